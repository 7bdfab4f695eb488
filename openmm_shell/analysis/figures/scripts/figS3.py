"""Fig. S3: single excitation (t_r = 1) at p0 = 0.05 (black) and 0.1 (red): (a) normalised length
bar-l of the excited spring, (b) normalised total area bar-A.

Curves: the first spring class; claims compare the two pressures spring class by spring class.
"""

from openmm_shell.analysis.figures import FigureContext, compare_single_excitations, run_script


def make(ctx: FigureContext) -> None:
    low, high = compare_single_excitations(ctx, "figS3", {"$p_0 = 0.05$": ("single-p005",),
                                                          "$p_0 = 0.1$": ("single-tr1",)}).values()
    for what, attr, sign in (("a deeper minimum of bar-l", "l_min", -1), ("a deeper dip of bar-A", "area_depth", +1),
                             ("an earlier minimum of bar-l", "t_min", -1),
                             ("a faster recovery of the spring (90 %)", "t_90", -1),
                             ("a faster recovery of the area (decay time)", "tau_area", -1)):
        ctx.claim_paired(f"Higher pressure (0.1 vs 0.05) gives {what}", "yes", high, low, attr, sign)


def main(argv: list[str] | None = None) -> int:
    return run_script(make, argv)


if __name__ == "__main__":
    raise SystemExit(main())
