/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "CommonCalcShellForceKernel.h"
#include "ShellCommonKernelSources.h"
#include "openmm/OpenMMException.h"
#include "openmm/common/ComputeForceInfo.h"
#include "openmm/common/ContextSelector.h"
#include "internal/ShellForceImpl.h"
#include "openmm/internal/ContextImpl.h"
#include <algorithm>
#include <climits>
#include <limits>
#include <map>
#include <numeric>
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
    explicit ForceInfo(const ShellForce& force) {
        map<int, int> particleShell;
        groups.resize(force.getNumShells());
        for (int i = 0; i < force.getNumTriangles(); i++) {
            int shell, p[3];
            force.getTriangleParameters(i, shell, p[0], p[1], p[2]);
            for (int particle : p)
                if (particleShell.insert(make_pair(particle, shell)).second)
                    groups[shell].push_back(particle);
        }
        for (int i = 0; i < force.getNumSprings(); i++) {
            int p1, p2;
            double stiffness, restLength;
            force.getSpringParameters(i, p1, p2, stiffness, restLength);
            if (particleShell.count(p1) == 0)
                groups.push_back({p1, p2});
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

void CommonCalcShellForceKernel::initialize(const System& /*system*/, const ShellForce& force) {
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
    uploadWindows(force);

    // Triangles grouped by shell, in the order they were added; blocks of at most TrianglesPerBlock.

    vector<vector<mm_int4> > byShell(numShells);
    for (int i = 0; i < numTriangles; i++) {
        int shell, p1, p2, p3;
        force.getTriangleParameters(i, shell, p1, p2, p3);
        byShell[shell].push_back(mm_int4(p1, p2, p3, shell));
    }
    vector<mm_int4> triangleVector;
    vector<mm_int2> blockVector;
    vector<int> origin(numShells), blockStart(numShells+1, 0);
    for (int shell = 0; shell < numShells; shell++) {
        origin[shell] = byShell[shell][0].x;
        const int first = triangleVector.size();
        triangleVector.insert(triangleVector.end(), byShell[shell].begin(), byShell[shell].end());
        for (int start = first; start < (int) triangleVector.size(); start += TrianglesPerBlock)
            blockVector.push_back(mm_int2(start, min(start+TrianglesPerBlock, (int) triangleVector.size())));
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

    initializeArray(cc, shellPressure, numShells, mixedSize, "shellPressure");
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
    pressuresKernel->addArg(shellPressure);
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
    cc.addForce(new ForceInfo(force));
}

void CommonCalcShellForceKernel::copyExcitation(const ShellForce& force) {
    cubic = (force.getSpringLaw() == ShellForce::Cubic);
    excitedStiffness = force.getExcitedStiffness();
    excitedLengthFactor = force.getExcitedLengthFactor();
}

void CommonCalcShellForceKernel::uploadShells(const ShellForce& force) {
    vector<double> pressure(numShells);
    vector<mm_double4> feedback(numShells);
    for (int shell = 0; shell < numShells; shell++) {
        int gain;
        pressure[shell] = force.getShellPressure(shell);
        force.getShellFeedback(shell, gain, feedback[shell].y, feedback[shell].z, feedback[shell].w);
        feedback[shell].x = gain;
    }
    uploadPadded(shellPressure, pressure);
    uploadPadded(shellFeedback, feedback);
}

void CommonCalcShellForceKernel::uploadWindows(const ShellForce& force) {
    vector<int> identity(numSprings), start;
    iota(identity.begin(), identity.end(), 0);
    vector<long long> on, off;
    ShellForceImpl::groupWindows(force, identity, start, on, off);
    initializeArray(cc, windowOn, on.size(), sizeof(long long), "shellWindowOn");
    initializeArray(cc, windowOff, off.size(), sizeof(long long), "shellWindowOff");
    uploadPadded(windowStart, start);
    uploadPadded(windowOn, on);
    uploadPadded(windowOff, off);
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

void CommonCalcShellForceKernel::copyParametersToContext(ContextImpl& /*context*/, const ShellForce& force,
        const vector<int>& changedSprings, bool windowsChanged) {
    ContextSelector selector(cc);
    if (force.getNumShells() != numShells || force.getNumSprings() != numSprings || force.getNumTriangles() != numTriangles)
        throw OpenMMException("ShellForce: updateParametersInContext cannot change the number of shells, triangles or springs (create a new Context)");
    // Only the range of changed springs travels (as OpenMM does for its bonded forces).

    int first = numSprings, last = 0;
    for (int index : changedSprings) {
        int p1, p2;
        mm_int2& particles = springParticlesHost[index];
        force.getSpringParameters(index, p1, p2, springParametersHost[index].x, springParametersHost[index].y);
        if (min(p1, p2) != min(particles.x, particles.y) || max(p1, p2) != max(particles.x, particles.y))
            throw OpenMMException("ShellForce: updateParametersInContext cannot change the particles of spring "+to_string(index));
        particles = mm_int2(p1, p2);
        first = min(first, index);
        last = max(last, index+1);
    }
    if (first < last)
        springParticles.uploadSubArray(&springParticlesHost[first], first, last-first);
    uploadPairs(springParameters, springParametersHost, first, last);
    copyExcitation(force);
    uploadShells(force);
    if (windowsChanged)
        uploadWindows(force);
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
