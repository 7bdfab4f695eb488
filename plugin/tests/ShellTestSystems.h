#ifndef OPENMM_SHELL_SHELLTESTSYSTEMS_H_
#define OPENMM_SHELL_SHELLTESTSYSTEMS_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

/**
 * What the C++ test cases (ShellTestCases.h) build their Systems from: meshes of closed shells, shells
 * added to a ShellForce, the energy's formula evaluated here, and the loading of the plugin's libraries.
 */

#include "ShellForce.h"
#include "openmm/OpenMMException.h"
#include "openmm/Platform.h"
#include "openmm/System.h"
#include "openmm/Vec3.h"
#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace ShellTests {

using namespace OpenMM;
using namespace OpenMMShell;
using std::map;
using std::pair;
using std::string;
using std::vector;

/** Platform properties of the platform under test (precision, threads). */
typedef map<string, string> Properties;

/** A closed triangulated shell: outward counter-clockwise triangles and the springs along their edges. */
struct Mesh {
    vector<Vec3> positions;
    vector<int> triangles;  // three particles each
    vector<pair<int, int>> edges;
};

/** The octahedron's triangles subdivided `levels` times (8 * 4^levels triangles) on the sphere of
 * `radius`, every vertex then moved off the sphere by a fixed pattern so that no two springs or
 * triangles are alike. */
inline Mesh sphereMesh(int levels, double radius) {
    Mesh mesh;
    mesh.positions = {Vec3(1, 0, 0), Vec3(-1, 0, 0), Vec3(0, 1, 0), Vec3(0, -1, 0), Vec3(0, 0, 1), Vec3(0, 0, -1)};
    for (int x = 0; x < 2; x++)
        for (int y = 2; y < 4; y++)
            for (int z = 4; z < 6; z++) {
                const bool outward = ((x == 0) == (y == 2)) == (z == 4);
                mesh.triangles.insert(mesh.triangles.end(), {x, outward ? y : z, outward ? z : y});
            }
    for (int level = 0; level < levels; level++) {
        map<pair<int, int>, int> middle;
        auto midpoint = [&](int a, int b) {
            pair<int, int> key(std::min(a, b), std::max(a, b));
            auto found = middle.find(key);
            if (found != middle.end())
                return found->second;
            Vec3 m = (mesh.positions[a]+mesh.positions[b])*0.5;
            mesh.positions.push_back(m/std::sqrt(m.dot(m)));
            return middle[key] = (int) mesh.positions.size()-1;
        };
        vector<int> finer;
        for (size_t t = 0; t < mesh.triangles.size(); t += 3) {
            int a = mesh.triangles[t], b = mesh.triangles[t+1], c = mesh.triangles[t+2];
            int ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
            finer.insert(finer.end(), {a, ab, ca, ab, b, bc, ca, bc, c, ab, bc, ca});
        }
        mesh.triangles = finer;
    }
    for (size_t i = 0; i < mesh.positions.size(); i++)
        mesh.positions[i] = mesh.positions[i]*(radius*(1+0.05*std::sin(1.7*i+0.3)))
                            + Vec3(0.02*std::cos(1.0*i), 0.015*std::sin(2.0*i), 0.01*std::cos(3.0*i));
    map<pair<int, int>, bool> seen;
    for (size_t t = 0; t < mesh.triangles.size(); t += 3)
        for (int k = 0; k < 3; k++) {
            int a = mesh.triangles[t+k], b = mesh.triangles[t+(k+1)%3];
            if (!seen[pair<int, int>(std::min(a, b), std::max(a, b))]) {
                seen[pair<int, int>(std::min(a, b), std::max(a, b))] = true;
                mesh.edges.push_back(pair<int, int>(a, b));
            }
        }
    return mesh;
}

/** The rest length of spring k of a mesh: 0.9 times its length in the mesh, varied by spring. */
inline double restLength(const Mesh& mesh, int k) {
    Vec3 d = mesh.positions[mesh.edges[k].first]-mesh.positions[mesh.edges[k].second];
    return 0.9*std::sqrt(d.dot(d))*(1+0.05*std::sin(2.3*k));
}

/** Add `copies` shells of the mesh to the force and `copies` * n particles of mass `mass` to the system
 * (copy c shifted by c * 10 nm along x), each shell at `pressure`; returns their positions. */
inline vector<Vec3> addShells(System& system, ShellForce& force, const Mesh& mesh, int copies, double pressure,
                              double mass = 1.0) {
    vector<Vec3> positions;
    for (int c = 0; c < copies; c++) {
        const int first = system.getNumParticles(), shell = force.addShell(pressure);
        for (const Vec3& r : mesh.positions) {
            system.addParticle(mass);
            positions.push_back(r+Vec3(10.0*c, 0, 0));
        }
        for (size_t t = 0; t < mesh.triangles.size(); t += 3)
            force.addTriangle(shell, first+mesh.triangles[t], first+mesh.triangles[t+1], first+mesh.triangles[t+2]);
        for (size_t k = 0; k < mesh.edges.size(); k++)
            force.addSpring(first+mesh.edges[k].first, first+mesh.edges[k].second, 1.0+0.1*k/mesh.edges.size(),
                            restLength(mesh, k));
    }
    return positions;
}

/** The energy of a ShellForce at `positions`, from its formula: each spring's K l^2 (r/l - 1)^4 / 4 (cubic,
 * Eq. 8) or K (r - l)^2 / 2 (Hookean, Eq. 3), with its excited K and l where `excited` says so, and
 * -p 3V for each shell, p its constant pressure or the feedback law of its area. */
inline double formulaEnergy(const ShellForce& force, const vector<Vec3>& positions, const vector<bool>& excited,
                            vector<double>* areas = NULL) {
    double energy = 0.0;
    for (int k = 0; k < force.getNumSprings(); k++) {
        int p1, p2;
        double stiffness, rest;
        force.getSpringParameters(k, p1, p2, stiffness, rest);
        if (!excited.empty() && excited[k]) {
            stiffness = force.getExcitedStiffness();
            rest *= force.getExcitedLengthFactor();
        }
        Vec3 d = positions[p1]-positions[p2];
        double r = std::sqrt(d.dot(d));
        if (force.getSpringLaw() == ShellForce::Cubic)
            energy += 0.25*stiffness*rest*rest*std::pow(r/rest-1, 4);
        else
            energy += 0.5*stiffness*(r-rest)*(r-rest);
    }
    vector<double> area(force.getNumShells(), 0.0), volume(force.getNumShells(), 0.0);
    for (int t = 0; t < force.getNumTriangles(); t++) {
        int shell, a, b, c;
        force.getTriangleParameters(t, shell, a, b, c);
        Vec3 cross = (positions[b]-positions[a]).cross(positions[c]-positions[a]);
        area[shell] += 0.5*std::sqrt(cross.dot(cross));
        volume[shell] += positions[a].dot(positions[b].cross(positions[c]))/6.0;
    }
    for (int s = 0; s < force.getNumShells(); s++) {
        int gain;
        double p0, A0, Amax;
        force.getShellFeedback(s, gain, p0, A0, Amax);
        double p = (gain == 0 ? force.getShellPressure(s) : p0*(1+gain*(area[s]-A0)/(Amax-A0)));
        energy -= 3*p*volume[s];
    }
    if (areas != NULL)
        *areas = area;
    return energy;
}

inline double maxNorm(const vector<Vec3>& v) {
    double norm = 0.0;
    for (const Vec3& x : v)
        norm = std::max(norm, std::sqrt(x.dot(x)));
    return norm;
}

/** A mesh's triangles with one edge flipped, in two triangles after the first: (a, b, c) and (b, a, d) become
 * (c, a, d) and (d, b, c), where c and d are not yet joined, so that the surface stays closed. */
inline vector<int> flipOneEdge(const vector<int>& triangles) {
    auto joined = [&](int p, int q) {
        for (size_t t = 0; t < triangles.size(); t += 3)
            for (int k = 0; k < 3; k++)
                if ((triangles[t+k] == p && triangles[t+(k+1)%3] == q) || (triangles[t+k] == q && triangles[t+(k+1)%3] == p))
                    return true;
        return false;
    };
    for (size_t t1 = 3; t1 < triangles.size(); t1 += 3)
        for (int k1 = 0; k1 < 3; k1++) {
            const int a = triangles[t1+k1], b = triangles[t1+(k1+1)%3], c = triangles[t1+(k1+2)%3];
            for (size_t t2 = 3; t2 < triangles.size(); t2 += 3)
                for (int k2 = 0; k2 < 3; k2++) {
                    const int d = triangles[t2+(k2+2)%3];
                    if (triangles[t2+k2] == b && triangles[t2+(k2+1)%3] == a && !joined(c, d)) {
                        vector<int> flipped = triangles;
                        std::copy_n(vector<int>({c, a, d}).begin(), 3, flipped.begin()+t1);
                        std::copy_n(vector<int>({d, b, c}).begin(), 3, flipped.begin()+t2);
                        return flipped;
                    }
                }
        }
    throw OpenMMException("no edge to flip");
}

/** Load OpenMM's own platforms (CPU, OpenCL, ... from the wheel's plugin folder) and then the given
 * kernel libraries of the plugin, as openmm_shell.native does in Python (Reference first, so that a
 * platform derived from it gets only the kernels it lacks). */
inline void loadPlugins(const vector<string>& libraries) {
    Platform::loadPluginsFromDirectory(OPENMM_PLUGIN_DIR);
    for (const string& library : libraries)
        Platform::loadPluginLibrary(library);
}

} // namespace ShellTests

#endif /*OPENMM_SHELL_SHELLTESTSYSTEMS_H_*/
