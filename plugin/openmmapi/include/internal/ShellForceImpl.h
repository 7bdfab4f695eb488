#ifndef OPENMM_SHELL_SHELLFORCEIMPL_H_
#define OPENMM_SHELL_SHELLFORCEIMPL_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "ShellForce.h"
#include "internal/ShellLayout.h"
#include "openmm/Kernel.h"
#include "openmm/internal/ForceImpl.h"
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace OpenMMShell {

/**
 * This is the internal implementation of ShellForce.  It validates the force when a Context
 * is created (one-line OpenMMException naming the problem), prepares what every platform's kernel
 * needs (ShellLayout) and forwards to the kernel.
 */
class OPENMM_EXPORT_SHELL ShellForceImpl : public OpenMM::ForceImpl {
public:
    ShellForceImpl(const ShellForce& owner);
    ~ShellForceImpl();
    void initialize(OpenMM::ContextImpl& context);
    const ShellForce& getOwner() const {
        return owner;
    }
    void updateContextState(OpenMM::ContextImpl& /*context*/, bool& /*forcesInvalid*/) {
        // This force does not change the state.
    }
    double calcForcesAndEnergy(OpenMM::ContextImpl& context, bool includeForces, bool includeEnergy, int groups);
    std::map<std::string, double> getDefaultParameters() {
        return std::map<std::string, double>();
    }
    std::vector<std::string> getKernelNames();
    std::vector<std::pair<int, int> > getBondedParticles() const;
    void updateParametersInContext(OpenMM::ContextImpl& context, const std::vector<int>& changedSprings, bool windowsChanged);
    std::vector<double> getShellAreas() const;
    std::vector<double> getShellPressures() const;
    /**
     * What was prepared for the kernels (the shells' particles and triangles, the copies, the windows).
     */
    const ShellLayout& getLayout() const {
        return layout;
    }
    /**
     * The CalcShellForceKernel of this force (a platform's integrator may step it as a whole).
     */
    OpenMM::Kernel& getKernel() {
        return kernel;
    }
    /**
     * Check a whole ShellForce for a System of numParticles particles (the setters of ShellForce have
     * checked everything that does not depend on the System: finite values, signs, feedback, windows
     * one by one); throw an OpenMMException naming the first problem found.  Returns the shell of each
     * particle (-1: none).
     */
    static std::vector<int> validate(const ShellForce& force, int numParticles);
    /**
     * Check the windows together (spring in range, no overlap within a spring).
     */
    static void validateWindows(const ShellForce& force);
private:
    const ShellForce& owner;
    ShellLayout layout;
    OpenMM::Kernel kernel;
};

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_SHELLFORCEIMPL_H_*/
