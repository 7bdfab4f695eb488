/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "FrictionLeapfrogIntegratorProxy.h"
#include "FrictionLeapfrogIntegrator.h"
#include "openmm/OpenMMException.h"
#include "openmm/serialization/SerializationNode.h"
#include <memory>

using namespace OpenMMShell;
using namespace OpenMM;

FrictionLeapfrogIntegratorProxy::FrictionLeapfrogIntegratorProxy() : SerializationProxy("FrictionLeapfrogIntegrator") {
}

void FrictionLeapfrogIntegratorProxy::serialize(const void* object, SerializationNode& node) const {
    node.setIntProperty("version", 2);
    const FrictionLeapfrogIntegrator& integrator = *reinterpret_cast<const FrictionLeapfrogIntegrator*>(object);
    node.setDoubleProperty("stepSize", integrator.getStepSize());
    node.setDoubleProperty("constraintTolerance", integrator.getConstraintTolerance());
    node.setDoubleProperty("friction", integrator.getFriction());
    node.setIntProperty("integrationForceGroups", integrator.getIntegrationForceGroups());
    node.setDoubleProperty("temperature", integrator.getTemperature());
    node.setLongProperty("noiseSeed", integrator.getNoiseSeed());
}

void* FrictionLeapfrogIntegratorProxy::deserialize(const SerializationNode& node) const {
    const int version = node.getIntProperty("version");
    if (version < 1 || version > 2)
        throw OpenMMException("FrictionLeapfrogIntegratorProxy: unsupported version number");
    // Owned here until returned, so that a missing or invalid property later on leaks nothing.
    std::unique_ptr<FrictionLeapfrogIntegrator> integrator(new FrictionLeapfrogIntegrator(node.getDoubleProperty("stepSize"), node.getDoubleProperty("friction")));
    integrator->setConstraintTolerance(node.getDoubleProperty("constraintTolerance"));
    integrator->setIntegrationForceGroups(node.getIntProperty("integrationForceGroups", 0xFFFFFFFF));
    if (version >= 2) {
        integrator->setTemperature(node.getDoubleProperty("temperature"));
        integrator->setNoiseSeed(node.getLongProperty("noiseSeed"));
    }
    return integrator.release();
}
