/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "FrictionLeapfrogIntegrator.h"
#include "FrictionLeapfrogIntegratorProxy.h"
#include "ShellForce.h"
#include "ShellForceProxy.h"
#include "openmm/serialization/SerializationProxy.h"

// The proxies register when the library is loaded (it is loaded by the kernel libraries and the
// Python module, so XmlSerializer knows ShellForce as soon as the plugin is imported).

#if defined(WIN32)
    #include <windows.h>
    extern "C" OPENMM_EXPORT_SHELL void registerShellSerializationProxies();
    BOOL WINAPI DllMain(HANDLE hModule, DWORD  ul_reason_for_call, LPVOID lpReserved) {
        if (ul_reason_for_call == DLL_PROCESS_ATTACH)
            registerShellSerializationProxies();
        return TRUE;
    }
#else
    extern "C" void __attribute__((constructor)) registerShellSerializationProxies();
#endif

using namespace OpenMMShell;
using namespace OpenMM;

extern "C" OPENMM_EXPORT_SHELL void registerShellSerializationProxies() {
    SerializationProxy::registerProxy(typeid(ShellForce), new ShellForceProxy());
    SerializationProxy::registerProxy(typeid(FrictionLeapfrogIntegrator), new FrictionLeapfrogIntegratorProxy());
}
