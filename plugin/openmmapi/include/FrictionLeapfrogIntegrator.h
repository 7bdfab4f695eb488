#ifndef OPENMM_SHELL_FRICTIONLEAPFROGINTEGRATOR_H_
#define OPENMM_SHELL_FRICTIONLEAPFROGINTEGRATOR_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "openmm/Integrator.h"
#include "openmm/Kernel.h"
#include "internal/windowsExportShell.h"
#include <string>
#include <vector>

namespace OpenMMShell {

/**
 * The friction leapfrog of Maji & Rabin (Eqs. 5-6), for each particle k of mass m_k:
 *
 *     v <- exp(-zeta dt / m_k) v + exp(-zeta dt / (2 m_k)) dt F(x) / m_k
 *     x <- x + dt v
 *
 * then the time advances by dt and the step count by one.  Particles of mass 0 do not move.
 *
 * With a temperature kT > 0 the velocity step is the exact Ornstein-Uhlenbeck step,
 *
 *     v <- exp(-zeta dt / m_k) v + exp(-zeta dt / (2 m_k)) dt F(x) / m_k + sqrt(kT/m_k (1 - exp(-2 zeta dt / m_k))) xi
 *
 * (for F = 0 the velocity variance is kT/m_k per coordinate at every dt), with xi a standard
 * normal per coordinate drawn from a counter-based generator: a hash of (noise seed, step count,
 * particle, coordinate) turned into a normal deviate by a ziggurat (see internal/ShellNoise.h).  The noise is thus the same on every thread count and
 * on the Reference and CPU platforms, and a Context restored to a step count (a checkpoint holds it)
 * continues with the same noise.  kT = 0 (the default) is the athermal step above.
 * The forces are those of the integration force groups (all groups by default).
 * Constraints are not supported; particle masses must be finite and non-negative.  Velocities are half a step behind the positions
 * (getVelocityTimeOffset() is dt/2), and the kinetic energy is computed from them as they are.
 */
class OPENMM_EXPORT_SHELL FrictionLeapfrogIntegrator : public OpenMM::Integrator {
public:
    /**
     * Create a FrictionLeapfrogIntegrator.
     *
     * @param stepSize  the step size dt (ps), finite and positive
     * @param friction  the friction coefficient zeta (amu/ps), finite and non-negative
     */
    FrictionLeapfrogIntegrator(double stepSize, double friction);
    /**
     * Set the step size dt (ps), finite and positive.
     */
    void setStepSize(double size);
    /**
     * Get the friction coefficient zeta (amu/ps).
     */
    double getFriction() const {
        return friction;
    }
    /**
     * Set the friction coefficient zeta.
     *
     * @param friction  zeta (amu/ps), finite and not negative
     */
    void setFriction(double friction);
    /**
     * Get the temperature kT (kJ/mol: an energy, not Kelvin); 0 means no thermal noise.
     */
    double getTemperature() const {
        return temperature;
    }
    /**
     * Set the temperature kT (kJ/mol: an energy, not Kelvin); it must be finite and not negative.
     */
    void setTemperature(double temperature);
    /**
     * Get the seed of the thermal noise.
     */
    long long getNoiseSeed() const {
        return noiseSeed;
    }
    /**
     * Set the seed of the thermal noise, not negative (every value, 0 included, gives its own reproducible stream).
     */
    void setNoiseSeed(long long seed);
    /**
     * Advance a simulation through time by taking a series of time steps.
     *
     * @param steps  the number of time steps to take
     */
    void step(int steps);
protected:
    void initialize(OpenMM::ContextImpl& context);
    void cleanup();
    std::vector<std::string> getKernelNames();
    double computeKineticEnergy();
    bool kineticEnergyRequiresForce() const {
        return false;
    }
    double getVelocityTimeOffset() const {
        return getStepSize()/2;
    }
private:
    double friction;
    double temperature = 0.0;
    long long noiseSeed = 0;
    OpenMM::Kernel kernel;
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_FRICTIONLEAPFROGINTEGRATOR_H_*/
