/**
 * The thermal noise generator of ShellNoise.h (SplitMix64 words, Doornik's ziggurat with the
 * tables zigX (129) and zigRatio (128)): the standard normal deviate number ``index`` of the step
 * of ``stepKey``.
 */
DEVICE mm_ulong shellNoiseMix(mm_ulong z) {
    z = (z^(z >> 30))*0xbf58476d1ce4e5b9UL;
    z = (z^(z >> 27))*0x94d049bb133111ebUL;
    return z^(z >> 31);
}

DEVICE mixed shellNoiseUniform(mm_ulong word) {
    return ((mixed) (word >> 11)+(mixed) 0.5)*(mixed) 1.1102230246251565404236316680908203125e-16;
}

DEVICE mixed shellNoiseNormal(mm_ulong stepKey, mm_ulong index, GLOBAL const mixed* RESTRICT zigX,
        GLOBAL const mixed* RESTRICT zigRatio) {
    const mm_ulong golden = 0x9e3779b97f4a7c15UL;
    const mixed tailStart = (mixed) 3.442619855899;
    const mm_ulong first = shellNoiseMix(stepKey+(index+1)*golden);
    mm_ulong word = first, next = 1;
    while (true) {
        const mixed u = 2*shellNoiseUniform(word)-1;
        const int layer = (int) (word & 0x7f);
        if (fabs(u) < zigRatio[layer])
            return u*zigX[layer];
        if (layer == 0) {
            while (true) {
                const mixed x = log(shellNoiseUniform(shellNoiseMix(first+(next++)*golden)))/tailStart;
                const mixed y = log(shellNoiseUniform(shellNoiseMix(first+(next++)*golden)));
                if (-2*y >= x*x)
                    return (u < 0 ? x-tailStart : tailStart-x);
            }
        }
        const mixed x = u*zigX[layer];
        const mixed f0 = exp((mixed) -0.5*(zigX[layer]*zigX[layer]-x*x));
        const mixed f1 = exp((mixed) -0.5*(zigX[layer+1]*zigX[layer+1]-x*x));
        if (f1+shellNoiseUniform(shellNoiseMix(first+(next++)*golden))*(f0-f1) < 1)
            return x;
        word = shellNoiseMix(first+(next++)*golden);
    }
}

/**
 * One step of the friction leapfrog, Eqs. 5-6 (supplement, "Integration algorithm"):
 *   v((n+1/2) dt) = exp(-zeta dt/m) v((n-1/2) dt) + exp(-zeta dt/(2m)) dt F(x(n dt))/m,
 *   x((n+1) dt) = x(n dt) + dt v((n+1/2) dt).
 * scales[i] = (exp(-zeta dt/m_i), exp(-zeta dt/(2 m_i)) dt/m_i), computed on the host in double
 * precision (internal/ShellLeapfrog.h); force is OpenMM's 64-bit fixed-point force buffer.  With mixed precision the position
 * is posq + posqCorrection, updated in double precision.  With thermal != 0 the exact
 * Ornstein-Uhlenbeck noise noiseScales[i] xi is added to the velocity after the kick, xi drawn
 * for the particle's original index atomIndex[i] in the step of stepKey.
 */
KERNEL void integrateFrictionLeapfrog(int numAtoms, mixed dt, GLOBAL real4* RESTRICT posq, GLOBAL mixed4* RESTRICT velm,
        GLOBAL const mm_long* RESTRICT force, GLOBAL const mixed2* RESTRICT scales,
        GLOBAL const int* RESTRICT atomIndex, GLOBAL const mixed* RESTRICT noiseScales, mm_ulong stepKey, int thermal,
        GLOBAL const mixed* RESTRICT zigX, GLOBAL const mixed* RESTRICT zigRatio
#ifdef USE_MIXED_PRECISION
        , GLOBAL real4* RESTRICT posqCorrection
#endif
        ) {
    const mixed fixedPointScale = 1/(mixed) 0x100000000;
    for (int index = GLOBAL_ID; index < numAtoms; index += GLOBAL_SIZE) {
        mixed4 velocity = velm[index];
        if (velocity.w == 0)
            continue;
        const mixed2 scale = scales[index];
        velocity.x = velocity.x*scale.x+(force[index]*fixedPointScale)*scale.y;
        velocity.y = velocity.y*scale.x+(force[index+PADDED_NUM_ATOMS]*fixedPointScale)*scale.y;
        velocity.z = velocity.z*scale.x+(force[index+2*PADDED_NUM_ATOMS]*fixedPointScale)*scale.y;
        if (thermal) {
            const mm_ulong first = 3*(mm_ulong) atomIndex[index];
            const mixed noiseScale = noiseScales[index];
            velocity.x += shellNoiseNormal(stepKey, first, zigX, zigRatio)*noiseScale;
            velocity.y += shellNoiseNormal(stepKey, first+1, zigX, zigRatio)*noiseScale;
            velocity.z += shellNoiseNormal(stepKey, first+2, zigX, zigRatio)*noiseScale;
        }
#ifdef USE_MIXED_PRECISION
        const real4 pos1 = posq[index];
        const real4 pos2 = posqCorrection[index];
        mixed4 pos = make_mixed4(pos1.x+(mixed) pos2.x, pos1.y+(mixed) pos2.y, pos1.z+(mixed) pos2.z, pos1.w);
#else
        real4 pos = posq[index];
#endif
        pos.x += velocity.x*dt;
        pos.y += velocity.y*dt;
        pos.z += velocity.z*dt;
#ifdef USE_MIXED_PRECISION
        posq[index] = make_real4((real) pos.x, (real) pos.y, (real) pos.z, (real) pos.w);
        posqCorrection[index] = make_real4(pos.x-(real) pos.x, pos.y-(real) pos.y, pos.z-(real) pos.z, 0);
#else
        posq[index] = pos;
#endif
        velm[index] = velocity;
    }
}
