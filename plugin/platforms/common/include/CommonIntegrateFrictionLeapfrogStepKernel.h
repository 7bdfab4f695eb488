#ifndef OPENMM_SHELL_COMMONINTEGRATEFRICTIONLEAPFROGSTEPKERNEL_H_
#define OPENMM_SHELL_COMMONINTEGRATEFRICTIONLEAPFROGSTEPKERNEL_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "ShellKernels.h"
#include "openmm/common/ComputeArray.h"
#include "openmm/common/ComputeContext.h"
#include <vector>

namespace OpenMMShell {

/**
 * This kernel is invoked by FrictionLeapfrogIntegrator to take one time step on a GPU platform
 * (OpenCL, CUDA): one kernel over the particles.  The per-particle factors exp(-zeta dt/m) and
 * exp(-zeta dt/(2m)) dt/m are computed on the host in double precision (shellLeapfrogScales(),
 * internal/ShellLeapfrog.h, as on Reference and CPU) and uploaded only when dt
 * or the friction changes; the thermal noise's amplitudes likewise when the temperature changes, and
 * its normals are drawn on the device as the host platforms draw them (internal/ShellNoise.h).
 */
class CommonIntegrateFrictionLeapfrogStepKernel : public IntegrateFrictionLeapfrogStepKernel {
public:
    CommonIntegrateFrictionLeapfrogStepKernel(std::string name, const OpenMM::Platform& platform, OpenMM::ComputeContext& cc) :
            IntegrateFrictionLeapfrogStepKernel(name, platform), cc(cc), hasInitializedKernel(false), lastStepSize(0.0), lastFriction(-1.0) {
    }
    void initialize(const OpenMM::System& system, const FrictionLeapfrogIntegrator& integrator);
    void execute(OpenMM::ContextImpl& context, const FrictionLeapfrogIntegrator& integrator);
    double computeKineticEnergy(OpenMM::ContextImpl& context, const FrictionLeapfrogIntegrator& integrator);
private:
    OpenMM::ComputeContext& cc;
    bool hasInitializedKernel;
    double lastStepSize, lastFriction;
    std::vector<double> masses;
    OpenMM::ComputeArray scales; // mixed2 per particle
    OpenMM::ComputeArray noiseScales; // mixed per particle: sqrt(kT/m (1 - exp(-2 zeta dt/m)))
    OpenMM::ComputeArray zigX, zigRatio; // the ziggurat's tables (internal/ShellNoise.h), mixed
    double lastNoiseStepSize = 0.0, lastNoiseFriction = -1.0, lastTemperature = -1.0;
    OpenMM::ComputeKernel kernel;
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_COMMONINTEGRATEFRICTIONLEAPFROGSTEPKERNEL_H_*/
