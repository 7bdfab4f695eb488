/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "FrictionLeapfrogIntegrator.h"
#include "ShellKernels.h"
#include "internal/ShellChecks.h"
#include "openmm/Context.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include <string>

using namespace OpenMMShell;
using namespace OpenMM;
using namespace std;

FrictionLeapfrogIntegrator::FrictionLeapfrogIntegrator(double stepSize, double friction) {
    setStepSize(stepSize);
    setFriction(friction);
    setConstraintTolerance(1e-5);
}

void FrictionLeapfrogIntegrator::setStepSize(double size) {
    Integrator::setStepSize(checkValue(size, Sign::Positive, "FrictionLeapfrogIntegrator", "stepSize"));
}

void FrictionLeapfrogIntegrator::setFriction(double friction) {
    this->friction = checkValue(friction, Sign::NonNegative, "FrictionLeapfrogIntegrator", "friction");
}

void FrictionLeapfrogIntegrator::setTemperature(double temperature) {
    this->temperature = checkValue(temperature, Sign::NonNegative, "FrictionLeapfrogIntegrator", "temperature");
}

void FrictionLeapfrogIntegrator::setNoiseSeed(long long seed) {
    if (seed < 0)
        throw OpenMMException("FrictionLeapfrogIntegrator: noiseSeed must be non-negative, not "+to_string(seed));
    noiseSeed = seed;
}

void FrictionLeapfrogIntegrator::initialize(ContextImpl& contextRef) {
    if (owner != NULL && &contextRef.getOwner() != owner)
        throw OpenMMException("This Integrator is already bound to a context");
    if (contextRef.getSystem().getNumConstraints() > 0)
        throw OpenMMException("FrictionLeapfrogIntegrator does not support constraints");
    for (int i = 0; i < contextRef.getSystem().getNumParticles(); i++)
        checkValue(contextRef.getSystem().getParticleMass(i), Sign::NonNegative, "FrictionLeapfrogIntegrator", "mass of particle "+to_string(i));
    context = &contextRef;
    owner = &contextRef.getOwner();
    kernel = context->getPlatform().createKernel(IntegrateFrictionLeapfrogStepKernel::Name(), contextRef);
    kernel.getAs<IntegrateFrictionLeapfrogStepKernel>().initialize(contextRef.getSystem(), *this);
}

void FrictionLeapfrogIntegrator::cleanup() {
    kernel = Kernel();
}

vector<string> FrictionLeapfrogIntegrator::getKernelNames() {
    vector<string> names;
    names.push_back(IntegrateFrictionLeapfrogStepKernel::Name());
    return names;
}

double FrictionLeapfrogIntegrator::computeKineticEnergy() {
    return kernel.getAs<IntegrateFrictionLeapfrogStepKernel>().computeKineticEnergy(*context, *this);
}

void FrictionLeapfrogIntegrator::step(int steps) {
    if (context == NULL)
        throw OpenMMException("This Integrator is not bound to a context!");
    IntegrateFrictionLeapfrogStepKernel& stepKernel = kernel.getAs<IntegrateFrictionLeapfrogStepKernel>();
    for (int i = 0; i < steps; i++) {
        context->updateContextState();
        const int taken = stepKernel.executeSteps(*context, *this, steps-i);
        if (taken > 0) {
            i += taken-1;
            continue;
        }
        context->calcForcesAndEnergy(true, false, getIntegrationForceGroups());
        stepKernel.execute(*context, *this);
    }
}
