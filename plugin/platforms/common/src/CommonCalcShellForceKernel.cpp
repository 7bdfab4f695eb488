/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "CommonCalcShellForceKernel.h"
#include "ShellCommonKernelSources.h"
#include "openmm/OpenMMException.h"
#include "openmm/common/ComputeForceInfo.h"
#include "openmm/common/ContextSelector.h"
#include "openmm/internal/ContextImpl.h"
#include <algorithm>
#include <climits>
#include <limits>
#include <map>
#include <string>
#include <utility>

using namespace OpenMMShell;
using namespace OpenMM;
using namespace std;

/**
 * What OpenMM's atom reordering needs to know: each shell (its particles) and each spring outside
 * a shell is a group, and no two groups are identical, so OpenMM never swaps the particles of two
 * shells (they differ in their windows and feedback, which the arrays here index by particle).
 */
class CommonCalcShellForceKernel::ForceInfo : public ComputeForceInfo {
public:
    explicit ForceInfo(const ShellLayout& layout) {
        for (int shell = 0; shell < layout.numShells; shell++)
            groups.push_back(vector<int>(layout.shellParticles.begin()+layout.shellParticleStart[shell],
                                         layout.shellParticles.begin()+layout.shellParticleStart[shell+1]));
        for (int slot = layout.groupSpringStart[layout.numShells]; slot < layout.groupSpringStart[layout.numShells+1]; slot++) {
            const pair<int, int>& ends = layout.springEnds[layout.slotSpring[slot]];
            groups.push_back({ends.first, ends.second});
        }
    }
    int getNumParticleGroups() {
        return groups.size();
    }
    void getParticlesInGroup(int index, vector<int>& particles) {
        particles = groups[index];
    }
    bool areGroupsIdentical(int group1, int group2) {
        return group1 == group2;
    }
private:
    vector<vector<int> > groups;
};

namespace {

/**
 * Size an array for count elements (at least one: a ComputeArray cannot be empty).
 */
void initializeArray(ComputeContext& cc, ComputeArray& array, int count, int elementSize, const string& name) {
    if (array.isInitialized())
        array.resize(max(count, 1));
    else
        array.initialize(cc, max(count, 1), elementSize, name);
}

template <class T>
void uploadPadded(ComputeArray& array, vector<T> values) {
    values.resize(array.getSize());
    array.upload(values, true);
}

/**
 * Upload values[first .. last) of double2 values into an array of real2 (float2 or double2).
 */
void uploadPairs(ComputeArray& array, const vector<mm_double2>& values, int first, int last) {
    if (first >= last)
        return;
    if (array.getElementSize() == sizeof(mm_double2)) {
        array.uploadSubArray(&values[first], first, last-first);
        return;
    }
    vector<mm_float2> converted(last-first);
    for (int i = first; i < last; i++)
        converted[i-first] = mm_float2((float) values[i].x, (float) values[i].y);
    array.uploadSubArray(&converted[0], first, last-first);
}

} // namespace

void CommonCalcShellForceKernel::initialize(const System& /*system*/, const ShellForce& force, const ShellLayout& layout) {
    ContextSelector selector(cc);
    if (cc.getNumContexts() > 1)
        throw OpenMMException("ShellForce runs on one device per Context on the "+getPlatform().getName()+" platform (set DeviceIndex to one device)");
    if (!cc.getSupports64BitGlobalAtomics())
        throw OpenMMException("ShellForce needs 64-bit atomic additions, which this "+getPlatform().getName()+" device does not have");
    numSprings = force.getNumSprings();
    numTriangles = force.getNumTriangles();
    numShells = force.getNumShells();
    const bool useDouble = cc.getUseDoublePrecision();
    const bool mixedIsDouble = useDouble || cc.getUseMixedPrecision();
    const int realSize = (useDouble ? sizeof(double) : sizeof(float));
    const int mixedSize = (mixedIsDouble ? sizeof(double) : sizeof(float));

    // Springs, in the order they were added.

    springParticlesHost.resize(numSprings);
    springParametersHost.resize(numSprings);
    for (int i = 0; i < numSprings; i++)
        force.getSpringParameters(i, springParticlesHost[i].x, springParticlesHost[i].y, springParametersHost[i].x, springParametersHost[i].y);
    initializeArray(cc, springParticles, numSprings, sizeof(mm_int2), "shellSpringParticles");
    initializeArray(cc, springParameters, numSprings, 2*realSize, "shellSpringParameters");
    uploadPadded(springParticles, springParticlesHost);
    uploadPairs(springParameters, springParametersHost, 0, numSprings);
    copyExcitation(force);
    initializeArray(cc, windowStart, numSprings+1, sizeof(int), "shellWindowStart");
    initializeArray(cc, windowCursor, numSprings, sizeof(int), "shellWindowCursor");
    uploadWindows(layout);

    // Triangles grouped by shell (the layout's order); blocks of at most TrianglesPerBlock.

    const vector<int>& particles = layout.triangleParticles;
    const vector<int>& triangleStart = layout.shellTriangleStart;
    vector<mm_int4> triangleVector;
    vector<mm_int2> blockVector;
    vector<int> origin(numShells), blockStart(numShells+1, 0);
    for (int shell = 0; shell < numShells; shell++) {
        origin[shell] = particles[3*triangleStart[shell]];
        for (int t = triangleStart[shell]; t < triangleStart[shell+1]; t++)
            triangleVector.push_back(mm_int4(particles[3*t], particles[3*t+1], particles[3*t+2], shell));
        for (int start = triangleStart[shell]; start < triangleStart[shell+1]; start += TrianglesPerBlock)
            blockVector.push_back(mm_int2(start, min(start+TrianglesPerBlock, triangleStart[shell+1])));
        blockStart[shell+1] = blockVector.size();
    }
    numBlocks = blockVector.size();
    initializeArray(cc, triangles, numTriangles, sizeof(mm_int4), "shellTriangles");
    initializeArray(cc, blockTriangles, numBlocks, sizeof(mm_int2), "shellBlockTriangles");
    initializeArray(cc, shellOrigin, numShells, sizeof(int), "shellOrigin");
    initializeArray(cc, shellBlockStart, numShells+1, sizeof(int), "shellBlockStart");
    initializeArray(cc, blockSums, numBlocks, 2*mixedSize, "shellBlockSums");
    uploadPadded(triangles, triangleVector);
    uploadPadded(blockTriangles, blockVector);
    uploadPadded(shellOrigin, origin);
    uploadPadded(shellBlockStart, blockStart);

    // Shells: pressure, feedback, and the results of the last evaluation (NaN before the first).

    initializeArray(cc, shellFeedback, numShells, 4*mixedSize, "shellFeedback");
    initializeArray(cc, shellArea, numShells, mixedSize, "shellArea");
    initializeArray(cc, shellPressureUsed, numShells, mixedSize, "shellPressureUsed");
    uploadShells(force);
    vector<double> notYet(numShells, numeric_limits<double>::quiet_NaN());
    uploadPadded(shellArea, notYet);
    uploadPadded(shellPressureUsed, notYet);

    // The kernels.

    map<string, string> defines;
    defines["PADDED_NUM_ATOMS"] = cc.intToString(cc.getPaddedNumAtoms());
    defines["SHELL_GROUP_SIZE"] = cc.intToString(ComputeContext::ThreadBlockSize);
    ComputeProgram program = cc.compileProgram(ShellCommonKernelSources::shellSprings+ShellCommonKernelSources::shellPressure, defines);
    springsKernel = program->createKernel("computeShellSprings");
    springsKernel->addArg(numSprings);
    springsKernel->addArg(cc.getPosq());
    springsKernel->addArg(cc.getLongForceBuffer());
    springsKernel->addArg(cc.getEnergyBuffer());
    springsKernel->addArg(springParticles);
    springsKernel->addArg(springParameters);
    springsKernel->addArg(windowStart);
    springsKernel->addArg(windowOn);
    springsKernel->addArg(windowOff);
    springsKernel->addArg(windowCursor);
    for (int i = 0; i < 5; i++)
        springsKernel->addArg(); // step, searchWindows, cubic, excitedStiffness, excitedLengthFactor: set in execute()
    blockSumsKernel = program->createKernel("computeShellBlockSums");
    blockSumsKernel->addArg(numBlocks);
    blockSumsKernel->addArg(cc.getPosq());
    blockSumsKernel->addArg(triangles);
    blockSumsKernel->addArg(blockTriangles);
    blockSumsKernel->addArg(shellOrigin);
    blockSumsKernel->addArg(blockSums);
    pressuresKernel = program->createKernel("computeShellPressures");
    pressuresKernel->addArg(numShells);
    pressuresKernel->addArg(shellBlockStart);
    pressuresKernel->addArg(blockSums);
    pressuresKernel->addArg(shellFeedback);
    pressuresKernel->addArg(shellArea);
    pressuresKernel->addArg(shellPressureUsed);
    pressuresKernel->addArg(cc.getEnergyBuffer());
    pressureForcesKernel = program->createKernel("applyShellPressure");
    pressureForcesKernel->addArg(numTriangles);
    pressureForcesKernel->addArg(cc.getPosq());
    pressureForcesKernel->addArg(triangles);
    pressureForcesKernel->addArg(shellPressureUsed);
    pressureForcesKernel->addArg(cc.getLongForceBuffer());
    lastStepCount = LLONG_MIN;
    cc.addForce(new ForceInfo(layout));
}

void CommonCalcShellForceKernel::copyExcitation(const ShellForce& force) {
    cubic = (force.getSpringLaw() == ShellForce::Cubic);
    excitedStiffness = force.getExcitedStiffness();
    excitedLengthFactor = force.getExcitedLengthFactor();
}

void CommonCalcShellForceKernel::uploadShells(const ShellForce& force) {
    vector<mm_double4> feedback(numShells);
    for (int shell = 0; shell < numShells; shell++) {
        int gain;
        force.getShellFeedback(shell, gain, feedback[shell].y, feedback[shell].z, feedback[shell].w);
        feedback[shell].x = gain;
    }
    uploadPadded(shellFeedback, feedback);
}

void CommonCalcShellForceKernel::uploadWindows(const ShellLayout& layout) {
    initializeArray(cc, windowOn, layout.windowOn.size(), sizeof(long long), "shellWindowOn");
    initializeArray(cc, windowOff, layout.windowOff.size(), sizeof(long long), "shellWindowOff");
    uploadPadded(windowStart, layout.windowStart);
    uploadPadded(windowOn, layout.windowOn);
    uploadPadded(windowOff, layout.windowOff);
    windowsReset = true;
}

double CommonCalcShellForceKernel::execute(ContextImpl& context, bool /*includeForces*/, bool /*includeEnergy*/) {
    ContextSelector selector(cc);
    const long long step = context.getStepCount();
    const bool useDouble = cc.getUseDoublePrecision();
    if (numSprings > 0) {
        springsKernel->setArg(10, step);
        springsKernel->setArg(11, (int) (windowsReset || step < lastStepCount));
        springsKernel->setArg(12, (int) cubic);
        if (useDouble) {
            springsKernel->setArg(13, excitedStiffness);
            springsKernel->setArg(14, excitedLengthFactor);
        }
        else {
            springsKernel->setArg(13, (float) excitedStiffness);
            springsKernel->setArg(14, (float) excitedLengthFactor);
        }
        springsKernel->execute(numSprings);
    }
    windowsReset = false;
    lastStepCount = step;
    if (numShells > 0) {
        blockSumsKernel->execute(numBlocks*ComputeContext::ThreadBlockSize, ComputeContext::ThreadBlockSize);
        pressuresKernel->execute(numShells*ComputeContext::ThreadBlockSize, ComputeContext::ThreadBlockSize);
        pressureForcesKernel->execute(numTriangles);
    }
    return 0.0;
}

void CommonCalcShellForceKernel::copyParametersToContext(ContextImpl& /*context*/, const ShellForce& force, const ShellLayout& layout,
        const vector<int>& changedSprings, bool windowsChanged) {
    ContextSelector selector(cc);
    // Only the range of changed springs travels (as OpenMM does for its bonded forces).

    int first = numSprings, last = 0;
    for (int index : changedSprings) {
        mm_int2& particles = springParticlesHost[index];
        force.getSpringParameters(index, particles.x, particles.y, springParametersHost[index].x, springParametersHost[index].y);
        first = min(first, index);
        last = max(last, index+1);
    }
    if (first < last)
        springParticles.uploadSubArray(&springParticlesHost[first], first, last-first);
    uploadPairs(springParameters, springParametersHost, first, last);
    copyExcitation(force);
    uploadShells(force);
    if (windowsChanged)
        uploadWindows(layout);
}

vector<double> CommonCalcShellForceKernel::downloadShellValues(const ComputeArray& array) const {
    ContextSelector selector(cc);
    vector<double> values;
    array.download(values, true);
    values.resize(numShells);
    return values;
}

vector<double> CommonCalcShellForceKernel::getShellAreas() const {
    return downloadShellValues(shellArea);
}

vector<double> CommonCalcShellForceKernel::getShellPressures() const {
    return downloadShellValues(shellPressureUsed);
}
