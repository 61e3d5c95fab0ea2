"""Where a Newton iteration's time goes on the drying leaf: assembly (by integral kind),
factorisation, solves.

Times (median of --repeat) of each piece of one exact Newton iteration as the solver does it
(residual, Hessian assembly, MUMPS LDL^T refactorisation with the analysis kept, triangular
solves), of the energy, and of the Jacobian's integrals of each kind assembled alone, on the
default leaf (or --set key=value overrides) at eps0 = --eps0 on the flat branch (the cost of
each piece does not depend on the state). Prints a table and the iteration's ratios to its
factorisation, and writes OUT/newton_split.csv and .png.

    python benchmarks/newton_split.py [--set h_lamina=2] [--repeat 5] [--out results/benchmarks]
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import leafshell  # noqa: F401
from mpi4py import MPI

from leafshell.leaf import config as lc
from leafshell.leaf import build_leaf
from leafshell.solve import NewtonSolver

from _timing import jacobian_split, newton_pieces, timed  # noqa: E402  (benchmarks/_timing.py)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--eps0", type=float, default=0.003)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--out", default="results/benchmarks")
    args = ap.parse_args()
    comm = MPI.COMM_WORLD
    say = print if comm.rank == 0 else (lambda *a, **k: None)
    leaf = build_leaf(lc.load(None, args.set), comm)
    prob = leaf.problem
    leaf.eps0.value = args.eps0
    newton = NewtonSolver(prob)
    newton.solve()
    r = args.repeat
    rows = newton_pieces(prob, r, newton.hessian)
    newton_it = rows.pop("iteration")
    rows["energy (line searches)"] = timed(prob.energy, r, comm)
    split = jacobian_split(prob, r)
    rows.update({f"  of it: {k}": v for k, v in split.items()})
    say(f"leaf: {prob.num_dofs} dofs, {comm.size} rank(s), median of {r}")
    for k, v in rows.items():
        say(f"  {k:34s} {v:8.4f} s")
    fac, jac = rows["LDL^T factorisation (MUMPS)"], rows["jacobian assembly"]
    say(f"one exact Newton iteration (residual + Hessian + LDL^T + solve): {newton_it:.4f} s, "
        f"{newton_it / fac:.2f} times its factorisation; the Hessian's assembly is {jac / fac:.2f} of it")
    if comm.rank == 0:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        with open(out / "newton_split.csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["piece", "seconds", "dofs", "ranks"])
            for k, v in rows.items():
                w.writerow([k, f"{v:.6g}", prob.num_dofs, comm.size])
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 3.2))
        ax.barh(list(rows), list(rows.values()))
        ax.invert_yaxis()
        ax.set_xlabel("seconds (median)")
        ax.set_title(f"drying leaf, {prob.num_dofs} dofs, {comm.size} rank(s)")
        fig.tight_layout()
        fig.savefig(out / "newton_split.png", dpi=150)
        say(f"wrote {out / 'newton_split.csv'}, {out / 'newton_split.png'}")


if __name__ == "__main__":
    main()
