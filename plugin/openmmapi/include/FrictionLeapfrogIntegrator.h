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
    OpenMM::Kernel kernel;
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_FRICTIONLEAPFROGINTEGRATOR_H_*/
