/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "CpuCalcShellForceKernel.h"
#include "openmm/internal/ContextImpl.h"
#include "openmm/internal/ThreadPool.h"
#include <algorithm>
#include <atomic>
#include <cstdlib>

using namespace OpenMMShell;
using namespace OpenMM;
using namespace std;

int CpuCalcShellForceKernel::getDefaultMinShellsForThreads() {
    return 32;
}

void CpuCalcShellForceKernel::initialize(const System& system, const ShellForce& force) {
    ReferenceCalcShellForceKernel::initialize(system, force);
    minShellsForThreads = getDefaultMinShellsForThreads();
    const char* value = getenv("OPENMM_SHELL_CPU_MIN_SHELLS");
    if (value != NULL && *value != '\0')
        minShellsForThreads = max(1, atoi(value));
}

double CpuCalcShellForceKernel::execute(ContextImpl& context, bool includeForces, bool /*includeEnergy*/) {
    const vector<Vec3>& positions = *data.positions;
    vector<Vec3>& forces = *data.forces;
    ThreadPool& threads = cpuData.threads;
    const int numShells = shellForce.getNumShells();
    const int numThreads = threads.getNumThreads();
    shellForce.beginEvaluation(context.getStepCount());
    if (numThreads < 2 || numShells < minShellsForThreads) {
        for (int shell = 0; shell < numShells; shell++)
            shellForce.computeShell(shell, positions, forces, includeForces);
    }
    else {
        // Shells are handed out in chunks; which thread takes a shell does not change its result.
        const int chunk = max(1, numShells/(4*numThreads));
        atomic<int> nextShell(0);
        threads.execute([&](ThreadPool& /*pool*/, int /*threadIndex*/) {
            while (true) {
                int first = nextShell.fetch_add(chunk);
                if (first >= numShells)
                    break;
                int last = min(numShells, first+chunk);
                for (int shell = first; shell < last; shell++)
                    shellForce.computeShell(shell, positions, forces, includeForces);
            }
        });
        threads.waitForThreads();
    }
    shellForce.computeLooseSprings(positions, forces, includeForces);
    return shellForce.getTotalEnergy();
}
