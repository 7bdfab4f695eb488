#ifndef OPENMM_SHELL_CPUCALCSHELLFORCEKERNEL_H_
#define OPENMM_SHELL_CPUCALCSHELLFORCEKERNEL_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "CpuShellBatch.h"
#include "ReferenceCalcShellForceKernel.h"
#include "openmm/cpu/CpuPlatform.h"
#include <vector>

namespace OpenMMShell {

/**
 * This kernel is invoked by ShellForce to calculate the forces acting on the system (CPU platform).
 *
 * With at least getMinShellsForBatch() shells that are copies of one shell (an ensemble's replicas),
 * the shells are computed vectorised over shells by CpuShellBatch, in blocks of
 * CpuShellBatch::getNumLanes(); otherwise shell by shell as on the Reference platform.  Either way,
 * with at least getMinShellsForThreads() shells and more than one thread, the blocks (or shells)
 * are handed out to the platform's ThreadPool.  Each shell's arithmetic is the Reference platform's,
 * in the same order, and each block or shell writes the forces of its own particles only, so the
 * results equal the Reference platform's and do not depend on the number of threads.
 *
 * The thread threshold can be overridden with the environment variable OPENMM_SHELL_CPU_MIN_SHELLS
 * (read when the Context is created).
 */
class CpuCalcShellForceKernel : public ReferenceCalcShellForceKernel {
public:
    CpuCalcShellForceKernel(std::string name, const OpenMM::Platform& platform, OpenMM::ReferencePlatform::PlatformData& data,
            OpenMM::CpuPlatform::PlatformData& cpuData) : ReferenceCalcShellForceKernel(name, platform, data), cpuData(cpuData),
            minShellsForThreads(0), batched(false), holdsAll(false) {
    }
    void initialize(const OpenMM::System& system, const ShellForce& force, const ShellLayout& layout);
    double execute(OpenMM::ContextImpl& context, bool includeForces, bool includeEnergy);
    void copyParametersToContext(OpenMM::ContextImpl& context, const ShellForce& force, const ShellLayout& layout,
            const std::vector<int>& changedSprings, bool windowsChanged);
    std::vector<double> getShellAreas() const;
    std::vector<double> getShellPressures() const;
    /**
     * The default number of shells from which the thread pool is used: 64, the crossover measured
     * with 92-vertex shells vectorised over shells and 2 threads on a 2-core machine (plugin/README.md).
     */
    static int getDefaultMinShellsForThreads();
    /**
     * The number of copies of one shell from which they are computed vectorised over shells: 4, the
     * crossover measured with 92-vertex shells (plugin/README.md).
     */
    static int getMinShellsForBatch();
    /**
     * The CPU ShellForce kernel of a Context that holds nothing else: its System's only force is a
     * ShellForce in the given force groups, computed vectorised over shells, whose shells hold every
     * particle (no springs outside them).  NULL otherwise.
     */
    static CpuCalcShellForceKernel* getSoleShellKernel(OpenMM::ContextImpl& context, int groups);
    /**
     * Take steps whole friction leapfrog steps (see CpuShellBatch::stepBlock()) of a Context for which
     * getSoleShellKernel() returned this kernel: the blocks of shells are handed to the thread pool
     * once (from two blocks on, whatever getMinShellsForThreads(): one hand-over per call costs little),
     * each thread taking all the steps of its blocks.  The factors are per particle, as
     * ReferenceIntegrateFrictionLeapfrogStepKernel holds them; the step count and time are not advanced.
     */
    void executeSteps(OpenMM::ContextImpl& context, int steps, const std::vector<double>& velocityScale,
            const std::vector<double>& forceScale, const std::vector<double>& noiseScale,
            const CpuShellBatch::LeapfrogStep& leapfrog);
    /**
     * Whether this kernel computes its shells vectorised over shells.
     */
    bool isBatched() const {
        return batched;
    }
private:
    OpenMM::CpuPlatform::PlatformData& cpuData;
    int minShellsForThreads;
    bool batched, holdsAll;
    CpuShellBatch batch;
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_CPUCALCSHELLFORCEKERNEL_H_*/
