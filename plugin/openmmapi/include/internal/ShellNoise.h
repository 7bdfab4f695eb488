#ifndef OPENMM_SHELL_NOISE_H_
#define OPENMM_SHELL_NOISE_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "internal/windowsExportShell.h"
#include <cmath>
#include <cstdint>

namespace OpenMMShell {

/**
 * The thermal noise of the friction leapfrog: a counter-based generator, so that the normal
 * deviates of a step depend only on (seed, step count, particle, coordinate), not on the order in
 * which they are drawn.  The step key is SplitMix64's finalizer applied to the seed and then to
 * the key xor the step count.  Deviate number j = 3 particle + coordinate starts from the word
 * w0 = SplitMix64 output number j+1 from the step key; the further words it may need are the
 * outputs w_n = mix(w0 + n golden) (n = 1, 2, ...).  Each word becomes a normal deviate by
 * Doornik's ziggurat (ZIGNOR, 128 layers: the low 7 bits pick the layer, the high 53 a uniform in
 * (-1, 1)), which needs no transcendental function in 98.8 % of the draws.
 * platforms/common/src/kernels/frictionLeapfrog.cc computes the same on GPUs.
 */
struct ShellZiggurat {
    static constexpr int Layers = 128;
    static constexpr double TailStart = 3.442619855899;
    double x[Layers+1];   // layer edges x_0 (V / f(R)) > x_1 = R > ... > x_128 = 0
    double ratio[Layers]; // x_{i+1} / x_i
};

/**
 * The ziggurat's tables (computed once).
 */
OPENMM_EXPORT_SHELL const ShellZiggurat& shellZiggurat();

inline uint64_t shellNoiseMix(uint64_t z) {
    z = (z^(z >> 30))*0xbf58476d1ce4e5b9ULL;
    z = (z^(z >> 27))*0x94d049bb133111ebULL;
    return z^(z >> 31);
}

/**
 * The key of one step's noise.
 */
inline uint64_t shellNoiseStepKey(long long seed, long long step) {
    return shellNoiseMix(shellNoiseMix((uint64_t) seed+0x9e3779b97f4a7c15ULL)^(uint64_t) step);
}

/**
 * A uniform deviate in (0, 1) from a word's high 53 bits.
 */
inline double shellNoiseUniform(uint64_t word) {
    return ((double) (int64_t) (word >> 11)+0.5)*0x1p-53; // below 2^53: a signed conversion is exact and fast
}

/**
 * The ziggurat's draw from its first word ``first`` when the word misses the rectangles (1.2 %
 * of the draws): the tail, a wedge, or further words w_n = mix(first + n golden).  Out of line, so
 * that the rectangles' test inlines small.
 */
OPENMM_EXPORT_SHELL double shellNoiseRejected(uint64_t first, const ShellZiggurat& zig);

/**
 * The standard normal deviate number ``index`` (3 particle + coordinate) of the step of ``stepKey``.
 */
inline double shellNoiseNormal(uint64_t stepKey, long long index, const ShellZiggurat& zig) {
    const uint64_t first = shellNoiseMix(stepKey+(uint64_t) (index+1)*0x9e3779b97f4a7c15ULL);
    const double u = 2*shellNoiseUniform(first)-1;
    const int layer = (int) (first & 0x7f);
    return (std::fabs(u) < zig.ratio[layer] ? u*zig.x[layer] : shellNoiseRejected(first, zig));
}

/**
 * The noise amplitude sqrt(kT/m (1 - exp(-2 zeta dt/m))) of a particle of mass m > 0.
 */
inline double shellNoiseScale(double temperature, double friction, double dt, double mass) {
    return std::sqrt(-temperature/mass*std::expm1(-2*friction*dt/mass));
}

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_NOISE_H_*/
