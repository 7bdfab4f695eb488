/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "CpuIntegrateFrictionLeapfrogStepKernel.h"
#include "CpuCalcShellForceKernel.h"
#include "CpuShellTargetClones.h"
#include "internal/ShellNoise.h"
#include "openmm/internal/ContextImpl.h"

using namespace OpenMMShell;
using namespace OpenMM;
using namespace std;

namespace {

/**
 * v <- v*velocityScale + f*forceScale, x <- x + v*dt for n coordinates.
 */
SHELL_TARGET_CLONES void leapfrog(int n, double dt, const double* velocityScale, const double* forceScale, const double* f,
        double* v, double* x) {
#pragma omp simd
    for (int i = 0; i < n; i++) {
        v[i] = v[i]*velocityScale[i]+f[i]*forceScale[i];
        x[i] += v[i]*dt;
    }
}

/**
 * v <- v*velocityScale + f*forceScale + noise, x <- x + v*dt for n coordinates.
 */
SHELL_TARGET_CLONES void thermalLeapfrog(int n, double dt, const double* velocityScale, const double* forceScale,
        const double* f, const double* noise, double* v, double* x) {
#pragma omp simd
    for (int i = 0; i < n; i++) {
        v[i] = v[i]*velocityScale[i]+f[i]*forceScale[i];
        v[i] += noise[i];
        x[i] += v[i]*dt;
    }
}

} // namespace

void CpuIntegrateFrictionLeapfrogStepKernel::initialize(const System& system, const FrictionLeapfrogIntegrator& integrator) {
    ReferenceIntegrateFrictionLeapfrogStepKernel::initialize(system, integrator);
    hasMasslessParticles = false;
    for (double mass : masses)
        if (mass == 0.0)
            hasMasslessParticles = true;
    coordinateVelocityScale.assign(3*masses.size(), 0.0);
    coordinateForceScale.assign(3*masses.size(), 0.0);
}

void CpuIntegrateFrictionLeapfrogStepKernel::updateCoordinateScales(double dt, double friction) {
    if (updateScales(dt, friction))
        for (int i = 0; i < (int) masses.size(); i++)
            for (int k = 0; k < 3; k++) {
                coordinateVelocityScale[3*i+k] = velocityScale[i];
                coordinateForceScale[3*i+k] = forceScale[i];
            }
}

int CpuIntegrateFrictionLeapfrogStepKernel::executeSteps(ContextImpl& context, const FrictionLeapfrogIntegrator& integrator,
        int steps) {
    if (hasMasslessParticles || hasVirtualSites)
        return 0;
    CpuCalcShellForceKernel* shells = CpuCalcShellForceKernel::getSoleShellKernel(context, integrator.getIntegrationForceGroups());
    if (shells == NULL)
        return 0;
    const double dt = integrator.getStepSize();
    updateCoordinateScales(dt, integrator.getFriction());
    const bool thermal = (integrator.getTemperature() > 0);
    if (thermal)
        updateNoiseScales(dt, integrator.getFriction(), integrator.getTemperature());
    shells->executeSteps(context, steps, velocityScale, forceScale, noiseScale, {dt, thermal, integrator.getNoiseSeed()});
    context.getLastForceGroups() = integrator.getIntegrationForceGroups();
    for (int i = 0; i < steps; i++)
        data.time += dt; // as step by step
    data.stepCount += steps;
    return steps;
}

void CpuIntegrateFrictionLeapfrogStepKernel::execute(ContextImpl& context, const FrictionLeapfrogIntegrator& integrator) {
    if (hasMasslessParticles || hasVirtualSites) {
        ReferenceIntegrateFrictionLeapfrogStepKernel::execute(context, integrator);
        return;
    }
    const double dt = integrator.getStepSize();
    const int numParticles = masses.size();
    updateCoordinateScales(dt, integrator.getFriction());
    if (integrator.getTemperature() > 0 && numParticles > 0) {
        updateNoiseScales(dt, integrator.getFriction(), integrator.getTemperature());
        drawThermalNoise(shellNoiseStepKey(integrator.getNoiseSeed(), data.stepCount));
        thermalLeapfrog(3*numParticles, dt, coordinateVelocityScale.data(), coordinateForceScale.data(), &(*data.forces)[0][0],
                        thermalNoise.data(), &(*data.velocities)[0][0], &(*data.positions)[0][0]);
    }
    else if (numParticles > 0)
        leapfrog(3*numParticles, dt, coordinateVelocityScale.data(), coordinateForceScale.data(), &(*data.forces)[0][0],
                 &(*data.velocities)[0][0], &(*data.positions)[0][0]);
    data.time += dt;
    data.stepCount++;
}
