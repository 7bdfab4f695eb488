/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "ReferenceCalcShellForceKernel.h"
#include "openmm/internal/ContextImpl.h"

using namespace OpenMMShell;
using namespace OpenMM;
using namespace std;

void ReferenceCalcShellForceKernel::initialize(const System& /*system*/, const ShellForce& force, const ShellLayout& layout) {
    shellForce.initialize(force, layout);
}

double ReferenceCalcShellForceKernel::execute(ContextImpl& context, bool includeForces, bool /*includeEnergy*/) {
    const vector<Vec3>& positions = *data.positions;
    vector<Vec3>& forces = *data.forces;
    shellForce.beginEvaluation(context.getStepCount());
    for (int shell = 0; shell < shellForce.getNumShells(); shell++)
        shellForce.computeShell(shell, positions, forces, includeForces);
    shellForce.computeLooseSprings(positions, forces, includeForces);
    return shellForce.getTotalEnergy();
}

void ReferenceCalcShellForceKernel::copyParametersToContext(ContextImpl& /*context*/, const ShellForce& force,
        const ShellLayout& /*layout*/, const vector<int>& changedSprings, bool windowsChanged) {
    shellForce.copyParameters(force, changedSprings, windowsChanged);
}

vector<double> ReferenceCalcShellForceKernel::getShellAreas() const {
    return shellForce.getShellAreas();
}

vector<double> ReferenceCalcShellForceKernel::getShellPressures() const {
    return shellForce.getShellPressures();
}
