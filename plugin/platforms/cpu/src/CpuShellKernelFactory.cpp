/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "CpuShellKernelFactory.h"
#include "CpuCalcShellForceKernel.h"
#include "CpuIntegrateFrictionLeapfrogStepKernel.h"
#include "openmm/OpenMMException.h"
#include "openmm/cpu/CpuPlatform.h"
#include "openmm/internal/ContextImpl.h"
#include <string>

using namespace OpenMMShell;
using namespace OpenMM;

extern "C" OPENMM_EXPORT void registerPlatforms() {
}

extern "C" OPENMM_EXPORT void registerKernelFactories() {
    for (int i = 0; i < Platform::getNumPlatforms(); i++) {
        Platform& platform = Platform::getPlatform(i);
        if (dynamic_cast<CpuPlatform*>(&platform) != NULL) {
            CpuShellKernelFactory* factory = new CpuShellKernelFactory();
            platform.registerKernelFactory(CalcShellForceKernel::Name(), factory);
            platform.registerKernelFactory(IntegrateFrictionLeapfrogStepKernel::Name(), factory);
        }
    }
}

extern "C" OPENMM_EXPORT void registerShellCpuKernelFactories() {
    registerKernelFactories();
}

KernelImpl* CpuShellKernelFactory::createKernelImpl(std::string name, const Platform& platform, ContextImpl& context) const {
    ReferencePlatform::PlatformData& data = *static_cast<ReferencePlatform::PlatformData*>(context.getPlatformData());
    CpuPlatform::PlatformData& cpuData = CpuPlatform::getPlatformData(context);
    if (name == CalcShellForceKernel::Name())
        return new CpuCalcShellForceKernel(name, platform, data, cpuData);
    if (name == IntegrateFrictionLeapfrogStepKernel::Name())
        return new CpuIntegrateFrictionLeapfrogStepKernel(name, platform, data);
    throw OpenMMException((std::string("Tried to create kernel with illegal kernel name '")+name+"'").c_str());
}
