/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

/*
 * The yardstick of `openmm-shell bench`: the paper's model as a plain compiled scalar loop, outside
 * OpenMM, the way a standalone program (the paper authors') would run it.  R copies of one shell,
 * one after the other: cubic springs (Eq. 8), pressure forces (Eq. 1) with constant pressure or area
 * feedback (Eq. 12), and the friction leapfrog (Eqs. 5-6).  No excitations, no output.
 *
 * C interface, called through ctypes (openmm_shell/tools/yardstick.py); no OpenMM dependency.
 */

#include <chrono>
#include <cmath>
#include <vector>

namespace {

struct Vec {
    double x, y, z;
};

} // namespace

extern "C" double openmmShellYardstick(int numShells, int numParticles, double* positions, double* velocities,
        int numSprings, const int* springs, const double* stiffness, const double* restLength,
        int numTriangles, const int* triangles, double pressure, int gain, double a0, double amax,
        double dt, double friction, double mass, long long steps) {
    const double velocityScale = std::exp(-friction*dt/mass);
    const double forceScale = std::exp(-friction*dt/(2*mass))*dt/mass;
    std::vector<Vec> force(numParticles), vectorArea(numTriangles);
    auto start = std::chrono::steady_clock::now();
    for (long long step = 0; step < steps; step++)
        for (int shell = 0; shell < numShells; shell++) {
            Vec* x = reinterpret_cast<Vec*>(positions)+shell*numParticles;
            Vec* v = reinterpret_cast<Vec*>(velocities)+shell*numParticles;
            for (Vec& f : force)
                f = {0.0, 0.0, 0.0};
            for (int s = 0; s < numSprings; s++) {
                const Vec& a = x[springs[2*s]];
                const Vec& b = x[springs[2*s+1]];
                double dx = a.x-b.x, dy = a.y-b.y, dz = a.z-b.z;
                double r = std::sqrt(dx*dx+dy*dy+dz*dz);
                double q = r/restLength[s]-1;
                double scale = -stiffness[s]*restLength[s]*q*q*q/r;
                Vec& fa = force[springs[2*s]];
                Vec& fb = force[springs[2*s+1]];
                fa.x += scale*dx;
                fa.y += scale*dy;
                fa.z += scale*dz;
                fb.x -= scale*dx;
                fb.y -= scale*dy;
                fb.z -= scale*dz;
            }
            double area = 0.0;
            for (int t = 0; t < numTriangles; t++) {
                const Vec& a = x[triangles[3*t]];
                const Vec& b = x[triangles[3*t+1]];
                const Vec& c = x[triangles[3*t+2]];
                double ux = b.x-a.x, uy = b.y-a.y, uz = b.z-a.z, wx = c.x-a.x, wy = c.y-a.y, wz = c.z-a.z;
                Vec an = {0.5*(uy*wz-uz*wy), 0.5*(uz*wx-ux*wz), 0.5*(ux*wy-uy*wx)};
                vectorArea[t] = an;
                area += std::sqrt(an.x*an.x+an.y*an.y+an.z*an.z);
            }
            double p = (gain == 0 ? pressure : pressure*(1.0+gain*(area-a0)/(amax-a0)));
            for (int t = 0; t < numTriangles; t++)
                for (int k = 0; k < 3; k++) {
                    Vec& f = force[triangles[3*t+k]];
                    f.x += p*vectorArea[t].x;
                    f.y += p*vectorArea[t].y;
                    f.z += p*vectorArea[t].z;
                }
            for (int i = 0; i < numParticles; i++) {
                v[i].x = v[i].x*velocityScale+force[i].x*forceScale;
                v[i].y = v[i].y*velocityScale+force[i].y*forceScale;
                v[i].z = v[i].z*velocityScale+force[i].z*forceScale;
                x[i].x += v[i].x*dt;
                x[i].y += v[i].y*dt;
                x[i].z += v[i].z*dt;
            }
        }
    return std::chrono::duration<double>(std::chrono::steady_clock::now()-start).count();
}
