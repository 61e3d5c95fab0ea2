"""Fig. 5: the midvein curvature kappa_x grows linearly with eps0; its collapse; eps0_c ~ (h/W)^2.

B: kappa_x against eps0 for three midvein stiffnesses at L/W = 2, h/W = 7.5e-3 (post-buckling
log slope of kappa_x against eps0 in the upper half of the path: paper 1). C: kappa_x W^(7/3) h^(-4/3) against
eps0 W^2 h^(-2) at fixed midvein geometry for several h/W (the paper's collapse). D: eps0_c
against h/W (paper: slope 2).

    python demos/fig5_scaling.py [--out results/fig5]   # full
    python demos/fig5_scaling.py --coarse
    mpiexec -n 2 python demos/fig5_scaling.py --coarse

Full mode: B with R/W = 0.0125, 0.025, 0.05 (E_v = 1000 MPa, B_v/B_l = 18, 291, 4654) to
eps0 = 0.1; C and D as the paper, R/h = 0.5 with the midvein as a rod (midvein = rod) at
h/W = 1e-3, 2e-3, 5e-3, 1e-2, to eps0 = 0.05 (first step 0.03 h/W, below eps0_c). Coarse mode (R/W = 0.05; B_v/B_l = 10 and
100 at h/W = 1e-2, and 100 at h/W = 1.5e-2: C and D at fixed B_v/B_l rather than fixed R/h)
runs to eps0 = 0.03 and asserts: kappa_x falls as B_v/B_l grows;
the post-buckling log slope lies in 1 +- 0.25; eps0_c grows with h/W with a log slope in 2 +- 0.5.
Writes fig5.png and fig5.csv.
"""

from __future__ import annotations

from pathlib import Path

import leafshell  # noqa: F401  (orders the FEniCSx imports)
import numpy as np
from mpi4py import MPI

from leafshell.leaf import LeafConfig, validate
from leafshell.leaf.studies import coarse_leaf, with_ratio
from _support import Checks, finish, main_exit, parser
from leafshell.leaf import run_leaves
from leafshell.io import write_csv

W, L = 10.0, 20.0
R_OVER_H = 0.5  # the paper's Fig. 5C-D midvein: a rod (midvein = rod), whatever the mesh
THICK_HW = (1e-3, 2e-3, 5e-3, 1e-2)


def cases(coarse: bool) -> tuple[dict, dict]:
    """(stiffness cases for panel B, thickness cases for panels C-D): {name: LeafConfig}."""
    if coarse:
        base = dict(R=0.5, eps0_max=0.03, eps0_stations=[0.015, 0.02, 0.025])
        stiff = {f"B={r:g}": with_ratio(coarse_leaf(**base), r) for r in (10.0, 100.0)}
        thick = {"B=100": stiff["B=100"], "hW=0.015": with_ratio(coarse_leaf(h=0.15, **base), 100.0)}
        return stiff, thick
    stiff = {f"R/W={r:g}": validate(LeafConfig(R=r * W, eps0_max=0.1)) for r in (0.0125, 0.025, 0.05)}
    thick = {f"hW={hw:g}": validate(LeafConfig(h=hw * W, R=R_OVER_H * hw * W, midvein="rod", eps0_max=0.05,
                                               step=0.03 * hw, max_step=0.005)) for hw in THICK_HW}
    return stiff, thick


def post_buckling_slope(eps, kappa, eps_c) -> float:
    """Least-squares log slope of kappa_x against eps0 over the upper half of the path
    (eps0 >= max(eps0_max / 2, 2 eps0_c)), as read off the paper's log-log plot. NaN with
    fewer than two such states."""
    sel = (eps >= max(0.5 * eps.max(), 2 * eps_c)) & (kappa > 0)
    if sel.sum() < 2:
        return float("nan")
    return float(np.polyfit(np.log(eps[sel]), np.log(kappa[sel]), 1)[0])


def main(argv=None) -> int:
    args = parser(__doc__, "fig5").parse_args(argv)
    comm = MPI.COMM_WORLD
    out = Path(args.out)
    stiff, thick = cases(args.coarse)
    runs = run_leaves({**thick, **stiff}, out, comm=comm, progress=not args.quiet)  # C-D first
    from leafshell.io import read_path

    paths = {name: read_path(out / name) for name in runs}
    rows = []
    for name, s in runs.items():
        d = paths[name]
        stable = np.asarray(d["stable"], bool)
        eps, kap = np.asarray(d["parameter"])[stable], np.abs(np.asarray(d["measures"]["kappa_x"]))[stable]
        slope = post_buckling_slope(eps, kap, s["eps0_c"]) if s["eps0_c"] else float("nan")
        rows.append(dict(case=name, B_v_over_B_l=s["B_v_over_B_l"], h_over_W=(stiff.get(name) or thick[name]).h / W,
                         eps0_c=s["eps0_c"], kappa_x_final=s["kappa_x"], eps0_final=s["eps0_final"],
                         post_buckling_slope=slope, mode=s["mode"], stable=s["stable"]))
    hw = np.array([r["h_over_W"] for r in rows if r["case"] in thick])
    ec = np.array([r["eps0_c"] or np.nan for r in rows if r["case"] in thick])
    crit_slope = float(np.polyfit(np.log(hw), np.log(ec), 1)[0]) if np.isfinite(ec).all() else float("nan")
    if comm.rank == 0:
        write_csv(rows, out / "fig5.csv")
        figure(out, runs, paths, stiff, thick, hw, ec, crit_slope)
        for r in rows:
            print(f"  {r['case']:>12}: B_v/B_l {r['B_v_over_B_l']:8.4g}  eps0_c {r['eps0_c']}  kappa_x "
                  f"{r['kappa_x_final']:.4g} /mm at {r['eps0_final']:g}  post-buckling slope {r['post_buckling_slope']:.3f}")
        print(f"  log slope of eps0_c against h/W: {crit_slope:.3f} (paper: 2); wrote {out / 'fig5.png'}")
    checks = Checks()
    by_ratio = sorted((r for r in rows if r["case"] in stiff), key=lambda r: r["B_v_over_B_l"])
    k = [abs(r["kappa_x_final"]) for r in by_ratio]
    checks.expect(all(r["stable"] for r in rows), "every final state is stable")
    checks.expect(all(a > b for a, b in zip(k, k[1:])), f"kappa_x falls as B_v/B_l grows: {np.round(k, 5)}")
    for r in by_ratio:
        checks.expect(abs(r["post_buckling_slope"] - 1) <= 0.25,
                      f"{r['case']}: post-buckling log slope {r['post_buckling_slope']:.3f} in 1 +- 0.25")
    checks.expect(abs(crit_slope - 2) <= 0.5, f"eps0_c ~ (h/W)^{crit_slope:.3f}, exponent in 2 +- 0.5")
    return finish(checks, args.coarse, comm)


def figure(out, runs, paths, stiff, thick, hw, ec, crit_slope):
    from matplotlib.figure import Figure

    from leafshell.plot import figure_panels as fp

    fig = Figure(figsize=(15, 4.5), layout="constrained")
    ax_b, ax_c, ax_d = (fig.add_subplot(1, 3, k) for k in (1, 2, 3))
    def buckled(name):
        """eps0 and |kappa_x| of the stable post-buckling states (the flat ones carry only noise)."""
        d = paths[name]
        eps, kx = np.asarray(d["parameter"]), np.abs(d["measures"]["kappa_x"])
        keep = np.asarray(d["stable"], bool) & (eps > (runs[name]["eps0_c"] or np.inf))
        return eps[keep], kx[keep]

    for name in stiff:
        ax_b.loglog(*buckled(name), "o-", ms=3, label=f"{name}, B_v/B_l = {runs[name]['B_v_over_B_l']:.3g}")
    ax_b.set(title=r"B: $\kappa_x$ against $\epsilon_0$", xlabel=r"$\epsilon_0$", ylabel=r"$\kappa_x$ (1/mm)")
    for name, cfg in thick.items():
        e, kx = buckled(name)
        ax_c.loglog(e * W ** 2 / cfg.h ** 2, kx * W ** (7 / 3) * cfg.h ** (-4 / 3), "o-", ms=3, label=name)
    ax_c.set(title="C: collapse", xlabel=r"$\epsilon_0 W^2 h^{-2}$", ylabel=r"$\kappa_x W^{7/3} h^{-4/3}$")
    ax_d.loglog(hw, ec, "o", label="computed")
    if np.isfinite(ec).all():
        ax_d.loglog(hw, ec[0] * (hw / hw[0]) ** 2, "--", color="0.4", label="slope 2")
    ax_d.set(title=rf"D: $\epsilon_0^c$ against h/W (log slope {crit_slope:.2f})", xlabel="h/W",
             ylabel=r"$\epsilon_0^c$")
    for ax in (ax_b, ax_c, ax_d):
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8, frameon=False)
    fp.save_figure(fig, out / "fig5.png")


if __name__ == "__main__":
    main_exit(main)
