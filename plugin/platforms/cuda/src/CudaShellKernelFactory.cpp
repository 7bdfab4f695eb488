/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

// The CUDA platform's ShellForce and FrictionLeapfrogIntegrator kernels: the common compute kernels
// (platforms/common) on its CudaContext.

#include "CommonShellKernelFactory.h"
#include "openmm/cuda/CudaContext.h"
#include "openmm/cuda/CudaPlatform.h"
#include "openmm/internal/windowsExport.h"

using namespace OpenMMShell;
using namespace OpenMM;

extern "C" OPENMM_EXPORT void registerPlatforms() {
}

extern "C" OPENMM_EXPORT void registerKernelFactories() {
    CommonShellKernelFactory<CudaPlatform, CudaContext>::registerOnPlatforms();
}

extern "C" OPENMM_EXPORT void registerShellCudaKernelFactories() {
    registerKernelFactories();
}
