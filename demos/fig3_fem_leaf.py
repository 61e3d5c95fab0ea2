"""Fig. 3: the simplified drying leaf (W = 10, L = 20, h = 0.075, R = 0.25 mm) shrunk to 10 %.

Panels: A the shape at eps0 = 0.1 coloured by w; B cross-sections of the lamina (yz plane at
mid-length) and of the midvein (xz plane at y = 0) as eps0 grows; C the strain along x,
eps_x = |d phi/dx| - 1, in the lamina (map) and along the midvein; D the membrane stresses
sigma_xx and sigma_yy (MPa, leafshell.analysis.strain); E w_max/W and kappa_x against eps0.

    python demos/fig3_fem_leaf.py [--out results/fig3]   # full: the paper's leaf, 42k dofs
    python demos/fig3_fem_leaf.py --coarse                # the same B_v/B_l on a coarse leaf
    mpiexec -n 2 python demos/fig3_fem_leaf.py --coarse

Full mode is the default leaf of `leafshell run` with stations at eps0 = 2, 4, 6, 8, 10 %.
Coarse mode (h/W = 1e-2, R/W = 0.1, E_v set for the same B_v/B_l = 290.9; eps0_c = 0.016
there) runs to 4 % and asserts: it buckles and ends stable and folded (Fig. 3A), kappa_x
grows with eps0, the lamina edge shortens more than the midvein, which shortens by less than
half the lamina's shrinkage (eps_x(edge) < eps_x(midvein) <= 0, eps_x(midvein) > -eps0/2;
Fig. 3C).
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

FIG3_RATIO = 290.9  # B_v/B_l of the paper's Fig. 3 leaf
STRAINS = (0.02, 0.04, 0.06, 0.08, 0.10)
COARSE_STRAINS = (0.02, 0.03, 0.04)


def config(coarse: bool):
    if coarse:
        return with_ratio(coarse_leaf(eps0_max=COARSE_STRAINS[-1], eps0_stations=list(COARSE_STRAINS)),
                             FIG3_RATIO)
    # isotropic midvein cells: the default's stretched ones fold the late lamina differently
    # (docs/performance.md, "The leaf against its mesh")
    return validate(LeafConfig(eps0_stations=list(STRAINS), vein_cell_aspect=1.0))


def fields_at(data, cfg, surface):
    from leafshell.analysis import membrane_fields
    from leafshell.leaf import equivalent_strip

    E_vein = cfg.strip_modulus if cfg.midvein == "strip" else equivalent_strip(cfg.R, cfg.E_v)[1]
    return membrane_fields(data["x"], data["y"], surface["X"], eps0=surface["parameter"], R=cfg.R,
                           E_lamina=cfg.E_l, E_vein=E_vein, nu=cfg.nu)


def figure(out: Path, cfg, summary, strains) -> dict:
    """Write fig3.png; returns the strain numbers the checks use."""
    import matplotlib
    from matplotlib.figure import Figure

    from leafshell.io import read_path
    from leafshell.plot import figure_panels as fp

    data = read_path(out / "leaf")
    surfaces = fp.surfaces_at(data, strains)
    x, y = data["x"], data["y"]
    i0, j0 = int(np.argmin(np.abs(x))), int(np.argmin(np.abs(y)))
    fig = Figure(figsize=(16, 13), layout="constrained")
    grid = fig.add_gridspec(4, 3)
    png = fp.render_states(data, strains[-1:], out, "shape")[0]
    fp.image(fig.add_subplot(grid[0, 0]), png, f"A: eps0 = {strains[-1]:g}, {summary['mode']}")
    colours = matplotlib.colormaps["viridis"](np.linspace(0, 0.9, len(strains)))
    ax_yz, ax_xz = fig.add_subplot(grid[0, 1]), fig.add_subplot(grid[0, 2])
    for c, t, s in zip(colours, strains, surfaces):
        if s is None:
            continue
        X = s["X"]
        ax_yz.plot(X[i0, :, 1], X[i0, :, 2] - X[i0, j0, 2], color=c, label=rf"$\epsilon_0$ = {t:g}")
        ax_xz.plot(X[:, j0, 0], X[:, j0, 2] - X[i0, j0, 2], color=c)
    for ax, title, xl in ((ax_yz, "B: lamina, yz at mid-length", "y"), (ax_xz, "B: midvein, xz at y = 0", "x")):
        ax.set(title=title, xlabel=f"{xl} (mm)", ylabel="z (mm)")
        ax.grid(alpha=0.3)
    ax_yz.legend(fontsize=8, frameon=False)
    last = surfaces[-1]
    f = fields_at(data, cfg, last)
    extent = (x[0], x[-1], y[0], y[-1])
    for k, (name, val, title) in enumerate((("eps_x", f.eps_x, r"C: $\epsilon_x$"),
                                             ("sigma_xx", f.sigma_xx, r"D: $\sigma_{xx}$ (MPa)"),
                                             ("sigma_yy", f.sigma_yy, r"D: $\sigma_{yy}$ (MPa)"))):
        ax = fig.add_subplot(grid[1, k])
        lim = np.nanpercentile(np.abs(val), 99) or 1.0
        im = ax.imshow(val.T, origin="lower", extent=extent, cmap="coolwarm", vmin=-lim, vmax=lim, aspect="equal")
        fig.colorbar(im, ax=ax, shrink=0.8)
        ax.set(title=f"{title} at eps0 = {last['parameter']:g}", xlabel="x (mm)", ylabel="y (mm)")
    ax = fig.add_subplot(grid[2, :])
    edge = int(np.argmax(y))
    for c, t, s in zip(colours, strains, surfaces):
        if s is not None:
            g = fields_at(data, cfg, s)
            ax.plot(x, g.eps_x[:, j0], "-", color=c, label=rf"midvein, $\epsilon_0$ = {t:g}")
            ax.plot(x, g.eps_x[:, edge], ":", color=c)
    ax.set(title=r"C: $\epsilon_x$ along the midvein (solid) and the lamina edge y = W/2 (dotted)",
           xlabel="x (mm)", ylabel=r"$\epsilon_x$")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=3, frameon=False)
    fp.curve(fig.add_subplot(grid[3, 0:2]), data, "w_max_over_W", ylabel="E: $w_{max}/W$", critical=summary["eps0_c"])
    fp.curve(fig.add_subplot(grid[3, 2]), data, "kappa_x", ylabel=r"E: $\kappa_x$ (1/mm)", critical=summary["eps0_c"])
    fp.save_figure(fig, out / "fig3.png")
    middle = slice(x.size // 4, 3 * x.size // 4)  # away from the free ends' boundary layers
    return {"eps_x_vein": float(np.nanmean(f.eps_x[middle, j0])), "eps_x_edge": float(np.nanmean(f.eps_x[middle, edge])),
            "eps0": float(last["parameter"]), "kappa_x": np.asarray(data["measures"]["kappa_x"]),
            "eps": np.asarray(data["parameter"]), "stable": np.asarray(data["stable"], bool)}


def main(argv=None) -> int:
    args = parser(__doc__, "fig3").parse_args(argv)
    comm = MPI.COMM_WORLD
    out = Path(args.out)
    strains = COARSE_STRAINS if args.coarse else STRAINS
    cfg = config(args.coarse)
    s = run_leaves({"leaf": cfg}, out, comm=comm, progress=not args.quiet)["leaf"]
    nums = figure(out, cfg, s, strains) if comm.rank == 0 else None
    nums = comm.bcast(nums, root=0)
    if comm.rank == 0:
        print(f"wrote {out / 'fig3.png'}")
    checks = Checks()
    checks.expect(s["stable"] and s["eps0_c"] is not None, f"buckles (eps0_c = {s['eps0_c']}) and ends stable")
    checks.expect(s["mode"] in ("folded", "folded-wavy"), f"ends folded: {s['mode']}")
    post = nums["stable"] & (nums["eps"] > (s["eps0_c"] or np.inf))
    k = nums["kappa_x"][post]
    checks.expect(k.size >= 2 and np.all(np.diff(k) > 0), f"kappa_x grows with eps0 after buckling: {np.round(k, 5)}")
    checks.expect(nums["eps_x_edge"] < nums["eps_x_vein"] <= 0 and nums["eps_x_vein"] > -nums["eps0"] / 2,
                  f"eps_x(edge) {nums['eps_x_edge']:.4g} < eps_x(midvein) {nums['eps_x_vein']:.4g} <= 0, "
                  f"midvein above -eps0/2 = {-nums['eps0'] / 2:.4g}")
    return finish(checks, args.coarse, comm)


if __name__ == "__main__":
    main_exit(main)
