/* -------------------------------------------------------------------------- *
 * OpenMMShell: elastic shells swollen by hydrostatic pressure                 *
 * -------------------------------------------------------------------------- */

#include "internal/ShellNoise.h"

using namespace OpenMMShell;

namespace {

/**
 * Doornik's ZIGNOR tables: R = 3.442619855899 and the layer area V = 9.91256303526217e-3 of the
 * normal density f(x) = exp(-x^2/2) in 128 layers.
 */
ShellZiggurat makeZiggurat() {
    const double area = 9.91256303526217e-3;
    const double r = ShellZiggurat::TailStart;
    ShellZiggurat zig;
    double f = std::exp(-0.5*r*r);
    zig.x[0] = area/f;
    zig.x[1] = r;
    zig.x[ShellZiggurat::Layers] = 0.0;
    for (int i = 2; i < ShellZiggurat::Layers; i++) {
        zig.x[i] = std::sqrt(-2*std::log(area/zig.x[i-1]+f));
        f = std::exp(-0.5*zig.x[i]*zig.x[i]);
    }
    for (int i = 0; i < ShellZiggurat::Layers; i++)
        zig.ratio[i] = zig.x[i+1]/zig.x[i];
    return zig;
}

} // namespace

const ShellZiggurat& OpenMMShell::shellZiggurat() {
    static const ShellZiggurat zig = makeZiggurat();
    return zig;
}

double OpenMMShell::shellNoiseRejected(uint64_t first, const ShellZiggurat& zig) {
    const uint64_t golden = 0x9e3779b97f4a7c15ULL;
    uint64_t word = first, next = 1;
    while (true) {
        const double u = 2*shellNoiseUniform(word)-1;
        const int layer = (int) (word & 0x7f);
        if (std::fabs(u) < zig.ratio[layer])
            return u*zig.x[layer];
        if (layer == 0) { // the tail beyond R
            while (true) {
                const double x = std::log(shellNoiseUniform(shellNoiseMix(first+(next++)*golden)))/ShellZiggurat::TailStart;
                const double y = std::log(shellNoiseUniform(shellNoiseMix(first+(next++)*golden)));
                if (-2*y >= x*x)
                    return (u < 0 ? x-ShellZiggurat::TailStart : ShellZiggurat::TailStart-x);
            }
        }
        const double x = u*zig.x[layer];
        const double f0 = std::exp(-0.5*(zig.x[layer]*zig.x[layer]-x*x));
        const double f1 = std::exp(-0.5*(zig.x[layer+1]*zig.x[layer+1]-x*x));
        if (f1+shellNoiseUniform(shellNoiseMix(first+(next++)*golden))*(f0-f1) < 1.0)
            return x;
        word = shellNoiseMix(first+(next++)*golden);
    }
}
