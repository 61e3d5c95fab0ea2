"""A whole leaf continuation against its floor: one Hessian assembly and one LDL^T per state.

Default mode: runs the leaf (the default Fig. 3 leaf, or --set key=value overrides) to
eps0_max with the stability check at every state and prints the work by record kind
(assemblies and factorisations per accepted state: regular steps, the critical
point's search, branch switches, energy descents), the time split into MUMPS factorisations
and the rest, and the ratio of the solve to the floor (one assembly + one factorisation per
accepted state, timed on the run's own mesh); writes OUT/continuation_cost.csv and .png.

Side by side (--beside CHECKOUT, e.g. a git worktree of the previous main): the same leaves
run alternately by that checkout's leafshell and by this one (benchmarks/_leaf_counted.py,
which counts both the same way), for each --case (default: the default leaf and the
isotropic one, vein_cell_aspect=1), landing on the same STATIONS; prints the wall-time ratio,
assemblies and factorisations per accepted state, eps0_c, the mode and stability at every
station and the end state's measures of each, and writes OUT/continuation_cost_beside.csv
and .png.

    python benchmarks/continuation_cost.py [--set eps0_max=0.03] [--out results/benchmarks]
    python benchmarks/continuation_cost.py --beside ../prev [--case default isotropic]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import leafshell  # noqa: F401
from mpi4py import MPI

from leafshell.io import write_csv
from leafshell.leaf import config as lc
from leafshell.leaf import run_leaf
from leafshell.solve import FactorClock

HERE = Path(__file__).resolve().parent
STATIONS = (0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09)
CASES = {"default": [], "isotropic": ["vein_cell_aspect=1"]}
END_MEASURES = ("eps0_c", "energy", "kappa_x", "w_max_over_W", "fold_angle")


def floor_seconds(summary, run_dir) -> float:
    """Seconds of one Hessian assembly + one LDL^T factorisation of the run's final state,
    times the accepted states: the floor of a continuation with a stability verdict per state."""
    from leafshell.leaf import build_leaf
    from leafshell.solve import checkpoint
    from leafshell.solve import Hessian

    leaf = build_leaf(lc.load(Path(run_dir) / "config.toml"))
    checkpoint.load(run_dir, leaf.problem)
    h = Hessian(leaf.problem)
    h.factor()  # analysis and first factorisation: not timed
    t0 = time.perf_counter()
    h.invalidate()
    h.factor()
    return (time.perf_counter() - t0) * summary["accepted_states"]


def own(args):
    comm = MPI.COMM_WORLD
    say = print if comm.rank == 0 else (lambda *a, **k: None)
    config = lc.load(None, args.set)
    out = Path(args.out)
    run_dir = out / "continuation_cost_run"
    if comm.rank == 0 and run_dir.exists():
        shutil.rmtree(run_dir)
    comm.barrier()
    clock = FactorClock(comm)
    summary = run_leaf(config, run_dir, comm=comm, progress=False)
    ev = clock.by_event()
    factor = sum(ev.values())
    total = summary["solve_seconds"]
    floor = floor_seconds(summary, run_dir)
    say(f"leaf: {summary['dofs']} dofs, {comm.size} rank(s), eps0 {config.eps0_start:g} -> {summary['eps0_final']:g}, "
        f"{summary['steps']} states, final mode {summary['mode']}, stable {summary['stable']}")
    rows = []
    for kind, w in summary["work_by_kind"].items():
        n = w["states"]
        rows.append({"kind": kind, "states": n, "assemblies_per_state": w.get("assemblies", 0) / n,
                     "factorisations_per_state": w.get("factorisations", 0) / n,
                     "shifted_per_state": w.get("shifted_factorisations", 0) / n})
        say(f"  {kind:9s} {n:3d} states: {rows[-1]['assemblies_per_state']:5.2f} assemblies, "
            f"{rows[-1]['factorisations_per_state']:5.2f} LDL^T, {rows[-1]['shifted_per_state']:5.2f} shifted LDL^T "
            f"per state")
    n = summary["accepted_states"]
    say(f"  whole run: {summary['assemblies'] / n:.2f} assemblies and "
        f"{(summary['factorisations'] + summary['shifted_factorisations']) / n:.2f} factorisations per accepted state")
    say(f"solve {total:.1f} s, of it factorisations {factor:.1f} s; floor (one assembly + one LDL^T per state) "
        f"{floor:.1f} s: solve / floor = {total / floor:.2f}")
    if comm.rank == 0:
        write_csv(rows, out / "continuation_cost.csv")
        _plot_own(rows, out / "continuation_cost.png", summary, total, floor)


def _run_counted(checkout, out_dir, sets, timeout):
    env = dict(os.environ, PYTHONPATH=str(checkout))
    if Path(out_dir).exists():
        shutil.rmtree(out_dir)
    cmd = [sys.executable, str(HERE / "_leaf_counted.py"), str(out_dir), *sets]
    res = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=str(checkout), timeout=timeout)
    if res.returncode not in (0, 1):
        raise RuntimeError(f"{' '.join(cmd)} (PYTHONPATH={checkout}) failed:\n{res.stderr[-3000:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def _stations(run_dir):
    from leafshell.io import read_path

    p = read_path(run_dir)
    out = {}
    for i in range(p["n_rows"]):
        for s in STATIONS:
            if abs(p["parameter"][i] - s) <= 1e-9 * s:
                out[s] = (str(p["mode"][i]), bool(p["stable"][i]))
    return out


def beside(args):
    out = Path(args.out).resolve()  # the runs' working directory is each checkout
    new_tree = HERE.parent
    rows = []
    for case in args.case:
        sets = CASES[case] + [f"eps0_stations={list(STATIONS)}"] + args.set
        runs = {}
        for label, tree in (("previous", Path(args.beside).resolve()), ("this", new_tree)):
            print(f"{case}: running {label} ({tree})", flush=True)
            runs[label] = r = _run_counted(tree, out / f"beside_{case}_{label}", sets, args.timeout)
            r["stations"] = _stations(out / f"beside_{case}_{label}")
            s = r["summary"]
            n = s["steps"]
            print(f"  {label}: {r['wall_seconds']:.0f} s, {n} states, {r['assemblies'] / n:.2f} assemblies and "
                  f"{r['factorisations'] / n:.2f} factorisations per state, eps0_c {s['eps0_c']}, "
                  f"final {s['mode']} stable {s['stable']}", flush=True)
        p, t = runs["previous"], runs["this"]
        same_stations = p["stations"] == t["stations"]
        row = {"case": case, "dofs": t["summary"]["dofs"], "speed_up": p["wall_seconds"] / t["wall_seconds"],
               "seconds_previous": p["wall_seconds"], "seconds_this": t["wall_seconds"],
               "states_previous": p["summary"]["steps"], "states_this": t["summary"]["steps"],
               "assemblies_per_state_previous": p["assemblies"] / p["summary"]["steps"],
               "assemblies_per_state_this": t["assemblies"] / t["summary"]["steps"],
               "factorisations_per_state_previous": p["factorisations"] / p["summary"]["steps"],
               "factorisations_per_state_this": t["factorisations"] / t["summary"]["steps"],
               "same_mode_and_stability_at_stations": same_stations}
        for k in END_MEASURES:
            a, b = p["summary"].get(k), t["summary"].get(k)
            row[f"{k}_previous"], row[f"{k}_this"] = a, b
            row[f"{k}_rel_diff"] = abs(b - a) / abs(a) if a and b is not None else None
        rows.append(row)
        print(f"{case}: this version {row['speed_up']:.2f} times as fast; stations the same: {same_stations}")
        for s in STATIONS:
            print(f"    eps0 {s:5.3f}: previous {p['stations'].get(s)}, this {t['stations'].get(s)}")
        for k in END_MEASURES:
            print(f"    {k:13s} previous {row[f'{k}_previous']}, this {row[f'{k}_this']}, "
                  f"relative difference {row[f'{k}_rel_diff']}")
    write_csv(rows, out / "continuation_cost_beside.csv")
    _plot_beside(rows, out / "continuation_cost_beside.png")
    print(f"wrote {out / 'continuation_cost_beside.csv'}, {out / 'continuation_cost_beside.png'}")


def _plot_own(rows, png, summary, total, floor):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from leafshell.plot import save_figure

    fig, ax = plt.subplots(figsize=(7, 3))
    kinds = [r["kind"] for r in rows]
    x = range(len(kinds))
    for off, key, label in ((-0.2, "assemblies_per_state", "assemblies"), (0.0, "factorisations_per_state", "LDL^T"),
                            (0.2, "shifted_per_state", "shifted LDL^T")):
        ax.bar([i + off for i in x], [r[key] for r in rows], width=0.2, label=label)
    ax.axhline(1.0, color="k", lw=0.8, ls="--")
    ax.set_xticks(list(x), [f"{k} ({r['states']})" for k, r in zip(kinds, rows)])
    ax.set_ylabel("per accepted state")
    ax.set_title(f"{summary['dofs']} dofs, {summary['steps']} states: solve / floor = {total / floor:.2f}", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, png)
    plt.close(fig)


def _plot_beside(rows, png):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from leafshell.plot import save_figure

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(9, 3))
    x = range(len(rows))
    ax.bar([i - 0.2 for i in x], [r["seconds_previous"] for r in rows], width=0.4, label="previous")
    ax.bar([i + 0.2 for i in x], [r["seconds_this"] for r in rows], width=0.4, label="this")
    ax.set_xticks(list(x), [f"{r['case']}\n{r['speed_up']:.2f}x" for r in rows])
    ax.set_ylabel("wall seconds (same machine, one run)")
    ax.legend(fontsize=7)
    for off, key, label in ((-0.3, "assemblies_per_state_previous", "assemblies, previous"),
                            (-0.1, "assemblies_per_state_this", "assemblies, this"),
                            (0.1, "factorisations_per_state_previous", "factorisations, previous"),
                            (0.3, "factorisations_per_state_this", "factorisations, this")):
        bx.bar([i + off for i in x], [r[key] for r in rows], width=0.2, label=label)
    bx.axhline(1.0, color="k", lw=0.8, ls="--")
    bx.set_xticks(list(x), [r["case"] for r in rows])
    bx.set_ylabel("per accepted state")
    bx.legend(fontsize=6)
    fig.tight_layout()
    save_figure(fig, png)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--out", default="results/benchmarks")
    ap.add_argument("--beside", metavar="CHECKOUT", help="a checkout of another leafshell version to run side by side")
    ap.add_argument("--case", nargs="+", choices=sorted(CASES), default=["default", "isotropic"])
    ap.add_argument("--timeout", type=float, default=4 * 3600, help="seconds allowed per run (--beside)")
    args = ap.parse_args()
    Path(args.out).mkdir(parents=True, exist_ok=True)
    beside(args) if args.beside else own(args)


if __name__ == "__main__":
    main()
