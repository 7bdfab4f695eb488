/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

// The shared test cases (tests/ShellTestCases.h) on the CPU platform with 2 threads, and the CPU kernel's
// threaded path (at least getDefaultMinShellsForThreads() = 64 shells) against Reference, bit for bit.

#include "ShellTestCases.h"

using namespace OpenMM;
using namespace OpenMMShell;
using namespace std;

/** 80 copies of a shell with windows, both feedback signs and thermal noise, 200 steps (in calls of
 * 1 and of 199 steps) on 1 and 2 threads: positions identical, bit for bit, to the Reference platform's. */
void testThreadedCopiesAreReferenceBitForBit() {
    vector<Vec3> final[3];
    for (int run = 0; run < 3; run++) {
        System system;
        ShellForce* force = new ShellForce();
        const ShellTests::Mesh mesh = ShellTests::sphereMesh(1, 1.2);
        vector<Vec3> positions = ShellTests::addShells(system, *force, mesh, 1, 0.3);
        force->setShellFeedback(0, -1, 0.3, 15.0, 40.0);
        force->addShellCopies(0, 79, (int) mesh.positions.size());
        for (int c = 1; c < 80; c++) {
            if (c%2 == 1)
                force->setShellFeedback(c, 1, 0.2, 15.0, 40.0);
            for (const Vec3& r : mesh.positions) {
                system.addParticle(1.0);
                positions.push_back(r+Vec3(10.0*c, 0, 0));
            }
        }
        force->setExcitation(10.0, 0.5);
        for (int c = 0; c < 80; c++)
            force->addWindow(c*force->getNumSprings()/80+c%5, 20+c, 90+2*c);
        system.addForce(force);
        FrictionLeapfrogIntegrator integrator(0.01, 6.0);
        integrator.setTemperature(0.002);
        integrator.setNoiseSeed(3);
        map<string, string> properties;
        if (run > 0)
            properties["Threads"] = (run == 1 ? "1" : "2");
        Context context(system, integrator, Platform::getPlatformByName(run == 0 ? "Reference" : "CPU"), properties);
        context.setPositions(positions);
        integrator.step(1);
        integrator.step(199);
        final[run] = context.getState(State::Positions).getPositions();
    }
    for (int run = 1; run < 3; run++)
        for (size_t i = 0; i < final[0].size(); i++)
            for (int k = 0; k < 3; k++)
                if (final[run][i][k] != final[0][i][k])
                    throw OpenMMException("CPU with " + to_string(run) + " thread(s) differs from Reference at particle "
                                          + to_string(i));
}

int main() {
    try {
        ShellTests::loadPlugins({SHELL_REFERENCE_LIBRARY, SHELL_CPU_LIBRARY});
        int status = ShellTests::runAll(Platform::getPlatformByName("CPU"), {{"Threads", "2"}}, 1e-10);
        testThreadedCopiesAreReferenceBitForBit();
        cout << "CPU: 80 copies on 1 and 2 threads, bit for bit as Reference: passed" << endl;
        return status;
    }
    catch (const exception& e) {
        cout << "exception: " << e.what() << endl;
        return 1;
    }
}
