"""koiter's membrane locking on the clamped semi-cylinder: full against Regge-interpolated
membrane strain, by interior penalty and mesh, beside koiter P3, naghdi and koiter-hhj (HHJ
bending without penalty, blended Regge membrane; its unknowns include the moment's).

Each row: the deflection under the load at P = 2000 against the reference 1.71505 (Abaqus
S4R, Sze et al. 2004), reached by ten equal load steps from the undeformed state; the number
of negative Hessian directions of the unloaded shell (0 expected: coercive); the wall time
from building the problem to the end state (warm form cache: the first row of each kind also
compiles its forms, the "s" column of a second run is the cost). A path that does not
converge (ten load steps, each cut back at most six times) is a row with converged False.
Writes every finished row to OUT/koiter_membrane.csv at once (rerun to continue: rows already there are skipped) and draws
OUT/koiter_membrane.png (relative error against unknowns).

    python benchmarks/koiter_membrane.py [--out results/koiter_membrane] [--quick]
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

import leafshell  # noqa: F401  (FEniCSx import order)
import numpy as np
from mpi4py import MPI

from leafshell.io import write_csv
from leafshell.plot import save_figure
from leafshell.shell import default_penalty
from leafshell.shell import evaluate, interpolate_vector
from leafshell.solve import load_loop
from leafshell.solve import NotConverged
from leafshell.verify import semicylinder
from leafshell.verify import check_at_rest as at_rest

FIELDS = ("model", "degree", "membrane", "penalty", "n", "dofs", "negative_at_rest", "converged", "w", "rel_error",
          "seconds")


def cases(quick: bool):
    """(model, degree, membrane, penalty or None, n) of every row."""
    meshes = (12, 20) if quick else (12, 20, 28)
    out = [("koiter", 2, membrane, penalty, n) for membrane in ("full", "regge") for penalty in (10.0, 1.5)
           for n in meshes]
    out += [("koiter", 3, "full", None, n) for n in ((20,) if quick else (20, 30, 40))]  # the Kirchhoff-Love limit
    out += [("naghdi", 2, "-", None, n) for n in ((20,) if quick else (20, 30))]
    out += [("koiter-hhj", 2, "blend", None, n) for n in meshes]  # HHJ bending: no penalty
    return out


def measure(model, degree, membrane, penalty, n) -> dict:
    t0 = time.perf_counter()
    opts = {}
    if model == "koiter":
        opts = {"degree": degree, "membrane": membrane} | ({} if penalty is None else {"penalty": penalty})
    prob = semicylinder.problem(model, n, **opts)
    negative = at_rest("semi-cylinder", model, prob).value
    try:
        load_loop(prob, list(np.linspace(0.1, 1.0, 10)))
    except NotConverged:  # recorded, not a result: the row says so
        converged, w = False, float("nan")
    else:
        converged, w = True, float(-evaluate(interpolate_vector(prob.u, prob.mesh), [[0.0, semicylinder.L]])[0][2])
    imap = prob.V.dofmap.index_map
    used = prob.model.penalty if model == "koiter" else ""  # naghdi and koiter-hhj have no penalty
    return {"model": model, "degree": degree, "membrane": membrane, "penalty": used, "n": n,
            "dofs": imap.size_global * prob.V.dofmap.index_map_bs, "negative_at_rest": int(negative),
            "converged": converged, "w": w,
            "rel_error": w / semicylinder.W_REFERENCE - 1.0, "seconds": time.perf_counter() - t0}


def key(row) -> tuple:
    penalty = "" if row["penalty"] in ("", None) else float(row["penalty"])
    return (row["model"], int(row["degree"]), row["membrane"], penalty, int(row["n"]))


def plot(rows, png: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    groups = {}
    for r in rows:
        if str(r["converged"]) != "True":
            continue
        names = {"naghdi": "naghdi", "koiter-hhj": "koiter-hhj (HHJ bending, blend membrane)"}
        label = names[r["model"]] if r["model"] in names else (
            f"koiter P{r['degree']} {r['membrane']}, penalty {float(r['penalty']):g}")
        groups.setdefault(label, []).append((int(r["dofs"]), abs(float(r["rel_error"]))))
    for label, pts in groups.items():
        pts.sort()
        ax.plot(*zip(*pts), "o-", label=label)
    ax.axhline(0.005, color="k", lw=0.8, ls="--")
    ax.set(xscale="log", yscale="log", xlabel="unknowns", ylabel="|w / 1.71505 - 1| at P = 2000",
           title="semi-cylinder: koiter's membrane strain")
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, png)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/koiter_membrane")
    ap.add_argument("--quick", action="store_true", help="two meshes, one P3 and one naghdi row")
    args = ap.parse_args(argv)
    if MPI.COMM_WORLD.size > 1:
        ap.error("a serial benchmark: run it without mpiexec")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "koiter_membrane.csv"
    rows = list(csv.DictReader(open(path))) if path.exists() else []
    if rows and tuple(rows[0]) != FIELDS:  # a file from before the converged column: every row converged
        rows = [{**{"converged": True}, **r} for r in rows]
        write_csv(rows, path, FIELDS)
    done = {key(r) for r in rows}
    for case in cases(args.quick):
        model, degree, membrane, penalty, n = case
        probe = {"model": model, "degree": degree, "membrane": membrane, "n": n,
                 "penalty": "" if model != "koiter" else (penalty if penalty is not None else default_penalty(degree))}
        if key(probe) in done:
            continue
        row = measure(*case)
        rows.append(row)
        write_csv(rows, path, FIELDS)  # each row kept as it comes (a serial benchmark: one process writes)
        result = f"w {row['w']:.6f} ({row['rel_error']:+.3%})" if row["converged"] else "NOT CONVERGED"
        print(f"{model} P{degree} {membrane:<5} penalty {row['penalty']!s:<5} {n}x{n} {row['dofs']:>6} dofs: "
              f"{result}, {row['negative_at_rest']} negative at rest, {row['seconds']:.1f} s", flush=True)
    plot(rows, out / "koiter_membrane.png")
    print(f"wrote {path}, {out / 'koiter_membrane.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
