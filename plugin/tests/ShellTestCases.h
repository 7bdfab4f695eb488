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
#include "ShellForce.h"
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
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace ShellTests {

using namespace OpenMM;
using namespace OpenMMShell;
using std::map;
using std::pair;
using std::string;
using std::vector;

/** Platform properties of the platform under test (precision, threads). */
typedef map<string, string> Properties;

/** A closed triangulated shell: outward counter-clockwise triangles and the springs along their edges. */
struct Mesh {
    vector<Vec3> positions;
    vector<int> triangles;  // three particles each
    vector<pair<int, int>> edges;
};

/** The octahedron's triangles subdivided `levels` times (8 * 4^levels triangles) on the sphere of
 * `radius`, every vertex then moved off the sphere by a fixed pattern so that no two springs or
 * triangles are alike. */
inline Mesh sphereMesh(int levels, double radius) {
    Mesh mesh;
    mesh.positions = {Vec3(1, 0, 0), Vec3(-1, 0, 0), Vec3(0, 1, 0), Vec3(0, -1, 0), Vec3(0, 0, 1), Vec3(0, 0, -1)};
    for (int x = 0; x < 2; x++)
        for (int y = 2; y < 4; y++)
            for (int z = 4; z < 6; z++) {
                const bool outward = ((x == 0) == (y == 2)) == (z == 4);
                mesh.triangles.insert(mesh.triangles.end(), {x, outward ? y : z, outward ? z : y});
            }
    for (int level = 0; level < levels; level++) {
        map<pair<int, int>, int> middle;
        auto midpoint = [&](int a, int b) {
            pair<int, int> key(std::min(a, b), std::max(a, b));
            auto found = middle.find(key);
            if (found != middle.end())
                return found->second;
            Vec3 m = (mesh.positions[a]+mesh.positions[b])*0.5;
            mesh.positions.push_back(m/std::sqrt(m.dot(m)));
            return middle[key] = (int) mesh.positions.size()-1;
        };
        vector<int> finer;
        for (size_t t = 0; t < mesh.triangles.size(); t += 3) {
            int a = mesh.triangles[t], b = mesh.triangles[t+1], c = mesh.triangles[t+2];
            int ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
            finer.insert(finer.end(), {a, ab, ca, ab, b, bc, ca, bc, c, ab, bc, ca});
        }
        mesh.triangles = finer;
    }
    for (size_t i = 0; i < mesh.positions.size(); i++)
        mesh.positions[i] = mesh.positions[i]*(radius*(1+0.05*std::sin(1.7*i+0.3)))
                            + Vec3(0.02*std::cos(1.0*i), 0.015*std::sin(2.0*i), 0.01*std::cos(3.0*i));
    map<pair<int, int>, bool> seen;
    for (size_t t = 0; t < mesh.triangles.size(); t += 3)
        for (int k = 0; k < 3; k++) {
            int a = mesh.triangles[t+k], b = mesh.triangles[t+(k+1)%3];
            if (!seen[pair<int, int>(std::min(a, b), std::max(a, b))]) {
                seen[pair<int, int>(std::min(a, b), std::max(a, b))] = true;
                mesh.edges.push_back(pair<int, int>(a, b));
            }
        }
    return mesh;
}

/** The rest length of spring k of a mesh: 0.9 times its length in the mesh, varied by spring. */
inline double restLength(const Mesh& mesh, int k) {
    Vec3 d = mesh.positions[mesh.edges[k].first]-mesh.positions[mesh.edges[k].second];
    return 0.9*std::sqrt(d.dot(d))*(1+0.05*std::sin(2.3*k));
}

/** Add `copies` shells of the mesh to the force and `copies` * n particles of mass `mass` to the system
 * (copy c shifted by c * 10 nm along x), each shell at `pressure`; returns their positions. */
inline vector<Vec3> addShells(System& system, ShellForce& force, const Mesh& mesh, int copies, double pressure,
                              double mass = 1.0) {
    vector<Vec3> positions;
    for (int c = 0; c < copies; c++) {
        const int first = system.getNumParticles(), shell = force.addShell(pressure);
        for (const Vec3& r : mesh.positions) {
            system.addParticle(mass);
            positions.push_back(r+Vec3(10.0*c, 0, 0));
        }
        for (size_t t = 0; t < mesh.triangles.size(); t += 3)
            force.addTriangle(shell, first+mesh.triangles[t], first+mesh.triangles[t+1], first+mesh.triangles[t+2]);
        for (size_t k = 0; k < mesh.edges.size(); k++)
            force.addSpring(first+mesh.edges[k].first, first+mesh.edges[k].second, 1.0+0.1*k/mesh.edges.size(),
                            restLength(mesh, k));
    }
    return positions;
}

/** The energy of a ShellForce at `positions`, from its formula: each spring's K l^2 (r/l - 1)^4 / 4 (cubic,
 * Eq. 8) or K (r - l)^2 / 2 (Hookean, Eq. 3), with its excited K and l where `excited` says so, and
 * -p 3V for each shell, p its constant pressure or the feedback law of its area. */
inline double formulaEnergy(const ShellForce& force, const vector<Vec3>& positions, const vector<bool>& excited,
                            vector<double>* areas = NULL) {
    double energy = 0.0;
    for (int k = 0; k < force.getNumSprings(); k++) {
        int p1, p2;
        double stiffness, rest;
        force.getSpringParameters(k, p1, p2, stiffness, rest);
        if (!excited.empty() && excited[k]) {
            stiffness = force.getExcitedStiffness();
            rest *= force.getExcitedLengthFactor();
        }
        Vec3 d = positions[p1]-positions[p2];
        double r = std::sqrt(d.dot(d));
        if (force.getSpringLaw() == ShellForce::Cubic)
            energy += 0.25*stiffness*rest*rest*std::pow(r/rest-1, 4);
        else
            energy += 0.5*stiffness*(r-rest)*(r-rest);
    }
    vector<double> area(force.getNumShells(), 0.0), volume(force.getNumShells(), 0.0);
    for (int t = 0; t < force.getNumTriangles(); t++) {
        int shell, a, b, c;
        force.getTriangleParameters(t, shell, a, b, c);
        Vec3 cross = (positions[b]-positions[a]).cross(positions[c]-positions[a]);
        area[shell] += 0.5*std::sqrt(cross.dot(cross));
        volume[shell] += positions[a].dot(positions[b].cross(positions[c]))/6.0;
    }
    for (int s = 0; s < force.getNumShells(); s++) {
        int gain;
        double p0, A0, Amax;
        force.getShellFeedback(s, gain, p0, A0, Amax);
        double p = (gain == 0 ? force.getShellPressure(s) : p0*(1+gain*(area[s]-A0)/(Amax-A0)));
        energy -= 3*p*volume[s];
    }
    if (areas != NULL)
        *areas = area;
    return energy;
}

inline double maxNorm(const vector<Vec3>& v) {
    double norm = 0.0;
    for (const Vec3& x : v)
        norm = std::max(norm, std::sqrt(x.dot(x)));
    return norm;
}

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

/** A mesh's triangles with one edge flipped, in two triangles after the first: (a, b, c) and (b, a, d) become
 * (c, a, d) and (d, b, c), where c and d are not yet joined, so that the surface stays closed. */
inline vector<int> flipOneEdge(const vector<int>& triangles) {
    auto joined = [&](int p, int q) {
        for (size_t t = 0; t < triangles.size(); t += 3)
            for (int k = 0; k < 3; k++)
                if ((triangles[t+k] == p && triangles[t+(k+1)%3] == q) || (triangles[t+k] == q && triangles[t+(k+1)%3] == p))
                    return true;
        return false;
    };
    for (size_t t1 = 3; t1 < triangles.size(); t1 += 3)
        for (int k1 = 0; k1 < 3; k1++) {
            const int a = triangles[t1+k1], b = triangles[t1+(k1+1)%3], c = triangles[t1+(k1+2)%3];
            for (size_t t2 = 3; t2 < triangles.size(); t2 += 3)
                for (int k2 = 0; k2 < 3; k2++) {
                    const int d = triangles[t2+(k2+2)%3];
                    if (triangles[t2+k2] == b && triangles[t2+(k2+1)%3] == a && !joined(c, d)) {
                        vector<int> flipped = triangles;
                        std::copy_n(vector<int>({c, a, d}).begin(), 3, flipped.begin()+t1);
                        std::copy_n(vector<int>({d, b, c}).begin(), 3, flipped.begin()+t2);
                        return flipped;
                    }
                }
        }
    throw OpenMMException("no edge to flip");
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

/** Load OpenMM's own platforms (CPU, OpenCL, ... from the wheel's plugin folder) and then the given
 * kernel libraries of the plugin, as openmm_shell.native does in Python (Reference first, so that a
 * platform derived from it gets only the kernels it lacks). */
inline void loadPlugins(const vector<string>& libraries) {
    Platform::loadPluginsFromDirectory(OPENMM_PLUGIN_DIR);
    for (const string& library : libraries)
        Platform::loadPluginLibrary(library);
}

/** Run every case on `platform`; prints one line per case; returns the exit status for CTest. */
inline int runAll(Platform& platform, const Properties& properties, double tolerance) {
    const pair<const char*, void (*)(Platform&, const Properties&, double)> cases[] = {
        {"forces are the energy's gradient", testForcesAreTheEnergysGradient},
        {"windows at their exact steps", testWindowsAtTheirExactSteps},
        {"feedback", testFeedback},
        {"shell copies", testShellCopies},
        {"shells alike but not copies", testShellsAlikeButNotCopies},
        {"updateParametersInContext", testUpdateParameters},
        {"integrator steps with unequal masses", testIntegratorStepWithUnequalMasses},
        {"a shell of 8192 triangles against Reference", testLargeShellMatchesReference},
        {"thermal noise: <m v^2> = kT, seeded", testThermalNoise},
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
