/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

// The serialization proxies: a ShellForce with every kind of parameter and a FrictionLeapfrogIntegrator
// written to XML and read back give the same objects, getter for getter; XML that lacks a property, or
// carries an unknown version, is refused with an exception.

#include "FrictionLeapfrogIntegrator.h"
#include "ShellForce.h"
#include "openmm/OpenMMException.h"
#include "openmm/serialization/XmlSerializer.h"
#include "openmm/internal/AssertionUtilities.h"
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

using namespace OpenMM;
using namespace OpenMMShell;
using namespace std;

void testShellForceRoundTrip() {
    ShellForce force;
    force.setForceGroup(3);
    force.setName("shells");
    force.setSpringLaw(ShellForce::Hookean);
    force.setExcitation(10.0, 0.5);
    force.addShell(0.1);
    force.addShell(0.25);
    force.setShellFeedback(1, -1, 0.2, 651.36, 1100.0);
    force.addTriangle(0, 0, 1, 2);
    force.addTriangle(1, 3, 4, 5);
    force.addSpring(0, 1, 1.0, 1.455);
    force.addSpring(3, 4, 2.5, 1.40);
    force.addSpring(6, 7, 0.5, 1.0 / 3.0);
    force.addWindow(1, 100, 200);
    force.addWindow(1, 9000000000LL, 9000000100LL);
    stringstream buffer;
    XmlSerializer::serialize<ShellForce>(&force, "ShellForce", buffer);
    unique_ptr<ShellForce> copy(XmlSerializer::deserialize<ShellForce>(buffer));
    ASSERT_EQUAL(force.getForceGroup(), copy->getForceGroup());
    ASSERT_EQUAL(force.getName(), copy->getName());
    ASSERT_EQUAL(force.getSpringLaw(), copy->getSpringLaw());
    ASSERT_EQUAL(force.getExcitedStiffness(), copy->getExcitedStiffness());
    ASSERT_EQUAL(force.getExcitedLengthFactor(), copy->getExcitedLengthFactor());
    ASSERT_EQUAL(force.getNumShells(), copy->getNumShells());
    for (int s = 0; s < force.getNumShells(); s++) {
        int gain1, gain2;
        double p01, A01, Amax1, p02, A02, Amax2;
        force.getShellFeedback(s, gain1, p01, A01, Amax1);
        copy->getShellFeedback(s, gain2, p02, A02, Amax2);
        ASSERT_EQUAL(force.getShellPressure(s), copy->getShellPressure(s));
        ASSERT(gain1 == gain2 && p01 == p02 && A01 == A02 && Amax1 == Amax2);
    }
    ASSERT_EQUAL(force.getNumTriangles(), copy->getNumTriangles());
    for (int t = 0; t < force.getNumTriangles(); t++) {
        int s1, a1, b1, c1, s2, a2, b2, c2;
        force.getTriangleParameters(t, s1, a1, b1, c1);
        copy->getTriangleParameters(t, s2, a2, b2, c2);
        ASSERT(s1 == s2 && a1 == a2 && b1 == b2 && c1 == c2);
    }
    ASSERT_EQUAL(force.getNumSprings(), copy->getNumSprings());
    for (int k = 0; k < force.getNumSprings(); k++) {
        int a1, b1, a2, b2;
        double k1, l1, k2, l2;
        force.getSpringParameters(k, a1, b1, k1, l1);
        copy->getSpringParameters(k, a2, b2, k2, l2);
        ASSERT(a1 == a2 && b1 == b2 && k1 == k2 && l1 == l2);  // doubles are written with all their digits
    }
    ASSERT_EQUAL(force.getNumWindows(), copy->getNumWindows());
    for (int w = 0; w < force.getNumWindows(); w++) {
        int spring1, spring2;
        long long on1, off1, on2, off2;
        force.getWindowParameters(w, spring1, on1, off1);
        copy->getWindowParameters(w, spring2, on2, off2);
        ASSERT(spring1 == spring2 && on1 == on2 && off1 == off2);
    }
}

void testIntegratorRoundTrip() {
    FrictionLeapfrogIntegrator integrator(0.01, 6.0);
    integrator.setConstraintTolerance(1e-6);
    integrator.setIntegrationForceGroups(1);
    stringstream buffer;
    XmlSerializer::serialize<Integrator>(&integrator, "Integrator", buffer);
    unique_ptr<Integrator> read(XmlSerializer::deserialize<Integrator>(buffer));
    FrictionLeapfrogIntegrator* copy = dynamic_cast<FrictionLeapfrogIntegrator*>(read.get());
    ASSERT(copy != NULL);
    ASSERT_EQUAL(integrator.getStepSize(), copy->getStepSize());
    ASSERT_EQUAL(integrator.getFriction(), copy->getFriction());
    ASSERT_EQUAL(integrator.getConstraintTolerance(), copy->getConstraintTolerance());
    ASSERT_EQUAL(integrator.getIntegrationForceGroups(), copy->getIntegrationForceGroups());
}

/** Each property removed in turn from the XML of a ShellForce, and a version that does not exist: every
 * deserialization throws (and frees what it had built: the proxies own the object until they return it). */
void testIncompleteXmlIsRefused() {
    ShellForce force;
    force.addShell(0.1);
    force.setShellFeedback(0, 1, 0.1, 10.0, 20.0);
    force.addTriangle(0, 0, 1, 2);
    force.addSpring(0, 1, 1.0, 1.0);
    force.addWindow(0, 1, 2);
    stringstream buffer;
    XmlSerializer::serialize<ShellForce>(&force, "ShellForce", buffer);
    const string xml = buffer.str();
    int refused = 0;
    for (const char* property : {"version", "springLaw", "excitedStiffness", "p0", "Amax", "p1", "k", "l", "on", "off"}) {
        const string key = string(" ") + property + "=\"";
        size_t at = xml.find(key, xml.find("?>"));  // after the XML declaration (its own version)
        ASSERT(at != string::npos);
        string damaged = xml.substr(0, at) + " x" + xml.substr(at + 1);
        stringstream input(damaged);
        try {
            delete XmlSerializer::deserialize<ShellForce>(input);
        }
        catch (const OpenMMException&) {
            refused++;
        }
    }
    ASSERT_EQUAL(10, refused);
    string future = xml;
    future.replace(future.find("version=\"1\""), 11, "version=\"99\"");
    stringstream input(future);
    bool threw = false;
    try {
        delete XmlSerializer::deserialize<ShellForce>(input);
    }
    catch (const OpenMMException&) {
        threw = true;
    }
    ASSERT(threw);
}

/** XML written when a shell held a constant pressure "p" and a feedback "p0" apart: the shell reads the one it
 * used, "p" at gain 0 and "p0" under feedback; written again, both are that value. */
void testSeparatePressuresReadAsTheOneUsed() {
    const string xml = "<Force excitedLengthFactor=\".5\" excitedStiffness=\"10\" forceGroup=\"0\" name=\"ShellForce\" "
        "springLaw=\"0\" type=\"ShellForce\" version=\"1\"><Shells>"
        "<Shell A0=\"0\" Amax=\"1\" gain=\"0\" p=\".25\" p0=\".75\"/>"
        "<Shell A0=\"10\" Amax=\"20\" gain=\"-1\" p=\".25\" p0=\".5\"/>"
        "</Shells><Triangles/><Springs/><Windows/></Force>";
    stringstream input(xml);
    unique_ptr<ShellForce> force(XmlSerializer::deserialize<ShellForce>(input));
    int gain;
    double p0, A0, Amax;
    force->getShellFeedback(0, gain, p0, A0, Amax);
    ASSERT(gain == 0 && p0 == 0.25 && force->getShellPressure(0) == 0.25);
    force->getShellFeedback(1, gain, p0, A0, Amax);
    ASSERT(gain == -1 && p0 == 0.5 && force->getShellPressure(1) == 0.5 && A0 == 10.0 && Amax == 20.0);
    stringstream output;
    XmlSerializer::serialize<ShellForce>(force.get(), "ShellForce", output);
    ASSERT(output.str().find("p=\".5\" p0=\".5\"") != string::npos);
    ASSERT(output.str().find("p=\".25\" p0=\".25\"") != string::npos);
}

int main() {
    try {
        testShellForceRoundTrip();
        testIntegratorRoundTrip();
        testIncompleteXmlIsRefused();
        testSeparatePressuresReadAsTheOneUsed();
        cout << "serialization: round trips and refused XML: passed" << endl;
        return 0;
    }
    catch (const exception& e) {
        cout << "exception: " << e.what() << endl;
        return 1;
    }
}
