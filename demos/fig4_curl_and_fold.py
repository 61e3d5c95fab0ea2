"""Fig. 4: a soft midvein curls the leaf, a stiff one folds it.

The paper's Fig. 4 leaves: L/W = 2, h/W = 1e-3, E_v/E_l = 1000/30, a cylinder midvein with
R/h = 0.5 (B_v/B_l = 0.02, curling, panels A-C) and R/h = 2.5 (B_v/B_l = 12.3, folding
with edge waves, panels D-F), shrunk to eps0 = 1, 2, 6 and 10 %. Panels: renders coloured by
w at those strains, edge profiles at y = W/2, w_max/W against eps0.

    python demos/fig4_curl_and_fold.py [--out results/fig4]    # full: the paper's leaves
    python demos/fig4_curl_and_fold.py --coarse                 # about a minute per leaf
    mpiexec -n 2 python demos/fig4_curl_and_fold.py --coarse

Full mode: the paper's cylinders as rods (midvein = rod: R = 5e-4 W and 2.5e-3 W on one
mesh), first step 1e-5 (below eps0_c). Edge waves of the paper's
lambda ~ h^(2/3) eps0^(-1/2) W^(1/3) (0.3-0.7 mm here) are shorter than these 1 mm cells:
the full mode shows the curl and the fold, not the waves. Coarse mode keeps R/h and E_v/E_l but at h/W = 1e-2
(so B_v/B_l = 0.196 and 123), the cylinders replaced by strips of width 0.2 W with the same
bending AND stretching stiffness relative to the lamina (leafshell.leaf.studies.paper.matched_strip),
runs to eps0 = 2 % and asserts: both buckle and end stable, the soft midvein curls (C- or
S-curl), the stiff one folds, with the larger fold angle.
Writes fig4.png and one run folder per leaf under --out.
"""

from __future__ import annotations

from pathlib import Path

import leafshell  # noqa: F401  (orders the FEniCSx imports)
from mpi4py import MPI

from leafshell.leaf import LeafConfig, validate
from leafshell.leaf.studies import E_L, coarse_leaf, cylinder_ratios, matched_strip
from _support import Checks, finish, main_exit, parser
from leafshell.leaf import run_leaves

CURL_RH, FOLD_RH, H_OVER_W, COARSE_H_OVER_W = 0.5, 2.5, 1e-3, 1e-2
STRAINS = (0.01, 0.02, 0.06, 0.10)
COARSE_STRAINS = (0.01, 0.015, 0.02)
W, L = 10.0, 20.0


def cases(coarse: bool) -> dict:
    """{'curl': LeafConfig, 'fold': LeafConfig} of the chosen mode."""
    if coarse:
        base = coarse_leaf(eps0_max=COARSE_STRAINS[-1], eps0_stations=list(COARSE_STRAINS))
        return {name: matched_strip(base, *cylinder_ratios(rh, COARSE_H_OVER_W))
                for name, rh in (("curl", CURL_RH), ("fold", FOLD_RH))}
    h = H_OVER_W * W
    return {name: validate(LeafConfig(W=W, L=L, h=h, R=rh * h, E_l=E_L, E_v=1000.0, midvein="rod", h_lamina=1.0,
                                      mesh_grading=1.0, eps0_max=STRAINS[-1], eps0_stations=list(STRAINS),
                                      step=1e-5, max_step=0.01))
            for name, rh in (("curl", CURL_RH), ("fold", FOLD_RH))}


def figure(out, summaries, strains) -> None:
    from matplotlib.figure import Figure

    from leafshell.io import read_path
    from leafshell.plot import figure_panels as fp

    fig = Figure(figsize=(4 * len(strains) + 2, 10), layout="constrained")
    grid = fig.add_gridspec(4, len(strains))
    for r, name in enumerate(("curl", "fold")):
        data = read_path(out / name)
        pngs = fp.render_states(data, strains, out / name, "shape")
        for k, png in enumerate(pngs):
            fp.image(fig.add_subplot(grid[2 * r, k]), png, f"{name}, B_v/B_l = {summaries[name]['B_v_over_B_l']:.3g}")
        fp.edge_profiles(fig.add_subplot(grid[2 * r + 1, : len(strains) // 2]), data, strains, data["W"])
        fp.curve(fig.add_subplot(grid[2 * r + 1, len(strains) // 2:]), data, "w_max_over_W", ylabel="$w_{max}/W$",
                 critical=summaries[name]["eps0_c"])
    fp.save_figure(fig, out / "fig4.png")


def main(argv=None) -> int:
    args = parser(__doc__, "fig4").parse_args(argv)
    comm = MPI.COMM_WORLD
    out = Path(args.out)
    strains = COARSE_STRAINS if args.coarse else STRAINS
    summaries = run_leaves(cases(args.coarse), out, comm=comm, progress=not args.quiet)
    if comm.rank == 0:
        figure(out, summaries, strains)
        print(f"wrote {out / 'fig4.png'}")
    checks = Checks()
    curl, fold = summaries["curl"], summaries["fold"]
    for name, s in summaries.items():
        checks.expect(s["stable"] and s["eps0_c"] is not None,
                      f"{name}: buckles (eps0_c = {s['eps0_c']}) and ends stable ({s['stable']})")
    checks.expect(curl["mode"] in ("C-curl", "S-curl"), f"soft midvein curls: {curl['mode']}")
    checks.expect(fold["mode"] in ("folded", "folded-wavy"), f"stiff midvein folds: {fold['mode']}")
    checks.expect(fold["fold_angle"] > curl["fold_angle"],
                  f"fold angle stiff {fold['fold_angle']:.3g} > soft {curl['fold_angle']:.3g} rad")
    return finish(checks, args.coarse, comm)


if __name__ == "__main__":
    main_exit(main)
