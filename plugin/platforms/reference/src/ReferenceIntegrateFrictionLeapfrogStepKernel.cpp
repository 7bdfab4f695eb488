/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "ReferenceIntegrateFrictionLeapfrogStepKernel.h"
#include "internal/ShellLeapfrog.h"
#include "internal/ShellNoise.h"
#include "openmm/internal/ContextImpl.h"

using namespace OpenMMShell;
using namespace OpenMM;
using namespace std;

void ReferenceIntegrateFrictionLeapfrogStepKernel::initialize(const System& system, const FrictionLeapfrogIntegrator& /*integrator*/) {
    int numParticles = system.getNumParticles();
    masses.resize(numParticles);
    hasVirtualSites = false;
    for (int i = 0; i < numParticles; i++) {
        masses[i] = system.getParticleMass(i);
        if (system.isVirtualSite(i))
            hasVirtualSites = true;
    }
    velocityScale.assign(numParticles, 0.0);
    forceScale.assign(numParticles, 0.0);
    lastStepSize = 0.0;
    lastFriction = -1.0;
    noiseScale.assign(numParticles, 0.0);
    lastTemperature = -1.0;
    ziggurat = &shellZiggurat();
}

bool ReferenceIntegrateFrictionLeapfrogStepKernel::updateScales(double dt, double friction) {
    if (dt == lastStepSize && friction == lastFriction)
        return false;
    for (int i = 0; i < (int) masses.size(); i++) {
        if (masses[i] == 0.0)
            continue;
        const ShellLeapfrogScales scales = shellLeapfrogScales(friction, dt, masses[i]);
        velocityScale[i] = scales.velocity;
        forceScale[i] = scales.force;
    }
    lastStepSize = dt;
    lastFriction = friction;
    return true;
}

void ReferenceIntegrateFrictionLeapfrogStepKernel::updateNoiseScales(double dt, double friction, double temperature) {
    if (dt == lastNoiseStepSize && friction == lastNoiseFriction && temperature == lastTemperature)
        return;
    for (int i = 0; i < (int) masses.size(); i++)
        if (masses[i] != 0.0)
            noiseScale[i] = shellNoiseScale(temperature, friction, dt, masses[i]);
    lastNoiseStepSize = dt;
    lastNoiseFriction = friction;
    lastTemperature = temperature;
}

void ReferenceIntegrateFrictionLeapfrogStepKernel::drawThermalNoise(uint64_t stepKey) {
    const ShellZiggurat& zig = *ziggurat;
    const int numCoordinates = 3*masses.size();
    thermalNoise.resize(numCoordinates);
    for (int i = 0; i < numCoordinates; i++)
        thermalNoise[i] = shellNoiseNormal(stepKey, i, zig);
    for (int i = 0; i < numCoordinates; i++)
        thermalNoise[i] *= noiseScale[i/3];
}

void ReferenceIntegrateFrictionLeapfrogStepKernel::execute(ContextImpl& context, const FrictionLeapfrogIntegrator& integrator) {
    const double dt = integrator.getStepSize();
    const int numParticles = masses.size();
    updateScales(dt, integrator.getFriction());
    vector<Vec3>& positions = *data.positions;
    vector<Vec3>& velocities = *data.velocities;
    const vector<Vec3>& forces = *data.forces;
    const bool thermal = (integrator.getTemperature() > 0);
    if (thermal) {
        updateNoiseScales(dt, integrator.getFriction(), integrator.getTemperature());
        drawThermalNoise(shellNoiseStepKey(integrator.getNoiseSeed(), data.stepCount));
    }
    for (int i = 0; i < numParticles; i++) {
        if (masses[i] == 0.0)
            continue;
        velocities[i] = velocities[i]*velocityScale[i]+forces[i]*forceScale[i];
        if (thermal)
            velocities[i] += Vec3(thermalNoise[3*i], thermalNoise[3*i+1], thermalNoise[3*i+2]);
        positions[i] += velocities[i]*dt;
    }
    if (hasVirtualSites)
        context.computeVirtualSites();
    data.time += dt;
    data.stepCount++;
}

double ReferenceIntegrateFrictionLeapfrogStepKernel::computeKineticEnergy(ContextImpl& /*context*/, const FrictionLeapfrogIntegrator& /*integrator*/) {
    const vector<Vec3>& velocities = *data.velocities;
    double energy = 0.0;
    for (int i = 0; i < (int) masses.size(); i++)
        energy += 0.5*masses[i]*velocities[i].dot(velocities[i]);
    return energy;
}
