#ifndef OPENMM_SHELL_COMMONCALCSHELLFORCEKERNEL_H_
#define OPENMM_SHELL_COMMONCALCSHELLFORCEKERNEL_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "ShellKernels.h"
#include "openmm/common/ComputeArray.h"
#include "openmm/common/ComputeContext.h"
#include <vector>

namespace OpenMMShell {

/**
 * This kernel is invoked by ShellForce to calculate the forces acting on the system, on a GPU
 * platform (OpenCL, CUDA), written once against OpenMM's common compute API.
 *
 * Everything that scales with the number of shells stays on the device: the springs with their
 * excitation windows (a cursor per spring, moved by the step count, which is a kernel argument),
 * each shell's area, volume and feedback pressure, and the forces.  An evaluation launches four
 * kernels (springs; per-block sums; per-shell pressures; pressure forces) and transfers nothing.
 * Host traffic happens only in copyParametersToContext() (uploads) and getShellAreas() /
 * getShellPressures() (one download each).
 *
 * The sums of area and volume run in a fixed order, and forces are summed in OpenMM's 64-bit fixed
 * point, so a run repeats bit for bit on the same device and precision.
 */
class CommonCalcShellForceKernel : public CalcShellForceKernel {
public:
    CommonCalcShellForceKernel(std::string name, const OpenMM::Platform& platform, OpenMM::ComputeContext& cc) :
            CalcShellForceKernel(name, platform), cc(cc) {
    }
    void initialize(const OpenMM::System& system, const ShellForce& force, const ShellLayout& layout);
    double execute(OpenMM::ContextImpl& context, bool includeForces, bool includeEnergy);
    void copyParametersToContext(OpenMM::ContextImpl& context, const ShellForce& force, const ShellLayout& layout,
            const std::vector<int>& changedSprings, bool windowsChanged);
    std::vector<double> getShellAreas() const;
    std::vector<double> getShellPressures() const;
    /**
     * The number of triangles summed by one work group (a block lies in one shell).
     */
    static const int TrianglesPerBlock = 2048;
private:
    class ForceInfo;
    void copyExcitation(const ShellForce& force);
    void uploadShells(const ShellForce& force);
    void uploadWindows(const ShellLayout& layout);
    std::vector<double> downloadShellValues(const OpenMM::ComputeArray& array) const; // R values, as double
    OpenMM::ComputeContext& cc;
    int numSprings, numTriangles, numShells, numBlocks;
    bool cubic, windowsReset;
    double excitedStiffness, excitedLengthFactor;
    long long lastStepCount;
    std::vector<OpenMM::mm_int2> springParticlesHost;
    std::vector<OpenMM::mm_double2> springParametersHost;       // (stiffness, rest length)
    OpenMM::ComputeArray springParticles, springParameters;          // int2, real2 (stiffness, rest length)
    OpenMM::ComputeArray windowStart, windowOn, windowOff, windowCursor; // int, mm_long, mm_long, int
    OpenMM::ComputeArray triangles, blockTriangles, shellOrigin;    // int4 (a, b, c, shell), int2, int
    OpenMM::ComputeArray shellBlockStart, blockSums;                 // int, mixed2 (area, 3V)
    OpenMM::ComputeArray shellFeedback;                              // mixed4 (gain, p0, A0, Amax)
    OpenMM::ComputeArray shellArea, shellPressureUsed;               // mixed
    OpenMM::ComputeKernel springsKernel, blockSumsKernel, pressuresKernel, pressureForcesKernel;
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_COMMONCALCSHELLFORCEKERNEL_H_*/
