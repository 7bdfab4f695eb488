#ifndef OPENMM_SHELL_OPENCLSHELLKERNELFACTORY_H_
#define OPENMM_SHELL_OPENCLSHELLKERNELFACTORY_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "openmm/KernelFactory.h"

namespace OpenMMShell {

/**
 * This KernelFactory creates the OpenCL platform's ShellForce and FrictionLeapfrogIntegrator kernels:
 * the common compute kernels (platforms/common) on the platform's OpenCLContext.
 */
class OpenCLShellKernelFactory : public OpenMM::KernelFactory {
public:
    OpenMM::KernelImpl* createKernelImpl(std::string name, const OpenMM::Platform& platform, OpenMM::ContextImpl& context) const;
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_OPENCLSHELLKERNELFACTORY_H_*/
