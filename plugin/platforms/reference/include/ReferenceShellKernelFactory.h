#ifndef OPENMM_SHELL_REFERENCESHELLKERNELFACTORY_H_
#define OPENMM_SHELL_REFERENCESHELLKERNELFACTORY_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "openmm/KernelFactory.h"

namespace OpenMMShell {

/**
 * This KernelFactory creates the Reference implementations of the OpenMMShell kernels.
 * It is registered on the Reference platform, and on platforms derived from it (CPU) for the
 * kernels they do not already have.
 */
class ReferenceShellKernelFactory : public OpenMM::KernelFactory {
public:
    OpenMM::KernelImpl* createKernelImpl(std::string name, const OpenMM::Platform& platform, OpenMM::ContextImpl& context) const;
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_REFERENCESHELLKERNELFACTORY_H_*/
