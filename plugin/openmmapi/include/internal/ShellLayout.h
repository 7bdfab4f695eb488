#ifndef OPENMM_SHELL_SHELLLAYOUT_H_
#define OPENMM_SHELL_SHELLLAYOUT_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "ShellForce.h"
#include "internal/ShellWindows.h"
#include <utility>
#include <vector>

namespace OpenMMShell {

/**
 * What every platform's kernel needs of a validated ShellForce, prepared once by ShellForceImpl (at
 * Context creation, the windows again when they change) and read by the kernels:
 *
 *  - which shell each particle is in, and each shell's particles;
 *  - the triangles and the springs grouped by shell, in the order they were added (group numShells:
 *    the springs in no shell), with each spring's slot in that order;
 *  - whether the shells are copies of shell 0 (as ShellForce::addShellCopies() makes them), and their
 *    particle offsets;
 *  - the windows of each spring sorted by onStep, and each group's window transitions sorted by step.
 * @private
 */
class OPENMM_EXPORT_SHELL ShellLayout {
public:
    /**
     * Prepare a ShellForce validated by ShellForceImpl::validate(), which found the shell of each particle.
     */
    void initialize(const ShellForce& force, std::vector<int> shellOfParticle);
    /**
     * Prepare the windows again (the force's windows changed; validated).
     */
    void updateWindows(const ShellForce& force);
    int numShells;
    /** Particle -> its shell (-1: none), one per particle of the System. */
    std::vector<int> particleShell;
    /** The particles of shell s, ascending: shellParticles[shellParticleStart[s] .. shellParticleStart[s+1]). */
    std::vector<int> shellParticleStart, shellParticles;
    /** The triangles grouped by shell, three particles each: shell s holds triangles shellTriangleStart[s] .. [s+1]. */
    std::vector<int> shellTriangleStart, triangleParticles;
    /** The springs grouped by shell: group g holds slots groupSpringStart[g] .. [g+1]; size numShells+2. */
    std::vector<int> groupSpringStart;
    /** Spring index -> its slot, and slot -> spring index. */
    std::vector<int> springSlot, slotSpring;
    /** The particles (smaller, larger) of each spring, by spring index, as the Context was created with them. */
    std::vector<std::pair<int, int> > springEnds;
    /**
     * Whether every shell is shell 0 shifted by shellOffset[s] in its triangles and springs (in order), the
     * shells' particle ranges disjoint and increasing.
     */
    bool shellsAreCopies;
    std::vector<int> shellOffset;
    /** The windows of spring i (by spring index), sorted by onStep: windowOn/Off[windowStart[i] .. windowStart[i+1]). */
    std::vector<int> windowStart;
    std::vector<long long> windowOn, windowOff;
    /**
     * The window transitions of group g, sorted by step: transitions[groupTransitionStart[g] .. [g+1]), each
     * indexing the spring by its position in its group (slot - groupSpringStart[g]).
     */
    std::vector<int> groupTransitionStart;
    std::vector<ShellTransition> transitions;
private:
    void findCopies();
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_SHELLLAYOUT_H_*/
