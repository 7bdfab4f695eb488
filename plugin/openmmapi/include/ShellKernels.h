#ifndef OPENMM_SHELL_SHELLKERNELS_H_
#define OPENMM_SHELL_SHELLKERNELS_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "FrictionLeapfrogIntegrator.h"
#include "ShellForce.h"
#include "internal/ShellLayout.h"
#include "openmm/KernelImpl.h"
#include "openmm/Platform.h"
#include "openmm/System.h"
#include <string>
#include <vector>

namespace OpenMMShell {

/**
 * This kernel is invoked by ShellForce to calculate the forces acting on the system and the energy of the system.
 */
class CalcShellForceKernel : public OpenMM::KernelImpl {
public:
    static std::string Name() {
        return "CalcShellForce";
    }
    CalcShellForceKernel(std::string name, const OpenMM::Platform& platform) : OpenMM::KernelImpl(name, platform) {
    }
    /**
     * Initialize the kernel.  The ShellForce has been validated by ShellForceImpl.
     *
     * @param system  the System this kernel will be applied to
     * @param force   the ShellForce this kernel will be used for
     * @param layout  what ShellForceImpl prepared of it for every platform
     */
    virtual void initialize(const OpenMM::System& system, const ShellForce& force, const ShellLayout& layout) = 0;
    /**
     * Execute the kernel to calculate the forces and/or energy.
     *
     * @param context        the context in which to execute this kernel
     * @param includeForces  true if forces should be calculated
     * @param includeEnergy  true if the energy should be calculated
     * @return the potential energy due to the force
     */
    virtual double execute(OpenMM::ContextImpl& context, bool includeForces, bool includeEnergy) = 0;
    /**
     * Copy changed parameters over to a context (validated by ShellForceImpl, which has prepared the
     * windows again in layout if they changed; the numbers of shells, triangles and springs and the
     * particles of the springs are those of initialize()).
     *
     * @param context         the context to copy parameters to
     * @param force           the ShellForce to copy the parameters from
     * @param layout          what ShellForceImpl prepared of it
     * @param changedSprings  the indices of the springs whose parameters changed
     * @param windowsChanged  whether the windows changed
     */
    virtual void copyParametersToContext(OpenMM::ContextImpl& context, const ShellForce& force, const ShellLayout& layout,
            const std::vector<int>& changedSprings, bool windowsChanged) = 0;
    /**
     * Get the area of each shell at the last evaluation.
     */
    virtual std::vector<double> getShellAreas() const = 0;
    /**
     * Get the pressure each shell used at the last evaluation.
     */
    virtual std::vector<double> getShellPressures() const = 0;
};

/**
 * This kernel is invoked by FrictionLeapfrogIntegrator to take one time step.
 */
class IntegrateFrictionLeapfrogStepKernel : public OpenMM::KernelImpl {
public:
    static std::string Name() {
        return "IntegrateFrictionLeapfrogStep";
    }
    IntegrateFrictionLeapfrogStepKernel(std::string name, const OpenMM::Platform& platform) : OpenMM::KernelImpl(name, platform) {
    }
    /**
     * Initialize the kernel.
     *
     * @param system      the System this kernel will be applied to
     * @param integrator  the FrictionLeapfrogIntegrator this kernel will be used for
     */
    virtual void initialize(const OpenMM::System& system, const FrictionLeapfrogIntegrator& integrator) = 0;
    /**
     * Execute the kernel: update velocities and positions from the forces already computed.
     *
     * @param context     the context in which to execute this kernel
     * @param integrator  the FrictionLeapfrogIntegrator this kernel is being used for
     */
    virtual void execute(OpenMM::ContextImpl& context, const FrictionLeapfrogIntegrator& integrator) = 0;
    /**
     * Take up to steps whole steps at once (forces, then velocities and positions, for each step)
     * where the platform can do so faster than execute() step by step with the same results.
     * The default takes none.
     *
     * @param context     the context in which to execute this kernel
     * @param integrator  the FrictionLeapfrogIntegrator this kernel is being used for
     * @param steps       the number of steps asked for
     * @return the number of steps taken: 0 (then step by step) or steps
     */
    virtual int executeSteps(OpenMM::ContextImpl& /*context*/, const FrictionLeapfrogIntegrator& /*integrator*/, int /*steps*/) {
        return 0;
    }
    /**
     * Compute the kinetic energy.
     */
    virtual double computeKineticEnergy(OpenMM::ContextImpl& context, const FrictionLeapfrogIntegrator& integrator) = 0;
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_SHELLKERNELS_H_*/
