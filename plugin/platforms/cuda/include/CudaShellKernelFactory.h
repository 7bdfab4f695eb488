#ifndef OPENMM_SHELL_CUDASHELLKERNELFACTORY_H_
#define OPENMM_SHELL_CUDASHELLKERNELFACTORY_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "openmm/KernelFactory.h"

namespace OpenMMShell {

/**
 * This KernelFactory creates the CUDA platform's ShellForce and FrictionLeapfrogIntegrator kernels:
 * the common compute kernels (platforms/common) on the platform's CudaContext.
 */
class CudaShellKernelFactory : public OpenMM::KernelFactory {
public:
    OpenMM::KernelImpl* createKernelImpl(std::string name, const OpenMM::Platform& platform, OpenMM::ContextImpl& context) const;
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_CUDASHELLKERNELFACTORY_H_*/
