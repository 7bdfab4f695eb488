/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "CpuShellBatch.h"
#include "CpuShellTargetClones.h"
#include "internal/ShellNoise.h"
#include <algorithm>

using namespace OpenMMShell;
using namespace OpenMM;
using namespace std;

namespace {

/**
 * The friction leapfrog of one block in lanes: v <- v*velocityScale + f*forceScale (+ noise),
 * x <- x + v*dt, in the order of ReferenceIntegrateFrictionLeapfrogStepKernel::execute().  Coordinates
 * are [3*particle+k][lane], the factors [particle][lane].
 */
template <bool THERMAL>
inline __attribute__((always_inline)) void leapfrogLanes(int numParticles, double dt, const double* velocityScale,
        const double* forceScale, const double* f, const double* noise, double* v, double* x) {
    const int L = CpuShellBatch::Lanes;
    for (int i = 0; i < numParticles; i++) {
        const double* vs = velocityScale+i*L;
        const double* fs = forceScale+i*L;
        for (int k = 0; k < 3; k++) {
            const int at = (3*i+k)*L;
#pragma omp simd
            for (int l = 0; l < L; l++) {
                v[at+l] = v[at+l]*vs[l]+f[at+l]*fs[l];
                if (THERMAL)
                    v[at+l] += noise[at+l];
                x[at+l] += v[at+l]*dt;
            }
        }
    }
}

SHELL_TARGET_CLONES void athermalLeapfrogLanes(int numParticles, double dt, const double* velocityScale,
        const double* forceScale, const double* f, double* v, double* x) {
    leapfrogLanes<false>(numParticles, dt, velocityScale, forceScale, f, NULL, v, x);
}

SHELL_TARGET_CLONES void thermalLeapfrogLanes(int numParticles, double dt, const double* velocityScale,
        const double* forceScale, const double* f, const double* noise, double* v, double* x) {
    leapfrogLanes<true>(numParticles, dt, velocityScale, forceScale, f, noise, v, x);
}

} // namespace

void CpuShellBatch::setLeapfrogScales(const vector<double>& velocityScale, const vector<double>& forceScale,
        const vector<double>& noiseScale) {
    const int L = getNumLanes(), N = numTemplateParticles;
    laneVelocityScale.resize(numBlocks*N*L);
    laneForceScale.resize(numBlocks*N*L);
    laneNoiseScale.resize(numBlocks*N*L);
    for (int b = 0; b < numBlocks; b++)
        for (int i = 0; i < N; i++)
            for (int l = 0; l < L; l++) {
                const int particle = templateParticles[i]+shellOffset[min(b*L+l, numShells-1)];
                const int at = (b*N+i)*L+l;
                laneVelocityScale[at] = velocityScale[particle];
                laneForceScale[at] = forceScale[particle];
                laneNoiseScale[at] = noiseScale[particle];
            }
}

void CpuShellBatch::stepBlock(int block, int thread, long long firstStep, int steps, const LeapfrogStep& leapfrog,
        vector<Vec3>& positions, vector<Vec3>& velocities, vector<Vec3>& forces) {
    const int L = getNumLanes(), N = numTemplateParticles;
    double* x = scratchPositions[thread].data();
    double* v = scratchVelocities[thread].data();
    double* f = scratchForces[thread].data();
    double* noise = scratchNoise[thread].data();
    gatherBlock(block, positions, x);
    gatherBlock(block, velocities, v);
    const double* velocityScale = laneVelocityScale.data()+block*N*L;
    const double* forceScale = laneForceScale.data()+block*N*L;
    const double* noiseScale = laneNoiseScale.data()+block*N*L;
    double energy[Lanes], area[Lanes], pressure[Lanes];
    const ShellZiggurat& zig = shellZiggurat();
    for (int s = 0; s < steps; s++) {
        const long long step = firstStep+s;
        advanceWindows(block, step);
        fill(f, f+3*N*L, 0.0); // the platform clears the forces before each evaluation
        computeLanesOf(block, x, f, scratchVectorAreas[thread].data(), energy, area, pressure);
        if (leapfrog.thermal) {
            // The noise of each lane's particle, drawn as the Reference kernel draws it (ShellNoise.h).
            const uint64_t stepKey = shellNoiseStepKey(leapfrog.noiseSeed, step);
            for (int l = 0; l < L; l++) {
                const int offset = shellOffset[min(block*L+l, numShells-1)];
                for (int i = 0; i < N; i++)
                    for (int k = 0; k < 3; k++)
                        noise[(3*i+k)*L+l] = shellNoiseNormal(stepKey, 3*(long long) (templateParticles[i]+offset)+k, zig)
                                             *noiseScale[i*L+l];
            }
        }
        if (leapfrog.thermal)
            thermalLeapfrogLanes(N, leapfrog.dt, velocityScale, forceScale, f, noise, v, x);
        else
            athermalLeapfrogLanes(N, leapfrog.dt, velocityScale, forceScale, f, v, x);
    }
    recordBlock(block, energy, area, pressure);
    scatterBlock(block, x, positions);
    scatterBlock(block, v, velocities);
    scatterBlock(block, f, forces);
}
