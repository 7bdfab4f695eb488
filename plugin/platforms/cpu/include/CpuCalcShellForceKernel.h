#ifndef OPENMM_SHELL_CPUCALCSHELLFORCEKERNEL_H_
#define OPENMM_SHELL_CPUCALCSHELLFORCEKERNEL_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "ReferenceCalcShellForceKernel.h"
#include "openmm/cpu/CpuPlatform.h"
#include <vector>

namespace OpenMMShell {

/**
 * This kernel is invoked by ShellForce to calculate the forces acting on the system (CPU platform).
 *
 * With at least getMinShellsForThreads() shells and more than one thread, shells are handed out to
 * the platform's ThreadPool; each shell is computed entirely by one thread, in the same order and
 * with the same arithmetic as on the Reference platform, writing the forces of its own particles
 * only, so results do not depend on the number of threads.  With fewer shells the thread pool's
 * fixed cost per evaluation exceeds the work, and shells are computed on the calling thread.
 *
 * The threshold can be overridden with the environment variable OPENMM_SHELL_CPU_MIN_SHELLS
 * (read when the Context is created).
 */
class CpuCalcShellForceKernel : public ReferenceCalcShellForceKernel {
public:
    CpuCalcShellForceKernel(std::string name, const OpenMM::Platform& platform, OpenMM::ReferencePlatform::PlatformData& data,
            OpenMM::CpuPlatform::PlatformData& cpuData) : ReferenceCalcShellForceKernel(name, platform, data), cpuData(cpuData), minShellsForThreads(0) {
    }
    void initialize(const OpenMM::System& system, const ShellForce& force);
    double execute(OpenMM::ContextImpl& context, bool includeForces, bool includeEnergy);
    /**
     * The default number of shells from which the thread pool is used: 32, the crossover measured
     * with 92-vertex shells and 2 threads on a 2-core machine (plugin/README.md).
     */
    static int getDefaultMinShellsForThreads();
private:
    OpenMM::CpuPlatform::PlatformData& cpuData;
    int minShellsForThreads;
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_CPUCALCSHELLFORCEKERNEL_H_*/
