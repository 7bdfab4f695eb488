#ifndef OPENMM_SHELL_CPUSHELLBATCH_H_
#define OPENMM_SHELL_CPUSHELLBATCH_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "ReferenceShellForce.h"
#include "ShellForce.h"
#include "internal/ShellLayout.h"
#include "internal/ShellWindows.h"
#include "openmm/Vec3.h"
#include <vector>

namespace OpenMMShell {

/**
 * The shells of a ShellForce that are copies of one template shell, computed lane-parallel.
 *
 * When every shell has the same triangles and springs as shell 0, shifted by a particle offset
 * (the replicas of an ensemble, as ShellLayout finds them), the shells are computed getNumLanes() at a time in blocks whose
 * arrays keep the shell index innermost: position component k of template particle i of the
 * block's lane l is at (3*i+k)*getNumLanes()+l.  The arithmetic of one spring or one triangle is then
 * one vector operation over the block's shells, with no gathers or scatters; the library is compiled
 * for AVX-512, AVX2 and SSE2 and the loader picks the widest the processor has.
 *
 * Each lane does the arithmetic of ReferenceShellForce::computeShell() for its shell, operation for
 * operation and in the same order (the laws of ShellLaws.h; no contraction into fused multiply-adds),
 * so the results are identical to the Reference platform's.  Blocks are independent, so they do not depend on the
 * number of threads that compute them.
 *
 * Excitation windows are kept per block as the layout's transitions of its shells, merged and sorted
 * by step, with a ShellWindowCursor (the Reference kernel's mechanism): an evaluation applies the
 * transitions up to its step, and each lane's parameters are recomputed when a transition touches it.
 * Blocks keep their own cursors, so a block can also be stepped through many steps on its own
 * (stepBlock(), CpuShellBatchSteps.cpp) while another thread steps another block.
 */
class CpuShellBatch {
public:
    /**
     * Shells per block.
     */
    static constexpr int Lanes = 8;
    static int getNumLanes();
    /**
     * Set up from a ShellForce, its layout and its Reference arithmetic (both kept: they must outlive
     * this).  Returns false (and sets up nothing) unless the shells are copies of shell 0.
     */
    bool initialize(const ShellForce& force, const ShellLayout& layout, const ReferenceShellForce& grouped, int numThreads);
    /**
     * Copy the pressures, feedback, law and excitation, and the windows (prepared again in the layout)
     * if windowsChanged, after grouped.copyParameters() has copied them; every lane's spring parameters
     * are then recomputed from grouped at the next evaluation.
     */
    void copyParameters(const ShellForce& force, bool windowsChanged);
    /**
     * Call once per evaluation before computeBlock(): applies the window transitions up to stepCount.
     */
    void beginEvaluation(long long stepCount);
    int getNumBlocks() const {
        return numBlocks;
    }
    /**
     * Whether every one of numParticles particles is in one of the shells.
     */
    bool holdsAllParticles(int numParticles) const {
        return numShells*numTemplateParticles == numParticles;
    }
    /**
     * The friction leapfrog's factors per particle (as ReferenceIntegrateFrictionLeapfrogStepKernel
     * holds them), copied to the blocks' lanes for stepBlock().
     */
    void setLeapfrogScales(const std::vector<double>& velocityScale, const std::vector<double>& forceScale,
            const std::vector<double>& noiseScale);
    /**
     * What stepBlock() needs of the integrator: dt, and the noise seed when kT > 0.
     */
    struct LeapfrogStep {
        double dt;
        bool thermal;
        long long noiseSeed;
    };
    /**
     * Take steps whole steps of one block from step count firstStep, using the scratch arrays of one
     * thread: at each step the block's windows, its forces (computeBlock()'s arithmetic) and the
     * friction leapfrog of ReferenceIntegrateFrictionLeapfrogStepKernel::execute() (noise included),
     * with the block's coordinates held in lanes throughout.  Writes back the positions and velocities
     * after the last step, and the forces, energies, areas and pressures of its last evaluation.
     */
    void stepBlock(int block, int thread, long long firstStep, int steps, const LeapfrogStep& leapfrog,
            std::vector<OpenMM::Vec3>& positions, std::vector<OpenMM::Vec3>& velocities, std::vector<OpenMM::Vec3>& forces);
    /**
     * Compute the shells of one block, using the scratch arrays of one thread, and add their forces.
     */
    void computeBlock(int block, int thread, const std::vector<OpenMM::Vec3>& positions, std::vector<OpenMM::Vec3>& forces,
            bool includeForces);
    /**
     * Energy, area and pressure of each shell in the last evaluation.
     */
    const std::vector<double>& getShellEnergies() const {
        return shellEnergy;
    }
    const std::vector<double>& getShellAreas() const {
        return shellArea;
    }
    const std::vector<double>& getShellPressures() const {
        return shellPressureUsed;
    }
private:
    void copyPressures(const ShellForce& force);
    void copyWindows();
    /**
     * Recompute the stiffness and rest length of one lane of a block (index: spring j, lane l is j*Lanes+l).
     */
    void applyExcitation(int block, int index);
    /**
     * Apply the window transitions of one block up to stepCount (replaying them if needed).
     */
    void advanceWindows(int block, long long stepCount);
    /**
     * The lanes' arithmetic of one block from its coordinates x: adds to f, records per lane.
     */
    void computeLanesOf(int block, const double* x, double* f, double* vectorArea, double* energy, double* area,
            double* pressure) const;
    /**
     * Copy one block's coordinates (positions or velocities, [3*particle+k][lane]) in and out of lanes.
     */
    void gatherBlock(int block, const std::vector<OpenMM::Vec3>& from, double* to) const;
    void scatterBlock(int block, const double* from, std::vector<OpenMM::Vec3>& to) const;
    void recordBlock(int block, const double* energy, const double* area, const double* pressure);
    const ShellLayout* layout;
    const ReferenceShellForce* grouped;
    int numShells, numBlocks, numTemplateParticles, numTemplateSprings, numTemplateTriangles;
    bool cubic;
    double excitedStiffness, excitedLengthFactor;
    // The template: particles of shell 0 (absolute indices) and its springs and triangles by local index.
    std::vector<int> templateParticles, springParticles, triangleParticles;
    std::vector<int> particleTriangleStart, particleTriangles; // each local particle's triangles, in order
    int centerParticle;                 // local index of the first vertex of shell 0's first triangle
    std::vector<int> shellOffset;       // particle offset of each shell
    // Per block, spring and lane: the stiffness and rest length in effect, and its base spring slot.
    std::vector<double> laneStiffness, laneRestLength;
    std::vector<int> laneSlot;           // lane -> spring slot in the layout
    // Per block and lane: feedback gain, p0, A0, Amax.
    std::vector<double> laneGain, laneP0, laneA0, laneAmax;
    // Windows as sorted transitions per block, each with its cursor.
    std::vector<std::vector<ShellTransition> > transitions;
    std::vector<ShellWindowCursor> windowCursor;
    // Per block, particle and lane ([block][particle][lane]): the leapfrog's factors.
    std::vector<double> laneVelocityScale, laneForceScale, laneNoiseScale;
    // Scratch per thread: positions, forces, vector areas, velocities and noise of one block.
    std::vector<std::vector<double> > scratchPositions, scratchForces, scratchVectorAreas, scratchVelocities, scratchNoise;
    std::vector<double> shellEnergy, shellArea, shellPressureUsed;
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_CPUSHELLBATCH_H_*/
