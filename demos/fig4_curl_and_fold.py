"""Fig. 4: a soft midvein curls the leaf, a stiff one folds it (the paper; here both curl).

The paper's Fig. 4 leaves: L/W = 2, h/W = 1e-3, E_v/E_l = 1000/30, a cylinder midvein with
R/h = 0.5 (B_v/B_l = 0.02, curling, panels A-C) and R/h = 2.5 (B_v/B_l = 12.3; the paper
says 12.9; folding with edge waves, panels D-F), shrunk to eps0 = 1, 2, 6 and 10 %. Panels:
renders coloured by w at those strains, edge profiles at y = W/2, w_max/W against eps0.

    python demos/fig4_curl_and_fold.py [--out results/fig4]    # full: to eps0 = 0.1
    python demos/fig4_curl_and_fold.py --coarse                 # the same leaves to eps0 = 0.001
    mpiexec -n 2 python demos/fig4_curl_and_fold.py --coarse

Both modes run the paper's leaves with the cylinders as rods (midvein = rod: R = 5e-4 W and
2.5e-3 W on one mesh), first step 1e-5 (below eps0_c). Full mode: lamina cells of 1 mm, to
eps0 = 0.1; edge waves of the paper's lambda ~ h^(2/3) eps0^(-1/2) W^(1/3) (0.3-0.7 mm here)
are shorter than these cells, which resolve the curl, not the waves. Coarse mode:
lamina cells of 2 mm, to eps0 = 0.001 (past both critical strains, 1.2e-4 and 3.0e-5),
no error estimate. Both check what the full mode finds (docs/reproduction.md): both leaves
buckle, end stable and curl (C- or S-curl: the fold angle below the curl angle). Where the
paper differs (its fold at R/h = 2.5) one line says so; only leafshell's checks set the exit
status (coarse mode).
Writes fig4.png and one run folder per leaf under --out.
"""

from __future__ import annotations

from pathlib import Path

import leafshell  # noqa: F401  (orders the FEniCSx imports)
from mpi4py import MPI

from leafshell.leaf import LeafConfig, validate
from leafshell.leaf.studies import E_L
from _support import CURLS, Checks, against_paper, finish, main_exit, parser
from leafshell.leaf import run_leaves

CURL_RH, FOLD_RH, H_OVER_W = 0.5, 2.5, 1e-3
#: the paper's modes of the two leaves (its Fig. 4)
PAPER = {"curl": "curls", "fold": "folds"}
STRAINS = (0.01, 0.02, 0.06, 0.10)
COARSE_STRAINS = (0.0005, 0.001)
COARSE_H_LAMINA = 2.0
W, L = 10.0, 20.0
COARSE_HELP = (f"the full mode's leaves (h/W = {H_OVER_W:g}, rods of R/h {CURL_RH:g} and {FOLD_RH:g}) with "
               f"{COARSE_H_LAMINA:g} mm lamina cells to eps0 = {COARSE_STRAINS[-1]:g}")


def cases(coarse: bool) -> dict:
    """{'curl': LeafConfig, 'fold': LeafConfig} of the chosen mode: the same leaves, the coarse
    mode's on a coarser lamina mesh, to a smaller eps0, without an error estimate."""
    h = H_OVER_W * W
    if coarse:
        mode = dict(h_lamina=COARSE_H_LAMINA, eps0_max=COARSE_STRAINS[-1], eps0_stations=list(COARSE_STRAINS),
                    error_estimate="none")
    else:
        mode = dict(h_lamina=1.0, eps0_max=STRAINS[-1], eps0_stations=list(STRAINS))
    return {name: validate(LeafConfig(W=W, L=L, h=h, R=rh * h, E_l=E_L, E_v=1000.0, midvein="rod", mesh_grading=1.0,
                                      step=1e-5, max_step=0.01, **mode))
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
    args = parser(__doc__, "fig4", COARSE_HELP).parse_args(argv)
    comm = MPI.COMM_WORLD
    out = Path(args.out)
    strains = COARSE_STRAINS if args.coarse else STRAINS
    if comm.rank == 0:
        print("fig4 " + ("coarse mode: " + COARSE_HELP if args.coarse else "full mode: the paper's leaves to eps0 = 0.1"))
    summaries = run_leaves(cases(args.coarse), out, comm=comm, progress=not args.quiet)
    if comm.rank == 0:
        figure(out, summaries, strains)
        print(f"wrote {out / 'fig4.png'}")
    checks = Checks()
    for name, s in summaries.items():
        checks.expect(s["stable"] and s["eps0_c"] is not None,
                      f"{name}: buckles (eps0_c = {s['eps0_c']}) and ends stable ({s['stable']})")
        checks.expect(s["mode"] in CURLS and s["fold_angle"] < s["curl_angle"],
                      f"{name} (B_v/B_l {s['B_v_over_B_l']:.3g}) curls: {s['mode']}, fold angle {s['fold_angle']:.3g} "
                      f"< curl angle {s['curl_angle']:.3g} rad")
    if comm.rank == 0:
        for name, s in summaries.items():
            line = against_paper(PAPER[name], s, f"R/h {CURL_RH if name == 'curl' else FOLD_RH:g} (B_v/B_l "
                                 f"{s['B_v_over_B_l']:.3g}), h/W {H_OVER_W:g}, eps0 {s['eps0_final']:g} (the "
                                 f"paper's: {STRAINS[0]:g}-{STRAINS[-1]:g})")
            if line:
                print(line)
    return finish(checks, args.coarse, comm)


if __name__ == "__main__":
    main_exit(main)
