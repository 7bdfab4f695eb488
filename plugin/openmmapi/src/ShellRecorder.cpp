/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "ShellRecorder.h"
#include "internal/ShellChecks.h"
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

/**
 * Each group's members as a start offset per group and one list (a compressed sparse row).
 */
void groupMembers(const vector<int>& groupOf, int numGroups, vector<int>& start, vector<int>& members) {
    start.assign(numGroups+1, 0);
    for (int g : groupOf)
        if (g >= 0)
            start[g+1]++;
    for (int g = 0; g < numGroups; g++)
        start[g+1] += start[g];
    members.resize(start[numGroups]);
    vector<int> next(start.begin(), start.end()-1);
    for (int i = 0; i < (int) groupOf.size(); i++)
        if (groupOf[i] >= 0)
            members[next[groupOf[i]]++] = i;
}

} // namespace

ShellRecorder::ShellRecorder(const ShellForce& force, const vector<int>& triangles, const vector<int>& springs,
                             double minArea, double maxArea) : force(force), numShells(force.getNumShells()),
                             minArea(minArea), maxArea(maxArea) {
    if (std::isnan(minArea) || std::isnan(maxArea) || minArea > maxArea)
        throw OpenMMException("ShellRecorder: minArea and maxArea must not be NaN, with minArea <= maxArea, not "+
                              formatValue(minArea)+" and "+formatValue(maxArea));
    const int numTriangles = force.getNumTriangles();
    triangleParticles.resize(3*numTriangles);
    vector<int> triangleShell(numTriangles), particleShell;
    for (int t = 0; t < numTriangles; t++) {
        int* p = &triangleParticles[3*t];
        force.getTriangleParameters(t, triangleShell[t], p[0], p[1], p[2]);
        const int largest = max(p[0], max(p[1], p[2]));
        if (largest >= (int) particleShell.size())
            particleShell.resize(largest+1, -1);
        for (int k = 0; k < 3; k++)
            particleShell[p[k]] = triangleShell[t];
    }
    groupMembers(triangleShell, numShells, shellTriangleStart, shellTriangles);
    groupMembers(particleShell, numShells, shellParticleStart, shellParticles);
    for (int t : triangles) {
        if (t < 0 || t >= numTriangles)
            throw OpenMMException("ShellRecorder: triangle "+to_string(t)+" is not one of the force's "+
                                  to_string(numTriangles)+" triangles");
        loggedTriangles.push_back(t);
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
    return 1+3*numShells+(int) loggedTriangles.size()+(int) loggedSpringParticles.size()/2;
}

bool ShellRecorder::record(Context& context) {
    const State state = context.getState(State::Positions | State::Energy);
    const vector<Vec3>& x = state.getPositions();
    if (!shellParticles.empty() && shellParticles.back() >= (int) x.size())
        throw OpenMMException("ShellRecorder.record: the Context has fewer particles than the force's triangles use");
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
        for (int i = shellParticleStart[shell]; i < shellParticleStart[shell+1]; i++) {
            const Vec3& r = x[shellParticles[i]];
            flagged |= !(std::isfinite(r[0]) && std::isfinite(r[1]) && std::isfinite(r[2]));
            center += r;
        }
        const int vertices = shellParticleStart[shell+1]-shellParticleStart[shell];
        if (vertices > 0)
            center *= 1.0/vertices;
        for (int i = shellTriangleStart[shell]; i < shellTriangleStart[shell+1] && !flagged; i++) {
            const int* p = &triangleParticles[3*shellTriangles[i]];
            const Vec3 vector = areaVector(x[p[0]], x[p[1]], x[p[2]]);
            const double margin = 1e-8*norm1(vector)*(norm1(x[p[0]])+norm1(center));
            flagged = !(vector.dot(x[p[0]]-center) > margin);
        }
        rows.push_back(flagged ? 1.0 : 0.0);
        anyFlagged |= flagged;
    }
    for (int t : loggedTriangles) {
        const int* p = &triangleParticles[3*t];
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
