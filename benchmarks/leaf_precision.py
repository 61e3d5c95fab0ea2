"""Work against precision on the Fig. 3 leaf: kappa_x, w_max/W, fold angle, energy at eps0 = 0.1, eps0_c.

Runs the default leaf (koiter P2, dried to eps0 = 0.1 with the stability check at every
state) on these meshes (4 cells across the midvein unless said):

  stretched8  midvein cells 8 times longer along the strip than across  (~4e3 dofs)
  stretched4  4 times: the built-in default                             (~7e3 dofs)
  stretched2  2 times                                                    (~16e3 dofs)
  isotropic   isotropic cells (the default before stretched cells)      (~42e3 dofs)
  fine        isotropic, 6 cells across, h_lamina 0.75                  (~84e3 dofs)

and compares the --levels (default: all but fine) with the --reference (default
isotropic, whose eps0_c is within 0.19 % of a mesh with every cell halved). Each run goes
to OUT/leaf_precision/NAME and is skipped when it finished before with the same
configuration, so the long ones can be run once (or ahead, e.g. `leafshell run --set
vein_cell_aspect=1 --out OUT/leaf_precision/isotropic`). The times are each run's own wall
seconds (runs of minutes to hours cannot be interleaved: compare them as rough ratios).
A leaf that ends unstable or in another mode than the reference (folded with or without
edge waves counting as one) followed another path: it is listed, without errors. Writes
OUT/leaf_precision.csv and .png.

    python benchmarks/leaf_precision.py [--out results/benchmarks] [--levels ...] [--reference NAME]
    python benchmarks/leaf_precision.py --set membrane=regge --levels stretched4 isotropic --out OUT
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import leafshell  # noqa: F401
from mpi4py import MPI

from leafshell.leaf import run_leaves
from leafshell.io import write_csv
from leafshell.leaf import config as lc

LEVELS = {"stretched8": ["vein_cell_aspect=8"], "stretched4": ["vein_cell_aspect=4"],
          "stretched2": ["vein_cell_aspect=2"], "isotropic": ["vein_cell_aspect=1"],
          "fine": ["vein_cell_aspect=1", "cells_across_vein=6", "h_lamina=0.75"]}
QUANTITIES = ("kappa_x", "w_max_over_W", "fold_angle", "energy", "eps0_c")


def errors(summaries: dict, reference: str) -> list[dict]:
    """One row per run: dofs, seconds, the quantities and their relative errors against the
    reference run (None for a run that ends unstable or in another family of modes than the
    reference, folded and folded-wavy being one family: its path differs, no error can be
    read off). ValueError if the reference itself ends unstable."""
    ref = summaries[reference]
    if not ref["stable"]:
        raise ValueError(f"the reference {reference} ends unstable")
    rows = []
    for name, s in summaries.items():
        same = s["stable"] and _family(s["mode"]) == _family(ref["mode"])
        row = {"run": name, "dofs": s["dofs"], "seconds": s["seconds"], "mode": s["mode"], "steps": s["steps"],
               "comparable": same}
        for q in QUANTITIES:
            row[q] = s[q]
            row[f"error_{q}"] = abs(s[q] / ref[q] - 1) if same else None
        rows.append(row)
    return rows


def _family(mode: str) -> str:
    return mode.removesuffix("-wavy")


def plot(rows, png, reference):
    from leafshell.plot import save_figure
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 4))
    pts = sorted((r for r in rows if r["run"] != reference and r["comparable"]), key=lambda r: r["seconds"])
    t = [r["seconds"] for r in pts]
    for q, marker in zip(QUANTITIES, "osv^D"):
        ax.loglog(t, [max(r[f"error_{q}"], 1e-16) for r in pts], marker + "-", label=q)
    for r, ti in zip(pts, t):
        ax.annotate(f"{r['run']}\n{r['dofs']} dofs", (ti, 0.98), xycoords=("data", "axes fraction"), fontsize=7,
                    ha="center", va="top")
    ref = next(r for r in rows if r["run"] == reference)
    ax.set_xlabel("wall time of the run (s)")
    ax.set_ylabel(f"relative error against {reference} ({ref['dofs']} dofs)")
    ax.set_title("Fig. 3 leaf (koiter P2) at eps0 = 0.1", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.tight_layout()
    save_figure(fig, png)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/benchmarks")
    ap.add_argument("--levels", nargs="+", choices=list(LEVELS), default=[k for k in LEVELS if k != "fine"])
    ap.add_argument("--reference", choices=list(LEVELS), default="isotropic")
    ap.add_argument("--no-compare", action="store_true", help="only run the levels")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a leaf option of every level (repeatable), e.g. --set membrane=regge")
    args = ap.parse_args(argv)
    out = Path(args.out)
    names = list(dict.fromkeys(args.levels + [args.reference]))
    level_keys = set().union(*(lc.override_keys(sets) for sets in LEVELS.values()))
    if clash := sorted(lc.override_keys(args.set) & level_keys):
        ap.error(f"--set cannot change what defines a level: {', '.join(clash)}")
    try:
        cases = {name: lc.load(None, LEVELS[name] + args.set) for name in names}
    except ValueError as exc:
        ap.error(str(exc))
    summaries = run_leaves(cases, out / "leaf_precision")
    if args.no_compare:
        return 0
    say = print if MPI.COMM_WORLD.rank == 0 else (lambda *a, **k: None)
    try:
        rows = errors(summaries, args.reference)
    except ValueError as exc:
        say(f"refused: {exc}")
        return 1
    for r in rows:
        say(f"{r['run']:10s} {r['dofs']:7d} dofs {r['seconds']:8.0f} s  {r['mode']:11s} " +
            ("  ".join(f"{q} {r[q]:.6g} (err {r[f'error_{q}']:.2e})" for q in QUANTITIES) if r["comparable"]
             else "another mode than the reference: no error"))
    if MPI.COMM_WORLD.rank == 0:
        write_csv(rows, out / "leaf_precision.csv")
        plot(rows, out / "leaf_precision.png", args.reference)
    say(f"wrote {out / 'leaf_precision.csv'}, {out / 'leaf_precision.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
