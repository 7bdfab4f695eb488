/**
 * The hydrostatic pressure of ShellForce (Eq. 1, energy -3pV) with the area feedback of Eqs. 12-13,
 * in three passes over the triangles, which are grouped by shell.  triangles[t] = (a, b, c, shell),
 * with the outward area vector a_t n_t = (r_b - r_a) x (r_c - r_a) / 2.
 *
 *   1. computeShellBlockSums: one work group per block of triangles (a block lies in one shell):
 *      blockSums[block] = (sum a_t, sum (r_a - r_origin) . a_t n_t), the block's area and 3V, summed
 *      in a fixed order (a tree in local memory), so that every run gives the same bits;
 *   2. computeShellPressures: one work group per shell: its area A and 3V from its blocks, its
 *      pressure p (p0 at gain 0, else p0 (1 + gain (A - A0)/(Amax - A0)): the feedback law as the host
 *      kernels' ShellLaws.h writes it), the energy -p 3V;
 *   3. applyShellPressure: one thread per triangle: the force p a_t n_t on each of its three vertices.
 *
 * Work groups in passes 1 and 2 have SHELL_GROUP_SIZE threads (a power of two).
 */

DEVICE real3 shellAreaVector(real4 a, real4 b, real4 c) {
    real3 ab = make_real3(b.x-a.x, b.y-a.y, b.z-a.z);
    real3 ac = make_real3(c.x-a.x, c.y-a.y, c.z-a.z);
    return make_real3((ab.y*ac.z-ab.z*ac.y)*((real) 0.5), (ab.z*ac.x-ab.x*ac.z)*((real) 0.5), (ab.x*ac.y-ab.y*ac.x)*((real) 0.5));
}

/**
 * Sum area[0 .. SHELL_GROUP_SIZE) and volume[...] into element 0, in a fixed order.
 */
DEVICE void shellGroupSum(LOCAL_ARG mixed* area, LOCAL_ARG mixed* volume) {
    for (int stride = SHELL_GROUP_SIZE/2; stride > 0; stride /= 2) {
        if (LOCAL_ID < stride) {
            area[LOCAL_ID] += area[LOCAL_ID+stride];
            volume[LOCAL_ID] += volume[LOCAL_ID+stride];
        }
        SYNC_THREADS;
    }
}

KERNEL void computeShellBlockSums(int numBlocks, GLOBAL const real4* RESTRICT posq, GLOBAL const int4* RESTRICT triangles,
        GLOBAL const int2* RESTRICT blockTriangles, GLOBAL const int* RESTRICT shellOrigin, GLOBAL mixed2* RESTRICT blockSums) {
    LOCAL mixed area[SHELL_GROUP_SIZE];
    LOCAL mixed volume[SHELL_GROUP_SIZE];
    for (int block = GROUP_ID; block < numBlocks; block += NUM_GROUPS) {
        const int2 range = blockTriangles[block];
        const real4 origin = posq[shellOrigin[triangles[range.x].w]];
        mixed blockArea = 0, blockVolume = 0;
        for (int t = range.x+LOCAL_ID; t < range.y; t += LOCAL_SIZE) {
            const int4 triangle = triangles[t];
            const real4 a = posq[triangle.x];
            const real3 an = shellAreaVector(a, posq[triangle.y], posq[triangle.z]);
            blockArea += SQRT(an.x*an.x+an.y*an.y+an.z*an.z);
            blockVolume += (a.x-origin.x)*an.x+(a.y-origin.y)*an.y+(a.z-origin.z)*an.z;
        }
        area[LOCAL_ID] = blockArea;
        volume[LOCAL_ID] = blockVolume;
        SYNC_THREADS;
        shellGroupSum(area, volume);
        if (LOCAL_ID == 0)
            blockSums[block] = make_mixed2(area[0], volume[0]);
        SYNC_THREADS;
    }
}

KERNEL void computeShellPressures(int numShells, GLOBAL const int* RESTRICT shellBlockStart, GLOBAL const mixed2* RESTRICT blockSums,
        GLOBAL const mixed4* RESTRICT shellFeedback, GLOBAL mixed* RESTRICT shellArea,
        GLOBAL mixed* RESTRICT shellPressureUsed, GLOBAL mixed* RESTRICT energyBuffer) {
    LOCAL mixed area[SHELL_GROUP_SIZE];
    LOCAL mixed volume[SHELL_GROUP_SIZE];
    mixed energy = 0;
    for (int shell = GROUP_ID; shell < numShells; shell += NUM_GROUPS) {
        mixed shellSumArea = 0, shellSumVolume = 0;
        for (int block = shellBlockStart[shell]+LOCAL_ID; block < shellBlockStart[shell+1]; block += LOCAL_SIZE) {
            mixed2 sums = blockSums[block];
            shellSumArea += sums.x;
            shellSumVolume += sums.y;
        }
        area[LOCAL_ID] = shellSumArea;
        volume[LOCAL_ID] = shellSumVolume;
        SYNC_THREADS;
        shellGroupSum(area, volume);
        if (LOCAL_ID == 0) {
            const mixed4 feedback = shellFeedback[shell]; // (gain, p0, A0, Amax)
            mixed p = feedback.y;
            if (feedback.x != 0)
                p = feedback.y*(1+feedback.x*(area[0]-feedback.z)/(feedback.w-feedback.z));
            shellArea[shell] = area[0];
            shellPressureUsed[shell] = p;
            energy -= p*volume[0];
        }
        SYNC_THREADS;
    }
    energyBuffer[GLOBAL_ID] += energy;
}

KERNEL void applyShellPressure(int numTriangles, GLOBAL const real4* RESTRICT posq, GLOBAL const int4* RESTRICT triangles,
        GLOBAL const mixed* RESTRICT shellPressureUsed, GLOBAL mm_ulong* RESTRICT forceBuffer) {
    for (int t = GLOBAL_ID; t < numTriangles; t += GLOBAL_SIZE) {
        const int4 triangle = triangles[t];
        const real p = (real) shellPressureUsed[triangle.w];
        if (p == 0)
            continue;
        const real3 an = shellAreaVector(posq[triangle.x], posq[triangle.y], posq[triangle.z]);
        const mm_ulong fx = (mm_ulong) realToFixedPoint(an.x*p);
        const mm_ulong fy = (mm_ulong) realToFixedPoint(an.y*p);
        const mm_ulong fz = (mm_ulong) realToFixedPoint(an.z*p);
        ATOMIC_ADD(&forceBuffer[triangle.x], fx);
        ATOMIC_ADD(&forceBuffer[triangle.x+PADDED_NUM_ATOMS], fy);
        ATOMIC_ADD(&forceBuffer[triangle.x+2*PADDED_NUM_ATOMS], fz);
        ATOMIC_ADD(&forceBuffer[triangle.y], fx);
        ATOMIC_ADD(&forceBuffer[triangle.y+PADDED_NUM_ATOMS], fy);
        ATOMIC_ADD(&forceBuffer[triangle.y+2*PADDED_NUM_ATOMS], fz);
        ATOMIC_ADD(&forceBuffer[triangle.z], fx);
        ATOMIC_ADD(&forceBuffer[triangle.z+PADDED_NUM_ATOMS], fy);
        ATOMIC_ADD(&forceBuffer[triangle.z+2*PADDED_NUM_ATOMS], fz);
    }
}
