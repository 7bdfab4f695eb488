/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "CudaShellKernelFactory.h"
#include "CommonCalcShellForceKernel.h"
#include "CommonIntegrateFrictionLeapfrogStepKernel.h"
#include "openmm/cuda/CudaContext.h"
#include "openmm/cuda/CudaPlatform.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include "openmm/internal/windowsExport.h"

using namespace OpenMMShell;
using namespace OpenMM;

extern "C" OPENMM_EXPORT void registerPlatforms() {
}

extern "C" OPENMM_EXPORT void registerKernelFactories() {
    for (int i = 0; i < Platform::getNumPlatforms(); i++) {
        Platform& platform = Platform::getPlatform(i);
        if (dynamic_cast<CudaPlatform*>(&platform) != NULL) {
            CudaShellKernelFactory* factory = new CudaShellKernelFactory();
            platform.registerKernelFactory(CalcShellForceKernel::Name(), factory);
            platform.registerKernelFactory(IntegrateFrictionLeapfrogStepKernel::Name(), factory);
        }
    }
}

extern "C" OPENMM_EXPORT void registerShellCudaKernelFactories() {
    registerKernelFactories();
}

KernelImpl* CudaShellKernelFactory::createKernelImpl(std::string name, const Platform& platform, ContextImpl& context) const {
    CudaContext& cc = *static_cast<CudaPlatform::PlatformData*>(context.getPlatformData())->contexts[0];
    if (name == CalcShellForceKernel::Name())
        return new CommonCalcShellForceKernel(name, platform, cc);
    if (name == IntegrateFrictionLeapfrogStepKernel::Name())
        return new CommonIntegrateFrictionLeapfrogStepKernel(name, platform, cc);
    throw OpenMMException((std::string("Tried to create kernel with illegal kernel name '")+name+"'").c_str());
}
