"""The midvein as a rod (midvein = rod) on the Fig. 3 leaf, against the resolved strip.

Prints eps0_c (leafshell.leaf.critical.critical_strain) of: the rod on the default mesh and
two refinements; the cylinder-equivalent strip (2R wide) on two meshes; strips of the same EA
and EI but narrower (2R/2, 2R/4); the rod with vertex penalties 5, 10, 100, 1000 and without
its vertex terms; the rod for R = 0.05 ... 0.35 on one mesh. With --runs, compares kappa_x,
w_max/W and the fold angle at eps0 = 0.03, 0.04, 0.05 of finished leaf runs (path.h5 folders:
the first is the reference), e.g. of

    leafshell run --set midvein=rod --set eps0_max=0.05 --set "eps0_stations=[0.03, 0.04, 0.05]" --out OUT/rod
    leafshell run --set midvein=cylinder ... --out OUT/cylinder

    python benchmarks/rod_midvein.py [--quick] [--runs OUT/rod OUT/cylinder ...]

--quick: only the default-mesh rows.
"""

from __future__ import annotations

import argparse
import math
import time

import leafshell  # noqa: F401  (FEniCSx import order)
import numpy as np
from mpi4py import MPI

from leafshell.leaf.config import LeafConfig, validate
from leafshell.leaf.critical import critical_strain

STATIONS = (0.03, 0.04, 0.05)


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


def compare_runs(folders):
    from leafshell.io.run_files import read_path

    runs = [(f, read_path(f)) for f in folders]
    ref_name, ref = runs[0]
    say(f"post-buckling measures against {ref_name}:")
    for eps in STATIONS:
        for name, r in runs:
            p = np.asarray(r["parameter"])
            i = int(np.argmin(np.abs(p - eps)))
            j = int(np.argmin(np.abs(np.asarray(ref["parameter"]) - eps)))
            if abs(p[i] - eps) > 1e-9 or abs(ref["parameter"][j] - eps) > 1e-9:
                say(f"  {name}: no state at eps0 = {eps:g}")
                continue
            vals = []
            for key in ("kappa_x", "w_max_over_W", "fold_angle"):
                v, v0 = r["measures"][key][i], ref["measures"][key][j]
                vals.append(f"{key} {v:.5g} ({v / v0 - 1:+.2%})")
            say(f"  eps0 {eps:g} {name}: " + ", ".join(vals) + f", {r['mode'][i]}, stable {bool(r['stable'][i])}")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="default-mesh rows only")
    p.add_argument("--runs", nargs="*", default=[], help="leaf run folders to compare (first: reference)")
    args = p.parse_args()
    t0 = time.perf_counter()
    if args.runs:
        compare_runs(args.runs)
    else:
        critical_rows(args.quick)
    say(f"total {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
