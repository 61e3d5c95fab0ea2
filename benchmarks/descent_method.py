"""The two energy descents across snaps, side by side: descent_method = shifted against flow.

The same leaf (default: the default Fig. 3 leaf to eps0 = 0.1; --set key=value overrides)
is run twice at once, one rank each, with ``descent_method = shifted`` (Levenberg-Marquardt
shifted Newton, leafshell/solve/descent.py) and ``flow`` (the pseudo-transient flow,
leafshell/solve/release.py), so both share the machine's load. Prints, for each, the wall
time, the assemblies and factorisations per accepted state, those of the states reached by a
descent (work_by_kind's "descent"), eps0_c, the mode, stability and energy at the end, and
the wall-time ratio flow / shifted; writes OUT/descent_method.csv (one row per method) and
OUT/descent_method.png (work per kind of state).

    python benchmarks/descent_method.py [--set eps0_max=0.05] [--out docs/data/descent_method_default]
        [--runs /work/runs/descent_method]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from _side_by_side import run_together  # benchmarks/_side_by_side.py

METHODS = ("shifted", "flow")
FIELDS = ("descent_method", "wall_seconds", "accepted_states", "assemblies", "factorisations", "shifted_matrix_factorisations",
          "assemblies_per_state", "descent_states", "descent_assemblies", "eps0_c", "mode", "stable", "energy",
          "kappa_x")


def command(sets: list[str], method: str, out: Path) -> list[str]:
    """The ``leafshell run`` of one method (no error estimate: the path's work only)."""
    sets = [*sets, f"descent_method={method}", "error_estimate=none"]
    return [sys.executable, "-m", "leafshell", "run", "--quiet", *[a for s in sets for a in ("--set", s)],
            "--out", str(out), "--overwrite"]


def row(method: str, wall: float, summary: dict) -> dict:
    """One method's row from its run's summary.json."""
    kinds = summary.get("work_by_kind") or {}
    descent = kinds.get("descent", {})
    states = summary["accepted_states"]
    return {"descent_method": method, "wall_seconds": round(wall, 1), "accepted_states": states,
            "assemblies": summary["assemblies"], "factorisations": summary["factorisations"],
            "shifted_matrix_factorisations": summary["shifted_factorisations"],
            "assemblies_per_state": round(summary["assemblies"] / states, 2),
            "descent_states": descent.get("states", 0), "descent_assemblies": descent.get("assemblies", 0),
            "eps0_c": summary["eps0_c"], "mode": summary["mode"], "stable": summary["stable"],
            "energy": summary["energy"], "kappa_x": summary["kappa_x"]}


def plot(rows: list[dict], png: Path, title: str) -> None:
    """Assemblies of descent states against the rest, per method."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6, 3.6))
    ax = fig.subplots()
    names = [r["descent_method"] for r in rows]
    descent = [r["descent_assemblies"] for r in rows]
    rest = [r["assemblies"] - d for r, d in zip(rows, descent)]
    ax.bar(names, rest, label="other states")
    ax.bar(names, descent, bottom=rest, label="states reached by a descent")
    for i, r in enumerate(rows):
        ax.annotate(f"{r['wall_seconds']:.0f} s", (i, r["assemblies"]), ha="center", xytext=(0, 3),
                    textcoords="offset points", fontsize=8)
    ax.set_ylabel("Hessian assemblies of the whole path")
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(png, dpi=110)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="the leaf's options; repeatable")
    p.add_argument("--out", default="results/descent_method", help="folder of the CSV and PNG")
    p.add_argument("--runs", default="results/descent_method_runs", help="folder of the run folders")
    args = p.parse_args(argv)
    from leafshell.io import write_csv  # after argparse: --help without FEniCSx

    out, runs = Path(args.out), Path(args.runs)
    out.mkdir(parents=True, exist_ok=True)
    folders = [runs / m for m in METHODS]
    rows = []
    for method, folder, (code, wall) in zip(METHODS, folders, run_together(
            [command(args.set, m, f) for m, f in zip(METHODS, folders)])):
        if code != 0:
            print(f"{method}: failed (exit {code}); see {folder}", flush=True)
            continue
        rows.append(row(method, wall, json.loads((folder / "summary.json").read_text())))
        r = rows[-1]
        print(f"{method}: {r['wall_seconds']} s, {r['accepted_states']} states, {r['assemblies_per_state']} assemblies "
              f"per state ({r['descent_assemblies']} in {r['descent_states']} descent states), eps0_c "
              f"{r['eps0_c']:.6g}, {r['mode']}, stable {r['stable']}, energy {r['energy']:.7g}", flush=True)
    if len(rows) == 2:
        print(f"wall time flow / shifted: {rows[1]['wall_seconds'] / rows[0]['wall_seconds']:.3f}")
    write_csv(rows, out / "descent_method.csv", list(FIELDS))
    plot(rows, out / "descent_method.png", " ".join(args.set) or "the default leaf to eps0 = 0.1")
    print(f"wrote {out / 'descent_method.csv'} and {out / 'descent_method.png'}")
    return 0 if len(rows) == 2 else 1


if __name__ == "__main__":
    sys.exit(main())
