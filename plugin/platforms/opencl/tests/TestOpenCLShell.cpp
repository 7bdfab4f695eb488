/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

// The shared test cases (tests/ShellTestCases.h) on the OpenCL platform in double precision (forces are
// summed in 64-bit fixed point there, hence the looser tolerance).  Skipped (exit 77) where OpenMM finds
// no OpenCL device.

#include "ShellTestCases.h"

int main() {
    try {
        ShellTests::loadPlugins({SHELL_REFERENCE_LIBRARY, SHELL_OPENCL_LIBRARY});
        OpenMM::Platform* platform = NULL;
        try {
            platform = &OpenMM::Platform::getPlatformByName("OpenCL");
            OpenMM::System system;
            system.addParticle(1.0);
            OpenMM::VerletIntegrator integrator(0.001);
            OpenMM::Context context(system, integrator, *platform, {{"Precision", "double"}});
        }
        catch (const std::exception& e) {
            std::cout << "OpenCL: skipped, no OpenCL device with double precision: " << e.what() << std::endl;
            return 77;
        }
        return ShellTests::runAll(*platform, {{"Precision", "double"}}, 1e-7);
    }
    catch (const std::exception& e) {
        std::cout << "exception: " << e.what() << std::endl;
        return 1;
    }
}
