"""Fig. 6: phase diagram of the final shape over B_v/B_l and h/W (an MPI task farm).

Each point is a leaf (L/W = 2) shrunk to eps0 = 0.1 and classified (flat, C-curl, S-curl,
folded, folded-wavy; leafshell.analysis.classify). The paper varies B_v/B_l through the
midvein radius at E_v/E_l = 1000/30; in full mode every midvein is that cylinder as a rod
(midvein = rod, leafshell.leaf.studies.paper.paper_rod: radius, axial, bending and torsional
stiffness of the cylinder on the centre line), so one mesh serves every point; the first
step is 0.01 h/W (below every eps0_c). Coarse mode puts the cylinder's stiffness on a strip
(leafshell.leaf.studies.paper.paper_midvein).

    mpiexec -n 2 python demos/fig6_phase_diagram.py [--ranks-per-run 1] [--out results/fig6]
    python demos/fig6_phase_diagram.py --coarse

Full mode: B_v/B_l in {0.3, 1, 3, 10, 30, 100} x h/W in {1e-3, 2.5e-3, 5e-3, 1e-2} (24 leaves,
resumable: rerun to continue; --ratios and --thickness give another grid, in another --out).
Coarse mode: B_v/B_l in {0.3, 100} at h/W = 1e-2 to eps0 = 0.02 on the coarse leaf,
asserting: both stable, the soft midvein curls, the stiff one folds. Full mode on the
paper's grid compares the same two with the paper (printed; the exit status is 0); on
another grid it checks only that every point ends stable. Writes fig6.png, sweep.csv,
boundary.csv (the B_v/B_l bracket where the final mode turns from curl to fold at each h/W,
from this grid and any --merge'd one), one folder per point.
"""

from __future__ import annotations

from pathlib import Path

import leafshell  # noqa: F401  (orders the FEniCSx imports)
from mpi4py import MPI

from leafshell.leaf import LeafConfig, apply_overrides, from_dict
from leafshell.leaf.studies import coarse_leaf, paper_midvein, paper_rod
from leafshell.analysis import phase_boundary
from leafshell.io import write_csv
from _support import Checks, finish, main_exit, parser
from leafshell.leaf import Sweep, finished_rows, run_sweep

RATIOS = (0.3, 1.0, 3.0, 10.0, 30.0, 100.0)
THICKNESS = (1e-3, 2.5e-3, 5e-3, 1e-2)
COARSE_RATIOS, COARSE_THICKNESS = (0.3, 100.0), (1e-2,)
STRIP_KEYS = ("h", "strip_thickness", "strip_modulus")
ROD_KEYS = ("h", "step", "R")


def sweep(coarse: bool, out: Path, ranks_per_run: int, ratios=None, thickness=None, overrides=()) -> Sweep:
    """The grid's sweep; ratios, thickness and 'key=value' overrides of the leaf's options (full
    mode only) replace the paper's grid and the full mode's leaf."""
    if coarse:
        ratios, thickness = COARSE_RATIOS, COARSE_THICKNESS
    else:
        ratios, thickness = ratios or RATIOS, thickness or THICKNESS
    points = []
    for hw in thickness:
        for b in ratios:
            if coarse:
                base_cfg = coarse_leaf(h=hw * 10.0, eps0_max=0.02)
                points.append({k: getattr(paper_midvein(base_cfg, b), k) for k in STRIP_KEYS})
            else:
                c = paper_rod(full_leaf(hw, overrides), b)
                points.append({k: getattr(c, k) for k in ROD_KEYS})
    if coarse:
        base = {k: v for k, v in coarse_leaf(eps0_max=0.02).as_dict().items() if k not in STRIP_KEYS}
        base.update(midvein="strip")
    else:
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


def main(argv=None) -> int:
    p = parser(__doc__, "fig6")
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
    grid = sweep(args.coarse, out, args.ranks_per_run, args.ratios, args.thickness, args.set)
    rows = run_sweep(grid, comm=comm, progress=not args.quiet)
    if comm.rank == 0:
        from leafshell.plot import plot_phase_diagram

        drawn = rows + [r for d in args.merge for r in finished_rows(d)]
        for r in drawn:
            r["h_over_W"] = r["h"] / 10.0
        plot_phase_diagram(drawn, ["B_v_over_B_l", "h_over_W"], out / "fig6.png",
                           title="Fig. 6: final mode at the last eps0", labels={"B_v_over_B_l": "$B_v/B_l$", "h_over_W": "h/W"})
        for r in sorted(drawn, key=lambda r: (r["h_over_W"], r.get("B_v_over_B_l") or 0)):
            print(f"  B_v/B_l {r.get('B_v_over_B_l') or float('nan'):8.3g}  h/W {r['h_over_W']:.4g}: "
                  f"{r.get('mode')} (stable {r.get('stable')}, {r['status']})")
        print_boundary(phase_boundary(drawn, "B_v_over_B_l", "h_over_W"), out / "boundary.csv")
        print(f"wrote {out / 'fig6.png'}")
    checks = Checks()
    checks.expect(all(r["status"] != "failed" and r.get("stable") for r in rows), "every point ran and ends stable")
    if not (args.ratios or args.thickness or args.set):  # the paper's claims hold for its grid, not for any other
        soft = min(rows, key=lambda r: r["B_v_over_B_l"] or 0)
        stiff = max(rows, key=lambda r: r["B_v_over_B_l"] or 0)
        claim = "" if args.coarse else "as in the paper: "
        checks.expect(soft.get("mode") in ("C-curl", "S-curl"), f"{claim}softest midvein curls: {soft.get('mode')}")
        checks.expect(stiff.get("mode") in ("folded", "folded-wavy"), f"{claim}stiffest midvein folds: {stiff.get('mode')}")
    return finish(checks, args.coarse, comm)


if __name__ == "__main__":
    main_exit(main)
