"""Roll a cantilever strip into a circle with an end moment (Sze et al. 2004, problem 3.2).

A real, quick leafshell simulation: L = 12, b = 1, t = 0.1, E = 1.2e6, nu = 0, clamped at
x = 0, end moment M = lam * 2 pi E I / L at x = L. The exact solution is an arc of angle
2 pi lam; at lam = 1 the strip closes into a circle of radius L / (2 pi).

    python demos/cantilever_rollup.py [--model koiter|naghdi] [--nx 48] [--out results/demo]
    mpiexec -n 2 python demos/cantilever_rollup.py

Writes rollup.png (computed centrelines against the exact arcs) and tip.csv to --out.
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

import leafshell  # noqa: F401  (orders the FEniCSx imports)
import numpy as np
from mpi4py import MPI

from leafshell.shell import evaluate, interpolate_vector
from leafshell.solve import load_loop
from leafshell.verify import cantilever as case


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--model", default="koiter", choices=("koiter", "naghdi"))
    p.add_argument("--nx", type=int, default=48, help="cells along the strip (default 48)")
    p.add_argument("--steps", type=int, default=20, help="load steps to M_max (default 20)")
    p.add_argument("--out", default="results/demo", help="output folder")
    args = p.parse_args(argv)
    comm = MPI.COMM_WORLD
    say = print if comm.rank == 0 else (lambda *a, **k: None)
    out = Path(args.out)
    t0 = time.perf_counter()
    prob = case.problem(args.model, args.nx, 2)
    say(f"cantilever roll-up: model {args.model}, {prob.num_dofs} dofs, forms ready in {time.perf_counter() - t0:.1f} s")
    xs = np.linspace(0, case.L, 97)
    rows, shapes = [], {}

    def on_step(lam, res):
        u = interpolate_vector(prob.u, prob.mesh)
        line = evaluate(u, np.column_stack([xs, np.full_like(xs, case.B / 2)]))
        tip = line[-1]
        exact = case.exact_tip(lam)
        err = np.hypot(tip[0] - exact[0], tip[2] - exact[1]) / case.L
        rows.append((lam, tip[0], tip[2], exact[0], exact[1], err, res.iterations))
        say(f"  M/Mmax = {lam:5.3f}  Newton its {res.iterations:2d}  tip (u, w) = ({tip[0]:8.4f}, {tip[2]:8.4f})  "
            f"exact ({exact[0]:8.4f}, {exact[1]:8.4f})  |err|/L = {err:.1e}")
        shapes[round(lam, 6)] = (xs + line[:, 0], line[:, 2])

    load_loop(prob, np.linspace(0, 1, args.steps + 1)[1:], on_step=on_step)
    if comm.rank == 0:
        out.mkdir(parents=True, exist_ok=True)
        with open(out / "tip.csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["M_over_Mmax", "u_tip", "w_tip", "u_exact", "w_exact", "err_over_L", "newton_its"])
            w.writerows(rows)
        plot(shapes, out / "rollup.png", args.model)
        say(f"max tip error/L = {max(r[5] for r in rows):.2e}; {time.perf_counter() - t0:.1f} s")
        say(f"results: {out / 'rollup.png'}, {out / 'tip.csv'}")
    return 0


def plot(shapes, path, model):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    show = [lam for lam in sorted(shapes) if np.isclose(lam * 4, round(lam * 4))]
    for lam in show:
        x, z = shapes[lam]
        ax.plot(x, z, lw=2, label=f"M/Mmax = {lam:g}")
        th = 2 * np.pi * lam * np.linspace(0, 1, 200)
        r = case.L / (2 * np.pi * lam)
        ax.plot(r * np.sin(th), r * (1 - np.cos(th)), "k:", lw=1)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("z")
    ax.set_title(f"end-moment cantilever, {model} (dotted: exact arcs)")
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
