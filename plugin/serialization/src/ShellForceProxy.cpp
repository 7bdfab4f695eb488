/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "ShellForceProxy.h"
#include "ShellForce.h"
#include "StrictProperties.h"
#include "openmm/OpenMMException.h"
#include "openmm/serialization/SerializationNode.h"
#include <memory>
#include <string>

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
    const StrictProperties xml(node, "ShellForceProxy");
    const int version = xml.getInt("version");
    if (version != 1)
        throw OpenMMException("ShellForceProxy: unsupported version number "+to_string(version));
    // Owned here until returned, so that a missing or invalid property later on leaks nothing.
    unique_ptr<ShellForce> force(new ShellForce());
    const int group = xml.getInt("forceGroup", 0);
    xml.apply({"forceGroup"}, [&] { force->setForceGroup(group); });
    force->setName(node.getStringProperty("name", force->getName()));
    const int law = xml.getInt("springLaw");
    xml.apply({"springLaw"}, [&] { force->setSpringLaw((ShellForce::SpringLaw) law); });
    const double excitedStiffness = xml.getDouble("excitedStiffness"), lengthFactor = xml.getDouble("excitedLengthFactor");
    xml.apply({"excitedStiffness", "excitedLengthFactor"}, [&] { force->setExcitation(excitedStiffness, lengthFactor); });
    int index = 0;
    for (const SerializationNode& shell : node.getChildNode("Shells").getChildren()) {
        // The pressure the shell used: "p" at gain 0, "p0" under feedback.
        const StrictProperties child(shell, "ShellForceProxy: Shell "+to_string(index++));
        const int gain = child.getInt("gain");
        const double p = child.getDouble("p"), p0 = child.getDouble("p0"), A0 = child.getDouble("A0"), Amax = child.getDouble("Amax");
        child.apply({"gain", "p", "p0", "A0", "Amax"}, [&] { force->setShellFeedback(force->addShell(p), gain, gain == 0 ? p : p0, A0, Amax); });
    }
    index = 0;
    for (const SerializationNode& triangle : node.getChildNode("Triangles").getChildren()) {
        const StrictProperties child(triangle, "ShellForceProxy: Triangle "+to_string(index++));
        const int shell = child.getInt("s"), p1 = child.getInt("p1"), p2 = child.getInt("p2"), p3 = child.getInt("p3");
        child.apply({"s", "p1", "p2", "p3"}, [&] { force->addTriangle(shell, p1, p2, p3); });
    }
    index = 0;
    for (const SerializationNode& spring : node.getChildNode("Springs").getChildren()) {
        const StrictProperties child(spring, "ShellForceProxy: Spring "+to_string(index++));
        const int p1 = child.getInt("p1"), p2 = child.getInt("p2");
        const double k = child.getDouble("k"), l = child.getDouble("l");
        child.apply({"p1", "p2", "k", "l"}, [&] { force->addSpring(p1, p2, k, l); });
    }
    index = 0;
    for (const SerializationNode& window : node.getChildNode("Windows").getChildren()) {
        const StrictProperties child(window, "ShellForceProxy: Window "+to_string(index++));
        const int spring = child.getInt("spring");
        const long long on = child.getLong("on"), off = child.getLong("off");
        child.apply({"spring", "on", "off"}, [&] { force->addWindow(spring, on, off); });
    }
    return force.release();
}
