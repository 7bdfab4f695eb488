# Turns the GPU kernel sources platforms/common/src/kernels/*.cc into the C++ class
# OpenMMShell::ShellCommonKernelSources, one static string per file (its name without .cc), as raw
# string literals.  Run with cmake -P, given KERNEL_DIR and OUTPUT_DIR.
file(GLOB kernel_files "${KERNEL_DIR}/*.cc")
list(SORT kernel_files)
set(header "// Generated from platforms/common/src/kernels by EncodeKernelSources.cmake: do not edit.\n")
string(APPEND header "#ifndef OPENMM_SHELL_SHELLCOMMONKERNELSOURCES_H_\n#define OPENMM_SHELL_SHELLCOMMONKERNELSOURCES_H_\n")
string(APPEND header "#include <string>\nnamespace OpenMMShell {\nclass ShellCommonKernelSources {\npublic:\n")
set(source "// Generated from platforms/common/src/kernels by EncodeKernelSources.cmake: do not edit.\n")
string(APPEND source "#include \"ShellCommonKernelSources.h\"\nusing namespace OpenMMShell;\n")
foreach(file ${kernel_files})
    get_filename_component(name "${file}" NAME_WE)
    file(READ "${file}" content)
    string(APPEND header "    static const std::string ${name};\n")
    string(APPEND source "const std::string ShellCommonKernelSources::${name} = R\"SHELL_KERNEL(${content})SHELL_KERNEL\";\n")
endforeach()
string(APPEND header "};\n} // namespace OpenMMShell\n#endif\n")
file(WRITE "${OUTPUT_DIR}/ShellCommonKernelSources.h.tmp" "${header}")
file(WRITE "${OUTPUT_DIR}/ShellCommonKernelSources.cpp.tmp" "${source}")
# Rewrite only what changed, so that an unchanged kernel does not rebuild both GPU libraries.
foreach(ext h cpp)
    execute_process(COMMAND "${CMAKE_COMMAND}" -E copy_if_different
        "${OUTPUT_DIR}/ShellCommonKernelSources.${ext}.tmp" "${OUTPUT_DIR}/ShellCommonKernelSources.${ext}")
    file(REMOVE "${OUTPUT_DIR}/ShellCommonKernelSources.${ext}.tmp")
endforeach()
