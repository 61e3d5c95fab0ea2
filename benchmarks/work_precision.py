"""Work against precision: wall time against error for each model, mesh and degree.

(a) the clamped semi-cylinder (Sze et al. 2004) at P = 2000 against 1.71505, reached by
    adaptive load continuation (no stability check: the path is stable) from P = 0, and
    for naghdi also by one Newton solve at the full load with each update's largest entry
    capped at R/2 ("naghdi 1 step": only the end
    state is wanted, and the path is stable), and by that solve on the n/2 x n/2 mesh followed
    by one on the n x n mesh from its interpolated state ("naghdi 2 meshes", m the even
    number nearest n/2);
(b) the end-moment cantilever at M = M_max (a closed circle) against the exact tip.
koiter is run with the full membrane strain (P2, P3), on the semi-cylinder with the
Regge-interpolated one (P2, "koiter regge": docs/models.md), and as koiter-hhj (HHJ bending,
blended Regge membrane; P2) on both cases.
fvk is not run: it needs a flat reference (a) and small slopes (b).
Times are wall seconds from building the problem (warm form cache) to the converged end
state, measured one after another in this run. Writes OUT/work_precision.csv and .png.

    python benchmarks/work_precision.py [--out results/benchmarks] [--quick]
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

import leafshell  # noqa: F401
import numpy as np

from leafshell.shell import evaluate, interpolate_vector
from leafshell.shell import transfer_state
from leafshell.solve import Continuation, ContinuationOptions
from leafshell.solve import NewtonSolver
from leafshell.verify import cantilever, semicylinder

W_REF = 1.71505


def follow(prob, step, max_step, newton_options=None, **options):
    opts = ContinuationOptions(step=step, max_step=max_step, target_its=8, stability=False, switch=False,
                               progress=False, **options)
    cont = Continuation(prob, prob.load_factor, options=opts, newton_options=newton_options, name="load")
    path = cont.run(1.0)
    return sum(r.newton_its for r in path.records), len(path.records) - 1


# every Newton solve factors the symmetric Jacobian (the energy's Hessian) by MUMPS LDL^T
ONE_STEP = dict(newton_max_it=60, descent=False, newton_max_update=0.5 * semicylinder.R, newton_options={})


def semicylinder_case(model, n, one_step=False, **opts):
    """The semi-cylinder to P = 2000: one capped Newton solve (one_step) or the adaptive
    continuation (exact Newton, a factorisation per iteration)."""
    t0 = time.perf_counter()
    prob = semicylinder.problem(model, n, **opts)
    its, steps = follow(prob, 1.0, 1.0, **ONE_STEP) if one_step else follow(prob, 0.25, 1.0)
    return _semicylinder_row(prob, model + (" 1 step" if one_step else ""), n, steps, its, t0, **opts)


def _semicylinder_row(prob, label, n, steps, its, t0, **opts):
    """The work-precision row of a solved semi-cylinder: the deflection under the load."""
    u = interpolate_vector(prob.u, prob.mesh)
    w = -evaluate(u, [[0.0, semicylinder.L]])[0][2]
    return dict(case="semicylinder", model=label, mesh=f"{n}x{n}", dofs=prob.num_dofs, steps=steps, newton_its=its,
                seconds=time.perf_counter() - t0, value=w, error=abs(w - W_REF) / W_REF, **opts)


def semicylinder_sequenced(model, n):
    """The semi-cylinder by mesh sequencing: one capped Newton solve at the full load on a
    mesh half as fine (m x m, m the even number nearest n/2: the load sits at the crown), its
    state interpolated onto the n x n mesh, one capped Newton solve there."""
    t0 = time.perf_counter()
    coarse = semicylinder.problem(model, 2 * max(1, round(n / 4)))
    its, _ = follow(coarse, 1.0, 1.0, **ONE_STEP)
    prob = semicylinder.problem(model, n)
    prob.load_factor.value = 1.0
    transfer_state(coarse, prob)
    res = NewtonSolver(prob, options=ONE_STEP["newton_options"], max_update=ONE_STEP["newton_max_update"]).solve()
    return _semicylinder_row(prob, model + " 2 meshes", n, 2, its + res.iterations, t0)


def cantilever_case(model, nx, ny, **opts):
    t0 = time.perf_counter()
    prob = cantilever.problem(model, nx, ny, **opts)
    its, steps = follow(prob, 0.1, 0.25)
    u = interpolate_vector(prob.u, prob.mesh)
    tip = evaluate(u, [[cantilever.L, cantilever.B / 2]])[0]
    ex = cantilever.exact_tip(1.0)
    err = float(np.hypot(tip[0] - ex[0], tip[2] - ex[1]) / cantilever.L)
    return dict(case="cantilever", model=model, mesh=f"{nx}x{ny}", dofs=prob.num_dofs, steps=steps, newton_its=its,
                seconds=time.perf_counter() - t0, value=float(tip[2]), error=err, **opts)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/benchmarks")
    ap.add_argument("--quick", action="store_true", help="two meshes per line")
    args = ap.parse_args()
    semi = {"naghdi": [10, 16, 20, 30], "koiter": [10, 20, 30], "koiter-hhj": [10, 16, 20]}
    cant = {"naghdi": [(12, 2), (24, 2), (48, 2)], "koiter": [(24, 2), (48, 2), (96, 2)],
            "koiter-hhj": [(24, 2), (48, 2), (96, 2)]}
    if args.quick:
        semi = {k: v[:2] for k, v in semi.items()}
        cant = {k: v[:2] for k, v in cant.items()}
    rows = []

    def add(row):
        rows.append(row)
        extra = (f" degree {row['degree']}" if "degree" in row else "") + (
            f" {row['membrane']}" if "membrane" in row else "")
        print(f"{row['case']:12s} {row['model']:10s}{extra:9s} {row['mesh']:>6s} dofs={row['dofs']:6d} "
              f"steps={row['steps']:3d} its={row['newton_its']:4d} {row['seconds']:7.2f} s  error={row['error']:.3e}",
              flush=True)

    # a first, untimed run of each line on its coarsest mesh compiles its forms (warm cache)
    for model, ns in semi.items():
        semicylinder_case(model, ns[0])
        for n in ns:
            add(semicylinder_case(model, n))
    for n in semi["naghdi"]:
        add(semicylinder_case("naghdi", n, one_step=True))
    for n in semi["naghdi"]:
        add(semicylinder_sequenced("naghdi", n))
    semicylinder_case("koiter", 10, degree=3)
    for n in semi["koiter"][:2]:
        add(semicylinder_case("koiter", n, degree=3))
    semicylinder_case("koiter", 10, membrane="regge")
    for n in semi["koiter"]:
        add(semicylinder_case("koiter", n, membrane="regge"))
    for model, meshes in cant.items():
        cantilever_case(model, *meshes[0])
        for nx, ny in meshes:
            add(cantilever_case(model, nx, ny))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fields = ["case", "model", "degree", "membrane", "mesh", "dofs", "steps", "newton_its", "seconds", "value", "error"]
    with open(out / "work_precision.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, case in zip(axes, ("semicylinder", "cantilever")):
        lines = {}
        for r in rows:
            if r["case"] == case:
                label = r["model"] + (f" P{r['degree']}" if "degree" in r else "") + (
                    f" {r['membrane']}" if "membrane" in r else "")
                lines.setdefault(label, []).append((r["seconds"], max(r["error"], 1e-16)))
        for label, pts in lines.items():
            t, e = np.array(sorted(pts)).T
            ax.loglog(t, e, "o-", label=label)
        ax.set_xlabel("wall time (s)")
        ax.set_ylabel("relative error")
        ax.set_title({"semicylinder": "clamped semi-cylinder, w(P = 2000)",
                      "cantilever": "end-moment cantilever, tip at M = M_max"}[case])
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    fig.tight_layout()
    from leafshell.plot import save_figure

    save_figure(fig, out / "work_precision.png")
    print(f"wrote {out / 'work_precision.csv'}, {out / 'work_precision.png'}")


if __name__ == "__main__":
    main()
