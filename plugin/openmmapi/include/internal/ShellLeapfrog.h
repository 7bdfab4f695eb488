#ifndef OPENMM_SHELL_LEAPFROG_H_
#define OPENMM_SHELL_LEAPFROG_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include <cmath>

namespace OpenMMShell {

/**
 * The per-particle factors of the friction leapfrog (Eqs. 5-6),
 *
 *     v <- velocity v + force F(x),
 *
 * for a particle of mass m > 0: velocity = exp(-zeta dt/m) and force = exp(-zeta dt/(2m)) dt/m.
 * @private
 */
struct ShellLeapfrogScales {
    double velocity, force;
};

/**
 * The factors of a particle of mass m > 0 with friction zeta and step dt, in double precision:
 * every platform's integrator (Reference and CPU on the host, OpenCL and CUDA uploaded) takes them
 * from here, so that they are the same bits everywhere.  The thermal noise's amplitude is
 * shellNoiseScale() (internal/ShellNoise.h).
 * @private
 */
inline ShellLeapfrogScales shellLeapfrogScales(double friction, double dt, double mass) {
    return {std::exp(-friction*dt/mass), std::exp(-friction*dt/(2*mass))*dt/mass};
}

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_LEAPFROG_H_*/
