# The OpenMMShell plugin: four libraries and a SWIG module, laid out like openmmexampleplugin.
#   libOpenMMShell.so           API (ShellForce, FrictionLeapfrogIntegrator, kernel interfaces) + serialization proxies
#   libOpenMMShellReference.so  Reference kernels (also used by the CPU platform where it has none of its own)
#   libOpenMMShellCPU.so        CPU ShellForce kernel (vectorised over replica shells, threads over blocks of shells)
#   libOpenMMShellOpenCL.so     OpenCL kernels (platforms/common, written once against OpenMM's common compute API),
#                               where the wheel has its OpenCL platform and the OpenCL headers are installed
#   libOpenMMShellCUDA.so       the same kernels on the CUDA platform, where OpenMM's CUDA platform (openmm-cuda-12/-13
#                               in the build environment) and a CUDA toolkit are found
#   libOpenMMShellYardstick.so  the benchmark's compiled scalar loop (no OpenMM)
#   _shellplugin*.so + shellplugin.py   Python bindings
# Everything is installed into openmm_shell/native with RUNPATH $ORIGIN and the openmm wheel's libraries
# (site-packages/openmm_shell/native -> site-packages/OpenMM.libs/lib).

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra)
add_link_options("LINKER:--enable-new-dtags")
set(CMAKE_INSTALL_RPATH "\$ORIGIN;\$ORIGIN/../../OpenMM.libs/lib;\$ORIGIN/../../OpenMM.libs/lib/plugins")

# The OpenMM SDK from the wheel, as imported targets.  Its headers are SYSTEM headers (their
# warnings are not ours); the CPU platform's headers include their neighbours without a path.
add_library(OpenMM::OpenMM SHARED IMPORTED)
set_target_properties(OpenMM::OpenMM PROPERTIES
    IMPORTED_LOCATION "${OPENMM_LIBRARY_DIR}/libOpenMM.so"
    INTERFACE_INCLUDE_DIRECTORIES "${OPENMM_INCLUDE_DIR}"
    INTERFACE_SYSTEM_INCLUDE_DIRECTORIES "${OPENMM_INCLUDE_DIR}")
add_library(OpenMM::CPU SHARED IMPORTED)
set_target_properties(OpenMM::CPU PROPERTIES
    IMPORTED_LOCATION "${OPENMM_LIBRARY_DIR}/plugins/libOpenMMCPU.so"
    INTERFACE_INCLUDE_DIRECTORIES "${OPENMM_INCLUDE_DIR}/openmm/cpu;${OPENMM_INCLUDE_DIR}/openmm/reference"
    INTERFACE_SYSTEM_INCLUDE_DIRECTORIES "${OPENMM_INCLUDE_DIR}/openmm/cpu;${OPENMM_INCLUDE_DIR}/openmm/reference")

# API library (with the serialization proxies, which register themselves when it is loaded).
file(GLOB SHELL_API_SOURCES CONFIGURE_DEPENDS openmmapi/src/*.cpp serialization/src/*.cpp)
add_library(OpenMMShell SHARED ${SHELL_API_SOURCES})
target_include_directories(OpenMMShell PUBLIC
    "${CMAKE_CURRENT_SOURCE_DIR}/openmmapi/include"
    "${CMAKE_CURRENT_SOURCE_DIR}/serialization/include")
target_compile_definitions(OpenMMShell PRIVATE OPENMM_SHELL_BUILDING_SHARED_LIBRARY)
target_link_libraries(OpenMMShell PUBLIC OpenMM::OpenMM)

# Reference kernels.
file(GLOB SHELL_REFERENCE_SOURCES CONFIGURE_DEPENDS platforms/reference/src/*.cpp)
add_library(OpenMMShellReference SHARED ${SHELL_REFERENCE_SOURCES})
target_include_directories(OpenMMShellReference PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/platforms/reference/include")
target_link_libraries(OpenMMShellReference PUBLIC OpenMMShell)

# CPU kernel.
file(GLOB SHELL_CPU_SOURCES CONFIGURE_DEPENDS platforms/cpu/src/*.cpp)
add_library(OpenMMShellCPU SHARED ${SHELL_CPU_SOURCES})
target_include_directories(OpenMMShellCPU PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/platforms/cpu/include")
target_link_libraries(OpenMMShellCPU PRIVATE OpenMMShellReference OpenMM::CPU)
# The lane loops of CpuShellBatch: vectorised (OpenMP SIMD pragmas only, no OpenMP runtime; sqrt without
# errno, selects without traps), and never contracted into fused multiply-adds, so that each lane rounds as the Reference kernel does.
target_compile_options(OpenMMShellCPU PRIVATE -fopenmp-simd -fno-math-errno -fno-trapping-math -ffp-contract=off)

# The benchmark's yardstick: the model as a plain compiled scalar loop outside OpenMM (C interface, ctypes),
# built with the same flags as the Reference kernels.
add_library(OpenMMShellYardstick SHARED benchmarks/ShellYardstick.cpp)

install(TARGETS OpenMMShell OpenMMShellReference OpenMMShellCPU OpenMMShellYardstick
    LIBRARY DESTINATION "${SHELL_NATIVE_INSTALL_DIR}"
    RUNTIME DESTINATION "${SHELL_NATIVE_INSTALL_DIR}")

# GPU kernels: platforms/common (the kernels, once) built into one library per GPU platform found.  Each is
# optional: where it is not built, GPU_STATUS says why and the package runs without it.
set(SHELL_KERNEL_SOURCES_DIR "${CMAKE_CURRENT_BINARY_DIR}/common")
file(GLOB SHELL_COMMON_KERNELS CONFIGURE_DEPENDS platforms/common/src/kernels/*.cc)
file(MAKE_DIRECTORY "${SHELL_KERNEL_SOURCES_DIR}")
add_custom_command(
    OUTPUT "${SHELL_KERNEL_SOURCES_DIR}/ShellCommonKernelSources.cpp" "${SHELL_KERNEL_SOURCES_DIR}/ShellCommonKernelSources.h"
    COMMAND "${CMAKE_COMMAND}" "-DKERNEL_DIR=${CMAKE_CURRENT_SOURCE_DIR}/platforms/common/src/kernels"
        "-DOUTPUT_DIR=${SHELL_KERNEL_SOURCES_DIR}" -P "${CMAKE_CURRENT_SOURCE_DIR}/platforms/common/EncodeKernelSources.cmake"
    DEPENDS ${SHELL_COMMON_KERNELS} platforms/common/EncodeKernelSources.cmake
    COMMENT "Encoding the GPU kernel sources")
file(GLOB SHELL_COMMON_SOURCES CONFIGURE_DEPENDS platforms/common/src/*.cpp)

# add_shell_gpu_library(<OpenCL|CUDA> <platforms/ subfolder> <OpenMM's platform library> <more link libraries...>)
function(add_shell_gpu_library name folder openmm_library)
    file(GLOB sources CONFIGURE_DEPENDS platforms/${folder}/src/*.cpp)
    add_library(OpenMMShell${name} SHARED ${sources} ${SHELL_COMMON_SOURCES} "${SHELL_KERNEL_SOURCES_DIR}/ShellCommonKernelSources.cpp")
    target_include_directories(OpenMMShell${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/platforms/common/include"
        "${SHELL_KERNEL_SOURCES_DIR}")
    add_library(OpenMM::${name} SHARED IMPORTED)
    set_target_properties(OpenMM::${name} PROPERTIES IMPORTED_LOCATION "${openmm_library}")
    target_link_libraries(OpenMMShell${name} PRIVATE OpenMMShell OpenMM::${name} ${ARGN})
    install(TARGETS OpenMMShell${name} LIBRARY DESTINATION "${SHELL_NATIVE_INSTALL_DIR}")
endfunction()

set(SHELL_OPENCL_STATUS "not built: the openmm wheel has no OpenCL platform")
if(EXISTS "${OPENMM_LIBRARY_DIR}/plugins/libOpenMMOpenCL.so" AND EXISTS "${OPENMM_INCLUDE_DIR}/openmm/opencl/OpenCLContext.h")
    find_package(OpenCL QUIET)
    if(OpenCL_FOUND)
        add_shell_gpu_library(OpenCL opencl "${OPENMM_LIBRARY_DIR}/plugins/libOpenMMOpenCL.so" OpenCL::OpenCL)
        set(SHELL_OPENCL_STATUS "built")
    else()
        set(SHELL_OPENCL_STATUS "not built: no OpenCL headers and library were found (Debian: opencl-headers ocl-icd-opencl-dev)")
    endif()
endif()

set(SHELL_CUDA_STATUS "not built: OpenMM's CUDA platform is not installed in the build environment (openmm-cuda-12 or -13, with pip install --no-build-isolation)")
if(EXISTS "${OPENMM_LIBRARY_DIR}/plugins/libOpenMMCUDA.so" AND EXISTS "${OPENMM_INCLUDE_DIR}/openmm/cuda/CudaContext.h")
    find_package(CUDAToolkit QUIET)
    if(CUDAToolkit_FOUND)
        # The CUDA headers only: the driver (libcuda.so.1) comes with the GPU and is loaded by OpenMM's CUDA platform.
        add_shell_gpu_library(CUDA cuda "${OPENMM_LIBRARY_DIR}/plugins/libOpenMMCUDA.so")
        target_include_directories(OpenMMShellCUDA SYSTEM PRIVATE ${CUDAToolkit_INCLUDE_DIRS})
        set(SHELL_CUDA_STATUS "built (CUDA toolkit ${CUDAToolkit_VERSION})")
    else()
        set(SHELL_CUDA_STATUS "not built: no CUDA toolkit was found")
    endif()
endif()
message(STATUS "openmm-shell: OpenCL kernels ${SHELL_OPENCL_STATUS}; CUDA kernels ${SHELL_CUDA_STATUS}")
file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/GPU_STATUS" "OpenCL: ${SHELL_OPENCL_STATUS}\nCUDA: ${SHELL_CUDA_STATUS}\n")
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/GPU_STATUS" DESTINATION "${SHELL_NATIVE_INSTALL_DIR}")

# Python bindings.  The openmm wheel's wrapper was made by SWIG 4.5 (runtime version 5); a module made by
# an older SWIG compiles but cannot pass its objects to openmm (System.addForce raises TypeError).
find_program(SWIG_EXECUTABLE NAMES swig swig4.0)
set(SWIG_VERSION "")
if(SWIG_EXECUTABLE)
    execute_process(COMMAND "${SWIG_EXECUTABLE}" -version OUTPUT_VARIABLE swig_version_text ERROR_QUIET)
    string(REGEX MATCH "SWIG Version ([0-9]+\\.[0-9]+\\.[0-9]+)" _ "${swig_version_text}")
    set(SWIG_VERSION "${CMAKE_MATCH_1}")
endif()
if(NOT SWIG_EXECUTABLE)
    set(SHELL_SKIP_REASON "SWIG was not found when the package was built (pip install swig==4.5.0)" PARENT_SCOPE)
elseif(SWIG_VERSION VERSION_LESS 4.4)
    set(SHELL_SKIP_REASON "SWIG ${SWIG_VERSION} at ${SWIG_EXECUTABLE} is too old for the openmm wheel's bindings (use swig==4.5.0 from PyPI)" PARENT_SCOPE)
else()
    set(SHELL_SWIG_OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/shellpluginPYTHON_wrap.cxx")
    file(GLOB SHELL_API_HEADERS openmmapi/include/*.h openmmapi/include/internal/*.h)
    add_custom_command(
        OUTPUT "${SHELL_SWIG_OUTPUT}" "${CMAKE_CURRENT_BINARY_DIR}/shellplugin.py"
        COMMAND "${SWIG_EXECUTABLE}" -python -c++ -doxygen -w314,325,453
            "-I${OPENMM_INCLUDE_DIR}" "-I${CMAKE_CURRENT_SOURCE_DIR}/openmmapi/include"
            -outdir "${CMAKE_CURRENT_BINARY_DIR}" -o "${SHELL_SWIG_OUTPUT}"
            "${CMAKE_CURRENT_SOURCE_DIR}/python/shellplugin.i"
        DEPENDS python/shellplugin.i ${SHELL_API_HEADERS}
        COMMENT "SWIG ${SWIG_VERSION}: shellplugin.i"
        VERBATIM)
    Python_add_library(_shellplugin MODULE WITH_SOABI "${SHELL_SWIG_OUTPUT}")
    target_link_libraries(_shellplugin PRIVATE OpenMMShell)
    install(TARGETS _shellplugin LIBRARY DESTINATION "${SHELL_NATIVE_INSTALL_DIR}")
    install(FILES "${CMAKE_CURRENT_BINARY_DIR}/shellplugin.py" DESTINATION "${SHELL_NATIVE_INSTALL_DIR}")
endif()

# C++ tests, in the layout of openmmexampleplugin: each platforms/<name>/tests/Test*.cpp and serialization/tests/Test*.cpp
# is a program run by CTest.  The platform tests share their cases (tests/ShellTestCases.h) and load OpenMM's platforms
# and the plugin's kernel libraries from the build tree; a test exits 77 (skipped) where its platform has no device.
if(OPENMM_SHELL_BUILD_TESTS)
    set(SHELL_TEST_SOURCES_reference platforms/reference/tests)
    set(SHELL_TEST_SOURCES_cpu platforms/cpu/tests)
    set(SHELL_TEST_SOURCES_serialization serialization/tests)
    set(shell_test_groups reference cpu serialization)
    if(TARGET OpenMMShellOpenCL)
        set(SHELL_TEST_SOURCES_opencl platforms/opencl/tests)
        list(APPEND shell_test_groups opencl)
    endif()
    foreach(group ${shell_test_groups})
        file(GLOB sources CONFIGURE_DEPENDS ${SHELL_TEST_SOURCES_${group}}/Test*.cpp)
        foreach(source ${sources})
            get_filename_component(name "${source}" NAME_WE)
            add_executable(${name} "${source}")
            target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/tests")
            target_link_libraries(${name} PRIVATE OpenMMShell)
            target_compile_definitions(${name} PRIVATE "OPENMM_PLUGIN_DIR=\"${OPENMM_LIBRARY_DIR}/plugins\""
                "SHELL_REFERENCE_LIBRARY=\"$<TARGET_FILE:OpenMMShellReference>\""
                "SHELL_CPU_LIBRARY=\"$<TARGET_FILE:OpenMMShellCPU>\""
                "$<$<TARGET_EXISTS:OpenMMShellOpenCL>:SHELL_OPENCL_LIBRARY=\"$<TARGET_FILE:OpenMMShellOpenCL>\">")
            add_dependencies(${name} OpenMMShellReference OpenMMShellCPU)
            if(group STREQUAL "opencl")
                add_dependencies(${name} OpenMMShellOpenCL)
            endif()
            add_test(NAME ${name} COMMAND ${name})
            set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77)
        endforeach()
    endforeach()
endif()
