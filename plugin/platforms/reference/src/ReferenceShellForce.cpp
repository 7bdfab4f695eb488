/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "ReferenceShellForce.h"
#include "internal/ShellForceImpl.h"
#include "openmm/OpenMMException.h"
#include <algorithm>
#include <climits>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

using namespace OpenMMShell;
using namespace OpenMM;
using namespace std;

namespace {

/**
 * Energy and dU/dr of one spring.
 */
template <ShellForce::SpringLaw LAW>
inline void springLaw(double r, double stiffness, double restLength, double& energy, double& dEdR) {
    if (LAW == ShellForce::Cubic) {
        double x = r/restLength-1;
        double x3 = x*x*x;
        energy = 0.25*stiffness*restLength*restLength*x3*x;
        dEdR = stiffness*restLength*x3;
    }
    else {
        double dr = r-restLength;
        energy = 0.5*stiffness*dr*dr;
        dEdR = stiffness*dr;
    }
}

} // namespace

ReferenceShellForce::ReferenceShellForce() : numShells(0), law(ShellForce::Cubic), excitedStiffness(1.0), excitedLengthFactor(1.0),
        anyWindows(false), searchWindows(true), windowsReset(true), stepCount(0), lastStepCount(LLONG_MIN) {
}

void ReferenceShellForce::initialize(const ShellForce& force) {
    numShells = force.getNumShells();

    // Which shell each particle is in (from the triangles).

    int maxParticle = -1;
    for (int i = 0; i < force.getNumTriangles(); i++) {
        int shell, p1, p2, p3;
        force.getTriangleParameters(i, shell, p1, p2, p3);
        maxParticle = max(maxParticle, max(p1, max(p2, p3)));
    }
    vector<int> particleShell(maxParticle+1, -1);
    vector<int> trianglesInShell(numShells, 0);
    for (int i = 0; i < force.getNumTriangles(); i++) {
        int shell, p1, p2, p3;
        force.getTriangleParameters(i, shell, p1, p2, p3);
        particleShell[p1] = particleShell[p2] = particleShell[p3] = shell;
        trianglesInShell[shell]++;
    }

    // Triangles grouped by shell, in the order they were added.

    shellTriangleStart.assign(numShells+1, 0);
    for (int s = 0; s < numShells; s++)
        shellTriangleStart[s+1] = shellTriangleStart[s]+trianglesInShell[s];
    triangleParticles.resize(3*force.getNumTriangles());
    vector<int> next(shellTriangleStart.begin(), shellTriangleStart.end()-1);
    for (int i = 0; i < force.getNumTriangles(); i++) {
        int shell, p1, p2, p3;
        force.getTriangleParameters(i, shell, p1, p2, p3);
        int t = next[shell]++;
        triangleParticles[3*t] = p1;
        triangleParticles[3*t+1] = p2;
        triangleParticles[3*t+2] = p3;
    }
    vectorArea.resize(force.getNumTriangles());

    // Springs grouped by shell (last group: springs in no shell), in the order they were added.

    int numSprings = force.getNumSprings();
    vector<int> springGroup(numSprings);
    groupSpringStart.assign(numShells+2, 0);
    for (int i = 0; i < numSprings; i++) {
        int p1, p2;
        double stiffness, restLength;
        force.getSpringParameters(i, p1, p2, stiffness, restLength);
        int shell = (p1 <= maxParticle ? particleShell[p1] : -1);
        springGroup[i] = (shell >= 0 ? shell : numShells);
        groupSpringStart[springGroup[i]+1]++;
    }
    for (int g = 0; g <= numShells; g++)
        groupSpringStart[g+1] += groupSpringStart[g];
    springs.resize(numSprings);
    springSlot.resize(numSprings);
    next.assign(groupSpringStart.begin(), groupSpringStart.end()-1);
    for (int i = 0; i < numSprings; i++) {
        int slot = next[springGroup[i]]++;
        Spring& spring = springs[slot];
        force.getSpringParameters(i, spring.particle1, spring.particle2, spring.stiffness, spring.restLength);
        springSlot[i] = slot;
    }

    // Pressures, excitation, windows.

    shellPressure.resize(numShells);
    shellGain.resize(numShells);
    shellP0.resize(numShells);
    shellA0.resize(numShells);
    shellAmax.resize(numShells);
    copyParameters(force, vector<int>(), true);
    groupEnergy.assign(numShells+1, 0.0);
    shellArea.assign(numShells, numeric_limits<double>::quiet_NaN());
    shellPressureUsed.assign(numShells, numeric_limits<double>::quiet_NaN());
}

void ReferenceShellForce::copyParameters(const ShellForce& force, const vector<int>& changedSprings, bool windowsChanged) {
    if (force.getNumShells() != numShells || force.getNumSprings() != (int) springs.size() || 3*force.getNumTriangles() != (int) triangleParticles.size())
        throw OpenMMException("ShellForce: updateParametersInContext cannot change the number of shells, triangles or springs (create a new Context)");
    law = force.getSpringLaw();
    excitedStiffness = force.getExcitedStiffness();
    excitedLengthFactor = force.getExcitedLengthFactor();
    for (int s = 0; s < numShells; s++) {
        shellPressure[s] = force.getShellPressure(s);
        force.getShellFeedback(s, shellGain[s], shellP0[s], shellA0[s], shellAmax[s]);
    }
    for (int index : changedSprings) {
        Spring& spring = springs[springSlot[index]];
        int p1, p2;
        double stiffness, restLength;
        force.getSpringParameters(index, p1, p2, stiffness, restLength);
        if (min(p1, p2) != min(spring.particle1, spring.particle2) || max(p1, p2) != max(spring.particle1, spring.particle2))
            throw OpenMMException("ShellForce: updateParametersInContext cannot change the particles of spring "+to_string(index));
        spring.particle1 = p1;
        spring.particle2 = p2;
        spring.stiffness = stiffness;
        spring.restLength = restLength;
    }
    if (windowsChanged)
        copyWindows(force);
}

void ReferenceShellForce::copyWindows(const ShellForce& force) {
    ShellForceImpl::groupWindows(force, springSlot, windowStart, windowOn, windowOff);
    windowCursor.assign(windowStart.begin(), windowStart.end()-1);
    anyWindows = !windowOn.empty();
    windowsReset = true;
}

void ReferenceShellForce::beginEvaluation(long long step) {
    searchWindows = (windowsReset || step < lastStepCount);
    windowsReset = false;
    stepCount = step;
    lastStepCount = step;
}

double ReferenceShellForce::computeSprings(int group, const vector<Vec3>& positions, vector<Vec3>& forces, bool includeForces) {
    double energy = 0.0;
    const int first = groupSpringStart[group], last = groupSpringStart[group+1];
    const bool cubic = (law == ShellForce::Cubic);
    for (int slot = first; slot < last; slot++) {
        const Spring& spring = springs[slot];
        double stiffness = spring.stiffness, restLength = spring.restLength;
        if (anyWindows) {
            const int begin = windowStart[slot], end = windowStart[slot+1];
            if (begin < end) {
                int& cursor = windowCursor[slot];
                if (searchWindows)
                    cursor = upper_bound(windowOff.begin()+begin, windowOff.begin()+end, stepCount)-windowOff.begin();
                else
                    while (cursor < end && windowOff[cursor] <= stepCount)
                        cursor++;
                if (cursor < end && windowOn[cursor] <= stepCount) {
                    stiffness = excitedStiffness;
                    restLength *= excitedLengthFactor;
                }
            }
        }
        Vec3 delta = positions[spring.particle1]-positions[spring.particle2];
        double r = sqrt(delta.dot(delta));
        double springEnergy, dEdR;
        if (cubic)
            springLaw<ShellForce::Cubic>(r, stiffness, restLength, springEnergy, dEdR);
        else
            springLaw<ShellForce::Hookean>(r, stiffness, restLength, springEnergy, dEdR);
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

    const int first = shellTriangleStart[shell], last = shellTriangleStart[shell+1];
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

    double p = shellPressure[shell];
    if (shellGain[shell] != 0)
        p = shellP0[shell]*(1.0+shellGain[shell]*(area-shellA0[shell])/(shellAmax[shell]-shellA0[shell]));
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
