#ifndef OPENMM_SHELL_SHELLTESTCASES_H_
#define OPENMM_SHELL_SHELLTESTCASES_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

/**
 * The test cases every platform's kernels pass, written once; platforms/<name>/tests/Test<Name>Shell.cpp
 * runs them on its platform (CTest).  Each compares the kernels with something they did not compute:
 * the energy's formula evaluated here, central finite differences of the energy, the exact steps of a
 * window, the feedback law of Eqs. (12)-(13), the integrator's update of Eqs. (5)-(6) evaluated here,
 * and the Reference platform.
 */

#include "FrictionLeapfrogIntegrator.h"
#include "ShellTestSystems.h"
#include "ShellForce.h"
#include "ShellRecorder.h"
#include "openmm/Context.h"
#include "openmm/OpenMMException.h"
#include "openmm/Platform.h"
#include "openmm/State.h"
#include "openmm/System.h"
#include "openmm/VerletIntegrator.h"
#include "openmm/internal/AssertionUtilities.h"
#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace ShellTests {  // with the names ShellTestSystems.h brings into it

/** Energy against its formula and forces against central differences of the energy, for both spring
 * laws, on four shells at constant pressure (four copies: the CPU platform computes them vectorised). */
inline void testForcesAreTheEnergysGradient(Platform& platform, const Properties& properties, double tolerance) {
    for (ShellForce::SpringLaw law : {ShellForce::Cubic, ShellForce::Hookean}) {
        System system;
        ShellForce* force = new ShellForce();
        vector<Vec3> positions = addShells(system, *force, sphereMesh(1, 1.2), 4, 0.3);
        force->setShellPressure(1, 0.7);
        force->setShellPressure(3, -0.2);
        force->setSpringLaw(law);
        system.addForce(force);
        VerletIntegrator integrator(0.001);
        Context context(system, integrator, platform, properties);
        context.setPositions(positions);
        State state = context.getState(State::Energy | State::Forces);
        ASSERT_EQUAL_TOL(formulaEnergy(*force, positions, vector<bool>()), state.getPotentialEnergy(), tolerance);
        const double h = 1e-4, scale = maxNorm(state.getForces());
        for (int i = 0; i < system.getNumParticles(); i += 5)
            for (int k = 0; k < 3; k++) {
                vector<Vec3> moved = positions;
                moved[i][k] += h;
                double plus = formulaEnergy(*force, moved, vector<bool>());
                moved[i][k] -= 2*h;
                double minus = formulaEnergy(*force, moved, vector<bool>());
                ASSERT_EQUAL_TOL(-(plus-minus)/(2*h)/scale, state.getForces()[i][k]/scale, 1e-6);
            }
    }
}

/** Spring 3 has the window [5, 8) (added after its later one): excited at steps 5, 6 and 7 only, whichever way the step count got
 * there: the first evaluation of a Context (at the window's off step), steps forward one at a time,
 * setStepCount backwards and forwards again, and a checkpoint loaded at the off step.  Four copies of
 * the shell, the windows in the first and the last (the CPU platform computes copies vectorised). */
inline void testWindowsAtTheirExactSteps(Platform& platform, const Properties& properties, double tolerance) {
    System system;
    ShellForce* force = new ShellForce();
    vector<Vec3> positions = addShells(system, *force, sphereMesh(1, 1.2), 4, 0.2);
    const int last = 3*force->getNumSprings()/4;  // the last copy's first spring
    force->setExcitation(10.0, 0.5);
    force->addWindow(3, 12, 13);
    force->addWindow(3, 5, 8);
    force->addWindow(7, 0, 6);
    force->addWindow(last+5, 6, 7);
    system.addForce(force);
    VerletIntegrator integrator(0.001);
    Context context(system, integrator, platform, properties);
    context.setPositions(positions);
    auto expect = [&](long long step) {
        vector<bool> excited(force->getNumSprings(), false);
        excited[3] = (step >= 5 && step < 8) || step == 12;
        excited[7] = (step < 6);
        excited[last+5] = (step == 6);
        return formulaEnergy(*force, positions, excited);
    };
    auto check = [&](long long step, const string& how) {
        context.setStepCount(step);
        double energy = context.getState(State::Energy).getPotentialEnergy();
        if (std::fabs(energy-expect(step)) > tolerance*std::max(1.0, std::fabs(expect(step)))) {
            std::stringstream message;
            message << "window at step " << step << " (" << how << "): energy " << energy << ", expected " << expect(step);
            throw OpenMMException(message.str());
        }
    };
    check(8, "first evaluation, at an off step");
    for (long long step : {9LL, 10LL, 11LL, 12LL, 13LL})
        check(step, "forwards");
    for (long long step : {8LL, 7LL, 5LL, 4LL, 13LL, 6LL, 0LL, 6LL})
        check(step, "setStepCount back and forth");
    context.setStepCount(8);
    std::stringstream checkpoint;
    context.createCheckpoint(checkpoint);
    check(12, "before loading the checkpoint");
    context.loadCheckpoint(checkpoint);
    ASSERT_EQUAL(8, context.getStepCount());
    double energy = context.getState(State::Energy).getPotentialEnergy();
    ASSERT_EQUAL_TOL(expect(8), energy, tolerance);
    check(7, "after the checkpoint");
}

/** Negative and positive feedback (Eqs. 12-13) on four copies of a shell: the areas and pressures the
 * force reports, and its energy, against the law evaluated here at the area computed here. */
inline void testFeedback(Platform& platform, const Properties& properties, double tolerance) {
    System system;
    ShellForce* force = new ShellForce();
    vector<Vec3> positions = addShells(system, *force, sphereMesh(1, 1.2), 4, 0.1);
    force->setShellFeedback(0, -1, 0.1, 15.0, 40.0);
    force->setShellFeedback(1, 1, 0.2, 12.0, 30.0);
    force->setShellFeedback(3, -1, 0.3, 10.0, 50.0);
    system.addForce(force);
    VerletIntegrator integrator(0.001);
    Context context(system, integrator, platform, properties);
    context.setPositions(positions);
    vector<double> areas;
    double expected = formulaEnergy(*force, positions, vector<bool>(), &areas);
    ASSERT_EQUAL_TOL(expected, context.getState(State::Energy).getPotentialEnergy(), tolerance);
    vector<double> reportedAreas = force->getShellAreas(context), pressures = force->getShellPressures(context);
    const double p[4] = {0.1*(1-(areas[0]-15.0)/25.0), 0.2*(1+(areas[1]-12.0)/18.0), 0.1, 0.3*(1-(areas[3]-10.0)/40.0)};
    for (int s = 0; s < 4; s++) {
        ASSERT_EQUAL_TOL(areas[s], reportedAreas[s], tolerance);
        ASSERT_EQUAL_TOL(p[s], pressures[s], tolerance);
    }
}

/** Copies made by addShellCopies() give the forces of shells added one by one. */
inline void testShellCopies(Platform& platform, const Properties& properties, double tolerance) {
    const Mesh mesh = sphereMesh(1, 1.2);
    vector<Vec3> forces[2];
    for (int made = 0; made < 2; made++) {
        System system;
        ShellForce* force = new ShellForce();
        vector<Vec3> positions = addShells(system, *force, mesh, made == 0 ? 4 : 1, 0.3);
        force->setShellFeedback(0, -1, 0.3, 15.0, 40.0);
        if (made == 0)
            for (int s = 1; s < 4; s++)
                force->setShellFeedback(s, -1, 0.3, 15.0, 40.0);
        else {
            force->addShellCopies(0, 3, (int) mesh.positions.size());
            for (int c = 1; c < 4; c++)
                for (const Vec3& r : mesh.positions) {
                    system.addParticle(1.0);
                    positions.push_back(r+Vec3(10.0*c, 0, 0));
                }
        }
        ASSERT_EQUAL(4, force->getNumShells());
        system.addForce(force);
        VerletIntegrator integrator(0.001);
        Context context(system, integrator, platform, properties);
        context.setPositions(positions);
        forces[made] = context.getState(State::Forces).getForces();
    }
    const double scale = maxNorm(forces[0]);
    for (size_t i = 0; i < forces[0].size(); i++)
        for (int k = 0; k < 3; k++)
            ASSERT_EQUAL_TOL(forces[0][i][k]/scale, forces[1][i][k]/scale, tolerance);
}

/** addTriangles() and addSprings() (arrays) store what addTriangle() and addSpring() (one call each) store, so
 * four shells made either way give the same energy and forces bit for bit; a refused array call (rows that are
 * not whole, arrays of different lengths, a negative particle, a NaN stiffness in its last row) names what it
 * refused and adds nothing. */
inline void testArrayCalls(Platform& platform, const Properties& properties, double /*tolerance*/) {
    const Mesh mesh = sphereMesh(1, 1.2);
    const int n = mesh.positions.size(), springs = mesh.edges.size();
    System systems[2];
    ShellForce* forces[2] = {new ShellForce(), new ShellForce()};
    const vector<Vec3> positions = addShells(systems[0], *forces[0], mesh, 4, 0.3);
    for (int c = 0; c < 4; c++) {
        const int shell = forces[1]->addShell(0.3);
        vector<int> triangles, ends;
        vector<double> stiffness, lengths;
        for (int i : mesh.triangles)
            triangles.push_back(c*n+i);
        for (int k = 0; k < springs; k++) {
            ends.insert(ends.end(), {c*n+mesh.edges[k].first, c*n+mesh.edges[k].second});
            stiffness.push_back(1.0+0.1*k/springs);
            lengths.push_back(restLength(mesh, k));
        }
        for (int i = 0; i < n; i++)
            systems[1].addParticle(1.0);
        ASSERT_EQUAL(c*(int) mesh.triangles.size()/3, forces[1]->addTriangles(shell, triangles));
        ASSERT_EQUAL(c*springs, forces[1]->addSprings(ends, stiffness, lengths));
    }
    const ShellForce& loops = *forces[0];
    ShellForce& arrays = *forces[1];
    ASSERT_EQUAL(loops.getNumTriangles(), arrays.getNumTriangles());
    ASSERT_EQUAL(loops.getNumSprings(), arrays.getNumSprings());
    for (int t = 0; t < loops.getNumTriangles(); t++) {
        int s1, a1, b1, c1, s2, a2, b2, c2;
        loops.getTriangleParameters(t, s1, a1, b1, c1);
        arrays.getTriangleParameters(t, s2, a2, b2, c2);
        ASSERT(s1 == s2 && a1 == a2 && b1 == b2 && c1 == c2);
    }
    for (int k = 0; k < loops.getNumSprings(); k++) {
        int a1, b1, a2, b2;
        double k1, l1, k2, l2;
        loops.getSpringParameters(k, a1, b1, k1, l1);
        arrays.getSpringParameters(k, a2, b2, k2, l2);
        ASSERT(a1 == a2 && b1 == b2 && k1 == k2 && l1 == l2);
    }
    auto refused = [&](void (*call)(ShellForce&), const string& message) {
        const int triangles = arrays.getNumTriangles(), springCount = arrays.getNumSprings();
        try {
            call(arrays);
        }
        catch (const OpenMMException& e) {
            ASSERT_EQUAL(message, string(e.what()));
            ASSERT_EQUAL(triangles, arrays.getNumTriangles());
            ASSERT_EQUAL(springCount, arrays.getNumSprings());
            return;
        }
        throw OpenMMException("not refused: "+message);
    };
    refused([](ShellForce& f) { f.addTriangles(0, {0, 1, 2, 3}); },
            "ShellForce.addTriangles: triangleParticles holds 4 particle indices, not 3 per triangle");
    refused([](ShellForce& f) { f.addTriangles(0, {0, 1, 2, 3, -4, 5}); }, "ShellForce.addTriangles: particle2 -4 is negative (row 1)");
    refused([](ShellForce& f) { f.addTriangles(4, {0, 1, 2}); }, "ShellForce: shell index 4 out of range (there are 4)");
    refused([](ShellForce& f) { f.addSprings({0, 1, 2}, {1.0}, {1.0}); },
            "ShellForce.addSprings: springParticles holds 3 particle indices, not 2 per spring");
    refused([](ShellForce& f) { f.addSprings({0, 1, 2, 3}, {1.0, 1.0}, {1.0}); },
            "ShellForce.addSprings: 2 springs need 2 values of stiffness and of restLength, not 2 and 1");
    refused([](ShellForce& f) { f.addSprings({0, 1, 2, 3}, {1.0, std::nan("")}, {1.0, 1.0}); },
            "ShellForce.addSprings: stiffness must be finite and positive, not nan (row 1)");
    refused([](ShellForce& f) { f.addSprings({0, 1, 3, 3}, {1.0, 1.0}, {1.0, 1.0}); },
            "ShellForce.addSprings: the spring joins particle 3 to itself (row 1)");
    State states[2];
    for (int made = 0; made < 2; made++) {
        systems[made].addForce(forces[made]);
        VerletIntegrator integrator(0.001);
        Context context(systems[made], integrator, platform, properties);
        context.setPositions(positions);
        states[made] = context.getState(State::Energy | State::Forces);
    }
    ASSERT_EQUAL(states[0].getPotentialEnergy(), states[1].getPotentialEnergy());
    for (size_t i = 0; i < positions.size(); i++)
        for (int k = 0; k < 3; k++)
            ASSERT_EQUAL(states[0].getForces()[i][k], states[1].getForces()[i][k]);
}

/** updateParametersInContext on four copies: twice the parameters of two springs (one of them excited, one
 * with its particles given the other way round), a shell's pressure, another's feedback, the law and the
 * excitation, then a new window; the energy against the formula after each. */
inline void testUpdateParameters(Platform& platform, const Properties& properties, double tolerance) {
    System system;
    ShellForce* force = new ShellForce();
    vector<Vec3> positions = addShells(system, *force, sphereMesh(1, 1.2), 4, 0.2);
    const int spring = force->getNumSprings()/2+3;  // in the third shell
    force->addWindow(9, 0, 100);
    system.addForce(force);
    VerletIntegrator integrator(0.001);
    Context context(system, integrator, platform, properties);
    context.setPositions(positions);
    vector<bool> excited(force->getNumSprings(), false);
    excited[9] = true;
    auto check = [&]() {
        ASSERT_EQUAL_TOL(formulaEnergy(*force, positions, excited), context.getState(State::Energy).getPotentialEnergy(), tolerance);
    };
    check();
    int p1, p2;
    double stiffness, length;
    for (int round = 0; round < 2; round++) {  // the first update also copies the windows added before the Context
        force->getSpringParameters(spring, p1, p2, stiffness, length);
        force->setSpringParameters(spring, p2, p1, 3*stiffness, 0.8*length);
        force->getSpringParameters(9, p1, p2, stiffness, length);
        force->setSpringParameters(9, p1, p2, 2*stiffness, 1.1*length);
        force->setShellPressure(1, 0.45+0.1*round);
        force->setShellFeedback(2, 1, 0.15, 12.0+round, 30.0);
        force->setSpringLaw(round == 0 ? ShellForce::Hookean : ShellForce::Cubic);
        force->setExcitation(7.0+round, 0.6);
        force->updateParametersInContext(context);
        check();
    }
    force->addWindow(spring, 0, 50);
    force->updateParametersInContext(context);
    excited[spring] = true;
    check();
}

/** Four shells of one mesh's size that are not copies of shell 0, so that no platform may compute them as
 * copies: shells 1-3 have shell 0's springs and one edge of their triangles flipped, or shell 0's triangles
 * and two of its springs with the same first particle in the other order.  Energy and areas against the
 * formula. */
inline void testShellsAlikeButNotCopies(Platform& platform, const Properties& properties, double tolerance) {
    const Mesh mesh = sphereMesh(1, 1.2);
    const int n = mesh.positions.size();
    int first = 0, second = 1;  // two springs with the same first particle
    while (mesh.edges[first].first != mesh.edges[second].first)
        if (++second == (int) mesh.edges.size())
            second = ++first+1;
    for (bool flip : {true, false}) {
        const vector<int> triangles = (flip ? flipOneEdge(mesh.triangles) : mesh.triangles);
        vector<int> order(mesh.edges.size());
        for (size_t k = 0; k < order.size(); k++)
            order[k] = k;
        if (!flip)
            std::swap(order[first], order[second]);
        System system;
        ShellForce* force = new ShellForce();
        vector<Vec3> positions = addShells(system, *force, mesh, 1, 0.3);
        for (int s = 1; s < 4; s++) {
            const int offset = s*n, shell = force->addShell(0.3);
            for (int i = 0; i < n; i++) {
                system.addParticle(1.0);
                positions.push_back(mesh.positions[i]+Vec3(10.0*s, 0, 0));
            }
            for (size_t t = 0; t < triangles.size(); t += 3)
                force->addTriangle(shell, offset+triangles[t], offset+triangles[t+1], offset+triangles[t+2]);
            for (int k : order)
                force->addSpring(offset+mesh.edges[k].first, offset+mesh.edges[k].second, 1.0+0.1*k/mesh.edges.size(),
                                 restLength(mesh, k));
        }
        system.addForce(force);
        VerletIntegrator integrator(0.001);
        Context context(system, integrator, platform, properties);
        context.setPositions(positions);
        vector<double> areas;
        ASSERT_EQUAL_TOL(formulaEnergy(*force, positions, vector<bool>(), &areas),
                         context.getState(State::Energy).getPotentialEnergy(), tolerance);
        vector<double> reported = force->getShellAreas(context);
        for (int s = 0; s < 4; s++)
            ASSERT_EQUAL_TOL(areas[s], reported[s], tolerance);
        if (flip)
            ASSERT(std::fabs(areas[1]-areas[0]) > 1e-3*areas[0]);  // the flip changed the surface
    }
}

/** Three steps of the friction leapfrog (Eqs. 5-6) with unequal masses, none zero, the second with another
 * step size, the third with another friction, against the update evaluated here from the forces at the start of each step:
 * v' = e^(-zeta dt/m) v + e^(-zeta dt/2m) dt F/m, x' = x + dt v'; the step count and time advance. */
inline void testIntegratorStepWithUnequalMasses(Platform& platform, const Properties& properties, double tolerance) {
    System system;
    ShellForce* force = new ShellForce();
    const Mesh mesh = sphereMesh(1, 1.2);
    vector<Vec3> positions = addShells(system, *force, mesh, 2, 0.3);
    vector<Vec3> velocities;
    for (int i = 0; i < system.getNumParticles(); i++) {
        system.setParticleMass(i, 0.5+0.25*(i%7));
        velocities.push_back(Vec3(0.1*std::sin(1.0*i), 0.2*std::cos(2.0*i), 0.05*i/system.getNumParticles()));
    }
    system.addForce(force);
    FrictionLeapfrogIntegrator integrator(0.01, 6.0);
    Context context(system, integrator, platform, properties);
    context.setPositions(positions);
    context.setVelocities(velocities);
    double time = 0.0;
    for (int step = 0; step < 3; step++) {
        if (step == 1)
            integrator.setStepSize(0.004);
        if (step == 2)
            integrator.setFriction(2.5);
        const double dt = integrator.getStepSize(), friction = integrator.getFriction();
        State start = context.getState(State::Positions | State::Velocities | State::Forces);
        integrator.step(1);
        time += dt;
        State state = context.getState(State::Positions | State::Velocities);
        for (int i = 0; i < system.getNumParticles(); i++) {
            const double m = system.getParticleMass(i);
            Vec3 v = start.getVelocities()[i]*std::exp(-friction*dt/m)
                     + start.getForces()[i]*(std::exp(-friction*dt/(2*m))*dt/m);
            for (int k = 0; k < 3; k++) {
                ASSERT_EQUAL_TOL(v[k], state.getVelocities()[i][k], tolerance);
                ASSERT_EQUAL_TOL(start.getPositions()[i][k]+dt*v[k], state.getPositions()[i][k], tolerance);
            }
        }
        ASSERT_EQUAL(step+1, context.getStepCount());
        ASSERT_EQUAL_TOL(time, context.getTime(), 1e-12);
    }
}

/** A shell of 8192 triangles (more than a GPU kernel's block of 2048) and a small one, with and without
 * feedback, stepped with windows: areas, pressures and positions against the Reference platform. */
inline void testLargeShellMatchesReference(Platform& platform, const Properties& properties, double tolerance) {
    const Mesh large = sphereMesh(5, 4.0), small = sphereMesh(1, 1.2);
    for (int gain : {0, -1}) {
        vector<double> areas[2], pressures[2];
        vector<Vec3> final[2];
        for (int run = 0; run < 2; run++) {
            System system;
            ShellForce* force = new ShellForce();
            vector<Vec3> positions = addShells(system, *force, large, 1, 0.05);
            vector<Vec3> more = addShells(system, *force, small, 1, 0.2);
            positions.insert(positions.end(), more.begin(), more.end());
            if (gain != 0)
                force->setShellFeedback(0, gain, 0.05, 180.0, 400.0);
            force->setExcitation(10.0, 0.5);
            force->addWindow(11, 2, 6);
            system.addForce(force);
            FrictionLeapfrogIntegrator integrator(0.005, 6.0);
            Context context(system, integrator, run == 0 ? Platform::getPlatformByName("Reference") : platform,
                            run == 0 ? Properties() : properties);
            context.setPositions(positions);
            integrator.step(10);
            final[run] = context.getState(State::Positions).getPositions();
            areas[run] = force->getShellAreas(context);
            pressures[run] = force->getShellPressures(context);
        }
        for (int s = 0; s < 2; s++) {
            ASSERT_EQUAL_TOL(areas[0][s], areas[1][s], tolerance);
            ASSERT_EQUAL_TOL(pressures[0][s], pressures[1][s], tolerance);
        }
        for (size_t i = 0; i < final[0].size(); i++)
            ASSERT_EQUAL_VEC(final[0][i], final[1][i], tolerance);
    }
}

/** The friction leapfrog with kT > 0 (exact Ornstein-Uhlenbeck velocity step): free particles of four
 * masses started at rest reach <m v^2> = kT per coordinate, at gamma dt = 0.045 and 9 (a noise amplitude
 * of the Euler-Maruyama form, a missing factor 2 or a wrong mass fails one of them by far more than the
 * 5 standard errors allowed); the same seed gives the same steps, another seed other ones. */
inline void testThermalNoise(Platform& platform, const Properties& properties, double /*tolerance*/) {
    const int n = 2000, samples = 20;
    const double kT = 0.7, friction = 9.0;
    for (double dt : {0.005, 1.0}) {
        System system;
        for (int i = 0; i < n; i++)
            system.addParticle(0.5+0.5*(i%4));
        FrictionLeapfrogIntegrator integrator(dt, friction);
        integrator.setTemperature(kT);
        integrator.setNoiseSeed(12345);
        Context context(system, integrator, platform, properties);
        context.setPositions(vector<Vec3>(n, Vec3()));
        context.setVelocities(vector<Vec3>(n, Vec3()));
        const int every = std::max(1, (int) std::lround(1.0/dt)); // one time unit: gamma t >= 4.5, independent samples
        integrator.step(3*every);
        double sum[4] = {0, 0, 0, 0};
        for (int s = 0; s < samples; s++) {
            integrator.step(every);
            vector<Vec3> v = context.getState(State::Velocities).getVelocities();
            for (int i = 0; i < n; i++)
                sum[i%4] += system.getParticleMass(i)*v[i].dot(v[i])/kT;
        }
        const double perClass = 3.0*samples*n/4, error = std::sqrt(2.0/perClass);
        for (int c = 0; c < 4; c++)
            if (std::fabs(sum[c]/perClass-1) > 5*error) {
                std::stringstream message;
                message << "<m v^2>/kT = " << sum[c]/perClass << " for mass " << 0.5+0.5*c << " at dt = " << dt
                        << ", expected 1 within " << 5*error;
                throw OpenMMException(message.str());
            }
    }
    vector<Vec3> end[3];
    for (int run = 0; run < 3; run++) {
        System system;
        for (int i = 0; i < 10; i++)
            system.addParticle(1.0);
        FrictionLeapfrogIntegrator integrator(0.01, 6.0);
        integrator.setTemperature(0.5);
        integrator.setNoiseSeed(run < 2 ? 7 : 8);
        Context context(system, integrator, platform, properties);
        context.setPositions(vector<Vec3>(10, Vec3()));
        integrator.step(5);
        end[run] = context.getState(State::Positions).getPositions();
    }
    for (int i = 0; i < 10; i++)
        ASSERT_EQUAL_VEC(end[0][i], end[1][i], 0.0);
    ASSERT(end[0][0][0] != end[2][0][0]);
}

/** A ShellRecorder's rows: taken at the multiples of the interval while stepping, each shell's area and
 * pressure as the force reports them, the chosen triangles' areas and springs' lengths from the positions
 * (to the bit, as NumPy computes them), each by its getter and packed by getRows(), and the flags: a shell
 * with a vertex pushed through its centre (inverted triangles) or beyond the area bounds is flagged, and
 * step() stops after that row; a pressure bound above the pressures, or an inversion margin beyond any
 * rounding, flags every shell; bounds that are NaN, or a negative margin, are refused. */
inline void testRecorder(Platform& platform, const Properties& properties, double /*tolerance*/) {
    System system;
    ShellForce* force = new ShellForce();
    const Mesh mesh = sphereMesh(1, 1.2);
    vector<Vec3> positions = addShells(system, *force, mesh, 3, 0.1);
    force->setShellFeedback(0, -1, 0.1, 15.0, 40.0);
    system.addForce(force);
    FrictionLeapfrogIntegrator integrator(0.001, 1.0);
    Context context(system, integrator, platform, properties);
    context.setPositions(positions);
    const int T = (int) mesh.triangles.size()/3, M = (int) mesh.edges.size(), N = (int) mesh.positions.size();
    const vector<int> triangles = {0, T+5, 2*T+T-1}, springs = {3, M+7};
    ShellRecorder recorder(*force, triangles, springs, 1.0, 100.0);
    ASSERT_EQUAL(1+3*3+3+2, recorder.getRowSize());
    ASSERT_EQUAL(25, recorder.step(context, integrator, 25, 10));
    ASSERT_EQUAL(2, recorder.getNumRows());
    ASSERT(recorder.getSteps() == vector<long long>({10, 20}));
    ASSERT_EQUAL(6, (int) recorder.getAreas().size());
    ASSERT_EQUAL(6, (int) recorder.getFlags().size());
    ASSERT_EQUAL(6, (int) recorder.getTriangleAreas().size());
    ASSERT_EQUAL(4, (int) recorder.getSpringLengths().size());
    ASSERT_EQUAL(2*recorder.getRowSize(), (int) recorder.getRows().size());
    recorder.clearRows();
    ASSERT_EQUAL(0, recorder.getNumRows());
    ASSERT(recorder.getAreas().empty() && recorder.getRows().empty());
    ASSERT_EQUAL(5, recorder.step(context, integrator, 5, 10));  // to step 30: one row
    ASSERT(recorder.getSteps() == vector<long long>({30}));
    const vector<double> row = recorder.getRows(), rowAreas = recorder.getAreas(), rowPressures = recorder.getPressures();
    const vector<double> triangleAreas = recorder.getTriangleAreas(), springLengths = recorder.getSpringLengths();
    const vector<bool> flags = recorder.getFlags();
    ASSERT_EQUAL(30.0, row[0]);
    const vector<Vec3> x = context.getState(State::Positions).getPositions();
    const vector<double> areas = force->getShellAreas(context), pressures = force->getShellPressures(context);
    for (int s = 0; s < 3; s++) {
        ASSERT_EQUAL(areas[s], rowAreas[s]);
        ASSERT_EQUAL(pressures[s], rowPressures[s]);
        ASSERT(!flags[s]);
        ASSERT_EQUAL(areas[s], row[1+s]);
        ASSERT_EQUAL(pressures[s], row[4+s]);
        ASSERT_EQUAL(0.0, row[7+s]);
    }
    for (int i = 0; i < 3; i++) {
        int shell, a, b, c;
        force->getTriangleParameters(triangles[i], shell, a, b, c);
        const Vec3 u = x[b]-x[a], v = x[c]-x[a];
        const Vec3 n(0.5*(u[1]*v[2]-u[2]*v[1]), 0.5*(u[2]*v[0]-u[0]*v[2]), 0.5*(u[0]*v[1]-u[1]*v[0]));
        ASSERT_EQUAL(std::sqrt((n[0]*n[0]+n[1]*n[1])+n[2]*n[2]), triangleAreas[i]);
        ASSERT_EQUAL(triangleAreas[i], row[10+i]);
    }
    for (int i = 0; i < 2; i++) {
        int a, b;
        double stiffness, restLength;
        force->getSpringParameters(springs[i], a, b, stiffness, restLength);
        const Vec3 d = x[a]-x[b];
        ASSERT_EQUAL(std::sqrt((d[0]*d[0]+d[1]*d[1])+d[2]*d[2]), springLengths[i]);
        ASSERT_EQUAL(springLengths[i], row[13+i]);
    }
    const double lowest = *std::min_element(pressures.begin(), pressures.end());
    ShellRecorder pressureBound(*force, {}, {}, 1.0, 100.0, lowest), atPressure(*force, {}, {}, 1.0, 100.0, lowest*(1+1e-12));
    ASSERT(!pressureBound.record(context));
    ASSERT(atPressure.record(context));  // the shell of the lowest pressure, alone
    ASSERT(atPressure.getFlags() == vector<bool>({pressures[0] == lowest, pressures[1] == lowest, pressures[2] == lowest}));
    ShellRecorder wide(*force, {}, {}, 1.0, 100.0, 0.0, 1e3);
    ASSERT(wide.record(context));
    ASSERT(wide.getFlags() == vector<bool>({true, true, true}));
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (const auto& bounds : vector<vector<double>>({{nan, 100.0, 0.0, 1e-8}, {1.0, 100.0, nan, 1e-8}, {1.0, 100.0, 0.0, -1e-8},
                                                     {1.0, 100.0, 0.0, nan}, {100.0, 1.0, 0.0, 1e-8}})) {
        bool refused = false;
        try {
            ShellRecorder(*force, {}, {}, bounds[0], bounds[1], bounds[2], bounds[3]);
        }
        catch (const OpenMMException&) {
            refused = true;
        }
        ASSERT(refused);
    }
    vector<Vec3> folded = x;
    folded[N] = folded[N]*(-0.5)+Vec3(10.0, 0, 0)*1.5;  // shell 1's first vertex through its centre (shell 1 sits at x = 10)
    for (int i = 2*N; i < 3*N; i++)
        folded[i] = (folded[i]-Vec3(20.0, 0, 0))*3.0+Vec3(20.0, 0, 0);  // shell 2 swollen to 9 times its area
    context.setPositions(folded);
    recorder.clearRows();
    ASSERT_EQUAL(1, recorder.step(context, integrator, 15, 1));  // stops after the first, flagged, row
    ASSERT(recorder.getFlags() == vector<bool>({false, true, true}));
    ASSERT_EQUAL(0.0, recorder.getRows()[7]);
    ASSERT_EQUAL(1.0, recorder.getRows()[8]);
    ASSERT_EQUAL(1.0, recorder.getRows()[9]);
    ASSERT(recorder.record(context));
    ASSERT_EQUAL(2, recorder.getNumRows());
}

/** Run every case on `platform`; prints one line per case; returns the exit status for CTest. */
inline int runAll(Platform& platform, const Properties& properties, double tolerance) {
    const pair<const char*, void (*)(Platform&, const Properties&, double)> cases[] = {
        {"forces are the energy's gradient", testForcesAreTheEnergysGradient},
        {"windows at their exact steps", testWindowsAtTheirExactSteps},
        {"feedback", testFeedback},
        {"shell copies", testShellCopies},
        {"array calls store what the loop calls store", testArrayCalls},
        {"shells alike but not copies", testShellsAlikeButNotCopies},
        {"updateParametersInContext", testUpdateParameters},
        {"integrator steps with unequal masses", testIntegratorStepWithUnequalMasses},
        {"a shell of 8192 triangles against Reference", testLargeShellMatchesReference},
        {"thermal noise: <m v^2> = kT, seeded", testThermalNoise},
        {"recorded rows and flags", testRecorder},
    };
    int failed = 0;
    for (const auto& c : cases) {
        try {
            c.second(platform, properties, tolerance);
            std::cout << platform.getName() << ": " << c.first << ": passed" << std::endl;
        }
        catch (const std::exception& e) {
            std::cout << platform.getName() << ": " << c.first << ": FAILED: " << e.what() << std::endl;
            failed++;
        }
    }
    return failed == 0 ? 0 : 1;
}

} // namespace ShellTests

#endif /*OPENMM_SHELL_SHELLTESTCASES_H_*/
