#ifndef OPENMM_SHELL_CPUSHELLTARGETCLONES_H_
#define OPENMM_SHELL_CPUSHELLTARGETCLONES_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

/**
 * SHELL_TARGET_CLONES before a function compiles it once per instruction set (AVX-512, AVX2 and the
 * baseline); the loader picks the widest the processor has (GCC's target_clones, through ifunc).
 * Elsewhere it expands to nothing and the baseline is compiled.
 */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define SHELL_TARGET_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define SHELL_TARGET_CLONES
#endif

#endif /*OPENMM_SHELL_CPUSHELLTARGETCLONES_H_*/
