/**
 * The thermal noise generator of ShellNoise.h (SplitMix64 words, Box-Muller), for particle
 * ``atom`` in the step of ``stepKey``: three standard normal deviates.
 */
DEVICE mm_ulong shellNoiseMix(mm_ulong z) {
    z = (z^(z >> 30))*0xbf58476d1ce4e5b9UL;
    z = (z^(z >> 27))*0x94d049bb133111ebUL;
    return z^(z >> 31);
}

DEVICE mixed3 shellNoiseNormals(mm_ulong stepKey, int atom) {
    const mixed twoPi = (mixed) 6.283185307179586476925286766559;
    const mixed scale = 1/(mixed) 4294967296.0;
    mixed normals[3];
    for (int word = 0; word < 2; word++) {
        const mm_ulong bits = shellNoiseMix(stepKey+((mm_ulong) (2*atom+word+1))*0x9e3779b97f4a7c15UL);
        const mixed u1 = ((mixed) (bits >> 32)+(mixed) 0.5)*scale;
        const mixed u2 = ((mixed) (bits & 0xffffffffUL)+(mixed) 0.5)*scale;
        const mixed radius = sqrt(-2*log(u1));
        normals[2*word] = radius*cos(twoPi*u2);
        if (word == 0)
            normals[1] = radius*sin(twoPi*u2);
    }
    return make_mixed3(normals[0], normals[1], normals[2]);
}

/**
 * One step of the friction leapfrog, Eqs. 5-6 (supplement, "Integration algorithm"):
 *   v((n+1/2) dt) = exp(-zeta dt/m) v((n-1/2) dt) + exp(-zeta dt/(2m)) dt F(x(n dt))/m,
 *   x((n+1) dt) = x(n dt) + dt v((n+1/2) dt).
 * scales[i] = (exp(-zeta dt/m_i), exp(-zeta dt/(2 m_i)) dt/m_i), computed on the host in double
 * precision; force is OpenMM's 64-bit fixed-point force buffer.  With mixed precision the position
 * is posq + posqCorrection, updated in double precision.  With thermal != 0 the exact
 * Ornstein-Uhlenbeck noise noiseScales[i] xi is added to the velocity after the kick, xi drawn
 * for the particle's original index atomIndex[i] in the step of stepKey.
 */
KERNEL void integrateFrictionLeapfrog(int numAtoms, mixed dt, GLOBAL real4* RESTRICT posq, GLOBAL mixed4* RESTRICT velm,
        GLOBAL const mm_long* RESTRICT force, GLOBAL const mixed2* RESTRICT scales,
        GLOBAL const int* RESTRICT atomIndex, GLOBAL const mixed* RESTRICT noiseScales, mm_ulong stepKey, int thermal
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
            const mixed3 noise = shellNoiseNormals(stepKey, atomIndex[index]);
            const mixed noiseScale = noiseScales[index];
            velocity.x += noise.x*noiseScale;
            velocity.y += noise.y*noiseScale;
            velocity.z += noise.z*noiseScale;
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
