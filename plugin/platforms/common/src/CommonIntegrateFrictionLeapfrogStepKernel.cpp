/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "CommonIntegrateFrictionLeapfrogStepKernel.h"
#include "ShellCommonKernelSources.h"
#include "internal/ShellLeapfrog.h"
#include "internal/ShellNoise.h"
#include "openmm/common/ContextSelector.h"
#include "openmm/common/IntegrationUtilities.h"
#include "openmm/internal/ContextImpl.h"
#include <map>
#include <string>

using namespace OpenMMShell;
using namespace OpenMM;
using namespace std;

void CommonIntegrateFrictionLeapfrogStepKernel::initialize(const System& system, const FrictionLeapfrogIntegrator& /*integrator*/) {
    cc.initializeContexts();
    ContextSelector selector(cc);
    masses.resize(system.getNumParticles());
    for (int i = 0; i < system.getNumParticles(); i++)
        masses[i] = system.getParticleMass(i);
    const int mixedSize = (cc.getUseDoublePrecision() || cc.getUseMixedPrecision() ? sizeof(double) : sizeof(float));
    scales.initialize(cc, cc.getPaddedNumAtoms(), 2*mixedSize, "frictionLeapfrogScales");
    noiseScales.initialize(cc, cc.getPaddedNumAtoms(), mixedSize, "frictionLeapfrogNoiseScales");
    const ShellZiggurat& zig = shellZiggurat();
    zigX.initialize(cc, ShellZiggurat::Layers+1, mixedSize, "frictionLeapfrogZigguratX");
    zigRatio.initialize(cc, ShellZiggurat::Layers, mixedSize, "frictionLeapfrogZigguratRatio");
    zigX.upload(vector<double>(zig.x, zig.x+ShellZiggurat::Layers+1), true);
    zigRatio.upload(vector<double>(zig.ratio, zig.ratio+ShellZiggurat::Layers), true);
    map<string, string> defines;
    defines["PADDED_NUM_ATOMS"] = cc.intToString(cc.getPaddedNumAtoms());
    ComputeProgram program = cc.compileProgram(ShellCommonKernelSources::frictionLeapfrog, defines);
    kernel = program->createKernel("integrateFrictionLeapfrog");
}

void CommonIntegrateFrictionLeapfrogStepKernel::execute(ContextImpl& /*context*/, const FrictionLeapfrogIntegrator& integrator) {
    ContextSelector selector(cc);
    const double dt = integrator.getStepSize();
    const double friction = integrator.getFriction();
    const bool mixedIsDouble = cc.getUseDoublePrecision() || cc.getUseMixedPrecision();
    if (!hasInitializedKernel) {
        hasInitializedKernel = true;
        kernel->addArg(cc.getNumAtoms());
        kernel->addArg(); // dt
        kernel->addArg(cc.getPosq());
        kernel->addArg(cc.getVelm());
        kernel->addArg(cc.getLongForceBuffer());
        kernel->addArg(scales);
        kernel->addArg(cc.getAtomIndexArray());
        kernel->addArg(noiseScales);
        kernel->addArg(); // stepKey
        kernel->addArg(); // thermal
        kernel->addArg(zigX);
        kernel->addArg(zigRatio);
        if (cc.getUseMixedPrecision())
            kernel->addArg(cc.getPosqCorrection());
    }
    if (dt != lastStepSize || friction != lastFriction) {
        vector<mm_double2> values(cc.getPaddedNumAtoms(), mm_double2(0.0, 0.0));
        for (int i = 0; i < (int) masses.size(); i++)
            if (masses[i] != 0.0) {
                const ShellLeapfrogScales factors = shellLeapfrogScales(friction, dt, masses[i]);
                values[i] = mm_double2(factors.velocity, factors.force);
            }
        scales.upload(values, true);
        lastStepSize = dt;
        lastFriction = friction;
    }
    const double temperature = integrator.getTemperature();
    if (temperature > 0 && (dt != lastNoiseStepSize || friction != lastNoiseFriction || temperature != lastTemperature)) {
        vector<double> values(cc.getPaddedNumAtoms(), 0.0);
        for (int i = 0; i < (int) masses.size(); i++)
            if (masses[i] != 0.0)
                values[i] = shellNoiseScale(temperature, friction, dt, masses[i]);
        noiseScales.upload(values, true);
        lastNoiseStepSize = dt;
        lastNoiseFriction = friction;
        lastTemperature = temperature;
    }
    kernel->setArg(8, (uint64_t) shellNoiseStepKey(integrator.getNoiseSeed(), cc.getStepCount()));
    kernel->setArg(9, (int) (temperature > 0));
    if (mixedIsDouble)
        kernel->setArg(1, dt);
    else
        kernel->setArg(1, (float) dt);
    kernel->execute(cc.getNumAtoms());
    cc.getIntegrationUtilities().computeVirtualSites();
    cc.setTime(cc.getTime()+dt);
    cc.setStepCount(cc.getStepCount()+1);
    cc.reorderAtoms();
}

double CommonIntegrateFrictionLeapfrogStepKernel::computeKineticEnergy(ContextImpl& /*context*/, const FrictionLeapfrogIntegrator& /*integrator*/) {
    return cc.getIntegrationUtilities().computeKineticEnergy(0.0);
}
