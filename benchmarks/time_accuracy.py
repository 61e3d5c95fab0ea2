"""Time against accuracy of whole leaf paths: each discretisation on each mesh level, two at a time.

Each (discretisation, level) is one ``leafshell run`` of the same leaf (default: the Fig. 4
stiff leaf, h/W = 1e-3, rod midvein, B_v/B_l = 12.9, to eps0 = 0.01), level K being the
mesh refined K times (leafshell.leaf.refined_config; K = 0 is the default mesh), with
``error_estimate = none`` and ``mesh_sizing = options``. Runs go two at a time (one rank
each, side by side on a 2-core machine), so each pair's times share the machine's load.
Errors are relative to a limit given as a mesh study's table (benchmarks/mesh_study.py: the
Richardson extrapolation, order 1, of its two finest koiter-hhj levels at the same eps0).
naghdi is not in the study: a rod midvein is a koiter or fvk leaf's.

Writes OUT/time_accuracy.csv (one row per run as it ends; rerun to resume, finished runs
are kept) and OUT/time_accuracy.png (error of energy and kappa_x against wall seconds).

    python benchmarks/time_accuracy.py --limit docs/data/mesh_study_fig4/mesh_study.csv \\
        --out docs/data/time_accuracy_fig4 --runs /work/runs/time_accuracy [--levels 0 1]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from _side_by_side import run_together  # benchmarks/_side_by_side.py

FIG4_STIFF = ["h=0.01", "R=0.025314", "midvein=rod", "eps0_max=0.01"]
DISCRETISATIONS = {"koiter": ["bending=penalty", "membrane=full"], "koiter-regge": ["bending=penalty", "membrane=regge"],
                   "koiter-hhj": ["bending=hhj", "membrane=blend"]}
MESH = {"h_lamina": 1.0, "cells_across_vein": 4, "mesh_grading": 0.2}  # level 0: the default mesh
FIELDS = ("discretisation", "level", "dofs", "wall_seconds", "solve_seconds", "states", "eps0_c", "mode", "stable", "energy",
          "kappa_x", "energy_error", "kappa_x_error", "pair")
MEASURES = ("energy", "kappa_x")


def level_options(level: int) -> list[str]:
    """--set values of mesh level ``level`` (every cell size halved ``level`` times)."""
    f = 2**level
    return [f"h_lamina={MESH['h_lamina'] / f}", f"cells_across_vein={MESH['cells_across_vein'] * f}",
            f"mesh_grading={MESH['mesh_grading'] / f}"]


def command(leaf: list[str], name: str, level: int, out: Path) -> list[str]:
    sets = leaf + DISCRETISATIONS[name] + level_options(level) + ["error_estimate=none", "mesh_sizing=options"]
    return [sys.executable, "-m", "leafshell", "run", "--quiet", *[a for s in sets for a in ("--set", s)],
            "--out", str(out), "--overwrite"]


def limit(path: Path) -> dict:
    """The Richardson limit (order 1) of the two finest koiter-hhj uniform levels of a mesh study."""
    import csv

    rows = sorted((r for r in csv.DictReader(path.open()) if r["model"] == "koiter-hhj" and r["variant"] == "uniform"
                   and r["converged"] == "True"), key=lambda r: int(r["level"]))
    a, b = rows[-2], rows[-1]
    return {k: 2 * float(b[k]) - float(a[k]) for k in MEASURES}


def run_pair(jobs, runs: Path, leaf, ref: dict, pair: int) -> list[dict]:
    """Start the (name, level) jobs together, wait for both; their rows."""
    outs = [runs / f"{name}_L{level}" for name, level in jobs]
    ended = run_together([command(leaf, name, level, out) for (name, level), out in zip(jobs, outs)])
    rows = []
    for (name, level), out, (code, wall) in zip(jobs, outs, ended):
        if code != 0:
            print(f"{name} level {level}: failed (exit {code}); see {out}", flush=True)
            continue
        s = json.loads((out / "summary.json").read_text())
        row = {"discretisation": name, "level": level, "dofs": s["dofs"], "wall_seconds": round(wall, 1),
               "eps0_c": s["eps0_c"],
               "solve_seconds": round(s["solve_seconds"], 1), "states": s["accepted_states"], "mode": s["mode"],
               "stable": s["stable"], "energy": s["energy"],
               "kappa_x": s["kappa_x"], "pair": pair}
        row.update({f"{k}_error": abs(s[k] - ref[k]) / abs(ref[k]) for k in MEASURES})
        print(f"{name} level {level}: {s['dofs']} dofs, {wall:.0f} s, energy error {row['energy_error']:.2%}, "
              f"kappa_x error {row['kappa_x_error']:.2%}", flush=True)
        rows.append(row)
    return rows


def plot(rows: list[dict], png: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    fig = Figure(figsize=(11, 4.2))
    axes = fig.subplots(1, 2)
    for ax, measure in zip(axes, MEASURES):
        for name, marker in zip(DISCRETISATIONS, "osD"):
            pts = sorted((float(r["wall_seconds"]), float(r[f"{measure}_error"])) for r in rows
                         if r["discretisation"] == name)
            if pts:
                ax.loglog(*zip(*pts), marker=marker, label=name)
                for (t, e), r in zip(pts, sorted((r for r in rows if r["discretisation"] == name),
                                                 key=lambda r: float(r["wall_seconds"]))):
                    ax.annotate(f"L{r['level']}", (t, e), fontsize=7, xytext=(3, 3), textcoords="offset points")
        ax.axhline(0.02, color="0.6", lw=0.8, ls="--")
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("wall seconds of the whole path (one rank, two runs side by side)")
        ax.set_ylabel(f"relative error of {measure}")
        ax.grid(True, which="both", lw=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(png, dpi=110)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--limit", required=True, help="a mesh study's mesh_study.csv at the leaf's end state")
    p.add_argument("--out", default="results/time_accuracy", help="folder of the CSV and PNG")
    p.add_argument("--runs", default="results/time_accuracy_runs", help="folder of the run folders")
    p.add_argument("--levels", type=int, nargs="+", default=[0, 1])
    p.add_argument("--set", action="append", default=None, metavar="KEY=VALUE",
                   help="the leaf (default: the Fig. 4 stiff leaf to eps0 = 0.01); repeatable")
    args = p.parse_args(argv)
    from leafshell.io import write_csv  # after argparse: --help without FEniCSx

    out, runs = Path(args.out), Path(args.runs)
    out.mkdir(parents=True, exist_ok=True)
    runs.mkdir(parents=True, exist_ok=True)
    table = out / "time_accuracy.csv"
    import csv

    rows = list(csv.DictReader(table.open())) if table.exists() else []
    done = {(r["discretisation"], int(r["level"])) for r in rows}
    ref = limit(Path(args.limit))
    jobs = [(n, k) for k in args.levels for n in DISCRETISATIONS if (n, k) not in done]
    # pairs of about equal cost, cheapest first: by level, koiter-hhj (twice the unknowns) last
    jobs.sort(key=lambda j: (j[1], j[0] == "koiter-hhj"))
    pairs = [jobs[i:i + 2] for i in range(0, len(jobs), 2)]
    for i, pair in enumerate(pairs, start=len({r["pair"] for r in rows})):
        rows += run_pair(pair, runs, args.set or FIG4_STIFF, ref, i)
        write_csv(rows, table, list(FIELDS))
    plot(rows, out / "time_accuracy.png", "whole paths, Fig. 4 stiff leaf to eps0 = 0.01" if not args.set else
         " ".join(args.set))
    print(f"wrote {table} and {out / 'time_accuracy.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
