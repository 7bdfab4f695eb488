/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "CpuCalcShellForceKernel.h"
#include "internal/ShellForceImpl.h"
#include "openmm/internal/ContextImpl.h"
#include "openmm/internal/ThreadPool.h"
#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <functional>

using namespace OpenMMShell;
using namespace OpenMM;
using namespace std;

namespace {

/**
 * Run work(item, threadIndex) for item = 0 .. numItems-1, on the pool's threads in chunks when
 * threaded, else in order on the calling thread (thread index 0).
 */
void forEachItem(ThreadPool& threads, int numItems, bool threaded, const function<void (int, int)>& work) {
    if (!threaded) {
        for (int item = 0; item < numItems; item++)
            work(item, 0);
        return;
    }
    // Which thread takes an item does not change its result.
    const int chunk = max(1, numItems/(4*threads.getNumThreads()));
    atomic<int> nextItem(0);
    threads.execute([&](ThreadPool& /*pool*/, int threadIndex) {
        while (true) {
            int first = nextItem.fetch_add(chunk);
            if (first >= numItems)
                break;
            for (int item = first; item < min(numItems, first+chunk); item++)
                work(item, threadIndex);
        }
    });
    threads.waitForThreads();
}

} // namespace

int CpuCalcShellForceKernel::getDefaultMinShellsForThreads() {
    return 64;
}

int CpuCalcShellForceKernel::getMinShellsForBatch() {
    return 4;
}

void CpuCalcShellForceKernel::initialize(const System& system, const ShellForce& force, const ShellLayout& layout) {
    ReferenceCalcShellForceKernel::initialize(system, force, layout);
    minShellsForThreads = getDefaultMinShellsForThreads();
    const char* value = getenv("OPENMM_SHELL_CPU_MIN_SHELLS");
    if (value != NULL && *value != '\0')
        minShellsForThreads = max(1, atoi(value));
    batched = (force.getNumShells() >= getMinShellsForBatch() &&
               batch.initialize(force, layout, shellForce, cpuData.threads.getNumThreads()));
    const vector<int>& springStart = layout.groupSpringStart;
    holdsAll = (batched && springStart[force.getNumShells()+1] == springStart[force.getNumShells()] &&
                batch.holdsAllParticles(system.getNumParticles()));
}

CpuCalcShellForceKernel* CpuCalcShellForceKernel::getSoleShellKernel(ContextImpl& context, int groups) {
    if (context.getSystem().getNumForces() != 1)
        return NULL;
    ShellForceImpl* impl = dynamic_cast<ShellForceImpl*>(context.getForceImpls()[0]);
    if (impl == NULL || (groups&(1<<impl->getOwner().getForceGroup())) == 0)
        return NULL;
    CpuCalcShellForceKernel* kernel = dynamic_cast<CpuCalcShellForceKernel*>(&impl->getKernel().getImpl());
    return (kernel != NULL && kernel->holdsAll ? kernel : NULL);
}

void CpuCalcShellForceKernel::executeSteps(ContextImpl& context, int steps, const vector<double>& velocityScale,
        const vector<double>& forceScale, const vector<double>& noiseScale, const CpuShellBatch::LeapfrogStep& leapfrog) {
    batch.setLeapfrogScales(velocityScale, forceScale, noiseScale);
    const long long firstStep = context.getStepCount();
    // One hand-over for all the steps: each block is independent of the others through all of them.
    const bool threaded = (cpuData.threads.getNumThreads() > 1 && batch.getNumBlocks() > 1);
    forEachItem(cpuData.threads, batch.getNumBlocks(), threaded, [&](int block, int thread) {
        batch.stepBlock(block, thread, firstStep, steps, leapfrog, *data.positions, *data.velocities, *data.forces);
    });
}

double CpuCalcShellForceKernel::execute(ContextImpl& context, bool includeForces, bool /*includeEnergy*/) {
    const vector<Vec3>& positions = *data.positions;
    vector<Vec3>& forces = *data.forces;
    const int numShells = shellForce.getNumShells();
    const bool threaded = (cpuData.threads.getNumThreads() > 1 && numShells >= minShellsForThreads);
    shellForce.beginEvaluation(context.getStepCount());
    if (!batched) {
        forEachItem(cpuData.threads, numShells, threaded, [&](int shell, int /*thread*/) {
            shellForce.computeShell(shell, positions, forces, includeForces);
        });
        shellForce.computeLooseSprings(positions, forces, includeForces);
        return shellForce.getTotalEnergy();
    }
    batch.beginEvaluation(context.getStepCount());
    forEachItem(cpuData.threads, batch.getNumBlocks(), threaded, [&](int block, int thread) {
        batch.computeBlock(block, thread, positions, forces, includeForces);
    });
    shellForce.computeLooseSprings(positions, forces, includeForces);
    double energy = 0.0;
    for (double shellEnergy : batch.getShellEnergies())
        energy += shellEnergy;
    return energy+shellForce.getLooseSpringsEnergy();
}

void CpuCalcShellForceKernel::copyParametersToContext(ContextImpl& context, const ShellForce& force, const ShellLayout& layout,
        const vector<int>& changedSprings, bool windowsChanged) {
    ReferenceCalcShellForceKernel::copyParametersToContext(context, force, layout, changedSprings, windowsChanged);
    if (batched)
        batch.copyParameters(force, windowsChanged);
}

vector<double> CpuCalcShellForceKernel::getShellAreas() const {
    return batched ? batch.getShellAreas() : ReferenceCalcShellForceKernel::getShellAreas();
}

vector<double> CpuCalcShellForceKernel::getShellPressures() const {
    return batched ? batch.getShellPressures() : ReferenceCalcShellForceKernel::getShellPressures();
}
