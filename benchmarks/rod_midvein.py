"""The midvein as a rod (midvein = rod) against the resolved strip.

Prints, on the Fig. 3 leaf (eps0 to 0.02), eps0_c (leafshell.leaf.studies.critical.critical_strain)
of: the rod on the default mesh and two refinements; the cylinder-equivalent strip (2R wide)
on two meshes; strips of the same EA and EI but narrower (2R/2, 2R/4); the rod with vertex
penalties 5, 100, 1000 and without its vertex terms; the rod for R = 0.05 ... 0.35 on one
mesh. Then, on the coarse rod leaf of tests/test_rod_leaf.py (h/W = 1e-2, R = 0.5,
B_v/B_l = 1963), kappa_x, w_max/W and the fold angle (lamina halves |y| > R for every
model) at eps0 = 0.02 and 0.03 of the rod and of strips 2R, R, R/2 wide with the rod's EA
and EI (leafshell.leaf.studies.stations), each against the rod, and the strips' differences
extrapolated linearly in the width to zero.

    python benchmarks/rod_midvein.py [--quick | --post]

--quick: only the default-mesh rows and the post-buckling table; --post: only the table.
"""

from __future__ import annotations

import argparse
import math
import time

import leafshell  # noqa: F401  (FEniCSx import order)
from mpi4py import MPI

from leafshell.leaf import LeafConfig, validate
from leafshell.leaf.studies import critical_strain


def say(*a):
    if MPI.COMM_WORLD.rank == 0:
        print(*a, flush=True)


def fig3(**changes) -> LeafConfig:
    return validate(LeafConfig(**{"eps0_max": 0.02, **changes}))


def narrow_strip(width_fraction: float) -> LeafConfig:
    """A strip 2 R width_fraction wide with the Fig. 3 cylinder's EA and EI (thickness sqrt(3) R)."""
    c = fig3()
    t = math.sqrt(3) * c.R
    Rs = c.R * width_fraction
    return fig3(midvein="strip", R=Rs, strip_thickness=t, strip_modulus=c.E_v * math.pi * c.R**2 / (t * 2 * Rs))


def row(name, config, rod_options=None, reference=None):
    r = critical_strain(config, rod_options=rod_options)
    rel = f"{r.eps0_c / reference - 1:+.2%}" if reference and r.eps0_c else ""
    say(f"{name:44s} {r.eps0_c:.6f}  {rel:>8s}  {r.dofs:6d} dofs  {r.seconds:6.1f} s")
    return r.eps0_c


def critical_rows(quick: bool):
    say(f"{'Fig. 3 leaf, eps0_c of':44s} {'eps0_c':8s}  {'vs rod':>8s}")
    rod = row("rod (default mesh)", fig3(midvein="rod"))
    if not quick:
        row("rod, isotropic cells (vein_cell_aspect 1)", fig3(midvein="rod", vein_cell_aspect=1), reference=rod)
        row("rod, h_lamina 0.5", fig3(midvein="rod", h_lamina=0.5), reference=rod)
    row("strip 2R (cylinder-equivalent, default mesh)", fig3(), reference=rod)
    if not quick:
        row("strip 2R, isotropic cells", fig3(vein_cell_aspect=1), reference=rod)
        row("strip 2R/2, same EA and EI", narrow_strip(0.5), reference=rod)
        row("strip 2R/4, same EA and EI", narrow_strip(0.25), reference=rod)
    for alpha in (5.0, 100.0, 1000.0):
        row(f"rod, vertex penalty {alpha:g}", fig3(midvein="rod"), {"penalty": alpha}, reference=rod)
    row("rod without its vertex terms (hinges)", fig3(midvein="rod"), {"hinges": False}, reference=rod)
    if not quick:
        say("one mesh for every R:")
        for R in (0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35):
            c = fig3(midvein="rod", R=R, eps0_max=0.03)
            r = critical_strain(c)
            say(f"  R {R:5.2f}  B_v/B_l {r.B_v_over_B_l:8.4g}  eps0_c {r.eps0_c:.6f}  {r.dofs} dofs")


POST_STATIONS = (0.02, 0.03)
POST_KEYS = ("kappa_x", "w_max_over_W", "fold_angle")


def post_buckling_rows():
    from leafshell.leaf.studies import coarse_leaf
    from leafshell.leaf.studies import shape_at

    R = 0.5
    base = dict(R=R, vein_cell_aspect=4.0, bisect_rtol=1e-3, eps0_max=POST_STATIONS[-1])
    t = math.sqrt(3) * R

    def strip(fraction):
        Rs = R * fraction
        return coarse_leaf(**{**base, "midvein": "strip", "R": Rs, "strip_thickness": t,
                              "strip_modulus": 1000.0 * math.pi * R**2 / (t * 2 * Rs)})

    cases = [("rod", coarse_leaf(**base, midvein="rod"))] + [(f"strip {2 * f:g}R", strip(f)) for f in (1.0, 0.5, 0.25)]
    say(f"coarse leaf, B_v/B_l 1963: measures at eps0 {', '.join(map(str, POST_STATIONS))} (vs the rod)")
    results = {}
    for name, c in cases:
        t0 = time.perf_counter()
        r = shape_at(c, POST_STATIONS, sample_R=R)
        results[name] = r
        say(f"  {name:10s} eps0_c {r.eps0_c:.6f}  {r.dofs} dofs  {time.perf_counter() - t0:.0f} s")
        for eps in POST_STATIONS:
            st = r.stations[eps]
            ref = results["rod"].stations[eps]["measures"]
            vals = ", ".join(f"{k} {st['measures'][k]:.5g} ({st['measures'][k] / ref[k] - 1:+.2%})" for k in POST_KEYS)
            say(f"    eps0 {eps:g}: {vals}, {st['mode']}, stable {st['stable']}")
    say("  strips R and R/2 extrapolated linearly to zero width, vs the rod:")
    for eps in POST_STATIONS:
        ref = results["rod"].stations[eps]["measures"]
        wide, narrow = (results[n].stations[eps]["measures"] for n in ("strip 1R", "strip 0.5R"))
        say(f"    eps0 {eps:g}: " + ", ".join(f"{k} {(2 * narrow[k] - wide[k]) / ref[k] - 1:+.2%}" for k in POST_KEYS))


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="default-mesh rows and the post-buckling table only")
    p.add_argument("--post", action="store_true", help="the post-buckling table only")
    args = p.parse_args()
    t0 = time.perf_counter()
    if not args.post:
        critical_rows(args.quick)
    post_buckling_rows()
    say(f"total {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
