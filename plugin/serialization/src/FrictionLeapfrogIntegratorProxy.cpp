/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "FrictionLeapfrogIntegratorProxy.h"
#include "FrictionLeapfrogIntegrator.h"
#include "StrictProperties.h"
#include "internal/ShellChecks.h"
#include "openmm/OpenMMException.h"
#include "openmm/serialization/SerializationNode.h"
#include <memory>
#include <string>

using namespace OpenMMShell;
using namespace OpenMM;
using namespace std;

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
    const StrictProperties xml(node, "FrictionLeapfrogIntegratorProxy");
    const int version = xml.getInt("version");
    if (version < 1 || version > 2)
        throw OpenMMException("FrictionLeapfrogIntegratorProxy: unsupported version number "+to_string(version));
    const double stepSize = xml.getDouble("stepSize"), friction = xml.getDouble("friction");
    // Owned here until returned, so that a missing or invalid property later on leaks nothing.
    std::unique_ptr<FrictionLeapfrogIntegrator> integrator;
    xml.apply({"stepSize", "friction"}, [&] { integrator.reset(new FrictionLeapfrogIntegrator(stepSize, friction)); });
    const double tolerance = xml.getDouble("constraintTolerance"); // OpenMM's setter takes any value; a tolerance is one > 0
    xml.apply({"constraintTolerance"}, [&] {
        integrator->setConstraintTolerance(checkValue(tolerance, Sign::Positive, "FrictionLeapfrogIntegrator", "constraintTolerance"));
    });
    integrator->setIntegrationForceGroups(xml.getInt("integrationForceGroups", (int) 0xFFFFFFFF));
    if (version >= 2) {
        const double temperature = xml.getDouble("temperature");
        xml.apply({"temperature"}, [&] { integrator->setTemperature(temperature); });
        const long long seed = xml.getLong("noiseSeed");
        xml.apply({"noiseSeed"}, [&] { integrator->setNoiseSeed(seed); });
    }
    return integrator.release();
}
