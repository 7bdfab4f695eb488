#ifndef OPENMM_SHELL_WINDOWSEXPORTSHELL_H_
#define OPENMM_SHELL_WINDOWSEXPORTSHELL_H_

/*
 * Export macro for the OpenMMShell API library (same scheme as OpenMM's windowsExport.h).
 * On Linux and macOS symbols are visible by default, so the macro is empty.
 */

#ifdef _MSC_VER
    #pragma warning(disable:4251)
    #if defined(OPENMM_SHELL_BUILDING_SHARED_LIBRARY)
        #define OPENMM_EXPORT_SHELL __declspec(dllexport)
    #else
        #define OPENMM_EXPORT_SHELL __declspec(dllimport)
    #endif
#else
    #define OPENMM_EXPORT_SHELL
#endif

#endif // OPENMM_SHELL_WINDOWSEXPORTSHELL_H_
