# Build of the native OpenMM plugin of openmm-shell (driven by scikit-build-core from pyproject.toml).
#
# The plugin is built against the OpenMM SDK that ships inside the `openmm` wheel
# (site-packages/OpenMM.libs/include and lib), found from Python.  If no C++ compiler or no SDK
# is found, the build prints a warning and installs the pure-Python package only; then
# openmm_shell.native.AVAILABLE is False and UNAVAILABLE_REASON says why.

cmake_minimum_required(VERSION 3.18)
project(openmm_shell_native LANGUAGES NONE)

set(SHELL_NATIVE_INSTALL_DIR "openmm_shell/native")
set(SHELL_SKIP_REASON "")

include(CheckLanguage)
check_language(CXX)
if(NOT CMAKE_CXX_COMPILER)
    set(SHELL_SKIP_REASON "no C++ compiler was found when the package was built")
endif()

if(NOT SHELL_SKIP_REASON)
    enable_language(CXX)
    find_package(Python COMPONENTS Interpreter Development.Module)
    if(NOT Python_FOUND)
        set(SHELL_SKIP_REASON "the Python interpreter or its headers were not found when the package was built")
    endif()
endif()

if(NOT SHELL_SKIP_REASON)
    # The SDK: openmm.version.openmm_library_path is .../OpenMM.libs/lib, the headers are beside it.
    execute_process(
        COMMAND "${Python_EXECUTABLE}" -c "import openmm.version as v; print(v.openmm_library_path)"
        OUTPUT_VARIABLE OPENMM_LIBRARY_DIR RESULT_VARIABLE openmm_rc
        OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_VARIABLE openmm_error)
    if(NOT openmm_rc EQUAL 0 OR NOT OPENMM_LIBRARY_DIR)
        string(REGEX REPLACE "\n" " " openmm_error "${openmm_error}")
        set(SHELL_SKIP_REASON "the openmm package could not be imported when the package was built (${openmm_error})")
    else()
        get_filename_component(OPENMM_DIR "${OPENMM_LIBRARY_DIR}" DIRECTORY)
        set(OPENMM_INCLUDE_DIR "${OPENMM_DIR}/include")
        if(NOT EXISTS "${OPENMM_INCLUDE_DIR}/openmm/Force.h" OR NOT EXISTS "${OPENMM_INCLUDE_DIR}/openmm/cpu/CpuPlatform.h"
           OR NOT EXISTS "${OPENMM_LIBRARY_DIR}/libOpenMM.so" OR NOT EXISTS "${OPENMM_LIBRARY_DIR}/plugins/libOpenMMCPU.so")
            set(SHELL_SKIP_REASON "the OpenMM SDK (headers and libraries) was not found beside ${OPENMM_LIBRARY_DIR} when the package was built")
        endif()
    endif()
endif()

# The plugin's C++ tests (CTest; plugin/platforms/*/tests, plugin/serialization/tests): off in `pip install`,
# on in the test build of .ci/run (cmake -DOPENMM_SHELL_BUILD_TESTS=ON, then ctest).
option(OPENMM_SHELL_BUILD_TESTS "Build the native plugin's C++ tests" OFF)
if(NOT SHELL_SKIP_REASON)
    message(STATUS "openmm-shell: building the native plugin against the OpenMM SDK in ${OPENMM_DIR}")
    if(OPENMM_SHELL_BUILD_TESTS)
        enable_testing()
    endif()
    add_subdirectory(plugin)
endif()

if(SHELL_SKIP_REASON)
    message(WARNING "openmm-shell: the native OpenMM plugin is NOT built: ${SHELL_SKIP_REASON}. "
                    "The pure-Python package is installed; openmm_shell.native.AVAILABLE will be False.")
    set(SHELL_BUILD_STATUS "unavailable: ${SHELL_SKIP_REASON}")
else()
    set(SHELL_BUILD_STATUS "built: ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}, OpenMM SDK ${OPENMM_DIR}")
endif()
file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/BUILD_STATUS" "${SHELL_BUILD_STATUS}\n")
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/BUILD_STATUS" DESTINATION "${SHELL_NATIVE_INSTALL_DIR}")
