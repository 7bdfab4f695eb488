#ifndef OPENMM_SHELL_REFERENCECALCSHELLFORCEKERNEL_H_
#define OPENMM_SHELL_REFERENCECALCSHELLFORCEKERNEL_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "ReferenceShellForce.h"
#include "ShellKernels.h"
#include "openmm/reference/ReferencePlatform.h"
#include <vector>

namespace OpenMMShell {

/**
 * This kernel is invoked by ShellForce to calculate the forces acting on the system (Reference platform):
 * all shells one after the other on the calling thread.
 */
class ReferenceCalcShellForceKernel : public CalcShellForceKernel {
public:
    ReferenceCalcShellForceKernel(std::string name, const OpenMM::Platform& platform, OpenMM::ReferencePlatform::PlatformData& data) :
            CalcShellForceKernel(name, platform), data(data) {
    }
    void initialize(const OpenMM::System& system, const ShellForce& force, const ShellLayout& layout);
    double execute(OpenMM::ContextImpl& context, bool includeForces, bool includeEnergy);
    void copyParametersToContext(OpenMM::ContextImpl& context, const ShellForce& force, const ShellLayout& layout,
            const std::vector<int>& changedSprings, bool windowsChanged);
    std::vector<double> getShellAreas() const;
    std::vector<double> getShellPressures() const;
protected:
    OpenMM::ReferencePlatform::PlatformData& data;
    ReferenceShellForce shellForce;
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_REFERENCECALCSHELLFORCEKERNEL_H_*/
