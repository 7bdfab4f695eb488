#ifndef OPENMM_SHELL_REFERENCEINTEGRATEFRICTIONLEAPFROGSTEPKERNEL_H_
#define OPENMM_SHELL_REFERENCEINTEGRATEFRICTIONLEAPFROGSTEPKERNEL_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "ShellKernels.h"
#include "internal/ShellNoise.h"
#include "openmm/reference/ReferencePlatform.h"
#include <cstdint>
#include <vector>

namespace OpenMMShell {

/**
 * This kernel is invoked by FrictionLeapfrogIntegrator to take one time step (Reference platform,
 * also used on the CPU platform, whose state lives in the same host arrays).
 */
class ReferenceIntegrateFrictionLeapfrogStepKernel : public IntegrateFrictionLeapfrogStepKernel {
public:
    ReferenceIntegrateFrictionLeapfrogStepKernel(std::string name, const OpenMM::Platform& platform, OpenMM::ReferencePlatform::PlatformData& data) :
            IntegrateFrictionLeapfrogStepKernel(name, platform), data(data), hasVirtualSites(false), lastStepSize(0.0), lastFriction(-1.0) {
    }
    void initialize(const OpenMM::System& system, const FrictionLeapfrogIntegrator& integrator);
    void execute(OpenMM::ContextImpl& context, const FrictionLeapfrogIntegrator& integrator);
    double computeKineticEnergy(OpenMM::ContextImpl& context, const FrictionLeapfrogIntegrator& integrator);
protected:
    /**
     * Recompute velocityScale and forceScale if dt or the friction changed; returns whether they did.
     */
    bool updateScales(double dt, double friction);
    /**
     * Recompute noiseScale if dt, the friction or the temperature changed.
     */
    void updateNoiseScales(double dt, double friction, double temperature);
    /**
     * Draw the thermal noise of the step of ``stepKey`` into thermalNoise: noiseScale times a
     * standard normal, per coordinate (3 per particle).
     */
    void drawThermalNoise(uint64_t stepKey);
    OpenMM::ReferencePlatform::PlatformData& data;
    std::vector<double> masses;
    std::vector<double> velocityScale, forceScale; // exp(-zeta dt/m) and exp(-zeta dt/(2m)) dt/m, per particle (internal/ShellLeapfrog.h)
    std::vector<double> noiseScale; // sqrt(kT/m (1 - exp(-2 zeta dt/m))), per particle
    const ShellZiggurat* ziggurat = nullptr; // the noise's tables, set by initialize()
    std::vector<double> thermalNoise; // this step's noise, per coordinate
    bool hasVirtualSites;
    double lastStepSize, lastFriction;
    double lastNoiseStepSize = 0.0, lastNoiseFriction = -1.0, lastTemperature = -1.0;
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_REFERENCEINTEGRATEFRICTIONLEAPFROGSTEPKERNEL_H_*/
