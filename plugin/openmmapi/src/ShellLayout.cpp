/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "internal/ShellLayout.h"
#include <algorithm>

using namespace OpenMMShell;
using namespace std;

namespace {

/**
 * counts[0 .. n) -> their running sums from 0, n+1 values (start[i] .. start[i+1] is item i's range).
 */
vector<int> startsOf(const vector<int>& counts) {
    vector<int> start(counts.size()+1, 0);
    for (size_t i = 0; i < counts.size(); i++)
        start[i+1] = start[i]+counts[i];
    return start;
}

} // namespace

void ShellLayout::initialize(const ShellForce& force, vector<int> shellOfParticle) {
    numShells = force.getNumShells();
    particleShell = move(shellOfParticle);

    // Each shell's particles, ascending.

    vector<int> count(numShells, 0);
    for (int shell : particleShell)
        if (shell >= 0)
            count[shell]++;
    shellParticleStart = startsOf(count);
    shellParticles.resize(shellParticleStart[numShells]);
    vector<int> next(shellParticleStart.begin(), shellParticleStart.end()-1);
    for (int p = 0; p < (int) particleShell.size(); p++)
        if (particleShell[p] >= 0)
            shellParticles[next[particleShell[p]]++] = p;

    // Triangles grouped by shell, in the order they were added.

    count.assign(numShells, 0);
    for (int i = 0; i < force.getNumTriangles(); i++) {
        int shell, p1, p2, p3;
        force.getTriangleParameters(i, shell, p1, p2, p3);
        count[shell]++;
    }
    shellTriangleStart = startsOf(count);
    triangleParticles.resize(3*force.getNumTriangles());
    next.assign(shellTriangleStart.begin(), shellTriangleStart.end()-1);
    for (int i = 0; i < force.getNumTriangles(); i++) {
        int shell, p[3];
        force.getTriangleParameters(i, shell, p[0], p[1], p[2]);
        copy(p, p+3, triangleParticles.begin()+3*next[shell]++);
    }

    // Springs grouped by shell (last group: springs in no shell), in the order they were added.

    const int numSprings = force.getNumSprings();
    vector<int> springGroup(numSprings);
    springEnds.resize(numSprings);
    count.assign(numShells+1, 0);
    for (int i = 0; i < numSprings; i++) {
        int p1, p2;
        double stiffness, restLength;
        force.getSpringParameters(i, p1, p2, stiffness, restLength);
        springEnds[i] = make_pair(min(p1, p2), max(p1, p2));
        springGroup[i] = (particleShell[p1] >= 0 ? particleShell[p1] : numShells);
        count[springGroup[i]]++;
    }
    groupSpringStart = startsOf(count);
    springSlot.resize(numSprings);
    slotSpring.resize(numSprings);
    next.assign(groupSpringStart.begin(), groupSpringStart.end()-1);
    for (int i = 0; i < numSprings; i++) {
        springSlot[i] = next[springGroup[i]]++;
        slotSpring[springSlot[i]] = i;
    }
    findCopies();
    updateWindows(force);
}

void ShellLayout::findCopies() {
    // Shell s must be shell 0 shifted by offset[s], its particles past those of shell s-1.

    shellsAreCopies = false;
    shellOffset.assign(numShells, 0);
    if (numShells == 0)
        return;
    const int T = shellTriangleStart[1], S = groupSpringStart[1];
    const int span = shellParticles[shellParticleStart[1]-1]-shellParticles[0]+1;
    for (int s = 1; s < numShells; s++) {
        const int offset = shellOffset[s] = triangleParticles[3*shellTriangleStart[s]]-triangleParticles[0];
        if (shellTriangleStart[s+1]-shellTriangleStart[s] != T || groupSpringStart[s+1]-groupSpringStart[s] != S ||
                offset-shellOffset[s-1] < span)
            return;
        for (int i = 0; i < 3*T; i++)
            if (triangleParticles[3*shellTriangleStart[s]+i] != triangleParticles[i]+offset)
                return;
        for (int j = 0; j < S; j++) {
            const pair<int, int>& ends = springEnds[slotSpring[groupSpringStart[s]+j]];
            const pair<int, int>& base = springEnds[slotSpring[j]];
            if (ends.first != base.first+offset || ends.second != base.second+offset)
                return;
        }
    }
    shellsAreCopies = true;
}

void ShellLayout::updateWindows(const ShellForce& force) {
    // Windows by spring, sorted by onStep.

    const int numSprings = springSlot.size();
    vector<int> count(numSprings, 0);
    for (int i = 0; i < force.getNumWindows(); i++) {
        int spring;
        long long onStep, offStep;
        force.getWindowParameters(i, spring, onStep, offStep);
        count[spring]++;
    }
    windowStart = startsOf(count);
    vector<pair<long long, long long> > windows(windowStart[numSprings]);
    vector<int> next(windowStart.begin(), windowStart.end()-1);
    for (int i = 0; i < force.getNumWindows(); i++) {
        int spring;
        long long onStep, offStep;
        force.getWindowParameters(i, spring, onStep, offStep);
        windows[next[spring]++] = make_pair(onStep, offStep);
    }
    windowOn.resize(windows.size());
    windowOff.resize(windows.size());
    for (int i = 0; i < numSprings; i++) {
        sort(windows.begin()+windowStart[i], windows.begin()+windowStart[i+1]);
        for (int w = windowStart[i]; w < windowStart[i+1]; w++) {
            windowOn[w] = windows[w].first;
            windowOff[w] = windows[w].second;
        }
    }

    // Each group's transitions (onStep: +1, offStep: -1), sorted by step.

    transitions.clear();
    transitions.reserve(2*windows.size());
    groupTransitionStart.assign(numShells+2, 0);
    for (int g = 0; g <= numShells; g++) {
        for (int slot = groupSpringStart[g]; slot < groupSpringStart[g+1]; slot++) {
            const int spring = slotSpring[slot], index = slot-groupSpringStart[g];
            for (int w = windowStart[spring]; w < windowStart[spring+1]; w++) {
                transitions.push_back({windowOn[w], index, 1});
                transitions.push_back({windowOff[w], index, -1});
            }
        }
        groupTransitionStart[g+1] = transitions.size();
        stable_sort(transitions.begin()+groupTransitionStart[g], transitions.end(), [](const ShellTransition& a, const ShellTransition& b) {
            return a.step < b.step;
        });
    }
}
