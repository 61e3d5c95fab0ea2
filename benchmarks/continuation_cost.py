"""A whole leaf continuation against its factorisations: total solve time / factorisation time.

Runs the leaf (the default Fig. 3 leaf, or --set key=value overrides) to eps0_max with the
stability check at every state, and splits the solve time (measurements and output
excluded) into MUMPS LU (Newton), MUMPS LDL^T (inertia checks, energy descents) and the
rest (assembly, energy evaluations, vector work). Prints the table and the ratio of the
total to the factorisations alone; writes OUT/continuation_cost.csv and .png and the run
itself in OUT/continuation_cost_run/.

    python benchmarks/continuation_cost.py [--set eps0_max=0.03] [--out results/benchmarks]
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import leafshell  # noqa: F401
from mpi4py import MPI

from leafshell.demo_support import write_csv
from leafshell.leaf import config as lc
from leafshell.leaf.run import run_leaf
from leafshell.solve.factor_clock import FactorClock


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--out", default="results/benchmarks")
    args = ap.parse_args()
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
    lu = ev["MatLUFactorSym"] + ev["MatLUFactorNum"]
    ldl = ev["MatCholFctrSym"] + ev["MatCholFctrNum"]
    total = summary["solve_seconds"]
    rows = [("LU factorisations (Newton)", lu), ("LDL^T factorisations (inertia, descents)", ldl),
            ("everything else (assembly, energies, vectors)", total - lu - ldl)]
    say(f"leaf: {summary['dofs']} dofs, {comm.size} rank(s), eps0 {config.eps0_start:g} -> {summary['eps0_final']:g}, "
        f"{summary['steps']} states, final mode {summary['mode']}, stable {summary['stable']}")
    for k, v in rows:
        say(f"  {k:48s} {v:9.2f} s  ({v / total:5.1%})")
    n = clock.counts()
    say(f"  numeric factorisations: {n['MatLUFactorNum']} LU (one per Newton Jacobian), "
        f"{n['MatCholFctrNum']} LDL^T (one per Hessian)")
    say(f"total solve {total:.2f} s; ratio to the factorisations alone: {total / (lu + ldl):.2f}")
    if comm.rank == 0:
        write_csv([{"piece": k, "seconds": f"{v:.6g}", "dofs": summary["dofs"], "ranks": comm.size,
                    "states": summary["steps"], "eps0_final": summary["eps0_final"]} for k, v in rows],
                  out / "continuation_cost.csv")
        _plot(rows, total, summary, out / "continuation_cost.png")


def _plot(rows, total, summary, png):
    from leafshell.plot.curves import save_figure
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 2.6))
    left = 0.0
    for (name, v), colour in zip(rows, ("tab:blue", "tab:orange", "tab:grey")):
        ax.barh([0], [v], height=0.5, left=left, color=colour, label=f"{name}: {v:.0f} s")
        left += v
    ax.set_ylim(-0.4, 1.9)
    ax.set_yticks([])
    ax.set_xlabel("wall seconds")
    ax.set_title(f"leaf continuation, {summary['dofs']} dofs, {summary['steps']} states: "
                 f"total / factorisations = {total / (rows[0][1] + rows[1][1]):.2f}", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    save_figure(fig, png)
    plt.close(fig)


if __name__ == "__main__":
    main()
