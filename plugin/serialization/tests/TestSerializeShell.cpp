/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

// The serialization proxies: a ShellForce with every kind of parameter and a FrictionLeapfrogIntegrator
// written to XML and read back give the same objects, getter for getter; XML that lacks a property, carries
// an unknown version, or a numeric attribute that is damaged (not a number of its type, or refused by its
// setter), is refused with an exception.

#include "FrictionLeapfrogIntegrator.h"
#include "ShellForce.h"
#include "openmm/OpenMMException.h"
#include "openmm/serialization/XmlSerializer.h"
#include "openmm/internal/AssertionUtilities.h"
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <tuple>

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

/** The XML of a ShellForce with one of everything: a shell under feedback, a triangle, a spring and a window. */
string smallForceXml() {
    ShellForce force;
    force.addShell(0.1);
    force.setShellFeedback(0, 1, 0.1, 10.0, 20.0);
    force.addTriangle(0, 0, 1, 2);
    force.addSpring(0, 1, 1.0, 1.0);
    force.addWindow(0, 1, 2);
    stringstream buffer;
    XmlSerializer::serialize<ShellForce>(&force, "ShellForce", buffer);
    return buffer.str();
}

/** Each property removed in turn from the XML of a ShellForce, and a version that does not exist: every
 * deserialization throws (and frees what it had built: the proxies own the object until they return it). */
void testIncompleteXmlIsRefused() {
    const string xml = smallForceXml();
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

/** xml with attribute name of the first <tag element set to value. */
string withAttribute(const string& xml, const string& tag, const string& name, const string& value) {
    const size_t element = xml.find("<"+tag+" ");
    ASSERT(element != string::npos);
    const size_t start = xml.find(" "+name+"=\"", element)+name.size()+3;
    ASSERT(start < xml.find(">", element));
    return xml.substr(0, start)+value+xml.substr(xml.find('"', start));
}

/** Each numeric attribute of both proxies, damaged in turn (not a number, not an integer, beyond its type, or
 * refused by its setter): every deserialization throws one line that names the attribute and holds its text. */
void testDamagedAttributesAreRefused() {
    FrictionLeapfrogIntegrator integrator(0.01, 6.0);
    integrator.setTemperature(0.5);
    integrator.setNoiseSeed(7);
    stringstream integratorBuffer;
    XmlSerializer::serialize<Integrator>(&integrator, "Integrator", integratorBuffer);
    struct Damage {
        const char *tag, *name, *value, *why;
    };
    const Damage integratorDamage[] = {
        {"Integrator", "version", "2.0", "is not an integer"},
        {"Integrator", "stepSize", "abc", "is not a number"},
        {"Integrator", "stepSize", "-0.01", "stepSize must be finite and positive, not -0.01"},
        {"Integrator", "friction", "1e999", "does not fit a double"},
        {"Integrator", "friction", " 6", "is not a number"},
        {"Integrator", "constraintTolerance", "nan", "constraintTolerance must be finite and positive, not nan"},
        {"Integrator", "integrationForceGroups", "1.5", "is not an integer"},
        {"Integrator", "integrationForceGroups", "4294967296", "does not fit a 32-bit integer"},
        {"Integrator", "temperature", "abc", "is not a number"},
        {"Integrator", "temperature", "-1", "temperature must be finite and non-negative, not -1"},
        {"Integrator", "noiseSeed", "abc", "is not an integer"},
        {"Integrator", "noiseSeed", "1e99", "is not an integer"},
        {"Integrator", "noiseSeed", "99999999999999999999", "does not fit a 64-bit integer"},
        {"Integrator", "noiseSeed", "-1", "noiseSeed must be non-negative, not -1"},
    };
    const Damage forceDamage[] = {
        {"ShellForce", "version", "1x", "is not an integer"},
        {"ShellForce", "forceGroup", "x", "is not an integer"},
        {"ShellForce", "forceGroup", "40", "Force group must be between 0 and 31"},
        {"ShellForce", "springLaw", "0.5", "is not an integer"},
        {"ShellForce", "springLaw", "7", "unknown spring law 7"},
        {"ShellForce", "excitedStiffness", "abc", "is not a number"},
        {"ShellForce", "excitedLengthFactor", "-1", "lengthFactor must be finite and positive, not -1"},
        {"Shell", "gain", "1e99", "is not an integer"},
        {"Shell", "gain", "2", "gain of shell 0 must be -1, 0 or 1, not 2"},
        {"Shell", "p", "abc", "is not a number"},
        {"Shell", "p0", "1e999", "does not fit a double"},
        {"Shell", "A0", "inf", "A0 must be finite, not inf"},
        {"Shell", "Amax", "", "is not a number"},
        {"Triangle", "s", "3000000000", "does not fit a 32-bit integer"},
        {"Triangle", "p1", "abc", "is not an integer"},
        {"Triangle", "p2", "-1", "particle2 -1 is negative"},
        {"Triangle", "p3", "2.0", "is not an integer"},
        {"Spring", "p1", "+1", "is not an integer"},
        {"Spring", "p2", "0x1", "is not an integer"},
        {"Spring", "k", "abc", "is not a number"},
        {"Spring", "l", "-1", "restLength must be finite and positive, not -1"},
        {"Window", "spring", "abc", "is not an integer"},
        {"Window", "on", "1e99", "is not an integer"},
        {"Window", "off", "99999999999999999999", "does not fit a 64-bit integer"},
        {"Window", "off", "0", "offStep 0 <= onStep 1"},
    };
    int refused = 0, cases = 0;
    for (const auto& [xml, damages, count] : {make_tuple(integratorBuffer.str(), integratorDamage, size(integratorDamage)),
                                              make_tuple(smallForceXml(), forceDamage, size(forceDamage))}) {
        for (size_t i = 0; i < count; i++, cases++) {
            const Damage& damage = damages[i];
            stringstream input(withAttribute(xml, damage.tag, damage.name, damage.value));
            try {
                if (damages == integratorDamage)
                    delete XmlSerializer::deserialize<Integrator>(input);
                else
                    delete XmlSerializer::deserialize<ShellForce>(input);
                cout << "accepted: " << damage.tag << " " << damage.name << "=\"" << damage.value << "\"" << endl;
            }
            catch (const OpenMMException& e) {
                const string message = e.what();
                const string quoted = string(damage.name)+"=\""+damage.value+"\"";
                if (message.find(quoted) == string::npos || message.find(damage.why) == string::npos || message.find('\n') != string::npos)
                    cout << "message of " << quoted << ": " << message << endl;
                else
                    refused++;
            }
        }
    }
    ASSERT_EQUAL(cases, refused);
}

int main() {
    try {
        testShellForceRoundTrip();
        testIntegratorRoundTrip();
        testIncompleteXmlIsRefused();
        testSeparatePressuresReadAsTheOneUsed();
        testDamagedAttributesAreRefused();
        cout << "serialization: round trips and refused XML: passed" << endl;
        return 0;
    }
    catch (const exception& e) {
        cout << "exception: " << e.what() << endl;
        return 1;
    }
}
