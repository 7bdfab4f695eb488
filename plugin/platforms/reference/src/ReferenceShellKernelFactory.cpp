/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "ReferenceShellKernelFactory.h"
#include "ReferenceCalcShellForceKernel.h"
#include "ReferenceIntegrateFrictionLeapfrogStepKernel.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include "openmm/reference/ReferencePlatform.h"
#include <string>
#include <vector>

using namespace OpenMMShell;
using namespace OpenMM;
using namespace std;

extern "C" OPENMM_EXPORT void registerPlatforms() {
}

extern "C" OPENMM_EXPORT void registerKernelFactories() {
    const vector<string> kernelNames = {CalcShellForceKernel::Name(), IntegrateFrictionLeapfrogStepKernel::Name()};
    for (int i = 0; i < Platform::getNumPlatforms(); i++) {
        Platform& platform = Platform::getPlatform(i);
        if (dynamic_cast<ReferencePlatform*>(&platform) == NULL)
            continue;
        // The Reference platform gets every kernel.  A platform derived from it (CPU) runs on the same
        // host arrays, so it can use these kernels too, but only where it has no kernel of its own
        // (so the result does not depend on the order in which plugins are loaded).
        bool isReference = (platform.getName() == "Reference");
        ReferenceShellKernelFactory* factory = NULL;
        for (const string& name : kernelNames) {
            if (!isReference && platform.supportsKernels(vector<string>(1, name)))
                continue;
            if (factory == NULL)
                factory = new ReferenceShellKernelFactory();
            platform.registerKernelFactory(name, factory);
        }
    }
}

extern "C" OPENMM_EXPORT void registerShellReferenceKernelFactories() {
    registerKernelFactories();
}

KernelImpl* ReferenceShellKernelFactory::createKernelImpl(std::string name, const Platform& platform, ContextImpl& context) const {
    ReferencePlatform::PlatformData& data = *static_cast<ReferencePlatform::PlatformData*>(context.getPlatformData());
    if (name == CalcShellForceKernel::Name())
        return new ReferenceCalcShellForceKernel(name, platform, data);
    if (name == IntegrateFrictionLeapfrogStepKernel::Name())
        return new ReferenceIntegrateFrictionLeapfrogStepKernel(name, platform, data);
    throw OpenMMException((std::string("Tried to create kernel with illegal kernel name '")+name+"'").c_str());
}
