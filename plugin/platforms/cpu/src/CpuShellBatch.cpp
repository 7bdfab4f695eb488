/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "CpuShellBatch.h"
#include "CpuShellTargetClones.h"
#include "internal/ShellLaws.h"
#include <algorithm>
#include <cmath>
#include <limits>

using namespace OpenMMShell;
using namespace OpenMM;
using namespace std;

namespace {

const int LANES = CpuShellBatch::Lanes;

/**
 * Pointers to one block's arrays (see CpuShellBatch).
 */
struct Block {
    int numSprings, numTriangles;
    const int* springParticles;   // 2 local particle indices per spring
    const int* triangleParticles; // 3 per triangle
    int centerParticle;
    int numParticles;
    const int* particleTriangleStart; // particle i's triangles: particleTriangles[start[i] .. start[i+1])
    const int* particleTriangles;     // in increasing order
    const double* stiffness;      // [spring][lane]
    const double* restLength;
    const double* gain;           // [lane]
    const double* p0;
    const double* a0;
    const double* amax;
    const double* x;              // [3*particle+k][lane]
    double* f;
    double* vectorArea;           // [3*triangle+k][lane]
    double* energy;               // [lane]
    double* area;
    double* pressureUsed;
};

/**
 * ReferenceShellForce::computeShell() for LANES shells at once: the same operations in the same order.
 */
template <bool CUBIC>
inline __attribute__((always_inline)) void computeLanes(const Block& b) {
    const int L = LANES;
    double energy[LANES], area[LANES], volume3[LANES];
    for (int l = 0; l < L; l++)
        energy[l] = area[l] = volume3[l] = 0.0;
    for (int s = 0; s < b.numSprings; s++) {
        const double* x1 = b.x+3*L*b.springParticles[2*s];
        const double* x2 = b.x+3*L*b.springParticles[2*s+1];
        double* f1 = b.f+3*L*b.springParticles[2*s];
        double* f2 = b.f+3*L*b.springParticles[2*s+1];
        const double* stiffness = b.stiffness+L*s;
        const double* restLength = b.restLength+L*s;
#pragma omp simd
        for (int l = 0; l < L; l++) {
            double dx = x1[l]-x2[l], dy = x1[L+l]-x2[L+l], dz = x1[2*L+l]-x2[2*L+l];
            double r = sqrt(dx*dx+dy*dy+dz*dz);
            double springEnergy, dEdR;
            shellSpringLaw<CUBIC>(r, stiffness[l], restLength[l], springEnergy, dEdR);
            energy[l] += springEnergy;
            double scale = -dEdR/r;   // computed in every lane, used where r > 0 (as the Reference kernel)
            scale = (r > 0 ? scale : 0.0);
            f1[l] += dx*scale;
            f1[L+l] += dy*scale;
            f1[2*L+l] += dz*scale;
            f2[l] -= dx*scale;
            f2[L+l] -= dy*scale;
            f2[2*L+l] -= dz*scale;
        }
    }
    const double* center = b.x+3*L*b.centerParticle;
    for (int t = 0; t < b.numTriangles; t++) {
        const double* xa = b.x+3*L*b.triangleParticles[3*t];
        const double* xb = b.x+3*L*b.triangleParticles[3*t+1];
        const double* xc = b.x+3*L*b.triangleParticles[3*t+2];
        double* an = b.vectorArea+3*L*t;
#pragma omp simd
        for (int l = 0; l < L; l++) {
            double ux = xb[l]-xa[l], uy = xb[L+l]-xa[L+l], uz = xb[2*L+l]-xa[2*L+l];
            double wx = xc[l]-xa[l], wy = xc[L+l]-xa[L+l], wz = xc[2*L+l]-xa[2*L+l];
            double nx = (uy*wz-uz*wy)*0.5, ny = (uz*wx-ux*wz)*0.5, nz = (ux*wy-uy*wx)*0.5;
            an[l] = nx;
            an[L+l] = ny;
            an[2*L+l] = nz;
            area[l] += sqrt(nx*nx+ny*ny+nz*nz);
            volume3[l] += (xa[l]-center[l])*nx+(xa[L+l]-center[L+l])*ny+(xa[2*L+l]-center[2*L+l])*nz;
        }
    }
    double p[LANES];
    for (int l = 0; l < L; l++) {
        p[l] = shellFeedbackPressure(b.p0[l], b.gain[l], b.a0[l], b.amax[l], area[l]);
        b.energy[l] = energy[l]-p[l]*volume3[l];
        b.area[l] = area[l];
        b.pressureUsed[l] = p[l];
    }
    // The pressure forces particle by particle: each particle adds its triangles' a_i n_i p in the
    // order of the triangles, as the Reference kernel adds them triangle by triangle.
    for (int i = 0; i < b.numParticles; i++) {
        double* fi = b.f+3*L*i;
        double fx[LANES], fy[LANES], fz[LANES];
        for (int l = 0; l < L; l++) {
            fx[l] = fi[l];
            fy[l] = fi[L+l];
            fz[l] = fi[2*L+l];
        }
        for (int j = b.particleTriangleStart[i]; j < b.particleTriangleStart[i+1]; j++) {
            const double* an = b.vectorArea+3*L*b.particleTriangles[j];
#pragma omp simd
            for (int l = 0; l < L; l++) {
                fx[l] += an[l]*p[l];
                fy[l] += an[L+l]*p[l];
                fz[l] += an[2*L+l]*p[l];
            }
        }
        for (int l = 0; l < L; l++) {
            fi[l] = fx[l];
            fi[L+l] = fy[l];
            fi[2*L+l] = fz[l];
        }
    }
}

SHELL_TARGET_CLONES void computeLanesCubic(const Block& b) {
    computeLanes<true>(b);
}

SHELL_TARGET_CLONES void computeLanesHookean(const Block& b) {
    computeLanes<false>(b);
}

} // namespace

int CpuShellBatch::getNumLanes() {
    return LANES;
}

bool CpuShellBatch::initialize(const ShellForce& force, const ShellLayout& shellLayout, const ReferenceShellForce& groupedForce,
        int numThreads) {
    if (!shellLayout.shellsAreCopies)
        return false;
    const vector<int>& springStart = shellLayout.groupSpringStart;
    const int shells = shellLayout.numShells;
    const int S = springStart[1], T = shellLayout.shellTriangleStart[1];
    const vector<int> particles(shellLayout.shellParticles.begin(), shellLayout.shellParticles.begin()+shellLayout.shellParticleStart[1]);
    const vector<ReferenceShellForce::Spring>& springs = groupedForce.getSprings();

    // The template (shell 0) by local particle index.

    layout = &shellLayout;
    grouped = &groupedForce;
    numShells = shells;
    numBlocks = (shells+LANES-1)/LANES;
    numTemplateParticles = particles.size();
    numTemplateSprings = S;
    numTemplateTriangles = T;
    templateParticles = particles;
    shellOffset = shellLayout.shellOffset;
    auto local = [&](int particle) {
        return (int) (lower_bound(particles.begin(), particles.end(), particle)-particles.begin());
    };
    springParticles.resize(2*S);
    for (int j = 0; j < S; j++) {
        springParticles[2*j] = local(springs[j].particle1);
        springParticles[2*j+1] = local(springs[j].particle2);
    }
    triangleParticles.resize(3*T);
    for (int i = 0; i < 3*T; i++)
        triangleParticles[i] = local(shellLayout.triangleParticles[i]);
    centerParticle = triangleParticles[0];
    particleTriangleStart.assign(numTemplateParticles+1, 0);
    for (int i = 0; i < 3*T; i++)
        particleTriangleStart[triangleParticles[i]+1]++;
    for (int i = 0; i < numTemplateParticles; i++)
        particleTriangleStart[i+1] += particleTriangleStart[i];
    particleTriangles.resize(3*T);
    vector<int> filled(particleTriangleStart.begin(), particleTriangleStart.end()-1);
    for (int i = 0; i < 3*T; i++)
        particleTriangles[filled[triangleParticles[i]]++] = i/3; // (triangle, corner) order

    // Lanes: block b, spring j, lane l is ((b*S+j)*LANES+l), shell b*LANES+l; lanes past the last shell
    // repeat the last shell (computed, never written back).

    const int numLanes = numBlocks*S*LANES;
    laneSlot.resize(numLanes);
    for (int b = 0; b < numBlocks; b++)
        for (int j = 0; j < S; j++)
            for (int l = 0; l < LANES; l++)
                laneSlot[(b*S+j)*LANES+l] = springStart[min(b*LANES+l, shells-1)]+j;
    laneStiffness.resize(numLanes);
    laneRestLength.resize(numLanes);
    const int blockValues = numBlocks*LANES;
    laneGain.resize(blockValues);
    laneP0.resize(blockValues);
    laneA0.resize(blockValues);
    laneAmax.resize(blockValues);
    scratchPositions.assign(numThreads, vector<double>(3*numTemplateParticles*LANES));
    scratchForces.assign(numThreads, vector<double>(3*numTemplateParticles*LANES));
    scratchVectorAreas.assign(numThreads, vector<double>(3*T*LANES));
    scratchVelocities.assign(numThreads, vector<double>(3*numTemplateParticles*LANES));
    scratchNoise.assign(numThreads, vector<double>(3*numTemplateParticles*LANES));
    shellEnergy.assign(shells, 0.0);
    shellArea.assign(shells, numeric_limits<double>::quiet_NaN());
    shellPressureUsed.assign(shells, numeric_limits<double>::quiet_NaN());
    copyPressures(force);
    copyWindows();
    return true;
}

void CpuShellBatch::copyParameters(const ShellForce& force, bool windowsChanged) {
    // The base parameters live in grouped (already updated); replaying recomputes every lane from them.
    copyPressures(force);
    if (windowsChanged)
        copyWindows();
    for (ShellWindowCursor& cursor : windowCursor)
        cursor.replayNext();
}

void CpuShellBatch::copyPressures(const ShellForce& force) {
    cubic = (force.getSpringLaw() == ShellForce::Cubic);
    excitedStiffness = force.getExcitedStiffness();
    excitedLengthFactor = force.getExcitedLengthFactor();
    for (int v = 0; v < numBlocks*LANES; v++) {
        int gain;
        force.getShellFeedback(min(v, numShells-1), gain, laneP0[v], laneA0[v], laneAmax[v]);
        laneGain[v] = gain;
    }
}

void CpuShellBatch::copyWindows() {
    // Block b's list: the layout's transitions of its shells, spring j of lane l as index j*LANES+l, sorted by step.

    const vector<ShellTransition>& all = layout->transitions;
    const vector<int>& start = layout->groupTransitionStart;
    transitions.assign(numBlocks, vector<ShellTransition>());
    windowCursor.assign(numBlocks, ShellWindowCursor());
    for (int b = 0; b < numBlocks; b++) {
        vector<ShellTransition>& list = transitions[b];
        for (int l = 0; l < min(LANES, numShells-b*LANES); l++)
            for (int i = start[b*LANES+l]; i < start[b*LANES+l+1]; i++)
                list.push_back({all[i].step, all[i].index*LANES+l, all[i].change});
        stable_sort(list.begin(), list.end(), [](const ShellTransition& x, const ShellTransition& y) {
            return x.step < y.step;
        });
        windowCursor[b].assign(list.data(), list.data()+list.size(), numTemplateSprings*LANES);
    }
}

void CpuShellBatch::applyExcitation(int block, int index) {
    const int lane = block*numTemplateSprings*LANES+index;
    const ReferenceShellForce::Spring& spring = grouped->getSprings()[laneSlot[lane]];
    if (windowCursor[block].isExcited(index)) {
        laneStiffness[lane] = excitedStiffness;
        laneRestLength[lane] = spring.restLength*excitedLengthFactor;
    }
    else {
        laneStiffness[lane] = spring.stiffness;
        laneRestLength[lane] = spring.restLength;
    }
}

void CpuShellBatch::beginEvaluation(long long stepCount) {
    for (int block = 0; block < numBlocks; block++)
        advanceWindows(block, stepCount);
}

void CpuShellBatch::advanceWindows(int block, long long stepCount) {
    const bool replayed = windowCursor[block].advance(stepCount, [&](int index) {
        applyExcitation(block, index);
    });
    if (replayed)
        for (int index = 0; index < numTemplateSprings*LANES; index++)
            applyExcitation(block, index);
}

void CpuShellBatch::computeLanesOf(int block, const double* x, double* f, double* vectorArea, double* energy, double* area,
        double* pressure) const {
    const int L = LANES, S = numTemplateSprings;
    Block b = {S, numTemplateTriangles, springParticles.data(), triangleParticles.data(), centerParticle,
               numTemplateParticles, particleTriangleStart.data(), particleTriangles.data(),
               laneStiffness.data()+block*S*L, laneRestLength.data()+block*S*L, laneGain.data()+block*L, laneP0.data()+block*L, laneA0.data()+block*L, laneAmax.data()+block*L,
               x, f, vectorArea, energy, area, pressure};
    if (cubic)
        computeLanesCubic(b);
    else
        computeLanesHookean(b);
}

void CpuShellBatch::gatherBlock(int block, const vector<Vec3>& from, double* to) const {
    const int L = LANES, N = numTemplateParticles;
    // Lane l reads shell (block*L+l)'s particles (lanes past the last shell repeat it).
    const double* lane[LANES];
    for (int l = 0; l < L; l++)
        lane[l] = reinterpret_cast<const double*>(&from[templateParticles[0]+shellOffset[min(block*L+l, numShells-1)]]);
    for (int i = 0; i < N; i++) {
        const int at = 3*(templateParticles[i]-templateParticles[0]);
        for (int k = 0; k < 3; k++)
            for (int l = 0; l < L; l++)
                to[(3*i+k)*L+l] = lane[l][at+k]; // Vec3 is three doubles
    }
}

void CpuShellBatch::scatterBlock(int block, const double* from, vector<Vec3>& to) const {
    const int L = LANES, N = numTemplateParticles;
    for (int l = 0; l < min(L, numShells-block*L); l++) {
        double* lane = reinterpret_cast<double*>(&to[templateParticles[0]+shellOffset[block*L+l]]);
        for (int i = 0; i < N; i++) {
            const int at = 3*(templateParticles[i]-templateParticles[0]);
            for (int k = 0; k < 3; k++)
                lane[at+k] = from[(3*i+k)*L+l];
        }
    }
}

void CpuShellBatch::recordBlock(int block, const double* energy, const double* area, const double* pressure) {
    for (int l = 0; l < min(LANES, numShells-block*LANES); l++) {
        int shell = block*LANES+l;
        shellEnergy[shell] = energy[l];
        shellArea[shell] = area[l];
        shellPressureUsed[shell] = pressure[l];
    }
}

void CpuShellBatch::computeBlock(int block, int thread, const vector<Vec3>& positions, vector<Vec3>& forces, bool includeForces) {
    double* x = scratchPositions[thread].data();
    double* f = scratchForces[thread].data();
    gatherBlock(block, positions, x);
    gatherBlock(block, forces, f);
    double energy[LANES], area[LANES], pressure[LANES];
    computeLanesOf(block, x, f, scratchVectorAreas[thread].data(), energy, area, pressure);
    recordBlock(block, energy, area, pressure);
    if (includeForces)
        scatterBlock(block, f, forces);
}
