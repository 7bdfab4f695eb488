/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "ShellForce.h"
#include "internal/ShellChecks.h"
#include "internal/ShellForceImpl.h"
#include "openmm/OpenMMException.h"
#include <algorithm>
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

/** The particles and parameters of a spring, checked (particles distinct and not negative, K and l finite and positive). */
void checkSpring(const string& where, int particle1, int particle2, double stiffness, double restLength) {
    checkIndex32(particle1, where, "particle1");
    checkIndex32(particle2, where, "particle2");
    if (particle1 == particle2)
        throw OpenMMException(where+": the spring joins particle "+to_string(particle1)+" to itself");
    checkValue(stiffness, Sign::Positive, where, "stiffness");
    checkValue(restLength, Sign::Positive, where, "restLength");
}

/** The particles of a triangle, checked (not negative). */
void checkTriangle(const string& where, int particle1, int particle2, int particle3) {
    checkIndex32(particle1, where, "particle1");
    checkIndex32(particle2, where, "particle2");
    checkIndex32(particle3, where, "particle3");
}

/** check(row) for each row of an array call, in order; a refusal ends with the row it was about. */
template <class Check>
void checkRows(size_t rows, Check check) {
    size_t row = 0;
    try {
        for (; row < rows; row++)
            check(row);
    }
    catch (const OpenMMException& e) {
        throw OpenMMException(string(e.what())+" (row "+to_string(row)+")");
    }
}

/** The number of rows of an array call's flat `values`, `width` values a row, checked to be whole rows. */
size_t countRows(const string& where, const char* name, const vector<int>& values, int width, const char* item) {
    if (values.size()%width != 0)
        throw OpenMMException(where+": "+name+" holds "+to_string(values.size())+" particle indices, not "+to_string(width)+
                              " per "+item);
    return values.size()/width;
}

/** Room for `extra` more items, growing geometrically (so that many small array calls stay linear in time). */
template <class Items>
void reserveMore(Items& items, size_t extra) {
    if (items.capacity() < items.size()+extra)
        items.reserve(std::max(items.size()+extra, 2*items.capacity()));
}

} // namespace

ShellForce::ShellForce() : law(Cubic), excitedStiffness(10.0), excitedLengthFactor(0.5), windowsChanged(false) {
}

int ShellForce::addShell(double pressure) {
    checkValue(pressure, Sign::Any, "ShellForce.addShell", "pressure");
    shells.push_back(ShellInfo(pressure));
    return shells.size()-1;
}

void ShellForce::setShellPressure(int shell, double pressure) {
    checkIndex(shell, shells.size(), "shell");
    shells[shell].p0 = checkValue(pressure, Sign::Any, "ShellForce.setShellPressure", "pressure");
}

double ShellForce::getShellPressure(int shell) const {
    checkIndex(shell, shells.size(), "shell");
    return shells[shell].p0;
}

void ShellForce::setShellFeedback(int shell, int gain, double p0, double A0, double Amax) {
    checkIndex(shell, shells.size(), "shell");
    const string where = "ShellForce.setShellFeedback";
    if (gain < -1 || gain > 1)
        throw OpenMMException(where+": gain of shell "+to_string(shell)+" must be -1, 0 or 1, not "+to_string(gain));
    checkValue(p0, Sign::Any, where, "p0");
    checkValue(A0, Sign::Any, where, "A0");
    checkValue(Amax, Sign::Any, where, "Amax");
    if (gain != 0 && !(std::isfinite(Amax-A0) && Amax > A0))
        throw OpenMMException(where+": feedback of shell "+to_string(shell)+" needs Amax > A0 with Amax - A0 finite (Amax = "+
                              formatValue(Amax)+", A0 = "+formatValue(A0)+")");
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
    checkTriangle("ShellForce.addTriangle", particle1, particle2, particle3);
    triangles.push_back(TriangleInfo(shell, particle1, particle2, particle3));
    return triangles.size()-1;
}

int ShellForce::addTriangles(int shell, const vector<int>& triangleParticles) {
    checkIndex(shell, shells.size(), "shell");
    const string where = "ShellForce.addTriangles";
    const size_t rows = countRows(where, "triangleParticles", triangleParticles, 3, "triangle");
    checkIndex32(triangles.size()+(long long) rows, where, "the number of triangles");
    const int* p = triangleParticles.data();
    checkRows(rows, [&](size_t t) { checkTriangle(where, p[3*t], p[3*t+1], p[3*t+2]); });
    const int first = triangles.size();
    reserveMore(triangles, rows);
    for (size_t t = 0; t < rows; t++)
        triangles.push_back(TriangleInfo(shell, p[3*t], p[3*t+1], p[3*t+2]));
    return first;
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
    if (copies == 0)
        return shells.size();  // nothing to copy: no need to collect the shell's particles and springs
    const string where = "ShellForce.addShellCopies";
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
    if (copies > 0 && !particles.empty()) {
        const long long span = *particles.rbegin()-*particles.begin();
        if (particleStride <= span)
            throw OpenMMException(where+": particleStride "+to_string(particleStride)+" must exceed the span of shell "+to_string(shell)+
                                  "'s particle indices ("+to_string(span)+"), or the copies would share particles");
        checkIndex32(*particles.rbegin()+(long long) copies*particleStride, where,
                     "the last copy's largest particle index (copies "+to_string(copies)+" x particleStride "+to_string(particleStride)+" + "+
                     to_string(*particles.rbegin())+")");
    }
    checkIndex32(shells.size()+(long long) copies, where, "the number of shells");
    checkIndex32(triangles.size()+(long long) copies*shellTriangles.size(), where, "the number of triangles");
    checkIndex32(springs.size()+(long long) copies*shellSprings.size(), where, "the number of springs");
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
    checkSpring("ShellForce.addSpring", particle1, particle2, stiffness, restLength);
    springs.push_back(SpringInfo(particle1, particle2, stiffness, restLength));
    return springs.size()-1;
}

int ShellForce::addSprings(const vector<int>& springParticles, const vector<double>& stiffness, const vector<double>& restLength) {
    const string where = "ShellForce.addSprings";
    const size_t rows = countRows(where, "springParticles", springParticles, 2, "spring");
    if (stiffness.size() != rows || restLength.size() != rows)
        throw OpenMMException(where+": "+to_string(rows)+" springs need "+to_string(rows)+" values of stiffness and of restLength, not "+
                              to_string(stiffness.size())+" and "+to_string(restLength.size()));
    checkIndex32(springs.size()+(long long) rows, where, "the number of springs");
    const int* p = springParticles.data();
    checkRows(rows, [&](size_t k) { checkSpring(where, p[2*k], p[2*k+1], stiffness[k], restLength[k]); });
    const int first = springs.size();
    reserveMore(springs, rows);
    for (size_t k = 0; k < rows; k++)
        springs.push_back(SpringInfo(p[2*k], p[2*k+1], stiffness[k], restLength[k]));
    return first;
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
    checkSpring("ShellForce.setSpringParameters (spring "+to_string(index)+")", particle1, particle2, stiffness, restLength);
    springs[index] = SpringInfo(particle1, particle2, stiffness, restLength);
    changedSprings.insert(index);
}

void ShellForce::setSpringLaw(SpringLaw law) {
    if (law != Cubic && law != Hookean)
        throw OpenMMException("ShellForce: unknown spring law "+to_string((int) law));
    this->law = law;
}

void ShellForce::setExcitation(double excitedStiffness, double lengthFactor) {
    checkValue(excitedStiffness, Sign::Positive, "ShellForce.setExcitation", "excitedStiffness");
    checkValue(lengthFactor, Sign::Positive, "ShellForce.setExcitation", "lengthFactor");
    this->excitedStiffness = excitedStiffness;
    this->excitedLengthFactor = lengthFactor;
}

int ShellForce::addWindow(int spring, long long onStep, long long offStep) {
    checkIndex32(spring, "ShellForce.addWindow", "spring");
    if (offStep <= onStep)
        throw OpenMMException("ShellForce.addWindow: window of spring "+to_string(spring)+" has offStep "+to_string(offStep)+" <= onStep "+to_string(onStep));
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

const ShellLayout& ShellForce::getLayout(Context& context) const {
    return dynamic_cast<const ShellForceImpl&>(getImplInContext(context)).getLayout();
}

vector<double> ShellForce::getShellPressures(Context& context) const {
    return dynamic_cast<const ShellForceImpl&>(getImplInContext(context)).getShellPressures();
}

ForceImpl* ShellForce::createImpl() const {
    return new ShellForceImpl(*this);
}
