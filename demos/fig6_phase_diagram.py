"""Fig. 6: phase diagram of the final shape over B_v/B_l and h/W (an MPI task farm).

Each point is a leaf (L/W = 2) shrunk to eps0 = 0.1 and classified (flat, C-curl, S-curl,
folded, folded-wavy; leafshell.analysis.classify). The paper varies B_v/B_l through the
midvein radius at E_v/E_l = 1000/30; here every midvein is that cylinder as a rod
(midvein = rod, leafshell.leaf.studies.paper.paper_rod: radius, axial, bending and torsional
stiffness of the cylinder on the centre line), so one mesh serves every point; the first
step is 0.01 h/W (below every eps0_c).

    mpiexec -n 2 python demos/fig6_phase_diagram.py [--ranks-per-run 1] [--out results/fig6]
    python demos/fig6_phase_diagram.py --coarse

Full mode: B_v/B_l in {0.3, 1, 3, 10, 30, 100} x h/W in {1e-3, 2.5e-3, 5e-3, 1e-2} (24 leaves,
resumable: rerun to continue; --ratios and --thickness give another grid, in another --out).
Coarse mode: the full mode's leaves at B_v/B_l in {0.3, 10}, h/W = 1e-2 with 2 mm lamina
cells, to eps0 = 0.02, no error estimate (COARSE_SET). It stops at 10: from 30 on these
leaves fold first and curl only later (B_v/B_l = 100: folded at eps0 = 0.02, C-curl at 0.1),
which a short path cannot check. On the paper's grid both modes check what the full mode
finds (docs/reproduction.md): every point ends stable and curls; on another grid only that
every point ends stable. Where the paper's Fig. 6 differs (it folds from B_v/B_l = 12.9 at
h/W >= 1e-3, curls below 1) one line per point says so; only leafshell's checks set the
exit status (coarse mode). Writes fig6.png (the modes, and each point's fold angle over its
curl angle), fig6_shapes.png (each point's final shape on the grid, captioned with its mode,
both angles and the paper's mode), sweep.csv, boundary.csv (the B_v/B_l bracket where the final mode turns from
curl to fold at each h/W, from this grid and any --merge'd one), one folder per point.
"""

from __future__ import annotations

from pathlib import Path

import leafshell  # noqa: F401  (orders the FEniCSx imports)
from mpi4py import MPI

from leafshell.leaf import LeafConfig, apply_overrides, from_dict
from leafshell.leaf.studies import paper_mode, paper_rod
from leafshell.analysis import phase_boundary
from leafshell.io import write_csv
from _support import CURLS, Checks, against_paper, finish, main_exit, number, parser
from leafshell.leaf import Sweep, finished_rows, run_sweep

RATIOS = (0.3, 1.0, 3.0, 10.0, 30.0, 100.0)
THICKNESS = (1e-3, 2.5e-3, 5e-3, 1e-2)
COARSE_RATIOS, COARSE_THICKNESS = (0.3, 10.0), (1e-2,)
#: the coarse mode's changes to the full mode's leaf: 2 mm lamina cells, a shorter path, no error estimate
COARSE_SET = ("h_lamina=2.0", "eps0_max=0.02", "error_estimate=none")
COARSE_HELP = (f"the full mode's rod leaves at B_v/B_l {' and '.join(f'{b:g}' for b in COARSE_RATIOS)}, h/W = "
               f"{COARSE_THICKNESS[0]:g} with {', '.join(COARSE_SET)}")
ROD_KEYS = ("h", "step", "R")


def sweep(coarse: bool, out: Path, ranks_per_run: int, ratios=None, thickness=None, overrides=()) -> Sweep:
    """The grid's sweep; ratios, thickness and 'key=value' overrides of the leaf's options (full
    mode only) replace the paper's grid and the full mode's leaf; the coarse mode is the full
    mode's leaf with COARSE_SET on the coarse grid."""
    if coarse:
        ratios, thickness, overrides = COARSE_RATIOS, COARSE_THICKNESS, COARSE_SET
    else:
        ratios, thickness = ratios or RATIOS, thickness or THICKNESS
    points = [{k: getattr(paper_rod(full_leaf(hw, overrides), b), k) for k in ROD_KEYS}
              for hw in thickness for b in ratios]
    base = {k: v for k, v in full_leaf(THICKNESS[0], overrides).as_dict().items() if k not in ROD_KEYS}
    base.update(midvein="rod")
    return Sweep.from_points(base, points, out, ranks_per_run)


def full_base(hw: float) -> dict:
    """The full mode's leaf at h/W = hw before its midvein is set; the first step 0.01 h/W
    lies below every eps0_c of the grid."""
    return dict(h=hw * 10.0, R=0.25, mesh_grading=0.5, eps0_max=0.1, step=0.01 * hw)


def full_leaf(hw: float, overrides=()) -> LeafConfig:
    """The full mode's leaf at h/W = hw with 'key=value' overrides applied (checked)."""
    return from_dict(apply_overrides(full_base(hw), overrides))


def print_boundary(boundary: dict, path: Path):
    """Print the curl-to-fold bracket of B_v/B_l at each h/W and write it as a CSV table."""
    table = []
    for hw, b in boundary.items():
        table.append({"h_over_W": hw, "curls_up_to": b.curl, "folds_from": b.fold, "estimate": b.estimate,
                      "ordered": b.ordered})
        where = (f"between {b.curl:g} and {b.fold:g}" if b.estimate is not None else
                 f"above {b.curl:g} (no fold)" if b.fold is None else f"below {b.fold:g} (no curl)")
        print(f"  boundary at h/W {hw:.4g}: B_v/B_l {where}" + ("" if b.ordered else " (a curl above a fold)"))
    write_csv(table, path)


def print_paper(rows):
    """One line per point where the paper's mode differs from leafshell's (against_paper)."""
    for r in rows:
        paper = paper_mode(r.get("B_v_over_B_l") or 0.0, r["h_over_W"]) if r["status"] != "failed" else None
        line = paper and against_paper(paper, r, f"B_v/B_l {r['B_v_over_B_l']:.3g}, h/W {r['h_over_W']:.4g}")
        if line:
            print(line)


def main(argv=None) -> int:
    p = parser(__doc__, "fig6", COARSE_HELP)
    p.add_argument("--ranks-per-run", type=int, default=1, help="ranks per leaf (the world is split into groups)")
    p.add_argument("--ratios", type=float, nargs="+", help="full mode: these B_v/B_l instead of the paper's "
                   f"{' '.join(f'{b:g}' for b in RATIOS)} (use another --out: a sweep folder keeps its grid)")
    p.add_argument("--thickness", type=float, nargs="+", help="full mode: these h/W instead of "
                   f"{' '.join(f'{t:g}' for t in THICKNESS)}")
    p.add_argument("--merge", nargs="+", default=[], metavar="DIR",
                   help="full mode: draw (and bracket the boundary with) these other sweeps' finished points too")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="full mode: set a leaf option (docs/options.md), e.g. --set eps0_max=0.02; repeatable")
    args = p.parse_args(argv)
    if args.coarse and (args.ratios or args.thickness or args.set):
        p.error("--ratios, --thickness and --set change the full mode's grid; the coarse grid is fixed")
    comm = MPI.COMM_WORLD
    out = Path(args.out)
    if comm.rank == 0 and args.coarse:
        print(f"fig6 coarse mode: {COARSE_HELP}")
    grid = sweep(args.coarse, out, args.ranks_per_run, args.ratios, args.thickness, args.set)
    rows = run_sweep(grid, comm=comm, progress=not args.quiet)
    if comm.rank == 0:
        from leafshell.plot import plot_phase_diagram, plot_shape_gallery

        for r in rows:
            r["run_dir"] = out / r["run"]
        drawn = rows + [dict(r, run_dir=Path(d) / r["run"]) for d in args.merge for r in finished_rows(d)]
        for r in drawn:
            r["h_over_W"] = r["h"] / 10.0
        labels = {"B_v_over_B_l": "$B_v/B_l$", "h_over_W": "h/W"}
        plot_phase_diagram(drawn, ["B_v_over_B_l", "h_over_W"], out / "fig6.png",
                           title="Fig. 6: final mode at the last eps0", labels=labels)
        shapes = plot_shape_gallery(drawn, out / "fig6_shapes.png", labels={"B_v_over_B_l": "B_v/B_l", "h_over_W": "h/W"},
                                    paper=lambda r: paper_mode(r.get("B_v_over_B_l") or 0.0, r["h_over_W"]),
                                    title="Fig. 6: final shapes")
        for r in sorted(drawn, key=lambda r: (r["h_over_W"], r.get("B_v_over_B_l") or 0)):
            print(f"  B_v/B_l {r.get('B_v_over_B_l') or float('nan'):8.3g}  h/W {r['h_over_W']:.4g}: "
                  f"{r.get('mode')} (stable {r.get('stable')}, {r['status']}; fold angle "
                  f"{number(r.get('fold_angle')):.3g}, curl angle {number(r.get('curl_angle')):.3g} rad)")
        print_boundary(phase_boundary(drawn, "B_v_over_B_l", "h_over_W"), out / "boundary.csv")
        print(f"wrote {out / 'fig6.png'}" + (f", {shapes}" if shapes else ""))
    checks = Checks()
    checks.expect(all(r["status"] != "failed" and r.get("stable") for r in rows), "every point ran and ends stable")
    if not (args.ratios or args.thickness or args.set):  # the full mode's finding holds for its grid, not for any other
        modes = sorted({r.get("mode") or "none" for r in rows})
        checks.expect(all(r.get("mode") in CURLS for r in rows), f"every point curls: {', '.join(modes)}")
    if comm.rank == 0:
        print_paper(rows)
    return finish(checks, args.coarse, comm)


if __name__ == "__main__":
    main_exit(main)
