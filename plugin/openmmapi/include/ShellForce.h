#ifndef OPENMM_SHELL_SHELLFORCE_H_
#define OPENMM_SHELL_SHELLFORCE_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * (network model of Maji & Rabin).                                            *
 * -------------------------------------------------------------------------- */

#include "openmm/Context.h"
#include "openmm/Force.h"
#include "internal/windowsExportShell.h"
#include <set>
#include <vector>

namespace OpenMMShell {

class ShellLayout;

/**
 * A network of springs on one or more closed triangulated shells, each swollen by a
 * hydrostatic pressure.
 *
 * Springs: between particles i and j with stiffness K and rest length l, either the cubic
 * law (energy K l^2 (r/l - 1)^4 / 4, force -K l (r/l - 1)^3 r_hat) or Hooke's law
 * (energy K (r - l)^2 / 2).  At r = 0 exactly a spring exerts no force.
 *
 * Shells: each shell is a closed surface made of triangles (a, b, c) ordered
 * counter-clockwise seen from outside.  With V the enclosed volume and a_T n_T =
 * (r_b - r_a) x (r_c - r_a) / 2 the vector area of triangle T, the pressure p of a shell
 * puts the force p * sum_{T at k} a_T n_T on each of its vertices k, which is -grad(-3 p V);
 * the energy reported is -3 p V.
 *
 * Pressure: each shell has one pressure p0 (addShell, setShellPressure, setShellFeedback), either
 * constant (gain 0) or set by area feedback p = p0 (1 + g (A - A0) / (Amax - A0)) with g = -1 or +1
 * and A the shell's area at the positions being evaluated (setShellFeedback).  With feedback the
 * force is not conservative.
 *
 * Excitations: while a spring is excited its parameters (K, l) become (K_ex, f l), with
 * K_ex and f set for the whole force by setExcitation().  A spring is excited while
 * onStep <= stepCount < offStep for one of its windows (addWindow), where stepCount is the
 * Context's step count at the force evaluation.  Alternatively change a spring's parameters
 * with setSpringParameters() and call updateParametersInContext().
 *
 * Every value given to the setters must be finite (NaN and inf are refused with an OpenMMException
 * naming the argument), and particle indices must be non-negative; what depends on the System
 * (particle indices in range, closed shells, overlapping windows) is checked at Context creation.
 *
 * Every particle belongs to at most one shell (the shell whose triangles use it), and a
 * spring may not join two shells, nor a shell to a particle outside it.  Springs whose
 * particles are in no shell are allowed.
 */
class OPENMM_EXPORT_SHELL ShellForce : public OpenMM::Force {
public:
    /**
     * The force law of the springs.
     */
    enum SpringLaw {
        /** U = K l^2 (r/l - 1)^4 / 4 (Eq. 8 of the paper) */
        Cubic = 0,
        /** U = K (r - l)^2 / 2 (Eq. 3 of the paper) */
        Hookean = 1
    };
    /**
     * Create a ShellForce with no shells and no springs, the cubic law, and the paper's
     * excitation (K_ex = 10, f = 0.5).
     */
    ShellForce();
    /**
     * Get the number of shells.
     */
    int getNumShells() const {
        return shells.size();
    }
    /**
     * Get the number of triangles (all shells together).
     */
    int getNumTriangles() const {
        return triangles.size();
    }
    /**
     * Get the number of springs.
     */
    int getNumSprings() const {
        return springs.size();
    }
    /**
     * Get the number of excitation windows.
     */
    int getNumWindows() const {
        return windows.size();
    }
    /**
     * Add a shell with a constant pressure.
     *
     * @param pressure  the pressure, in kJ/mol/nm^3 (finite)
     * @return the index of the shell
     */
    int addShell(double pressure);
    /**
     * Set the pressure p0 of a shell: its constant pressure while its feedback gain is 0, the pressure at
     * A = A0 under feedback (the p0 of setShellFeedback()).
     *
     * @param shell     the index of the shell
     * @param pressure  the pressure, in kJ/mol/nm^3
     */
    void setShellPressure(int shell, double pressure);
    /**
     * Get the pressure p0 of a shell (the p0 of getShellFeedback()).
     *
     * @param shell  the index of the shell
     * @return the pressure, in kJ/mol/nm^3
     */
    double getShellPressure(int shell) const;
    /**
     * Set the area feedback of a shell: p = p0 (1 + gain (A - A0) / (Amax - A0)).  p0 is the shell's
     * pressure (setShellPressure() sets the same value).
     *
     * @param shell  the index of the shell
     * @param gain   -1 (negative feedback, Eq. 12), +1 (positive feedback, Eq. 13) or 0 (constant pressure)
     * @param p0     the pressure at A = A0, in kJ/mol/nm^3, finite
     * @param A0     the reference area, in nm^2, finite
     * @param Amax   the area scale, in nm^2, finite, which must exceed A0 (with Amax - A0 finite) unless gain is 0
     */
    void setShellFeedback(int shell, int gain, double p0, double A0, double Amax);
    /**
     * Get the area feedback of a shell (see setShellFeedback()).
     *
     * Returns (gain, p0, A0, Amax): the gain (-1, 0 or +1), p0 in kJ/mol/nm^3, A0 and Amax in nm^2.
     *
     * @param shell  the index of the shell
     */
    void getShellFeedback(int shell, int& gain, double& p0, double& A0, double& Amax) const;
    /**
     * Add a triangle to a shell, counter-clockwise seen from outside.
     *
     * @param shell      the index of the shell
     * @param particle1  the index of the triangle's first particle (corner a)
     * @param particle2  the index of its second particle (corner b)
     * @param particle3  the index of its third particle (corner c)
     * @return the index of the triangle
     */
    int addTriangle(int shell, int particle1, int particle2, int particle3);
    /**
     * Add many triangles to a shell in one call: the same as addTriangle() for each triangle in turn,
     * with the same checks, made for every triangle before any is added (a refused call adds none).
     * A refusal names the triangle's row.
     *
     * @param shell              the index of the shell
     * @param triangleParticles  the particles of the triangles, three per triangle (a, b, c,
     *                           counter-clockwise seen from outside), triangle after triangle; from
     *                           Python an integer array of shape (T, 3)
     * @return the index of the first triangle added (the number of triangles before the call)
     */
    int addTriangles(int shell, const std::vector<int>& triangleParticles);
    /**
     * Add copies of a shell, as an ensemble's replicas: copy c (c = 1 .. copies) has the shell's
     * pressure and feedback, its triangles, and the springs between its particles (those of its
     * triangles), with every particle index p replaced by p + c*particleStride.  Windows are not
     * copied.  Springs come after all springs added so far, copy by copy, in the shell's order.
     *
     * @param shell           the shell to copy
     * @param copies          how many copies (>= 0)
     * @param particleStride  the particle offset of one copy from the next, larger than the
     *                        difference of the shell's largest and smallest particle index (so
     *                        that the copies share no particle)
     * @return the index of the first new shell
     *
     * Refused when a copied particle index, or the number of shells, triangles or springs, would
     * not fit a 32-bit int.
     */
    int addShellCopies(int shell, int copies, int particleStride);
    /**
     * Get the shell and the particles of a triangle.
     *
     * Returns (shell, particle1, particle2, particle3): the indices of its shell and its corners.
     *
     * @param index  the index of the triangle
     */
    void getTriangleParameters(int index, int& shell, int& particle1, int& particle2, int& particle3) const;
    /**
     * Add a spring.
     *
     * @param particle1   the first particle (>= 0)
     * @param particle2   the second particle (>= 0, not particle1)
     * @param stiffness   K (kJ/mol/nm^2), finite and positive
     * @param restLength  l (nm), finite and positive
     * @return the index of the spring
     */
    int addSpring(int particle1, int particle2, double stiffness, double restLength);
    /**
     * Add many springs in one call: the same as addSpring() for each spring in turn, with the same
     * checks, made for every spring before any is added (a refused call adds none).  A refusal names
     * the spring's row.
     *
     * @param springParticles  the particles of the springs, two per spring, spring after spring; from
     *                         Python an integer array of shape (M, 2)
     * @param stiffness        K of each spring (kJ/mol/nm^2), finite and positive; M values (from Python
     *                         a float array of shape (M,))
     * @param restLength       l of each spring (nm), finite and positive; M values (from Python a float
     *                         array of shape (M,))
     * @return the index of the first spring added (the number of springs before the call)
     */
    int addSprings(const std::vector<int>& springParticles, const std::vector<double>& stiffness,
                   const std::vector<double>& restLength);
    /**
     * Get the parameters of a spring.
     *
     * Returns (particle1, particle2, stiffness, restLength): its particles, K in kJ/mol/nm^2 and l in nm.
     *
     * @param index  the index of the spring
     */
    void getSpringParameters(int index, int& particle1, int& particle2, double& stiffness, double& restLength) const;
    /**
     * Set the parameters of a spring.  The spring is marked as changed, and the next call to
     * updateParametersInContext() copies it (and only the changed springs) to the Context.
     * The particles of a spring cannot be changed once a Context exists.
     *
     * @param index       the index of the spring
     * @param particle1   the first particle
     * @param particle2   the second particle
     * @param stiffness   K (kJ/mol/nm^2), positive
     * @param restLength  l (nm), positive
     */
    void setSpringParameters(int index, int particle1, int particle2, double stiffness, double restLength);
    /**
     * Get the force law of the springs.
     *
     * @return ShellForce.Cubic (0) or ShellForce.Hookean (1)
     */
    SpringLaw getSpringLaw() const {
        return law;
    }
    /**
     * Set the force law of the springs (for all springs of this force).
     *
     * @param law  ShellForce.Cubic (0, Eq. 8) or ShellForce.Hookean (1, Eq. 3)
     */
    void setSpringLaw(SpringLaw law);
    /**
     * Set the parameters of excited springs: stiffness K_ex and rest length f l.
     *
     * @param excitedStiffness  K_ex, in kJ/mol/nm^2 (the paper's 10), finite and positive
     * @param lengthFactor      f, dimensionless (the paper's 0.5), finite and positive
     */
    void setExcitation(double excitedStiffness, double lengthFactor);
    /**
     * Get the stiffness of an excited spring, K_ex (kJ/mol/nm^2).
     */
    double getExcitedStiffness() const {
        return excitedStiffness;
    }
    /**
     * Get the rest-length factor f of an excited spring.
     */
    double getExcitedLengthFactor() const {
        return excitedLengthFactor;
    }
    /**
     * Add an excitation window: the spring is excited while onStep <= stepCount < offStep.
     * The windows of one spring must not overlap; spring >= 0 and offStep > onStep.
     *
     * @param spring   the index of the spring
     * @param onStep   the first step of the window (a step count, not a time)
     * @param offStep  the first step after the window, greater than onStep
     * @return the index of the window
     */
    int addWindow(int spring, long long onStep, long long offStep);
    /**
     * Get the parameters of a window.
     *
     * Returns (spring, onStep, offStep): the spring and the window's steps.
     *
     * @param index  the index of the window
     */
    void getWindowParameters(int index, int& spring, long long& onStep, long long& offStep) const;
    /**
     * Remove all windows.
     */
    void clearWindows();
    /**
     * Copy changed parameters to a Context: the springs changed by setSpringParameters() since
     * the last call (then forgotten), the pressures and feedback of all shells, the spring law,
     * the excitation, and the windows if they were changed since the last call.
     *
     * The record of changed springs is kept in this Force, so with one Force in several
     * Contexts, each change reaches only the first Context updated after it.
     *
     * @param context  a Context whose System holds this force
     */
    void updateParametersInContext(OpenMM::Context& context);
    /**
     * Get the area of each shell at the last force evaluation in a Context (no new
     * evaluation; NaN before the first one).
     *
     * @param context  a Context whose System holds this force
     * @return the area of each shell, in nm^2, in the order of addShell()
     */
    std::vector<double> getShellAreas(OpenMM::Context& context) const;
    /**
     * Get the pressure each shell used at the last force evaluation in a Context (no new
     * evaluation; NaN before the first one).
     *
     * @param context  a Context whose System holds this force
     * @return the pressure of each shell, in kJ/mol/nm^3, in the order of addShell()
     */
    std::vector<double> getShellPressures(OpenMM::Context& context) const;
    /**
     * This force does not use periodic boundary conditions.
     */
    bool usesPeriodicBoundaryConditions() const {
        return false;
    }
protected:
    OpenMM::ForceImpl* createImpl() const;
private:
    friend class ShellRecorder;
    /**
     * What ShellForceImpl prepared of this force for a Context (ShellRecorder reads its shells).
     */
    const ShellLayout& getLayout(OpenMM::Context& context) const;
    class ShellInfo;
    class TriangleInfo;
    class SpringInfo;
    class WindowInfo;
    std::vector<ShellInfo> shells;
    std::vector<TriangleInfo> triangles;
    std::vector<SpringInfo> springs;
    std::vector<WindowInfo> windows;
    SpringLaw law;
    double excitedStiffness, excitedLengthFactor;
    std::set<int> changedSprings;
    bool windowsChanged;
};

/**
 * This is an internal class used to record information about a shell.
 * @private
 */
class ShellForce::ShellInfo {
public:
    double p0, A0, Amax;
    int gain;
    ShellInfo() : p0(0.0), A0(0.0), Amax(1.0), gain(0) {
    }
    explicit ShellInfo(double p0) : p0(p0), A0(0.0), Amax(1.0), gain(0) {
    }
};

/**
 * This is an internal class used to record information about a triangle.
 * @private
 */
class ShellForce::TriangleInfo {
public:
    int shell, particle1, particle2, particle3;
    TriangleInfo() : shell(-1), particle1(-1), particle2(-1), particle3(-1) {
    }
    TriangleInfo(int shell, int particle1, int particle2, int particle3) :
        shell(shell), particle1(particle1), particle2(particle2), particle3(particle3) {
    }
};

/**
 * This is an internal class used to record information about a spring.
 * @private
 */
class ShellForce::SpringInfo {
public:
    int particle1, particle2;
    double stiffness, restLength;
    SpringInfo() : particle1(-1), particle2(-1), stiffness(0.0), restLength(0.0) {
    }
    SpringInfo(int particle1, int particle2, double stiffness, double restLength) :
        particle1(particle1), particle2(particle2), stiffness(stiffness), restLength(restLength) {
    }
};

/**
 * This is an internal class used to record information about an excitation window.
 * @private
 */
class ShellForce::WindowInfo {
public:
    int spring;
    long long onStep, offStep;
    WindowInfo() : spring(-1), onStep(0), offStep(0) {
    }
    WindowInfo(int spring, long long onStep, long long offStep) : spring(spring), onStep(onStep), offStep(offStep) {
    }
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_SHELLFORCE_H_*/
