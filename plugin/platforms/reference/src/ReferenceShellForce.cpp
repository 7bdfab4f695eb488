/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "ReferenceShellForce.h"
#include "internal/ShellLaws.h"
#include <cmath>
#include <limits>

using namespace OpenMMShell;
using namespace OpenMM;
using namespace std;

ReferenceShellForce::ReferenceShellForce() : layout(NULL), numShells(0), law(ShellForce::Cubic), excitedStiffness(1.0),
        excitedLengthFactor(1.0), stepCount(0) {
}

void ReferenceShellForce::initialize(const ShellForce& force, const ShellLayout& shellLayout) {
    layout = &shellLayout;
    numShells = force.getNumShells();
    vectorArea.resize(force.getNumTriangles());
    springs.resize(force.getNumSprings());
    for (int slot = 0; slot < (int) springs.size(); slot++) {
        Spring& spring = springs[slot];
        force.getSpringParameters(layout->slotSpring[slot], spring.particle1, spring.particle2, spring.stiffness, spring.restLength);
    }
    shellGain.resize(numShells);
    shellP0.resize(numShells);
    shellA0.resize(numShells);
    shellAmax.resize(numShells);
    windowCursor.resize(numShells+1);
    copyParameters(force, vector<int>(), true);
    groupEnergy.assign(numShells+1, 0.0);
    shellArea.assign(numShells, numeric_limits<double>::quiet_NaN());
    shellPressureUsed.assign(numShells, numeric_limits<double>::quiet_NaN());
}

void ReferenceShellForce::copyParameters(const ShellForce& force, const vector<int>& changedSprings, bool windowsChanged) {
    law = force.getSpringLaw();
    excitedStiffness = force.getExcitedStiffness();
    excitedLengthFactor = force.getExcitedLengthFactor();
    for (int s = 0; s < numShells; s++)
        force.getShellFeedback(s, shellGain[s], shellP0[s], shellA0[s], shellAmax[s]);
    for (int index : changedSprings) {
        Spring& spring = springs[layout->springSlot[index]];
        force.getSpringParameters(index, spring.particle1, spring.particle2, spring.stiffness, spring.restLength);
    }
    if (windowsChanged)
        copyWindows();
}

void ReferenceShellForce::copyWindows() {
    const vector<ShellTransition>& transitions = layout->transitions;
    const vector<int>& start = layout->groupTransitionStart;
    for (int g = 0; g <= numShells; g++)
        windowCursor[g].assign(transitions.data()+start[g], transitions.data()+start[g+1],
                               layout->groupSpringStart[g+1]-layout->groupSpringStart[g]);
}

void ReferenceShellForce::beginEvaluation(long long step) {
    stepCount = step;
}

double ReferenceShellForce::computeSprings(int group, const vector<Vec3>& positions, vector<Vec3>& forces, bool includeForces) {
    double energy = 0.0;
    const int first = layout->groupSpringStart[group], last = layout->groupSpringStart[group+1];
    const bool cubic = (law == ShellForce::Cubic);
    ShellWindowCursor& windows = windowCursor[group];
    const bool anyWindows = !windows.empty();
    if (anyWindows)
        windows.advance(stepCount, [](int /*index*/) {});
    for (int slot = first; slot < last; slot++) {
        const Spring& spring = springs[slot];
        double stiffness = spring.stiffness, restLength = spring.restLength;
        if (anyWindows && windows.isExcited(slot-first)) {
            stiffness = excitedStiffness;
            restLength *= excitedLengthFactor;
        }
        Vec3 delta = positions[spring.particle1]-positions[spring.particle2];
        double r = sqrt(delta.dot(delta));
        double springEnergy, dEdR;
        if (cubic)
            shellSpringLaw<true>(r, stiffness, restLength, springEnergy, dEdR);
        else
            shellSpringLaw<false>(r, stiffness, restLength, springEnergy, dEdR);
        energy += springEnergy;
        if (includeForces && r > 0) {
            Vec3 f = delta*(-dEdR/r);
            forces[spring.particle1] += f;
            forces[spring.particle2] -= f;
        }
    }
    return energy;
}

void ReferenceShellForce::computeShell(int shell, const vector<Vec3>& positions, vector<Vec3>& forces, bool includeForces) {
    double energy = computeSprings(shell, positions, forces, includeForces);

    // Area and volume.  With a_T n_T = (r_b - r_a) x (r_c - r_a) / 2 and any point c,
    // V = (1/3) sum_T (r_a - c) . a_T n_T on a closed surface; c = the shell's first vertex.

    const vector<int>& triangleParticles = layout->triangleParticles;
    const int first = layout->shellTriangleStart[shell], last = layout->shellTriangleStart[shell+1];
    const Vec3 center = positions[triangleParticles[3*first]];
    double area = 0.0, volume3 = 0.0;
    for (int t = first; t < last; t++) {
        const Vec3& ra = positions[triangleParticles[3*t]];
        const Vec3& rb = positions[triangleParticles[3*t+1]];
        const Vec3& rc = positions[triangleParticles[3*t+2]];
        Vec3 an = (rb-ra).cross(rc-ra)*0.5;
        vectorArea[t] = an;
        area += sqrt(an.dot(an));
        volume3 += (ra-center).dot(an);
    }

    // Pressure: constant or area feedback.  Energy -3 p V; force p a_T n_T on each vertex of T.

    const double p = shellFeedbackPressure(shellP0[shell], shellGain[shell], shellA0[shell], shellAmax[shell], area);
    energy -= p*volume3;
    if (includeForces && p != 0.0) {
        for (int t = first; t < last; t++) {
            Vec3 f = vectorArea[t]*p;
            forces[triangleParticles[3*t]] += f;
            forces[triangleParticles[3*t+1]] += f;
            forces[triangleParticles[3*t+2]] += f;
        }
    }
    groupEnergy[shell] = energy;
    shellArea[shell] = area;
    shellPressureUsed[shell] = p;
}

void ReferenceShellForce::computeLooseSprings(const vector<Vec3>& positions, vector<Vec3>& forces, bool includeForces) {
    groupEnergy[numShells] = computeSprings(numShells, positions, forces, includeForces);
}

double ReferenceShellForce::getTotalEnergy() const {
    double energy = 0.0;
    for (double e : groupEnergy)
        energy += e;
    return energy;
}
