/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "OpenCLShellKernelFactory.h"
#include "CommonCalcShellForceKernel.h"
#include "CommonIntegrateFrictionLeapfrogStepKernel.h"
#include "openmm/opencl/OpenCLContext.h"
#include "openmm/opencl/OpenCLPlatform.h"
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
        if (dynamic_cast<OpenCLPlatform*>(&platform) != NULL) {
            OpenCLShellKernelFactory* factory = new OpenCLShellKernelFactory();
            platform.registerKernelFactory(CalcShellForceKernel::Name(), factory);
            platform.registerKernelFactory(IntegrateFrictionLeapfrogStepKernel::Name(), factory);
        }
    }
}

extern "C" OPENMM_EXPORT void registerShellOpenCLKernelFactories() {
    registerKernelFactories();
}

KernelImpl* OpenCLShellKernelFactory::createKernelImpl(std::string name, const Platform& platform, ContextImpl& context) const {
    OpenCLContext& cc = *static_cast<OpenCLPlatform::PlatformData*>(context.getPlatformData())->contexts[0];
    if (name == CalcShellForceKernel::Name())
        return new CommonCalcShellForceKernel(name, platform, cc);
    if (name == IntegrateFrictionLeapfrogStepKernel::Name())
        return new CommonIntegrateFrictionLeapfrogStepKernel(name, platform, cc);
    throw OpenMMException((std::string("Tried to create kernel with illegal kernel name '")+name+"'").c_str());
}
