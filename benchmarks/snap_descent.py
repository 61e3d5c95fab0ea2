"""One snap, crossed by each energy descent side by side: descent_method = shifted, curvature and
flow, and pseudo-arclength along the branch through its fold.

Loads the state of a finished run at --eps0 (a state just before a fold of its branch, where
Newton finds nothing one step further), sets eps0 to --eps0 + --past and lets each descent
(leafshell/solve/descent.py, the shifted Newton, also with curvilinear negative-curvature
steps; leafshell/solve/release.py, the flow) take
the state to a minimum, polished by Newton, at most descent_max_it factorisations. They run
at once, one process each, so they share the machine's load. Prints, for each, the wall time,
the factorisations, whether it converged, and the end state's energy and negative
directions; writes OUT/snap_descent.csv and OUT/snap_descent.png. The candidate 'arclength'
follows the branch from the state with method = arclength (the run's step, down to 1e-4 of it,
at most --budget states) until eps0 reaches --eps0 + --past: its end counts as crossed only
when stable. --trace also writes each descent's iterations to OUT/snap_descent_METHOD_trace.csv
(shifted and curvature: energy, gradient norm, shift, line-search step and the factorisations
so far; the flow: its report). LEAFSHELL_SNAP_PROGRESS=1 prints the arclength path's table.

The thin rod leaf's snap (h/W = 1e-3, B_v/B_l = 100, released at 1e-2; its run folder is made
by ``mpiexec -n 2 python demos/fig6_phase_diagram.py --out docs/data/release_fig6_1e-3/release_0.01
--thickness 1e-3 --ratios 30 100 --set release_eps0=0.01 --set eps0_max=0.03``):

    python benchmarks/snap_descent.py "docs/data/release_fig6_1e-3/release_0.01/h=0.01_step=1e-05_R=0.04223889340587382" \\
        --eps0 0.0238248583984375 --past 6e-5 --out docs/data/snap_descent_thin
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from _side_by_side import run_together  # benchmarks/_side_by_side.py

METHODS = ("shifted", "curvature", "flow", "arclength")


SHIFTED_COLUMNS = ("iteration", "energy", "gradient_norm", "sigma", "alpha")  # descent.minimize's report
TRACE_COLUMNS = {"shifted": SHIFTED_COLUMNS, "curvature": SHIFTED_COLUMNS,
                 "flow": ("steps", "energy", "gradient_norm", "shift", "accepted")}


def descend(run_dir: str, eps0: float, past: float, method: str, budget: int, trace: list | None = None) -> dict:
    """One descent from the run's state at eps0, at eps0 + past (this process, one rank); each
    descent iteration's numbers appended to ``trace`` when given."""
    import leafshell  # noqa: F401
    from mpi4py import MPI

    from leafshell.leaf import continuation_options, finished_leaf
    from leafshell.solve import Continuation, FactorClock, NotConverged

    leaf, config, _ = finished_leaf(run_dir, MPI.COMM_SELF, eps0=eps0)
    if method == "arclength":
        return along_branch(leaf, config, eps0 + past, budget)
    opts = continuation_options(config, descent_method=method, descent_max_it=budget, progress=False)
    cont = Continuation(leaf.problem, leaf.eps0, options=opts, name="eps0")
    q0 = leaf.problem.q.x.array.copy()
    energy0 = leaf.problem.energy()
    clock = FactorClock(MPI.COMM_SELF)
    if trace is not None:
        def note(*values):
            trace.append({**dict(zip(TRACE_COLUMNS[method], values)),
                          "factorisations": sum(clock.counts().values()), "seconds": time.perf_counter() - t0})
        cont.context.descent_report = note
    t0 = time.perf_counter()
    try:
        res = cont.context.descend_at(eps0 + past, q0)
        converged, its = bool(res.converged), res.iterations
    except NotConverged as exc:
        converged, its = False, exc.result.iterations
    seconds = time.perf_counter() - t0
    inertia = cont.context.inertia() if converged else None
    row = {"descent_method": method, "seconds": round(seconds, 1), "factorisations": sum(clock.counts().values()),
           "iterations": its, "converged": converged, "energy_before": energy0,
           "energy": leaf.problem.energy() if converged else None,
           "negative_directions": inertia.negative if inertia else None}
    cont.destroy()
    return row


def along_branch(leaf, config, stop: float, budget: int) -> dict:
    """Pseudo-arclength from the leaf's state to eps0 = stop, at most ``budget`` states, its step
    down to 1e-4 of the run's."""
    from mpi4py import MPI

    from leafshell.leaf import continuation_options
    from leafshell.solve import Continuation, ContinuationError, FactorClock

    opts = continuation_options(config, method="arclength", max_steps=budget, release_at=None, min_step=1e-4 * config.step,
                                progress=bool(os.environ.get("LEAFSHELL_SNAP_PROGRESS")))
    energy0 = leaf.problem.energy()
    clock = FactorClock(MPI.COMM_SELF)
    t0 = time.perf_counter()
    with Continuation(leaf.problem, leaf.eps0, options=opts, name="eps0") as cont:
        try:
            records = cont.run(stop).records
        except ContinuationError:
            records = cont.path.records
    end = records[-1]
    crossed = end.parameter >= stop * (1 - 1e-12) and end.stable
    return {"descent_method": "arclength", "seconds": round(time.perf_counter() - t0, 1),
            "factorisations": sum(clock.counts().values()), "iterations": len(records) - 1, "converged": crossed,
            "energy_before": energy0, "energy": end.energy if crossed else None,
            "negative_directions": end.negative if crossed else None,
            "lowest_eps0": min(r.parameter for r in records)}


def plot(rows: list[dict], png: Path) -> None:
    """Factorisations and seconds per method."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6, 3.2))
    axes = fig.subplots(1, 2)
    names = [r["descent_method"] + ("" if r["converged"] else " (not converged)") for r in rows]
    for ax, key, label in zip(axes, ("factorisations", "seconds"), ("factorisations", "wall seconds")):
        ax.bar(names, [r[key] for r in rows], color=["C0" if r["converged"] else "C3" for r in rows])
        ax.set_ylabel(label)
    fig.suptitle("one snap, each descent (side by side)")
    fig.tight_layout()
    fig.savefig(png, dpi=120)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", help="a finished run folder (summary.json, path.h5, states/)")
    ap.add_argument("--eps0", type=float, required=True, help="the row's eps0 to start from")
    ap.add_argument("--past", type=float, default=6e-5, help="how far past it the descent runs (eps0)")
    ap.add_argument("--budget", type=int, default=1000, help="descent_max_it (factorisations)")
    ap.add_argument("--out", type=Path, default=Path("results/benchmarks/snap_descent"))
    ap.add_argument("--trace", action="store_true", help="write each descent's iterations")
    ap.add_argument("--methods", nargs="+", choices=METHODS, default=list(METHODS), help="the candidates run")
    ap.add_argument("--method", choices=METHODS, help=argparse.SUPPRESS)  # one descent, in this process
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    if args.method:
        trace = [] if args.trace else None
        row = descend(args.run, args.eps0, args.past, args.method, args.budget, trace)
        (args.out / f"snap_descent_{args.method}.json").write_text(json.dumps(row) + "\n")
        if trace:
            from leafshell.io import write_csv

            write_csv(trace, args.out / f"snap_descent_{args.method}_trace.csv")
        return 0
    common = [args.run, "--eps0", repr(args.eps0), "--past", repr(args.past), "--budget", str(args.budget),
              "--out", str(args.out)] + (["--trace"] if args.trace else [])
    ends = run_together([[sys.executable, __file__, *common, "--method", m] for m in args.methods])
    rows = []
    for m, (code, wall) in zip(args.methods, ends):
        if code != 0:
            print(f"{m}: exited with {code}")
            return 1
        rows.append({**json.loads((args.out / f"snap_descent_{m}.json").read_text()), "wall_seconds": round(wall, 1)})
        print(f"{m}: {rows[-1]}")
    from leafshell.io import write_csv

    write_csv(rows, args.out / "snap_descent.csv")
    plot(rows, args.out / "snap_descent.png")
    print(f"wrote {args.out / 'snap_descent.csv'}, {args.out / 'snap_descent.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
