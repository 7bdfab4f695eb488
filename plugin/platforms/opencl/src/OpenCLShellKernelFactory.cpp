/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

// The OpenCL platform's ShellForce and FrictionLeapfrogIntegrator kernels: the common compute kernels
// (platforms/common) on its OpenCLContext.

#include "CommonShellKernelFactory.h"
#include "openmm/opencl/OpenCLContext.h"
#include "openmm/opencl/OpenCLPlatform.h"
#include "openmm/internal/windowsExport.h"

using namespace OpenMMShell;
using namespace OpenMM;

extern "C" OPENMM_EXPORT void registerPlatforms() {
}

extern "C" OPENMM_EXPORT void registerKernelFactories() {
    CommonShellKernelFactory<OpenCLPlatform, OpenCLContext>::registerOnPlatforms();
}

extern "C" OPENMM_EXPORT void registerShellOpenCLKernelFactories() {
    registerKernelFactories();
}
