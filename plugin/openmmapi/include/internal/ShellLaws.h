#ifndef OPENMM_SHELL_SHELLLAWS_H_
#define OPENMM_SHELL_SHELLLAWS_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

namespace OpenMMShell {

/**
 * The spring laws of ShellForce, written once for the host kernels (ReferenceShellForce, and each lane of
 * CpuShellBatch): energy and dU/dr of a spring of stiffness K and rest length l at length r.  CUBIC: Eq. 8,
 * U = K l^2 (r/l - 1)^4 / 4; else Eq. 3, U = K (r - l)^2 / 2.  The operations and their order define the
 * bits of every host platform (the GPU kernels have their own copy in shellSprings.cc).
 * @private
 */
template <bool CUBIC>
inline __attribute__((always_inline)) void shellSpringLaw(double r, double stiffness, double restLength, double& energy,
        double& dEdR) {
    if (CUBIC) {
        double x = r/restLength-1;
        double x3 = x*x*x;
        energy = 0.25*stiffness*restLength*restLength*x3*x;
        dEdR = stiffness*restLength*x3;
    }
    else {
        double dr = r-restLength;
        energy = 0.5*stiffness*dr*dr;
        dEdR = stiffness*dr;
    }
}

/**
 * The pressure of a shell of area A (Eqs. 12-13): p0 while gain is 0, else p0 (1 + gain (A - A0)/(Amax - A0)).
 * Written once for the host kernels (the GPU kernels have their own copy in shellPressure.cc).
 * @private
 */
inline __attribute__((always_inline)) double shellFeedbackPressure(double p0, double gain, double A0, double Amax, double area) {
    if (gain == 0)
        return p0;
    return p0*(1.0+gain*(area-A0)/(Amax-A0));
}

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_SHELLLAWS_H_*/
