#ifndef OPENMM_SHELL_CPUINTEGRATEFRICTIONLEAPFROGSTEPKERNEL_H_
#define OPENMM_SHELL_CPUINTEGRATEFRICTIONLEAPFROGSTEPKERNEL_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "ReferenceIntegrateFrictionLeapfrogStepKernel.h"
#include <vector>

namespace OpenMMShell {

/**
 * This kernel is invoked by FrictionLeapfrogIntegrator to take one time step (CPU platform).
 *
 * Eqs. (5)-(6) as one vectorised loop over the 3N coordinates, with the Reference kernel's arithmetic
 * per coordinate (so the same results).  A System with massless particles or virtual sites is
 * stepped by the Reference kernel.  With kT > 0 the noise of each coordinate is drawn by the Reference
 * kernel's drawThermalNoise() before the loop, and added after the damped kick as there.
 *
 * A System of replica shells and nothing else is stepped many steps at a time (executeSteps()),
 * each thread taking its blocks of shells through every step with no hand-over between steps.
 */
class CpuIntegrateFrictionLeapfrogStepKernel : public ReferenceIntegrateFrictionLeapfrogStepKernel {
public:
    CpuIntegrateFrictionLeapfrogStepKernel(std::string name, const OpenMM::Platform& platform, OpenMM::ReferencePlatform::PlatformData& data) :
            ReferenceIntegrateFrictionLeapfrogStepKernel(name, platform, data), hasMasslessParticles(false) {
    }
    void initialize(const OpenMM::System& system, const FrictionLeapfrogIntegrator& integrator);
    void execute(OpenMM::ContextImpl& context, const FrictionLeapfrogIntegrator& integrator);
    /**
     * All steps at once when the System holds nothing but a ShellForce computed vectorised over
     * shells that holds every particle (CpuCalcShellForceKernel::getSoleShellKernel()), and no
     * massless particles or virtual sites; otherwise none.
     */
    int executeSteps(OpenMM::ContextImpl& context, const FrictionLeapfrogIntegrator& integrator, int steps);
private:
    void updateCoordinateScales(double dt, double friction);
    bool hasMasslessParticles;
    std::vector<double> coordinateVelocityScale, coordinateForceScale; // per coordinate (3 per particle)
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_CPUINTEGRATEFRICTIONLEAPFROGSTEPKERNEL_H_*/
