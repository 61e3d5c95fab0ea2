"""Cost of a Newton iteration and of a whole continuation step from about 1e4 to 1e6 dofs, and 1 rank against 2.

The clamped semi-cylinder (naghdi; or --model koiter) on n x n meshes at P = --load * 2000:
seconds of residual and Jacobian assembly, MUMPS LDL^T and solves; then one whole step of
the continuation to P = (--load + --step) * 2000 (tangent predictor, Newton, the inertia
check of the new state), its Newton iterations; the process's peak memory; exponents fitted
to time ~ dofs^p. --ranks-compare N runs the size N under
mpiexec -n 1 and -n 2 one after the other and prints the ratio. Writes OUT/cost_growth.csv
after every size (a killed run keeps the sizes it finished) and OUT/cost_growth.png at the
end; --append keeps the rows of OUT/cost_growth.csv for the sizes not measured now (a larger
size added to a finished table); --redraw CSV fits such a table again and draws it into OUT
without measuring.

    python benchmarks/cost_growth.py [--sizes 20 40 80 160] [--step 0.05] [--ranks-compare 80] [--append] [--out DIR]
    python benchmarks/cost_growth.py --redraw DIR/cost_growth.csv --out DIR
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
from pathlib import Path

import leafshell  # noqa: F401
import numpy as np
from mpi4py import MPI

from leafshell.runtime import peak_memory_mb
from leafshell.solve import Continuation, ContinuationOptions, load_loop
from leafshell.verify import semicylinder

from _timing import newton_pieces  # noqa: E402  (benchmarks/_timing.py)


def whole_step(prob, step: float) -> dict:
    """One continuation step of the load factor by ``step`` from the problem's converged state,
    with the stability check at both ends (no switch, no descent). Collective.

    Returns:
        {"whole step": seconds from the start state to the new one, "step Newton its": the
        iterations, "sub-steps": accepted states after the start (1 unless the step was cut)}.
        Continuation raises when the step fails.
    """
    lam = float(prob.load_factor.value)
    opts = ContinuationOptions(step=step, max_step=step, stability=True, switch=False, descent=False, progress=False)
    with Continuation(prob, prob.load_factor, options=opts, name="load") as cont:
        records = cont.run(lam + step).records
    return {"whole step": records[-1].seconds - records[0].seconds,
            "step Newton its": sum(r.newton_its for r in records[1:]), "sub-steps": len(records) - 1}


def measure(model, n, load, repeat, step):
    comm = MPI.COMM_WORLD
    prob = semicylinder.problem(model, n)
    load_loop(prob, np.linspace(0, load, 3)[1:])  # a deformed state
    t = newton_pieces(prob, repeat)
    t["peak_MB"] = comm.allreduce(peak_memory_mb())  # the sum over ranks, Newton's pieces only
    if step > 0:
        t.update(whole_step(prob, step))
        t["peak_step_MB"] = comm.allreduce(peak_memory_mb())  # with the step's stability check
    return dict(model=model, n=n, dofs=prob.num_dofs, ranks=comm.size, **t)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="naghdi", choices=("naghdi", "koiter"))
    ap.add_argument("--sizes", type=int, nargs="+", default=[20, 40, 80, 160])
    ap.add_argument("--load", type=float, default=0.5)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--step", type=float, default=0.05, help="the whole step's load increment (0: none)")
    ap.add_argument("--ranks-compare", type=int, default=0, metavar="N")
    ap.add_argument("--one", action="store_true", help=argparse.SUPPRESS)  # child of --ranks-compare
    ap.add_argument("--out", default="results/benchmarks")
    ap.add_argument("--redraw", type=Path, metavar="CSV", help="fit and draw this table instead of measuring")
    ap.add_argument("--append", action="store_true", help="keep OUT/cost_growth.csv's rows of other sizes")
    args = ap.parse_args()
    comm = MPI.COMM_WORLD
    out = Path(args.out)
    if args.redraw:
        if comm.rank == 0:
            rows = read_rows(args.redraw)
            report(rows, rows[0]["model"], "whole step" in rows[0], out)
        return
    if args.one:
        row = measure(args.model, args.sizes[0], args.load, args.repeat, 0.0)
        if comm.rank == 0:
            print(json.dumps(row))
        return
    kept = out / "cost_growth.csv"
    rows = [r for r in read_rows(kept) if int(r["n"]) not in args.sizes] if args.append and kept.exists() else []
    for n in args.sizes:
        row = measure(args.model, n, args.load, args.repeat, args.step)
        rows = sorted(rows + [row], key=lambda r: r["dofs"])
        if comm.rank == 0:
            write_rows(rows, out / "cost_growth.csv")
            print(f"{args.model} {n}x{n}: {row['dofs']:8d} dofs  residual {row['residual assembly']:.3f} s  "
                  f"jacobian {row['jacobian assembly']:.3f} s  LDL^T {row['LDL^T factorisation (MUMPS)']:.3f} s  "
                  f"solve {row['triangular solves']:.3f} s  iteration {row['iteration']:.3f} s  "
                  + (f"whole step {row['whole step']:.2f} s ({row['step Newton its']} its, {row['sub-steps']} sub-steps, "
                     f"peak {row['peak_step_MB']:.0f} MB)  " if args.step > 0 else "")
                  + f"peak {row['peak_MB']:.0f} MB", flush=True)
    if comm.rank != 0:
        return
    if args.ranks_compare:
        from leafshell.runtime import mpi_env, mpiexec_command

        res = {}
        for n_ranks in (1, 2):
            cmd = mpiexec_command(n_ranks) + [sys.executable, __file__, "--one", "--model", args.model,
                                              "--sizes", str(args.ranks_compare), "--load", str(args.load)]
            out = subprocess.run(cmd, capture_output=True, text=True, env=mpi_env(), check=True).stdout
            res[n_ranks] = json.loads(out.strip().splitlines()[-1])
        for key in ("jacobian assembly", "LDL^T factorisation (MUMPS)", "iteration"):
            print(f"{args.ranks_compare}x{args.ranks_compare} ({res[1]['dofs']} dofs) {key}: -n 1 {res[1][key]:.3f} s, "
                  f"-n 2 {res[2][key]:.3f} s, speed-up {res[1][key] / res[2][key]:.2f}")
    report(rows, args.model, args.step > 0, out)


def read_rows(path: Path) -> list[dict]:
    """The rows of a table written by write_rows, numbers as floats."""
    return [{k: (float(v) if k != "model" else v) for k, v in r.items() if v != ""}
            for r in csv.DictReader(path.open())]


def write_rows(rows: list[dict], path: Path) -> None:
    """The table so far, replaced whole (a temporary file, then renamed)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    tmp.replace(path)


def report(rows: list[dict], model: str, with_step: bool, out: Path) -> None:
    """Print the exponents of time ~ dofs^p and draw OUT/cost_growth.png (the table is the caller's)."""
    dofs = np.array([r["dofs"] for r in rows], float)
    fits = {}
    for key in ("jacobian assembly", "LDL^T factorisation (MUMPS)", "iteration", "peak_MB") + (
            ("whole step",) if with_step else ()):
        fits[key] = float(np.polyfit(np.log(dofs), np.log([r[key] for r in rows]), 1)[0])
        print(f"fitted exponent of {key} against dofs: {fits[key]:.2f}")
    out.mkdir(parents=True, exist_ok=True)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 4))
    for key in ("residual assembly", "jacobian assembly", "LDL^T factorisation (MUMPS)", "triangular solves",
                "iteration") + (("whole step",) if with_step else ()):
        label = key + (f" (p = {fits[key]:.2f})" if key in fits else "")
        ax.loglog(dofs, [r[key] for r in rows], "o-", label=label)
    ax.set_xlabel("dofs")
    ax.set_ylabel("seconds: a Newton iteration's pieces, a whole step")
    ax.set_title(f"semi-cylinder, {model}, 1 rank")
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "cost_growth.png", dpi=150)
    print(f"wrote {out / 'cost_growth.png'}")


if __name__ == "__main__":
    main()
