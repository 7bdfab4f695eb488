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
                             double minArea, double maxArea) : force(force), numShells(force.getNumShells()),
                             minArea(minArea), maxArea(maxArea) {
    if (std::isnan(minArea) || std::isnan(maxArea) || minArea > maxArea)
        throw OpenMMException("ShellRecorder: minArea and maxArea must not be NaN, with minArea <= maxArea, not "+
                              formatValue(minArea)+" and "+formatValue(maxArea));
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
    const vector<double> areas = force.getShellAreas(context);
    const vector<double> pressures = force.getShellPressures(context);
    rows.push_back((double) context.getStepCount());
    rows.insert(rows.end(), areas.begin(), areas.end());
    rows.insert(rows.end(), pressures.begin(), pressures.end());
    bool anyFlagged = false;
    for (int shell = 0; shell < numShells; shell++) {
        bool flagged = !(std::isfinite(areas[shell]) && std::isfinite(pressures[shell])) || pressures[shell] < 0 ||
                       areas[shell] < minArea || areas[shell] > maxArea;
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
            const double margin = 1e-8*norm1(vector)*(norm1(x[p[0]])+norm1(center));
            flagged = !(vector.dot(x[p[0]]-center) > margin);
        }
        rows.push_back(flagged ? 1.0 : 0.0);
        anyFlagged |= flagged;
    }
    for (size_t t = 0; t < loggedTriangleParticles.size(); t += 3) {
        const int* p = &loggedTriangleParticles[t];
        rows.push_back(norm3(areaVector(x[p[0]], x[p[1]], x[p[2]])));
    }
    for (size_t s = 0; s < loggedSpringParticles.size(); s += 2)
        rows.push_back(norm3(x[loggedSpringParticles[s]]-x[loggedSpringParticles[s+1]]));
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
    return (int) (rows.size()/getRowSize());
}

vector<double> ShellRecorder::getRows() const {
    return rows;
}

void ShellRecorder::clearRows() {
    rows.clear();
}
