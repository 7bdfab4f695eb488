/**
 * The springs of ShellForce, one thread per spring: the cubic law of Eq. 8,
 * U = K l^2 (r/l - 1)^4 / 4, or the Hookean Eq. 3, U = K (r - l)^2 / 2 (the laws as the host kernels'
 * ShellLaws.h writes them).
 *
 * Excitation windows: the windows of spring s are windowOn/windowOff[windowStart[s] .. windowStart[s+1]),
 * sorted by onStep (as ShellLayout prepares them); inside one (onStep <= step < offStep) the spring has stiffness excitedStiffness
 * and rest length l*excitedLengthFactor.  windowCursor[s] is the first window of s with offStep > the
 * step of the last evaluation; it moves forward with the step, and is found again by bisection when
 * searchWindows is set (new windows, or the step went back).  Forces go into OpenMM's 64-bit
 * fixed-point force buffer; the energy into energyBuffer[GLOBAL_ID].
 */
KERNEL void computeShellSprings(int numSprings, GLOBAL const real4* RESTRICT posq, GLOBAL mm_ulong* RESTRICT forceBuffer,
        GLOBAL mixed* RESTRICT energyBuffer, GLOBAL const int2* RESTRICT springParticles,
        GLOBAL const real2* RESTRICT springParameters, GLOBAL const int* RESTRICT windowStart,
        GLOBAL const mm_long* RESTRICT windowOn, GLOBAL const mm_long* RESTRICT windowOff, GLOBAL int* RESTRICT windowCursor,
        mm_long step, int searchWindows, int cubic, real excitedStiffness, real excitedLengthFactor) {
    mixed energy = 0;
    for (int spring = GLOBAL_ID; spring < numSprings; spring += GLOBAL_SIZE) {
        real2 parameters = springParameters[spring];
        real stiffness = parameters.x;
        real restLength = parameters.y;
        const int begin = windowStart[spring];
        const int end = windowStart[spring+1];
        if (begin < end) {
            int cursor;
            if (searchWindows) {
                int low = begin, high = end;
                while (low < high) {
                    int middle = (low+high)/2;
                    if (windowOff[middle] <= step)
                        low = middle+1;
                    else
                        high = middle;
                }
                cursor = low;
            }
            else {
                cursor = windowCursor[spring];
                while (cursor < end && windowOff[cursor] <= step)
                    cursor++;
            }
            windowCursor[spring] = cursor;
            if (cursor < end && windowOn[cursor] <= step) {
                stiffness = excitedStiffness;
                restLength *= excitedLengthFactor;
            }
        }
        int2 particles = springParticles[spring];
        real4 pos1 = posq[particles.x];
        real4 pos2 = posq[particles.y];
        real3 delta = make_real3(pos1.x-pos2.x, pos1.y-pos2.y, pos1.z-pos2.z);
        real r = SQRT(delta.x*delta.x+delta.y*delta.y+delta.z*delta.z);
        real dEdR;
        if (cubic) {
            real x = r/restLength-1;
            real x3 = x*x*x;
            energy += ((real) 0.25)*stiffness*restLength*restLength*x3*x;
            dEdR = stiffness*restLength*x3;
        }
        else {
            real dr = r-restLength;
            energy += ((real) 0.5)*stiffness*dr*dr;
            dEdR = stiffness*dr;
        }
        if (r > 0) {
            real scale = -dEdR/r;
            real3 force = make_real3(delta.x*scale, delta.y*scale, delta.z*scale);
            ATOMIC_ADD(&forceBuffer[particles.x], (mm_ulong) realToFixedPoint(force.x));
            ATOMIC_ADD(&forceBuffer[particles.x+PADDED_NUM_ATOMS], (mm_ulong) realToFixedPoint(force.y));
            ATOMIC_ADD(&forceBuffer[particles.x+2*PADDED_NUM_ATOMS], (mm_ulong) realToFixedPoint(force.z));
            ATOMIC_ADD(&forceBuffer[particles.y], (mm_ulong) realToFixedPoint(-force.x));
            ATOMIC_ADD(&forceBuffer[particles.y+PADDED_NUM_ATOMS], (mm_ulong) realToFixedPoint(-force.y));
            ATOMIC_ADD(&forceBuffer[particles.y+2*PADDED_NUM_ATOMS], (mm_ulong) realToFixedPoint(-force.z));
        }
    }
    energyBuffer[GLOBAL_ID] += energy;
}
