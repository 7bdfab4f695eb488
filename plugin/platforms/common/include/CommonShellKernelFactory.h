#ifndef OPENMM_SHELL_COMMONSHELLKERNELFACTORY_H_
#define OPENMM_SHELL_COMMONSHELLKERNELFACTORY_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "CommonCalcShellForceKernel.h"
#include "CommonIntegrateFrictionLeapfrogStepKernel.h"
#include "openmm/KernelFactory.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include <string>

namespace OpenMMShell {

/**
 * This KernelFactory creates the ShellForce and FrictionLeapfrogIntegrator kernels of a GPU platform
 * (PlatformType: OpenCLPlatform or CudaPlatform): the common compute kernels on the platform's
 * context (ContextType: OpenCLContext or CudaContext).
 */
template <class PlatformType, class ContextType>
class CommonShellKernelFactory : public OpenMM::KernelFactory {
public:
    OpenMM::KernelImpl* createKernelImpl(std::string name, const OpenMM::Platform& platform, OpenMM::ContextImpl& context) const {
        ContextType& cc = *static_cast<typename PlatformType::PlatformData*>(context.getPlatformData())->contexts[0];
        if (name == CalcShellForceKernel::Name())
            return new CommonCalcShellForceKernel(name, platform, cc);
        if (name == IntegrateFrictionLeapfrogStepKernel::Name())
            return new CommonIntegrateFrictionLeapfrogStepKernel(name, platform, cc);
        throw OpenMM::OpenMMException("Tried to create kernel with illegal kernel name '"+name+"'");
    }
    /**
     * Register a factory for both kernels on every registered platform of PlatformType.
     */
    static void registerOnPlatforms() {
        for (int i = 0; i < OpenMM::Platform::getNumPlatforms(); i++) {
            OpenMM::Platform& platform = OpenMM::Platform::getPlatform(i);
            if (dynamic_cast<PlatformType*>(&platform) != NULL) {
                CommonShellKernelFactory* factory = new CommonShellKernelFactory();
                platform.registerKernelFactory(CalcShellForceKernel::Name(), factory);
                platform.registerKernelFactory(IntegrateFrictionLeapfrogStepKernel::Name(), factory);
            }
        }
    }
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_COMMONSHELLKERNELFACTORY_H_*/
