/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "internal/ShellForceImpl.h"
#include "ShellKernels.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include <algorithm>
#include <array>
#include <map>
#include <string>
#include <tuple>
#include <utility>

using namespace OpenMMShell;
using namespace OpenMM;
using namespace std;

namespace {

[[noreturn]] void fail(const string& message) {
    throw OpenMMException("ShellForce: "+message);
}

} // namespace

ShellForceImpl::ShellForceImpl(const ShellForce& owner) : owner(owner) {
}

ShellForceImpl::~ShellForceImpl() {
}

void ShellForceImpl::validateWindows(const ShellForce& force) {
    // (spring, onStep, offStep, window index), sorted by spring then onStep.
    vector<tuple<int, long long, long long, int> > windows;
    for (int i = 0; i < force.getNumWindows(); i++) {
        int spring;
        long long onStep, offStep;
        force.getWindowParameters(i, spring, onStep, offStep);
        if (spring >= force.getNumSprings())
            fail("window "+to_string(i)+" has spring index "+to_string(spring)+" out of range (there are "+to_string(force.getNumSprings())+" springs)");
        windows.push_back(make_tuple(spring, onStep, offStep, i));
    }
    sort(windows.begin(), windows.end());
    for (int i = 1; i < (int) windows.size(); i++) {
        const auto& a = windows[i-1];
        const auto& b = windows[i];
        if (get<0>(a) == get<0>(b) && get<1>(b) < get<2>(a))
            fail("windows "+to_string(get<3>(a))+" ["+to_string(get<1>(a))+", "+to_string(get<2>(a))+") and "+to_string(get<3>(b))+
                 " ["+to_string(get<1>(b))+", "+to_string(get<2>(b))+") of spring "+to_string(get<0>(a))+" overlap");
    }
}

vector<int> ShellForceImpl::validate(const ShellForce& force, int numParticles) {
    int numShells = force.getNumShells();

    // Triangles: particles, membership of particles in shells.

    vector<int> particleShell(numParticles, -1);
    vector<int> trianglesInShell(numShells, 0);
    vector<array<int, 3> > edges; // (shell, from, to) of every directed edge
    edges.reserve(3*force.getNumTriangles());
    for (int i = 0; i < force.getNumTriangles(); i++) {
        int shell, p[3];
        force.getTriangleParameters(i, shell, p[0], p[1], p[2]);
        for (int j = 0; j < 3; j++)
            if (p[j] >= numParticles)
                fail("triangle "+to_string(i)+" has particle index "+to_string(p[j])+" out of range (the System has "+to_string(numParticles)+" particles)");
        if (p[0] == p[1] || p[1] == p[2] || p[2] == p[0])
            fail("triangle "+to_string(i)+" repeats a particle ("+to_string(p[0])+", "+to_string(p[1])+", "+to_string(p[2])+")");
        for (int j = 0; j < 3; j++) {
            int& s = particleShell[p[j]];
            if (s == -1)
                s = shell;
            else if (s != shell)
                fail("particle "+to_string(p[j])+" is in two shells ("+to_string(s)+" and "+to_string(shell)+")");
            edges.push_back({shell, p[j], p[(j+1)%3]});
        }
        trianglesInShell[shell]++;
    }
    for (int shell = 0; shell < numShells; shell++)
        if (trianglesInShell[shell] == 0)
            fail("shell "+to_string(shell)+" has no triangles");

    // Closure: every directed edge (a, b) once, and (b, a) once, within each shell.

    sort(edges.begin(), edges.end());
    for (int i = 0; i < (int) edges.size(); i++) {
        const array<int, 3>& e = edges[i];
        if (i > 0 && edges[i-1] == e)
            fail("triangles of shell "+to_string(e[0])+" do not close a surface: directed edge ("+to_string(e[1])+", "+to_string(e[2])+
                 ") appears more than once (check the orientation of its triangles)");
        array<int, 3> reverse = {e[0], e[2], e[1]};
        if (!binary_search(edges.begin(), edges.end(), reverse))
            fail("triangles of shell "+to_string(e[0])+" do not close a surface: edge ("+to_string(e[1])+", "+to_string(e[2])+
                 ") has no opposite edge ("+to_string(e[2])+", "+to_string(e[1])+")");
    }

    // Springs.

    map<pair<int, int>, int> firstSpring;
    for (int i = 0; i < force.getNumSprings(); i++) {
        int p1, p2;
        double stiffness, restLength;
        force.getSpringParameters(i, p1, p2, stiffness, restLength);
        for (int p : {p1, p2})
            if (p >= numParticles)
                fail("spring "+to_string(i)+" has particle index "+to_string(p)+" out of range (the System has "+to_string(numParticles)+" particles)");
        pair<int, int> key(min(p1, p2), max(p1, p2));
        auto inserted = firstSpring.insert(make_pair(key, i));
        if (!inserted.second)
            fail("springs "+to_string(inserted.first->second)+" and "+to_string(i)+" both join particles "+to_string(key.first)+" and "+to_string(key.second)+" (duplicate spring)");
        int s1 = particleShell[p1], s2 = particleShell[p2];
        if (s1 != s2) {
            if (s1 >= 0 && s2 >= 0)
                fail("spring "+to_string(i)+" joins two shells (particle "+to_string(p1)+" of shell "+to_string(s1)+
                     " and particle "+to_string(p2)+" of shell "+to_string(s2)+"); springs must not cross shells");
            int inShell = (s1 >= 0 ? p1 : p2), outside = (s1 >= 0 ? p2 : p1);
            fail("spring "+to_string(i)+" joins particle "+to_string(inShell)+" of shell "+to_string(max(s1, s2))+
                 " to particle "+to_string(outside)+", which is in no shell; springs must not cross shells");
        }
    }
    validateWindows(force);
    return particleShell;
}

void ShellForceImpl::initialize(ContextImpl& context) {
    const System& system = context.getSystem();
    layout.initialize(owner, validate(owner, system.getNumParticles()));
    kernel = context.getPlatform().createKernel(CalcShellForceKernel::Name(), context);
    kernel.getAs<CalcShellForceKernel>().initialize(system, owner, layout);
}

double ShellForceImpl::calcForcesAndEnergy(ContextImpl& context, bool includeForces, bool includeEnergy, int groups) {
    if ((groups&(1<<owner.getForceGroup())) != 0)
        return kernel.getAs<CalcShellForceKernel>().execute(context, includeForces, includeEnergy);
    return 0.0;
}

vector<string> ShellForceImpl::getKernelNames() {
    vector<string> names;
    names.push_back(CalcShellForceKernel::Name());
    return names;
}

vector<pair<int, int> > ShellForceImpl::getBondedParticles() const {
    int numSprings = owner.getNumSprings();
    vector<pair<int, int> > bonds(numSprings);
    for (int i = 0; i < numSprings; i++) {
        double stiffness, restLength;
        owner.getSpringParameters(i, bonds[i].first, bonds[i].second, stiffness, restLength);
    }
    return bonds;
}

void ShellForceImpl::updateParametersInContext(ContextImpl& context, const vector<int>& changedSprings, bool windowsChanged) {
    if (owner.getNumShells() != layout.numShells || owner.getNumSprings() != (int) layout.springSlot.size() ||
            3*owner.getNumTriangles() != (int) layout.triangleParticles.size())
        fail("updateParametersInContext cannot change the number of shells, triangles or springs (create a new Context)");
    for (int index : changedSprings) {
        int p1, p2;
        double stiffness, restLength;
        owner.getSpringParameters(index, p1, p2, stiffness, restLength);
        if (make_pair(min(p1, p2), max(p1, p2)) != layout.springEnds[index])
            fail("updateParametersInContext cannot change the particles of spring "+to_string(index));
    }
    if (windowsChanged) {
        validateWindows(owner);
        layout.updateWindows(owner);
    }
    kernel.getAs<CalcShellForceKernel>().copyParametersToContext(context, owner, layout, changedSprings, windowsChanged);
    context.systemChanged();
}

vector<double> ShellForceImpl::getShellAreas() const {
    return kernel.getAs<CalcShellForceKernel>().getShellAreas();
}

vector<double> ShellForceImpl::getShellPressures() const {
    return kernel.getAs<CalcShellForceKernel>().getShellPressures();
}
