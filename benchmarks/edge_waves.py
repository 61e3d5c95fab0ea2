"""Edge waves of folded rod leaves on meshes that resolve the paper's wavelength.

The paper predicts lambda ~ h^(2/3) eps0^(-1/2) W^(1/3) for the waves along a folded leaf's
free edge (0.9 to 2.3 mm at eps0 = 0.1 over the thicknesses below). Each leaf is L/W = 2
with the paper's cylinder as a rod (leafshell.leaf.studies.paper.paper_rod) at B_v/B_l = 1000, which
folds from h/W = 5e-3 up (docs/reproduction.md, Fig. 6 beyond the paper's grid), its edge
cells 0.15 mm (H_EDGE: at least 6 per predicted wave) and its surface sampled on 161 points
along x (8 per predicted wave at the thinnest), to eps0 = 0.1. Every path state classified
folded-wavy with at least 2 waves gives a wavelength along the edge
(leafshell.analysis.waviness: the dominant period after a degree-4 trend). A least-squares
fit log lambda = c + p log h + q log eps0 over them (paper: p = 2/3, q = -1/2).

    mpiexec -n 2 python benchmarks/edge_waves.py [--out results/edge_waves] [--thickness ...]

A task farm (leafshell.leaf.sweep, one rank per leaf), resumable: rerun to continue. Writes
OUT/edge_waves.csv (one row per wavy state), OUT/edge_waves_fit.json and OUT/edge_waves.png
(lambda against eps0 for each h/W, beside the paper's slope).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import leafshell  # noqa: F401  (FEniCSx import order)
from mpi4py import MPI

from leafshell.io import write_csv
from leafshell.leaf import LeafConfig, validate
from leafshell.leaf.studies import paper_rod
from leafshell.leaf import edge_wavelength
from leafshell.leaf import Sweep, run_sweep

THICKNESS = (5e-3, 1e-2, 2e-2)  # h/W
RATIO = 1000.0  # B_v/B_l
H_EDGE = 0.15  # mm
STATIONS = [0.04, 0.06, 0.08]
KEYS = ("h", "R", "step")
MIN_WAVES = 2.0
W = LeafConfig().W  # mm, every leaf's width


def config(h_over_W: float) -> LeafConfig:
    """The leaf at h/W (W = 10 mm); the first step 0.01 h/W lies below its eps0_c."""
    base = LeafConfig(h=h_over_W * W, R=0.25, mesh_grading=0.5, eps0_max=0.1, step=0.01 * h_over_W,
                      h_edge=H_EDGE, sample_nx=161, eps0_stations=STATIONS)
    return paper_rod(validate(base), RATIO)


def sweep(out: Path, thickness) -> Sweep:
    points = [{k: getattr(config(t), k) for k in KEYS} for t in thickness]
    base = {k: v for k, v in config(thickness[0]).as_dict().items() if k not in KEYS}
    return Sweep.from_points(base, points, out, 1)


def wavy_states(rows, out: Path) -> list[dict]:
    """One row per folded-wavy state with >= MIN_WAVES waves of every finished point."""
    from leafshell.io import read_path

    table = []
    for r in rows:
        if r["status"] == "failed":
            continue
        p = read_path(out / r["run"])
        m = p["measures"]
        for i in range(p["n_rows"]):
            if p["mode"][i] == "folded-wavy" and m["n_waves"][i] >= MIN_WAVES and p["stable"][i]:
                table.append({"h_over_W": r["h"] / W, "eps0": float(p["parameter"][i]),
                              "wavelength": float(m["wavelength"][i]), "n_waves": float(m["n_waves"][i]),
                              "wave_amplitude": float(m["wave_amplitude"][i]), "fold_angle": float(m["fold_angle"][i]),
                              "paper_scale": edge_wavelength(r["h"], W, float(p["parameter"][i]))})
    return table


def fit(table) -> dict:
    """Least squares log lambda = c + p log h + q log eps0 (p needs two thicknesses)."""
    lam = np.log([t["wavelength"] for t in table])
    h = np.log([t["h_over_W"] for t in table])
    e = np.log([t["eps0"] for t in table])
    cols = [np.ones_like(lam), e] + ([h] if len(set(h)) > 1 else [])
    coef, *_ = np.linalg.lstsq(np.column_stack(cols), lam, rcond=None)
    out = {"states": len(table), "q_eps0": float(coef[1]), "paper_q_eps0": -0.5, "paper_p_h": 2 / 3}
    out["p_h"] = float(coef[2]) if len(coef) > 2 else None
    per_h = {}
    for t in sorted({t["h_over_W"] for t in table}):
        sel = [x for x in table if x["h_over_W"] == t]
        if len(sel) >= 2:
            q = np.polyfit(np.log([x["eps0"] for x in sel]), np.log([x["wavelength"] for x in sel]), 1)[0]
            per_h[f"{t:g}"] = {"q_eps0": float(q), "wavelength_range": [min(x["wavelength"] for x in sel),
                                                                        max(x["wavelength"] for x in sel)]}
    out["per_h_over_W"] = per_h
    return out


def plot(table, png: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for t in sorted({t["h_over_W"] for t in table}):
        sel = [x for x in table if x["h_over_W"] == t]
        line, = ax.loglog([x["eps0"] for x in sel], [x["wavelength"] for x in sel], "o-", ms=3, label=f"h/W {t:g}")
        ax.loglog([x["eps0"] for x in sel], [x["paper_scale"] for x in sel], "--", color=line.get_color(), lw=1)
    ax.set_xlabel("eps0")
    ax.set_ylabel("edge wavelength (mm)")
    ax.set_title("edge waves, B_v/B_l = 1000: computed (o), paper's scale with prefactor 1 (--)", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="results/edge_waves")
    ap.add_argument("--thickness", type=float, nargs="+", default=list(THICKNESS), help="h/W values")
    args = ap.parse_args(argv)
    out = Path(args.out)
    rows = run_sweep(sweep(out, args.thickness), comm=MPI.COMM_WORLD)
    if MPI.COMM_WORLD.rank != 0:
        return 0
    table = wavy_states(rows, out)
    write_csv(table, out / "edge_waves.csv")
    for r in rows:
        print(f"  h/W {r['h'] / W:.4g}: {r.get('mode')} (stable {r.get('stable')}, {r['status']}, "
              f"{r.get('seconds') or 0:.0f} s, {r.get('dofs')} dofs)")
    if not table:
        print("no folded-wavy state with two or more waves: nothing to fit")
        return 1
    result = fit(table)
    (out / "edge_waves_fit.json").write_text(json.dumps(result, indent=1) + "\n")
    plot(table, out / "edge_waves.png")
    for t, f in result["per_h_over_W"].items():
        print(f"  h/W {t}: wavelength {f['wavelength_range'][0]:.3g}-{f['wavelength_range'][1]:.3g} mm, "
              f"exponent of eps0 {f['q_eps0']:.3f}")
    p = "-" if result["p_h"] is None else f"{result['p_h']:.3f}"
    print(f"fit over {result['states']} states: lambda ~ h^{p} eps0^{result['q_eps0']:.3f} (paper: h^0.667 eps0^-0.5)")
    print(f"wrote {out / 'edge_waves.csv'}, {out / 'edge_waves_fit.json'}, {out / 'edge_waves.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
