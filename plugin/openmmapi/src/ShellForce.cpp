/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "ShellForce.h"
#include "internal/ShellForceImpl.h"
#include "openmm/OpenMMException.h"
#include <set>
#include <string>
#include <vector>

using namespace OpenMMShell;
using namespace OpenMM;
using namespace std;

namespace {

void checkIndex(int index, int size, const char* what) {
    if (index < 0 || index >= size)
        throw OpenMMException(string("ShellForce: ")+what+" index "+to_string(index)+" out of range (there are "+to_string(size)+")");
}

} // namespace

ShellForce::ShellForce() : law(Cubic), excitedStiffness(10.0), excitedLengthFactor(0.5), windowsChanged(false) {
}

int ShellForce::addShell(double pressure) {
    shells.push_back(ShellInfo(pressure));
    return shells.size()-1;
}

void ShellForce::setShellPressure(int shell, double pressure) {
    checkIndex(shell, shells.size(), "shell");
    shells[shell].pressure = pressure;
}

double ShellForce::getShellPressure(int shell) const {
    checkIndex(shell, shells.size(), "shell");
    return shells[shell].pressure;
}

void ShellForce::setShellFeedback(int shell, int gain, double p0, double A0, double Amax) {
    checkIndex(shell, shells.size(), "shell");
    if (gain < -1 || gain > 1)
        throw OpenMMException("ShellForce: feedback gain of shell "+to_string(shell)+" must be -1, 0 or 1, not "+to_string(gain));
    ShellInfo& info = shells[shell];
    info.gain = gain;
    info.p0 = p0;
    info.A0 = A0;
    info.Amax = Amax;
}

void ShellForce::getShellFeedback(int shell, int& gain, double& p0, double& A0, double& Amax) const {
    checkIndex(shell, shells.size(), "shell");
    const ShellInfo& info = shells[shell];
    gain = info.gain;
    p0 = info.p0;
    A0 = info.A0;
    Amax = info.Amax;
}

int ShellForce::addTriangle(int shell, int particle1, int particle2, int particle3) {
    checkIndex(shell, shells.size(), "shell");
    triangles.push_back(TriangleInfo(shell, particle1, particle2, particle3));
    return triangles.size()-1;
}

void ShellForce::getTriangleParameters(int index, int& shell, int& particle1, int& particle2, int& particle3) const {
    checkIndex(index, triangles.size(), "triangle");
    const TriangleInfo& info = triangles[index];
    shell = info.shell;
    particle1 = info.particle1;
    particle2 = info.particle2;
    particle3 = info.particle3;
}

int ShellForce::addShellCopies(int shell, int copies, int particleStride) {
    checkIndex(shell, shells.size(), "shell");
    if (copies < 0 || particleStride < 1)
        throw OpenMMException("ShellForce: addShellCopies needs copies >= 0 and particleStride >= 1, got "+to_string(copies)+" and "+to_string(particleStride));
    vector<TriangleInfo> shellTriangles;
    set<int> particles;
    for (const TriangleInfo& t : triangles)
        if (t.shell == shell) {
            shellTriangles.push_back(t);
            particles.insert({t.particle1, t.particle2, t.particle3});
        }
    vector<SpringInfo> shellSprings;
    for (const SpringInfo& spring : springs)
        if (particles.count(spring.particle1) != 0 && particles.count(spring.particle2) != 0)
            shellSprings.push_back(spring);
    const int first = shells.size();
    triangles.reserve(triangles.size()+copies*shellTriangles.size());
    springs.reserve(springs.size()+copies*shellSprings.size());
    for (int c = 1; c <= copies; c++) {
        const int offset = c*particleStride, copy = shells.size();
        shells.push_back(shells[shell]);
        for (const TriangleInfo& t : shellTriangles)
            triangles.push_back(TriangleInfo(copy, t.particle1+offset, t.particle2+offset, t.particle3+offset));
        for (const SpringInfo& spring : shellSprings)
            springs.push_back(SpringInfo(spring.particle1+offset, spring.particle2+offset, spring.stiffness, spring.restLength));
    }
    return first;
}

int ShellForce::addSpring(int particle1, int particle2, double stiffness, double restLength) {
    springs.push_back(SpringInfo(particle1, particle2, stiffness, restLength));
    return springs.size()-1;
}

void ShellForce::getSpringParameters(int index, int& particle1, int& particle2, double& stiffness, double& restLength) const {
    checkIndex(index, springs.size(), "spring");
    const SpringInfo& info = springs[index];
    particle1 = info.particle1;
    particle2 = info.particle2;
    stiffness = info.stiffness;
    restLength = info.restLength;
}

void ShellForce::setSpringParameters(int index, int particle1, int particle2, double stiffness, double restLength) {
    checkIndex(index, springs.size(), "spring");
    springs[index] = SpringInfo(particle1, particle2, stiffness, restLength);
    changedSprings.insert(index);
}

void ShellForce::setSpringLaw(SpringLaw law) {
    if (law != Cubic && law != Hookean)
        throw OpenMMException("ShellForce: unknown spring law "+to_string((int) law));
    this->law = law;
}

void ShellForce::setExcitation(double excitedStiffness, double lengthFactor) {
    this->excitedStiffness = excitedStiffness;
    this->excitedLengthFactor = lengthFactor;
}

int ShellForce::addWindow(int spring, long long onStep, long long offStep) {
    windows.push_back(WindowInfo(spring, onStep, offStep));
    windowsChanged = true;
    return windows.size()-1;
}

void ShellForce::getWindowParameters(int index, int& spring, long long& onStep, long long& offStep) const {
    checkIndex(index, windows.size(), "window");
    const WindowInfo& info = windows[index];
    spring = info.spring;
    onStep = info.onStep;
    offStep = info.offStep;
}

void ShellForce::clearWindows() {
    windows.clear();
    windowsChanged = true;
}

void ShellForce::updateParametersInContext(Context& context) {
    vector<int> changed(changedSprings.begin(), changedSprings.end());
    dynamic_cast<ShellForceImpl&>(getImplInContext(context)).updateParametersInContext(getContextImpl(context), changed, windowsChanged);
    changedSprings.clear();
    windowsChanged = false;
}

vector<double> ShellForce::getShellAreas(Context& context) const {
    return dynamic_cast<const ShellForceImpl&>(getImplInContext(context)).getShellAreas();
}

vector<double> ShellForce::getShellPressures(Context& context) const {
    return dynamic_cast<const ShellForceImpl&>(getImplInContext(context)).getShellPressures();
}

ForceImpl* ShellForce::createImpl() const {
    return new ShellForceImpl(*this);
}
