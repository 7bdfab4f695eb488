#ifndef OPENMM_SHELL_REFERENCESHELLFORCE_H_
#define OPENMM_SHELL_REFERENCESHELLFORCE_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "ShellForce.h"
#include "openmm/Vec3.h"
#include <vector>

namespace OpenMMShell {

/**
 * The arithmetic of ShellForce on the host, shared by the Reference and CPU kernels.
 *
 * The work is split by shell: computeShell(s) computes everything of shell s (its springs,
 * area, volume, pressure and pressure forces) in a fixed order and writes the forces of
 * shell s's particles only, so shells can be computed by different threads in any order
 * with identical results.  Springs whose particles are in no shell form one more group,
 * computed by computeLooseSprings().
 */
class ReferenceShellForce {
public:
    ReferenceShellForce();
    /**
     * Set up from a ShellForce already validated by ShellForceImpl.
     */
    void initialize(const ShellForce& force);
    /**
     * Copy the parameters of the given springs, the pressures and feedback of all shells,
     * the spring law and excitation, and the windows if windowsChanged.
     */
    void copyParameters(const ShellForce& force, const std::vector<int>& changedSprings, bool windowsChanged);
    /**
     * Call once per evaluation before computeShell(): tells the window cursors the step count.
     */
    void beginEvaluation(long long stepCount);
    /**
     * Compute shell s: add its forces to forces (if includeForces) and record its energy,
     * area and pressure.
     */
    void computeShell(int shell, const std::vector<OpenMM::Vec3>& positions, std::vector<OpenMM::Vec3>& forces, bool includeForces);
    /**
     * Compute the springs that are in no shell; record their energy.
     */
    void computeLooseSprings(const std::vector<OpenMM::Vec3>& positions, std::vector<OpenMM::Vec3>& forces, bool includeForces);
    /**
     * The total energy of the last evaluation, summed in a fixed order.
     */
    double getTotalEnergy() const;
    /**
     * The energy of the springs in no shell in the last evaluation.
     */
    double getLooseSpringsEnergy() const {
        return groupEnergy[numShells];
    }
    int getNumShells() const {
        return numShells;
    }
    const std::vector<double>& getShellAreas() const {
        return shellArea;
    }
    const std::vector<double>& getShellPressures() const {
        return shellPressureUsed;
    }
    /**
     * A spring as the kernels store it.
     */
    struct Spring {
        int particle1, particle2;
        double stiffness, restLength;
    };
    /**
     * The springs grouped by shell, in the order they were added: group g (g = numShells: the
     * springs in no shell) is getSprings()[getGroupSpringStart()[g] .. getGroupSpringStart()[g+1]).
     */
    const std::vector<Spring>& getSprings() const {
        return springs;
    }
    const std::vector<int>& getGroupSpringStart() const {
        return groupSpringStart;
    }
    /**
     * Spring index (as in ShellForce) -> its position in getSprings().
     */
    const std::vector<int>& getSpringSlots() const {
        return springSlot;
    }
    /**
     * The triangles grouped by shell, three particles each: shell s holds triangles
     * getShellTriangleStart()[s] .. getShellTriangleStart()[s+1].
     */
    const std::vector<int>& getTriangleParticles() const {
        return triangleParticles;
    }
    const std::vector<int>& getShellTriangleStart() const {
        return shellTriangleStart;
    }
private:
    double computeSprings(int group, const std::vector<OpenMM::Vec3>& positions, std::vector<OpenMM::Vec3>& forces, bool includeForces);
    void copyWindows(const ShellForce& force);
    int numShells;
    ShellForce::SpringLaw law;
    double excitedStiffness, excitedLengthFactor;
    // Springs grouped by shell (group numShells holds the springs in no shell).
    std::vector<Spring> springs;
    std::vector<int> groupSpringStart;   // size numShells+2
    std::vector<int> springSlot;         // spring index -> position in springs
    // Triangles grouped by shell, three particles each.
    std::vector<int> triangleParticles;
    std::vector<int> shellTriangleStart; // size numShells+1
    std::vector<OpenMM::Vec3> vectorArea; // scratch, one per triangle
    // Pressure of each shell.
    std::vector<double> shellPressure, shellP0, shellA0, shellAmax;
    std::vector<int> shellGain;
    // Windows by spring slot, sorted by onStep; cursor = first window with offStep > step.
    std::vector<int> windowStart;        // size springs.size()+1
    std::vector<long long> windowOn, windowOff;
    std::vector<int> windowCursor;
    bool anyWindows, searchWindows, windowsReset;
    long long stepCount, lastStepCount;
    // Results of the last evaluation.
    std::vector<double> groupEnergy;     // size numShells+1
    std::vector<double> shellArea, shellPressureUsed;
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_REFERENCESHELLFORCE_H_*/
