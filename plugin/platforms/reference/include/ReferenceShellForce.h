#ifndef OPENMM_SHELL_REFERENCESHELLFORCE_H_
#define OPENMM_SHELL_REFERENCESHELLFORCE_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "ShellForce.h"
#include "internal/ShellLayout.h"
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
 * computed by computeLooseSprings().  Each group moves its own window cursor (ShellWindows.h).
 * The laws are those of ShellLaws.h.
 */
class ReferenceShellForce {
public:
    ReferenceShellForce();
    /**
     * Set up from a ShellForce validated and prepared by ShellForceImpl (layout is kept: it must outlive this).
     */
    void initialize(const ShellForce& force, const ShellLayout& layout);
    /**
     * Copy the parameters of the given springs, the pressures and feedback of all shells,
     * the spring law and excitation, and the windows (prepared again in the layout) if windowsChanged.
     */
    void copyParameters(const ShellForce& force, const std::vector<int>& changedSprings, bool windowsChanged);
    /**
     * Call once per evaluation before computeShell(): the step count whose windows are applied.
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
     * The springs in the layout's slots (grouped by shell), with their parameters now.
     */
    const std::vector<Spring>& getSprings() const {
        return springs;
    }
private:
    double computeSprings(int group, const std::vector<OpenMM::Vec3>& positions, std::vector<OpenMM::Vec3>& forces, bool includeForces);
    void copyWindows();
    const ShellLayout* layout;
    int numShells;
    ShellForce::SpringLaw law;
    double excitedStiffness, excitedLengthFactor;
    std::vector<Spring> springs;          // by slot
    std::vector<OpenMM::Vec3> vectorArea; // scratch, one per triangle
    // Pressure and feedback of each shell.
    std::vector<double> shellP0, shellA0, shellAmax;
    std::vector<int> shellGain;
    // The windows of each group of springs (the layout's transitions).
    std::vector<ShellWindowCursor> windowCursor;
    long long stepCount;
    // Results of the last evaluation.
    std::vector<double> groupEnergy;     // size numShells+1
    std::vector<double> shellArea, shellPressureUsed;
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_REFERENCESHELLFORCE_H_*/
