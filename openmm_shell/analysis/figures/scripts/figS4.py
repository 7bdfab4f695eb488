"""Fig. S4: single excitation (t_r = 1) for K = 1, m = 1 (black), K = 1, m = 2 (red) and K = 2,
m = 1 (green): (a) normalised length bar-l of the excited spring, (b) normalised total area bar-A.

The equations of motion are m dv/dt = -zeta v + F: with zeta = 6 fixed, m = 2 halves the damping
rate zeta/m. The paper does not say which it kept, so m = 2 is also run with zeta = 12 (damping
rate 6, blue).
"""

from openmm_shell.analysis.figures import FigureContext, compare_single_excitations, run_script

VARIANTS = {"$K = 1, m = 1$": ("single-tr1",), "$K = 1, m = 2$": ("single-m2",), "$K = 2, m = 1$": ("single-K2",),
            r"$m = 2, \zeta = 12$": ("single-m2", "model.friction=12.0")}


def make(ctx: FigureContext) -> None:
    base, m2, k2, m2_damped = compare_single_excitations(ctx, "figS4", VARIANTS).values()
    ctx.claim_paired("K = 2: shallower minimum of bar-l", "yes", k2, base, "l_min", +1)
    for heavy, how, rate in ((m2, "zeta = 6", 3), (m2_damped, "zeta = 12", 6)):
        context = f"; damping rate zeta/m = {rate}" + (" (halved: see the note)" if rate == 3 else "")
        ctx.claim_paired(f"m = 2 ({how}): shallower minimum of bar-l", "yes", heavy, base, "l_min", +1, context)
        ctx.claim(f"m = 2 ({how}): the shoulder at t ≈ 1 disappears", "no shoulder",
                  f"shoulder in {sum(r.shoulder for r in heavy)}/{len(heavy)} classes (m = 1: "
                  f"{sum(r.shoulder for r in base)}/{len(base)})",
                  not any(r.shoulder for r in heavy) and all(r.shoulder for r in base),
                  "bar-l levels off before t = 1 when its slope over [0.8, 1] is below a quarter of its steepest "
                  "recoil")
        ctx.claim_paired(f"m = 2 ({how}): slower recovery of the spring (90 %)", "slower", heavy, base, "t_90", +1,
                         context)
        ctx.claim_paired(f"m = 2 ({how}): shallower dip of bar-A", "yes", heavy, base, "area_depth", -1, context)
        ctx.claim_paired(f"m = 2 ({how}): slower relaxation of bar-A", "slower", heavy, base, "tau_area", +1,
                         context)
    ctx.claim_paired("K = 2: shallower dip of bar-A", "yes", k2, base, "area_depth", -1)
    ctx.claim_paired("K = 2: faster relaxation of bar-A", "faster", k2, base, "tau_area", -1)
    held = {how: sum(c.holds for c in ctx.result.claims if f"({how})" in c.claim) for how in ("zeta = 6", "zeta = 12")}
    total = sum("(zeta = 6)" in c.claim for c in ctx.result.claims)
    ctx.note(f"**Which mass convention?** The m = 2 claims hold {held['zeta = 6']}/{total} times with zeta = 6 "
             f"(damping rate zeta/m = 3: this package integrates m dv/dt = -zeta v + F with the scene's friction) and "
             f"{held['zeta = 12']}/{total} times with zeta = 12 (damping rate 6, as for m = 1). With the rate halved "
             "the heavier, less damped vertices overshoot: the spring contracts further and the area dips deeper, "
             "the opposite of the paper's trend. The paper's equations of motion are written for m = 1 "
             "and do not say which it kept; its m = 2 results match a damping rate kept at 6.")

def main(argv: list[str] | None = None) -> int:
    return run_script(make, argv)


if __name__ == "__main__":
    raise SystemExit(main())
