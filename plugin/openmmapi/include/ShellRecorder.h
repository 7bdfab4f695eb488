#ifndef OPENMM_SHELL_SHELLRECORDER_H_
#define OPENMM_SHELL_SHELLRECORDER_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "ShellForce.h"
#include "openmm/Context.h"
#include "openmm/Integrator.h"
#include "internal/windowsExportShell.h"
#include <vector>

namespace OpenMMShell {

/**
 * Rows of a run's log, recorded in C++ while a Context steps: per row, each shell's area and pressure as
 * the ShellForce computed and applied them, the areas of chosen triangles, the lengths of chosen springs,
 * and whether the row needs the run's full checks.
 *
 * A row is recorded at the Context's current positions: one force evaluation there (the energy's), then
 * the force's getShellAreas() and getShellPressures() and, from the positions, for each chosen triangle
 * the norm of its area vector a_i n_i = (b - a) x (c - a) / 2, and for each chosen spring the distance
 * between its two particles, computed as NumPy computes them (the components of the cross product,
 * then the halving, then sqrt((x*x + y*y) + z*z)), so that a log written from these rows has the
 * bytes of one written from the positions on the host.
 *
 * A shell is flagged in a row when one of its positions, its area or its pressure is not finite, its
 * pressure is below minPressure, its area lies outside [minArea, maxArea], or one of its triangles may
 * point inward: n . (r_a - o) <= inversionMargin N(a_i n_i) (N(r_a) + N(o)), with N the sum of the
 * absolute values of a vector's components, r_a the triangle's first vertex and o the mean position of
 * the shell's vertices.  The bounds are those the caller's exact checks use (openmm_shell hands the
 * recorder the values of its one table of them, engines.records.GuardBounds, which its guard reads
 * too); the flag is a superset of those checks: a non-finite pressure is flagged although the guard
 * lets it pass, and the margin (1e-8 by default) makes the inward test a superset of the exact one,
 * n . (r_a - o) < 0, whatever the order in which o is summed.  So a shell not flagged is one that
 * every check of its row passes.  step() stops after the first row with a flagged shell, so that the
 * caller can check that row in full with the Context at its positions.
 *
 * The recorder reads the chosen triangles' and springs' particles when it is created, and each shell's
 * particles and triangles from what the Context prepared for its kernels: create it after the shells
 * are complete.
 */
class OPENMM_EXPORT_SHELL ShellRecorder {
public:
    /**
     * Create a ShellRecorder.
     *
     * @param force            the ShellForce whose shells are recorded
     * @param triangles        the triangles (indices into the force's triangles) whose areas each row holds, in this order
     * @param springs          the springs (indices into the force's springs) whose lengths each row holds, in this order
     * @param minArea          a shell whose area is below this is flagged (nm^2; not NaN)
     * @param maxArea          a shell whose area is above this is flagged (nm^2; not NaN, at least minArea)
     * @param minPressure      a shell whose pressure is below this is flagged (kJ/mol/nm^3; not NaN)
     * @param inversionMargin  the relative margin of the inward test (finite and non-negative): 1e-8 covers the
     *                         rounding of the centre whatever the order of its sum; 0 tests n . (r_a - o) <= 0
     */
    ShellRecorder(const ShellForce& force, const std::vector<int>& triangles, const std::vector<int>& springs,
                  double minArea, double maxArea, double minPressure = 0.0, double inversionMargin = 1e-8);
    /**
     * Get the number of values in one row of getRows(): 1 + 3 * (number of shells) + (number of triangles) +
     * (number of springs).
     */
    int getRowSize() const;
    /**
     * Record one row of the Context's current state (one force evaluation).
     *
     * @param context  a Context whose System holds the force
     * @return whether a shell is flagged in the row
     */
    bool record(OpenMM::Context& context);
    /**
     * Take steps with an integrator, recording a row whenever the Context's step count reaches a
     * multiple of interval, and stop after the first row with a flagged shell.  If the integrator
     * throws (OpenMM's platforms refuse a NaN position before a step), the rows recorded before are
     * kept.
     *
     * @param context     a Context whose System holds the force, stepped by integrator
     * @param integrator  the Context's integrator
     * @param steps       the number of steps to take, at least 0
     * @param interval    the steps between two rows, at least 1
     * @return the number of steps taken: steps, or fewer when a row was flagged
     */
    int step(OpenMM::Context& context, OpenMM::Integrator& integrator, int steps, int interval);
    /**
     * Get the number of rows recorded since the last clearRows().
     */
    int getNumRows() const;
    /**
     * Get the step count of each row recorded since the last clearRows(): (number of rows) values.
     */
    std::vector<long long> getSteps() const;
    /**
     * Get each shell's area in each row (nm^2): (number of rows) x (number of shells) values, row after row.
     */
    std::vector<double> getAreas() const;
    /**
     * Get the pressure acting on each shell in each row (kJ/mol/nm^3): (number of rows) x (number of shells)
     * values, row after row.
     */
    std::vector<double> getPressures() const;
    /**
     * Get whether each shell is flagged in each row: (number of rows) x (number of shells) values, row after row.
     */
    std::vector<bool> getFlags() const;
    /**
     * Get the chosen triangles' areas in each row (nm^2): (number of rows) x (number of chosen triangles)
     * values, row after row, the triangles in the order given to the constructor.
     */
    std::vector<double> getTriangleAreas() const;
    /**
     * Get the chosen springs' lengths in each row (nm): (number of rows) x (number of chosen springs) values,
     * row after row, the springs in the order given to the constructor.
     */
    std::vector<double> getSpringLengths() const;
    /**
     * Get the rows recorded since the last clearRows() packed one after the other, getRowSize() values a
     * row: its step count, then each shell's area (nm^2), each shell's pressure (kJ/mol/nm^3), each shell's
     * flag (1 or 0), the chosen triangles' areas (nm^2) and the chosen springs' lengths (nm).  The getters
     * above give each of these by name.
     */
    std::vector<double> getRows() const;
    /**
     * Forget the rows recorded.
     */
    void clearRows();
private:
    const ShellForce& force;
    int numShells;
    double minArea, maxArea, minPressure, inversionMargin;
    std::vector<int> loggedTriangleParticles, loggedSpringParticles; // 3 per chosen triangle, 2 per chosen spring
    std::vector<long long> steps;
    std::vector<double> areas, pressures, triangleAreas, springLengths;
    std::vector<bool> flags;
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_SHELLRECORDER_H_*/
