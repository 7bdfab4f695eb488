#ifndef OPENMM_SHELL_CPUSHELLKERNELFACTORY_H_
#define OPENMM_SHELL_CPUSHELLKERNELFACTORY_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "openmm/KernelFactory.h"

namespace OpenMMShell {

/**
 * This KernelFactory creates the CPU platform's ShellForce kernel.  The integrator kernel on
 * the CPU platform is the Reference one (registered by the Reference plugin library).
 */
class CpuShellKernelFactory : public OpenMM::KernelFactory {
public:
    OpenMM::KernelImpl* createKernelImpl(std::string name, const OpenMM::Platform& platform, OpenMM::ContextImpl& context) const;
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_CPUSHELLKERNELFACTORY_H_*/
