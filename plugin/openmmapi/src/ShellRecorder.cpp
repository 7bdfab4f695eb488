/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "ShellRecorder.h"
#include "internal/ShellChecks.h"
#include "internal/ShellLayout.h"
#include "openmm/OpenMMException.h"
#include "openmm/State.h"
#include <algorithm>
#include <cmath>

using namespace OpenMMShell;
using namespace OpenMM;
using namespace std;

namespace {

/**
 * The area vector (b - a) x (c - a) / 2 of a triangle, as triangle_area_vectors() in NumPy computes it.
 */
inline Vec3 areaVector(const Vec3& a, const Vec3& b, const Vec3& c) {
    const Vec3 u = b-a, v = c-a;
    return Vec3(0.5*(u[1]*v[2]-u[2]*v[1]), 0.5*(u[2]*v[0]-u[0]*v[2]), 0.5*(u[0]*v[1]-u[1]*v[0]));
}

/**
 * |x| as numpy.linalg.norm(x, axis=-1) computes it for 3 components.
 */
inline double norm3(const Vec3& x) {
    return sqrt((x[0]*x[0]+x[1]*x[1])+x[2]*x[2]);
}

inline double norm1(const Vec3& x) {
    return fabs(x[0])+fabs(x[1])+fabs(x[2]);
}

} // namespace

ShellRecorder::ShellRecorder(const ShellForce& force, const vector<int>& triangles, const vector<int>& springs,
                             double minArea, double maxArea, double minPressure, double inversionMargin) :
                             force(force), numShells(force.getNumShells()), minArea(minArea), maxArea(maxArea),
                             minPressure(minPressure),
                             inversionMargin(checkValue(inversionMargin, Sign::NonNegative, "ShellRecorder", "inversionMargin")) {
    if (std::isnan(minArea) || std::isnan(maxArea) || minArea > maxArea)
        throw OpenMMException("ShellRecorder: minArea and maxArea must not be NaN, with minArea <= maxArea, not "+
                              formatValue(minArea)+" and "+formatValue(maxArea));
    if (std::isnan(minPressure))
        throw OpenMMException("ShellRecorder: minPressure must not be NaN");
    for (int t : triangles) {
        if (t < 0 || t >= force.getNumTriangles())
            throw OpenMMException("ShellRecorder: triangle "+to_string(t)+" is not one of the force's "+
                                  to_string(force.getNumTriangles())+" triangles");
        int shell, p[3];
        force.getTriangleParameters(t, shell, p[0], p[1], p[2]);
        loggedTriangleParticles.insert(loggedTriangleParticles.end(), p, p+3);
    }
    for (int s : springs) {
        if (s < 0 || s >= force.getNumSprings())
            throw OpenMMException("ShellRecorder: spring "+to_string(s)+" is not one of the force's "+
                                  to_string(force.getNumSprings())+" springs");
        int particle1, particle2;
        double stiffness, restLength;
        force.getSpringParameters(s, particle1, particle2, stiffness, restLength);
        loggedSpringParticles.push_back(particle1);
        loggedSpringParticles.push_back(particle2);
    }
}

int ShellRecorder::getRowSize() const {
    return 1+3*numShells+(int) (loggedTriangleParticles.size()/3+loggedSpringParticles.size()/2);
}

bool ShellRecorder::record(Context& context) {
    const ShellLayout& layout = force.getLayout(context); // the shells' particles and triangles, as the kernels read them
    const State state = context.getState(State::Positions | State::Energy);
    const vector<Vec3>& x = state.getPositions();
    const vector<double> rowAreas = force.getShellAreas(context);
    const vector<double> rowPressures = force.getShellPressures(context);
    steps.push_back(context.getStepCount());
    areas.insert(areas.end(), rowAreas.begin(), rowAreas.end());
    pressures.insert(pressures.end(), rowPressures.begin(), rowPressures.end());
    bool anyFlagged = false;
    for (int shell = 0; shell < numShells; shell++) {
        bool flagged = !(std::isfinite(rowAreas[shell]) && std::isfinite(rowPressures[shell])) ||
                       rowPressures[shell] < minPressure || rowAreas[shell] < minArea || rowAreas[shell] > maxArea;
        Vec3 center;
        for (int i = layout.shellParticleStart[shell]; i < layout.shellParticleStart[shell+1]; i++) {
            const Vec3& r = x[layout.shellParticles[i]];
            flagged |= !(std::isfinite(r[0]) && std::isfinite(r[1]) && std::isfinite(r[2]));
            center += r;
        }
        const int vertices = layout.shellParticleStart[shell+1]-layout.shellParticleStart[shell];
        if (vertices > 0)
            center *= 1.0/vertices;
        for (int t = layout.shellTriangleStart[shell]; t < layout.shellTriangleStart[shell+1] && !flagged; t++) {
            const int* p = &layout.triangleParticles[3*t];
            const Vec3 vector = areaVector(x[p[0]], x[p[1]], x[p[2]]);
            const double margin = inversionMargin*norm1(vector)*(norm1(x[p[0]])+norm1(center));
            flagged = !(vector.dot(x[p[0]]-center) > margin);
        }
        flags.push_back(flagged);
        anyFlagged |= flagged;
    }
    for (size_t t = 0; t < loggedTriangleParticles.size(); t += 3) {
        const int* p = &loggedTriangleParticles[t];
        triangleAreas.push_back(norm3(areaVector(x[p[0]], x[p[1]], x[p[2]])));
    }
    for (size_t s = 0; s < loggedSpringParticles.size(); s += 2)
        springLengths.push_back(norm3(x[loggedSpringParticles[s]]-x[loggedSpringParticles[s+1]]));
    return anyFlagged;
}

int ShellRecorder::step(Context& context, Integrator& integrator, int steps, int interval) {
    if (steps < 0)
        throw OpenMMException("ShellRecorder.step: steps must be at least 0, not "+to_string(steps));
    if (interval < 1)
        throw OpenMMException("ShellRecorder.step: interval must be at least 1, not "+to_string(interval));
    int taken = 0;
    while (taken < steps) {
        const long long count = context.getStepCount();
        const int toRow = (int) min<long long>(interval-count%interval, steps-taken);
        integrator.step(toRow);
        taken += toRow;
        if (context.getStepCount()%interval == 0 && record(context))
            break;
    }
    return taken;
}

int ShellRecorder::getNumRows() const {
    return (int) steps.size();
}

vector<long long> ShellRecorder::getSteps() const {
    return steps;
}

vector<double> ShellRecorder::getAreas() const {
    return areas;
}

vector<double> ShellRecorder::getPressures() const {
    return pressures;
}

vector<bool> ShellRecorder::getFlags() const {
    return flags;
}

vector<double> ShellRecorder::getTriangleAreas() const {
    return triangleAreas;
}

vector<double> ShellRecorder::getSpringLengths() const {
    return springLengths;
}

vector<double> ShellRecorder::getRows() const {
    const size_t triangles = loggedTriangleParticles.size()/3, springs = loggedSpringParticles.size()/2;
    vector<double> rows;
    rows.reserve(steps.size()*getRowSize());
    for (size_t row = 0; row < steps.size(); row++) {
        const size_t shells = row*numShells;
        rows.push_back((double) steps[row]);
        rows.insert(rows.end(), areas.begin()+shells, areas.begin()+shells+numShells);
        rows.insert(rows.end(), pressures.begin()+shells, pressures.begin()+shells+numShells);
        for (int shell = 0; shell < numShells; shell++)
            rows.push_back(flags[shells+shell] ? 1.0 : 0.0);
        rows.insert(rows.end(), triangleAreas.begin()+row*triangles, triangleAreas.begin()+(row+1)*triangles);
        rows.insert(rows.end(), springLengths.begin()+row*springs, springLengths.begin()+(row+1)*springs);
    }
    return rows;
}

void ShellRecorder::clearRows() {
    steps.clear();
    areas.clear();
    pressures.clear();
    flags.clear();
    triangleAreas.clear();
    springLengths.clear();
}
