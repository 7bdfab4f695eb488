#ifndef OPENMM_SHELL_CPUSHELLBATCH_H_
#define OPENMM_SHELL_CPUSHELLBATCH_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "ReferenceShellForce.h"
#include "ShellForce.h"
#include "openmm/Vec3.h"
#include <vector>

namespace OpenMMShell {

/**
 * The shells of a ShellForce that are copies of one template shell, computed lane-parallel.
 *
 * When every shell has the same triangles and springs as shell 0, shifted by a particle offset
 * (the replicas of an ensemble), the shells are computed getNumLanes() at a time in blocks whose
 * arrays keep the shell index innermost: position component k of template particle i of the
 * block's lane l is at (3*i+k)*getNumLanes()+l.  The arithmetic of one spring or one triangle is then
 * one vector operation over the block's shells, with no gathers or scatters; the library is compiled
 * for AVX-512, AVX2 and SSE2 and the loader picks the widest the processor has.
 *
 * Each lane does the arithmetic of ReferenceShellForce::computeShell() for its shell, operation for
 * operation and in the same order (no contraction into fused multiply-adds), so the results are
 * identical to the Reference platform's.  Blocks are independent, so they do not depend on the
 * number of threads that compute them.
 *
 * Excitation windows are kept as a list of transitions (a window's spring becomes excited at onStep
 * and relaxed at offStep) sorted by step: an evaluation applies the transitions up to its step, so
 * its cost does not grow with the number of windows.  Going back in steps replays the list.
 */
class CpuShellBatch {
public:
    /**
     * Shells per block.
     */
    static int getNumLanes();
    /**
     * Set up from a ShellForce and its grouped copy.  Returns false (and sets up nothing) unless the
     * shells are copies of shell 0.
     */
    bool initialize(const ShellForce& force, const ReferenceShellForce& grouped, int numThreads);
    /**
     * Copy the pressures, feedback, law and excitation, and the windows if windowsChanged, after
     * grouped.copyParameters() has copied them; every lane's spring parameters are then recomputed
     * from grouped at the next evaluation.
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
    struct Transition {
        long long step;
        int lane;   // index into laneStiffness / laneRestLength
        int change; // +1 at onStep, -1 at offStep
    };
    void copyPressures(const ShellForce& force);
    void copyWindows(const ShellForce& force);
    void applyExcitation(int lane);
    const ReferenceShellForce* grouped;
    int numShells, numBlocks, numTemplateParticles, numTemplateSprings, numTemplateTriangles;
    bool cubic;
    double excitedStiffness, excitedLengthFactor;
    // The template: particles of shell 0 (absolute indices) and its springs and triangles by local index.
    std::vector<int> templateParticles, springParticles, triangleParticles;
    int centerParticle;                 // local index of the first vertex of shell 0's first triangle
    std::vector<int> shellOffset;       // particle offset of each shell
    // Per block, spring and lane: the stiffness and rest length in effect, and its base spring slot.
    std::vector<double> laneStiffness, laneRestLength;
    std::vector<int> laneSlot, slotLane; // lane -> spring slot in grouped; spring slot -> lane (-1: no lane)
    // Per block and lane: pressure, and feedback gain, p0, A0, Amax.
    std::vector<double> lanePressure, laneGain, laneP0, laneA0, laneAmax;
    // Windows as sorted transitions.
    std::vector<Transition> transitions;
    std::vector<int> excitedCount;
    size_t nextTransition;
    long long lastStepCount;
    bool replayWindows;
    // Scratch per thread: positions, forces and vector areas of one block.
    std::vector<std::vector<double> > scratchPositions, scratchForces, scratchVectorAreas;
    std::vector<double> shellEnergy, shellArea, shellPressureUsed;
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_CPUSHELLBATCH_H_*/
