/**
 * One step of the friction leapfrog, Eqs. 5-6 (supplement, "Integration algorithm"):
 *   v((n+1/2) dt) = exp(-zeta dt/m) v((n-1/2) dt) + exp(-zeta dt/(2m)) dt F(x(n dt))/m,
 *   x((n+1) dt) = x(n dt) + dt v((n+1/2) dt).
 * scales[i] = (exp(-zeta dt/m_i), exp(-zeta dt/(2 m_i)) dt/m_i), computed on the host in double
 * precision; force is OpenMM's 64-bit fixed-point force buffer.  With mixed precision the position
 * is posq + posqCorrection, updated in double precision.
 */
KERNEL void integrateFrictionLeapfrog(int numAtoms, mixed dt, GLOBAL real4* RESTRICT posq, GLOBAL mixed4* RESTRICT velm,
        GLOBAL const mm_long* RESTRICT force, GLOBAL const mixed2* RESTRICT scales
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
