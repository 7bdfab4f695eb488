/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

// The shared test cases (tests/ShellTestCases.h) on the Reference platform, double precision.

#include "ShellTestCases.h"

int main() {
    try {
        ShellTests::loadPlugins({SHELL_REFERENCE_LIBRARY});
        return ShellTests::runAll(OpenMM::Platform::getPlatformByName("Reference"), {}, 1e-10);
    }
    catch (const std::exception& e) {
        std::cout << "exception: " << e.what() << std::endl;
        return 1;
    }
}
