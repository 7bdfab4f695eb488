#ifndef OPENMM_SHELL_NOISE_H_
#define OPENMM_SHELL_NOISE_H_

/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include <cmath>
#include <cstdint>

namespace OpenMMShell {

/**
 * The thermal noise of the friction leapfrog: a counter-based generator, so that the normal
 * deviates of a step depend only on (seed, step count, particle, coordinate), not on the order in
 * which they are drawn.  The step key is SplitMix64's finalizer applied to the seed and then to
 * the key xor the step count; particle i's two 64-bit words are SplitMix64's outputs number 2i and
 * 2i+1 from the step key.  Each word gives two uniforms in (0, 1) (its high and low 32 bits, plus
 * 1/2, over 2^32), and Box-Muller turns them into two normals: the first word gives x and y, the
 * second z.  platforms/common/src/kernels/frictionLeapfrog.cc computes the same on GPUs.
 */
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
 * The standard normal deviates (x, y, z) of particle ``particle`` in the step of ``stepKey``.
 */
inline void shellNoiseNormals(uint64_t stepKey, long long particle, double normals[3]) {
    const double twoPi = 6.283185307179586476925286766559;
    const double scale = 1.0/4294967296.0;
    for (int word = 0; word < 2; word++) {
        const uint64_t bits = shellNoiseMix(stepKey+(uint64_t) (2*particle+word+1)*0x9e3779b97f4a7c15ULL);
        const double u1 = ((double) (bits >> 32)+0.5)*scale;
        const double u2 = ((double) (bits & 0xffffffffULL)+0.5)*scale;
        const double radius = std::sqrt(-2.0*std::log(u1));
        normals[2*word] = radius*std::cos(twoPi*u2);
        if (word == 0)
            normals[1] = radius*std::sin(twoPi*u2);
    }
}

/**
 * The noise amplitude sqrt(kT/m (1 - exp(-2 zeta dt/m))) of a particle of mass m > 0.
 */
inline double shellNoiseScale(double temperature, double friction, double dt, double mass) {
    return std::sqrt(-temperature/mass*std::expm1(-2*friction*dt/mass));
}

} // namespace OpenMMShell

#endif /*OPENMM_SHELL_NOISE_H_*/
