"""eps0_c of the Fig. 3 leaf on two mesh levels, and eps0_c against h/W at fixed R/h.

Paper (eq. CritStrainScaling): eps0_c ~ (h/W)^2 at fixed R/h, so the log slope is 2.
Prints a table, writes OUT/critical_strain.csv and OUT/critical_strain.png.

    python benchmarks/critical_strain.py [--out results/benchmarks] [--quick]

--quick: the scaling on the coarse mesh (h_lamina = 2) only, for a smoke run.
--fixed-ratio: hold B_v/B_l at its Fig. 3 value (R varies with h) instead of R/h, to separate
the lamina's (h/W)^2 from the midvein's stiffening (B_v/B_l grows like h/W at fixed R/h).
--set KEY=VALUE (repeatable): a leaf option of every run (e.g. bending=hhj, membrane=blend).
--rod: the paper's Fig. 5D, R/h = 0.5 with the midvein as a rod (midvein = rod: the mesh does
not depend on R), h/W from 1e-3 to 1e-2, on mesh levels h_lamina = 1 and 0.5 mm; rows are
appended to OUT/critical_strain_rod.csv as they come and a rerun skips the rows it holds.
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import leafshell  # noqa: F401  (FEniCSx import order)
import numpy as np
from mpi4py import MPI

from leafshell.leaf import LeafConfig, apply_overrides, from_dict, validate
from leafshell.io import write_csv
from leafshell.leaf.studies import critical_strain

FIG3 = dict(W=10.0, L=20.0, h=0.075, R=0.25, E_l=30.0, E_v=1000.0, nu=0.48)
R_OVER_H = FIG3["R"] / FIG3["h"]


def radius(h_over_W, fixed_ratio):
    """Midvein half-width: R/h fixed, or (fixed_ratio) B_v/B_l fixed, R^4 ~ h^3 W."""
    h = h_over_W * FIG3["W"]
    if not fixed_ratio:
        return R_OVER_H * h
    return FIG3["R"] * (h / FIG3["h"]) ** 0.75


ROD_R_OVER_H = 0.5  # the paper's Fig. 5C-D


def with_sets(config: LeafConfig, sets=()) -> LeafConfig:
    """``config`` with the --set items applied, checked."""
    return from_dict(apply_overrides(config.as_dict(), sets)) if sets else config


def rod_config(h_over_W, h_lamina, sets=()):
    """The Fig. 3 leaf at h/W with a rod midvein of R/h = 0.5; the first step from eps0_c ~
    0.12 h/W (measured at h/W = 1e-3 and 2e-3), the path to 10 times that."""
    h = h_over_W * FIG3["W"]
    guess = 0.12 * h_over_W
    return with_sets(validate(LeafConfig(**{**FIG3, "h": h, "R": ROD_R_OVER_H * h}, midvein="rod", h_lamina=h_lamina,
                                         eps0_max=10 * guess, step=guess / 4, max_step=guess / 2)), sets)


def leaf_config(h_over_W, h_lamina, cells_across_vein=4, fixed_ratio=False, sets=()):
    h = h_over_W * FIG3["W"]
    guess = 80.0 * h_over_W**2  # eq. CritStrainScaling with the prefactor seen at Fig. 3
    return with_sets(validate(LeafConfig(**{**FIG3, "h": h, "R": radius(h_over_W, fixed_ratio)}, h_lamina=h_lamina,
                                         cells_across_vein=cells_across_vein, vein_cell_aspect=1.0,
                                         eps0_max=10 * guess, step=guess / 4, max_step=guess / 2)), sets)


ROD_HW = (1e-3, 2e-3, 5e-3, 1e-2)
ROD_LEVELS = (1.0, 0.5)
ROD_FIELDS = ["h_over_W", "R_over_h", "h_lamina", "dofs", "eps0_c", "lo", "hi", "B_v_over_B_l", "seconds"]


def rod_study(out: Path, comm, say, sets=()) -> int:
    """eps0_c against h/W at R/h = 0.5 (rod midvein) on two mesh levels; resumable (CSV rows)."""
    table = out / "critical_strain_rod.csv"
    rows = list(csv.DictReader(open(table))) if table.exists() else []
    done = {(float(r["h_over_W"]), float(r["h_lamina"])) for r in rows}
    for hl in ROD_LEVELS:
        for hw in ROD_HW:
            if (hw, hl) in done:
                continue
            r = critical_strain(rod_config(hw, hl, sets), comm=comm)
            if r.eps0_c is None:
                raise RuntimeError(f"no instability found (h/W = {hw:g}, h_lamina = {hl:g})")
            row = dict(h_over_W=hw, R_over_h=ROD_R_OVER_H, h_lamina=hl, dofs=r.dofs, eps0_c=r.eps0_c,
                       lo=r.bracket[0], hi=r.bracket[1], B_v_over_B_l=r.B_v_over_B_l, seconds=round(r.seconds, 1))
            say(f"rod h/W={hw:.4g} h_lamina={hl:g} dofs={r.dofs} eps0_c={r.eps0_c:.6g} "
                f"B_v/B_l={r.B_v_over_B_l:.4g} ({r.seconds:.0f} s)", flush=True)
            rows.append({k: str(v) for k, v in row.items()})
            if comm.rank == 0:
                write_csv(rows, table, ROD_FIELDS)
    curves, slopes = {}, {}
    for hl in ROD_LEVELS:
        x, y = np.array(sorted((float(r["h_over_W"]), float(r["eps0_c"])) for r in rows
                               if float(r["h_lamina"]) == hl)).T
        curves[hl], slopes[hl] = (x, y), np.polyfit(np.log(x), np.log(y), 1)[0]
        local = np.diff(np.log(y)) / np.diff(np.log(x))
        say(f"h_lamina = {hl:g}: log slope {slopes[hl]:.3f} (paper: 2); local slopes "
            + ", ".join(f"{v:.3f}" for v in local))
    if comm.rank == 0:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(4.5, 3.5))
        for hl, (x, y) in curves.items():
            ax.loglog(x, y, "o-", label=f"rod, h_lamina = {hl:g} mm (slope {slopes[hl]:.2f})")
        ax.loglog(x, y[0] * (x / x[0]) ** 2, "k--", lw=0.8, label="slope 2 (paper)")
        ax.loglog(x, y[0] * (x / x[0]), "k:", lw=0.8, label="slope 1")
        ax.set_xlabel("h / W")
        ax.set_ylabel(r"$\epsilon_0^c$")
        ax.set_title("R/h = 0.5, rod midvein, L/W = 2")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / "critical_strain_rod.png", dpi=150)
        say(f"wrote {table}, {out / 'critical_strain_rod.png'}")
    return 0 if all(math.isfinite(v) for v in slopes.values()) else 1


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/benchmarks")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--fixed-ratio", action="store_true")
    ap.add_argument("--rod", action="store_true", help="R/h = 0.5 with a rod midvein (Fig. 5D)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a leaf option of every run (repeatable), e.g. --set bending=hhj --set membrane=blend")
    args = ap.parse_args()
    comm = MPI.COMM_WORLD
    say = print if comm.rank == 0 else (lambda *a, **k: None)
    out = Path(args.out)
    if args.rod:
        return rod_study(out, comm, say, args.set)
    rows = []

    def measure(study, h_over_W, h_lamina, cells):
        cfg = leaf_config(h_over_W, h_lamina, cells, args.fixed_ratio, args.set)
        r = critical_strain(cfg, comm=comm)
        if r.eps0_c is None:
            raise RuntimeError(f"no instability found up to eps0 = {cfg.eps0_max:g} (h/W = {h_over_W:g})")
        row = dict(study=study, h_over_W=h_over_W, R_over_h=cfg.R / cfg.h, h_lamina=h_lamina, cells_across_vein=cells,
                   dofs=r.dofs, eps0_c=r.eps0_c, lo=r.bracket[0], hi=r.bracket[1], B_v_over_B_l=r.B_v_over_B_l,
                   seconds=r.seconds)
        say(f"{study:8s} h/W={h_over_W:.4g} h_lamina={h_lamina:g} cells={cells} dofs={r.dofs:7d} "
            f"eps0_c={r.eps0_c:.6g} [{r.bracket[0]:.6g}, {r.bracket[1]:.6g}] B_v/B_l={r.B_v_over_B_l:.4g} "
            f"({r.seconds:.0f} s)", flush=True)
        rows.append(row)
        return r.eps0_c

    # mesh level 2 halves every cell size: twice the cells across the midvein, half h_lamina
    levels = [(2.0, 4)] if args.quick or args.fixed_ratio else [(1.0, 4), (0.5, 8)]
    held = "B_v/B_l" if args.fixed_ratio else "R/h"
    hw = np.array([2.5e-3, 5e-3, 7.5e-3, 1e-2])
    hl, cells = levels[0]
    ec = np.array([measure("scaling", x, hl, cells) for x in hw])
    slope = np.polyfit(np.log(hw), np.log(ec), 1)[0]
    say(f"eps0_c against h/W at fixed {held}: log slope {slope:.3f} (paper: 2)")
    if not (args.quick or args.fixed_ratio):
        fine = np.array([measure("mesh", x, *levels[1]) for x in hw[2:]])
        for x, c, f in zip(hw[2:], ec[2:], fine):
            say(f"mesh levels at h/W = {x:g}: eps0_c {c:.6g} and {f:.6g}, relative difference {abs(c - f) / f:.3%}")
        slope_fine = np.log(fine[1] / fine[0]) / np.log(hw[3] / hw[2])
        slope_coarse = np.log(ec[3] / ec[2]) / np.log(hw[3] / hw[2])
        say(f"local log slope between h/W = {hw[2]:g} and {hw[3]:g}: {slope_coarse:.3f} (level 1), "
            f"{slope_fine:.3f} (level 2)")
    if comm.rank == 0:
        out.mkdir(parents=True, exist_ok=True)
        stem = "critical_strain_fixed_ratio" if args.fixed_ratio else "critical_strain"
        with open(out / f"{stem}.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(4.5, 3.5))
        ax.loglog(hw, ec, "o-", label=f"leafshell (slope {slope:.2f})")
        ax.loglog(hw, ec[2] * (hw / hw[2]) ** 2, "k--", lw=0.8, label="slope 2")
        ax.set_xlabel("h / W")
        ax.set_ylabel(r"$\epsilon_0^c$")
        held_value = rows[0]["B_v_over_B_l" if args.fixed_ratio else "R_over_h"]
        ax.set_title(f"{held} = {held_value:.4g} fixed, L/W = 2")
        ax.legend()
        fig.tight_layout()
        fig.savefig(out / f"{stem}.png", dpi=150)
        say(f"wrote {out / (stem + '.csv')}, {out / (stem + '.png')}")
    return 0 if math.isfinite(slope) else 1


if __name__ == "__main__":
    raise SystemExit(main())
