/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "ShellForceProxy.h"
#include "ShellForce.h"
#include "openmm/OpenMMException.h"
#include "openmm/serialization/SerializationNode.h"
#include <memory>

using namespace OpenMMShell;
using namespace OpenMM;
using namespace std;

ShellForceProxy::ShellForceProxy() : SerializationProxy("ShellForce") {
}

void ShellForceProxy::serialize(const void* object, SerializationNode& node) const {
    node.setIntProperty("version", 1);
    const ShellForce& force = *reinterpret_cast<const ShellForce*>(object);
    node.setIntProperty("forceGroup", force.getForceGroup());
    node.setStringProperty("name", force.getName());
    node.setIntProperty("springLaw", (int) force.getSpringLaw());
    node.setDoubleProperty("excitedStiffness", force.getExcitedStiffness());
    node.setDoubleProperty("excitedLengthFactor", force.getExcitedLengthFactor());
    SerializationNode& shells = node.createChildNode("Shells");
    for (int i = 0; i < force.getNumShells(); i++) {
        int gain;
        double p0, A0, Amax;
        force.getShellFeedback(i, gain, p0, A0, Amax);
        // "p" and "p0" are one value (version 1 wrote a constant pressure and a feedback p0 apart).
        shells.createChildNode("Shell").setDoubleProperty("p", p0).setIntProperty("gain", gain)
                .setDoubleProperty("p0", p0).setDoubleProperty("A0", A0).setDoubleProperty("Amax", Amax);
    }
    SerializationNode& triangles = node.createChildNode("Triangles");
    for (int i = 0; i < force.getNumTriangles(); i++) {
        int shell, p1, p2, p3;
        force.getTriangleParameters(i, shell, p1, p2, p3);
        triangles.createChildNode("Triangle").setIntProperty("s", shell).setIntProperty("p1", p1).setIntProperty("p2", p2).setIntProperty("p3", p3);
    }
    SerializationNode& springs = node.createChildNode("Springs");
    for (int i = 0; i < force.getNumSprings(); i++) {
        int p1, p2;
        double stiffness, restLength;
        force.getSpringParameters(i, p1, p2, stiffness, restLength);
        springs.createChildNode("Spring").setIntProperty("p1", p1).setIntProperty("p2", p2).setDoubleProperty("k", stiffness).setDoubleProperty("l", restLength);
    }
    SerializationNode& windows = node.createChildNode("Windows");
    for (int i = 0; i < force.getNumWindows(); i++) {
        int spring;
        long long onStep, offStep;
        force.getWindowParameters(i, spring, onStep, offStep);
        windows.createChildNode("Window").setIntProperty("spring", spring).setLongProperty("on", onStep).setLongProperty("off", offStep);
    }
}

void* ShellForceProxy::deserialize(const SerializationNode& node) const {
    if (node.getIntProperty("version") != 1)
        throw OpenMMException("ShellForceProxy: unsupported version number");
    // Owned here until returned, so that a missing or invalid property later on leaks nothing.
    std::unique_ptr<ShellForce> force(new ShellForce());
    force->setForceGroup(node.getIntProperty("forceGroup", 0));
    force->setName(node.getStringProperty("name", force->getName()));
    force->setSpringLaw((ShellForce::SpringLaw) node.getIntProperty("springLaw"));
    force->setExcitation(node.getDoubleProperty("excitedStiffness"), node.getDoubleProperty("excitedLengthFactor"));
    for (const SerializationNode& shell : node.getChildNode("Shells").getChildren()) {
        // The pressure the shell used: "p" at gain 0, "p0" under feedback.
        const int gain = shell.getIntProperty("gain");
        const double p = shell.getDoubleProperty("p"), p0 = shell.getDoubleProperty("p0");
        force->setShellFeedback(force->addShell(p), gain, gain == 0 ? p : p0, shell.getDoubleProperty("A0"), shell.getDoubleProperty("Amax"));
    }
    for (const SerializationNode& triangle : node.getChildNode("Triangles").getChildren())
        force->addTriangle(triangle.getIntProperty("s"), triangle.getIntProperty("p1"), triangle.getIntProperty("p2"), triangle.getIntProperty("p3"));
    for (const SerializationNode& spring : node.getChildNode("Springs").getChildren())
        force->addSpring(spring.getIntProperty("p1"), spring.getIntProperty("p2"), spring.getDoubleProperty("k"), spring.getDoubleProperty("l"));
    for (const SerializationNode& window : node.getChildNode("Windows").getChildren())
        force->addWindow(window.getIntProperty("spring"), window.getLongProperty("on"), window.getLongProperty("off"));
    return force.release();
}
