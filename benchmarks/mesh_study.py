"""Accuracy against cost of the leaf's discretisations, on one finished run's end state.

The end state of SOURCE (a finished run folder) is carried onto the mesh of each variant and
relaxed there at the same eps0 (leafshell.leaf.relax_onto: Newton from the carried state, an
energy descent if Newton fails): a mesh study at one state for the price of one Newton solve
per mesh instead of a whole path. Variants, each for every --models entry:

    uniform K   every cell size halved K times (leafshell.leaf.refined_config, K = 0 is
                SOURCE's own mesh sizes)
    vein K      only the cells at the midvein (cells_across_vein times 2^K)
    far K       only the far field (h_lamina / 2^K, the grading unchanged)

Models: koiter (the penalty bending, full membrane), koiter-regge (the penalty bending, Regge
membrane), koiter-hhj (HHJ bending, blended membrane). naghdi is not in the study (its
unknowns carry between meshes, but its relaxations were not measured here).

Each row: dofs, wall seconds of the relaxation (one rank unless run under mpiexec), the
measures, mode, stable, converged. The reference is the Richardson extrapolation (order 1,
the conservative bound of leafshell.leaf.error_estimate) of the two finest uniform levels of
--reference-model; errors are relative to it. Writes OUT/mesh_study.csv as each row ends
(rerun to resume: rows present are kept) and OUT/mesh_study.png (error in energy and kappa_x
against unknowns and against seconds).

    python benchmarks/mesh_study.py SOURCE --out docs/data/mesh_study_fig4 [--models ...] [--levels 0 1 2] [--eps0 X]
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import time
from pathlib import Path

import leafshell  # noqa: F401  (FEniCSx import order)
from mpi4py import MPI

from leafshell.io import write_csv
from leafshell.leaf import finished_leaf, refined_config, relax_onto

MODELS = {"koiter": dict(bending="penalty", membrane="full"), "koiter-regge": dict(bending="penalty", membrane="regge"),
          "koiter-hhj": dict(bending="hhj", membrane="blend")}
FIELDS = ("model", "variant", "level", "dofs", "seconds", "converged", "stable", "mode", "energy", "kappa_x",
          "w_max_over_W", "fold_angle", "newton_iterations")
MEASURES = ("energy", "kappa_x", "w_max_over_W", "fold_angle")


def variant_config(base, model: str, variant: str, level: int):
    """The LeafConfig of one variant: ``base`` with ``model``'s options and its mesh refined."""
    c = dataclasses.replace(base, penalty=0.0, **MODELS[model])
    if variant == "uniform":
        for _ in range(level):
            c = refined_config(c)
        return c
    if variant == "vein":
        return dataclasses.replace(c, cells_across_vein=c.cells_across_vein * 2**level)
    if variant == "far":
        return dataclasses.replace(c, h_lamina=c.h_lamina / 2**level)
    raise ValueError(f"unknown variant {variant!r}")


def read_rows(path: Path) -> list[dict]:
    if not path.exists():
        return []
    return list(csv.DictReader(path.open()))


def run(args, comm) -> list[dict]:
    out = Path(args.out)
    table = out / "mesh_study.csv"
    rows = read_rows(table) if comm.rank == 0 else None
    rows = comm.bcast(rows, root=0)
    done = {(r["model"], r["variant"], int(r["level"])) for r in rows}
    leaf, config, summary = finished_leaf(args.source, comm, eps0=args.eps0)
    problem = leaf.problem
    eps0 = float(leaf.eps0.value)
    todo = [(m, v, k) for m in args.models for v in args.variants for k in args.levels
            if (m, v, k) not in done and not (v != "uniform" and k == 0)]
    for model, variant, level in todo:
        c = variant_config(config, model, variant, level)
        if comm.rank == 0:
            print(f"{model} {variant} {level}: relaxing ...", flush=True)
        comm.barrier()
        t0 = time.perf_counter()
        r = relax_onto(problem, c, eps0, comm, target=f"{model} {variant} {level}", newton_first=True)
        seconds = comm.allreduce(time.perf_counter() - t0, op=MPI.MAX)
        row = {"model": model, "variant": variant, "level": level, "dofs": r.dofs, "seconds": round(seconds, 2),
               "converged": r.converged, "stable": r.stable, "mode": r.mode, "energy": r.energy,
               "kappa_x": r.kappa_x, "w_max_over_W": r.w_max_over_W, "fold_angle": r.fold_angle,
               "newton_iterations": r.newton_iterations}
        rows.append({k: str(v) for k, v in row.items()})
        if comm.rank == 0:
            print(f"  {r.dofs} dofs, {seconds:.0f} s, converged {r.converged}, stable {r.stable}, mode {r.mode}, "
                  f"energy {r.energy:.6g}, kappa_x {r.kappa_x}", flush=True)
            write_csv(rows, table, list(FIELDS))
    return rows


def reference(rows: list[dict], model: str) -> dict | None:
    """Richardson (order 1) from the two finest converged uniform levels of ``model``."""
    uni = sorted((r for r in rows if r["model"] == model and r["variant"] == "uniform" and r["converged"] == "True"),
                 key=lambda r: int(r["level"]))
    if len(uni) < 2:
        return None
    a, b = uni[-2], uni[-1]
    return {k: 2 * float(b[k]) - float(a[k]) for k in MEASURES if a[k] not in ("", "None") and b[k] not in ("", "None")}


def errors(rows: list[dict], ref: dict) -> list[dict]:
    """Each row's relative error against the reference, per measure."""
    out = []
    for r in rows:
        if r["converged"] != "True":
            continue
        e = {k: abs(float(r[k]) - ref[k]) / abs(ref[k]) for k in ref if r[k] not in ("", "None") and ref[k] != 0}
        out.append({**r, **{f"{k}_error": v for k, v in e.items()}})
    return out


def plot(errs: list[dict], png: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 4.2))
    axes = fig.subplots(1, 2)
    for ax, measure in zip(axes, ("energy", "kappa_x")):
        for (model, variant), marker in zip(sorted({(r["model"], r["variant"]) for r in errs}), "osD^v<>ph*"):
            pts = sorted((int(r["dofs"]), r[f"{measure}_error"]) for r in errs
                         if (r["model"], r["variant"]) == (model, variant) and f"{measure}_error" in r)
            if pts:
                ax.loglog(*zip(*pts), marker=marker, label=f"{model} {variant}")
        ax.axhline(0.02, color="0.6", lw=0.8, ls="--")
        ax.set_xlabel("unknowns")
        ax.set_ylabel(f"relative error of {measure}")
        ax.grid(True, which="both", lw=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(png, dpi=110)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("source", help="a finished run folder (its end state is carried)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--models", nargs="+", choices=list(MODELS), default=list(MODELS))
    ap.add_argument("--variants", nargs="+", choices=("uniform", "vein", "far"), default=["uniform"])
    ap.add_argument("--levels", nargs="+", type=int, default=[0, 1, 2])
    ap.add_argument("--eps0", type=float, default=None, help="the state of SOURCE's row at this eps0 (a station; "
                    "default: its end state)")
    ap.add_argument("--reference-model", default="koiter-hhj", choices=list(MODELS))
    args = ap.parse_args(argv)
    comm = MPI.COMM_WORLD
    Path(args.out).mkdir(parents=True, exist_ok=True)
    rows = run(args, comm)
    if comm.rank == 0:
        ref = reference(rows, args.reference_model)
        if ref is None:
            print("no reference: need two converged uniform levels of", args.reference_model)
            return 0
        errs = errors(rows, ref)
        print("reference (Richardson, order 1):", {k: f"{v:.6g}" for k, v in ref.items()})
        for r in errs:
            print(f"{r['model']:>13} {r['variant']:>7} {r['level']}  {int(r['dofs']):>7} dofs  {float(r['seconds']):7.1f} s"
                  + "".join(f"  {k} {r.get(k + '_error', float('nan')):.2%}" for k in MEASURES))
        write_csv(errs, Path(args.out) / "mesh_study_errors.csv")
        at = f" at eps0 = {args.eps0:g}" if args.eps0 is not None else ""
        plot(errs, Path(args.out) / "mesh_study.png", f"the state of {Path(args.source).name}{at} relaxed on each mesh")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
