"""The lamina-midvein joint: rigid (one continuous shell) against hinged (a rotational spring).

The paper ties the plate's edges to the solid cylinder's edges: a shell edge tied to a solid
transmits forces but no moment, a hinge. This runs the Fig. 6 full mode's strip leaves
(L/W = 2, the paper's cylinder stiffness on a strip 0.05 W wide, 6387 dofs, to eps0 = 0.1)
with `midvein_joint` rigid and hinged at the given h/W and B_v/B_l, and prints eps0_c, the
final mode, kappa_x, w_max/W and the fold angle side by side. At h/W = 1e-2 the strip is as
wide as the paper's cylinder (2R = 0.05 W at B_v/B_l = 123).

    python benchmarks/midvein_joint.py [--out results/midvein_joint] [--thickness 1e-2]
        [--ratios 30 100] [--joint-stiffness 1] [--ranks-per-run 1]

A task farm (leafshell.leaf.sweep), resumable: rerun to continue; OUT/sweep.csv grows as points
finish; OUT/midvein_joint.png shows every final shape. Exit 0 when every point ends stable.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import leafshell  # noqa: F401  (FEniCSx import order)
from mpi4py import MPI

from leafshell.leaf import LeafConfig
from leafshell.leaf.studies import paper_midvein
from leafshell.leaf import Sweep, run_sweep

KEYS = ("h", "strip_thickness", "strip_modulus", "midvein_joint", "joint_stiffness")
EPS0_MAX = 0.1


def point(h_over_W: float, ratio: float, joint: str, stiffness: float) -> dict:
    """The LeafConfig keys of one leaf (the Fig. 6 full mode's strip leaf, fig6_phase_diagram.full_base)."""
    c = paper_midvein(LeafConfig(h=h_over_W * 10.0, R=0.25, mesh_grading=0.5, eps0_max=EPS0_MAX, step=0.01 * h_over_W),
                      ratio)
    return dict({k: getattr(c, k) for k in KEYS[:3]}, midvein_joint=joint, joint_stiffness=stiffness)


def base(h_over_W: float) -> dict:
    b = LeafConfig(R=0.25, mesh_grading=0.5, eps0_max=EPS0_MAX, step=0.01 * h_over_W).as_dict()
    b = {k: v for k, v in b.items() if k not in KEYS}
    b.update(midvein="strip")
    return b


def tile_shapes(rows, out: Path) -> Path:
    """OUT/midvein_joint.png: every finished leaf's final shape (its shape_final.png), titled."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    done = [r for r in rows if r["status"] != "failed" and (out / r["run"] / "shape_final.png").exists()]
    cols = max(1, len({r["B_v_over_B_l"] for r in done}))
    fig, axes = plt.subplots(-(-len(done) // cols), cols, figsize=(4 * cols, 2.9 * -(-len(done) // cols)), squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for ax, r in zip(axes.flat, done):
        ax.imshow(plt.imread(out / r["run"] / "shape_final.png"))
        spring = f", k = {r['joint_stiffness']:g} D_l/W" if r["midvein_joint"] == "hinged" else ""
        ax.set_title(f"B_v/B_l {r['B_v_over_B_l']:.3g}, {r['midvein_joint']}{spring}: {r['mode']}", fontsize=9)
    fig.tight_layout()
    png = out / "midvein_joint.png"
    fig.savefig(png, dpi=90)
    plt.close(fig)
    return png


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/midvein_joint")
    ap.add_argument("--thickness", type=float, default=1e-2, help="h/W (one value: the first step is 0.01 h/W)")
    ap.add_argument("--ratios", type=float, nargs="+", default=(30.0, 100.0), help="B_v/B_l")
    ap.add_argument("--joint-stiffness", type=float, nargs="+", default=(1.0,),
                    help="hinged joints' spring(s) in units of D_l / W")
    ap.add_argument("--ranks-per-run", type=int, default=1)
    args = ap.parse_args(argv)
    comm = MPI.COMM_WORLD
    hw = args.thickness
    pts = [point(hw, b, "rigid", 1.0) for b in args.ratios]
    pts += [point(hw, b, "hinged", k) for b in args.ratios for k in args.joint_stiffness]
    sweep = Sweep.from_points(base(hw), pts, Path(args.out), ranks_per_run=args.ranks_per_run)
    rows = run_sweep(sweep, comm=comm, progress=True)
    if comm.rank == 0:
        print(f"\nh/W = {hw:g}, strip 0.05 W, to eps0 = {EPS0_MAX}:")
        print(f"  {'B_v/B_l':>8} {'joint':>7} {'k':>5} {'eps0_c':>10} {'mode':>12} {'kappa_x':>8} {'w_max/W':>8} "
              f"{'fold':>6} {'seconds':>8}")
        for r in rows:
            if r["status"] == "failed":
                print(f"  {r.get('B_v_over_B_l') or float('nan'):8.3g} {r['midvein_joint']:>7}: failed: {r.get('error')}")
                continue
            print(f"  {r['B_v_over_B_l']:8.3g} {r['midvein_joint']:>7} {r['joint_stiffness']:5.3g} {r['eps0_c']:10.4e} "
                  f"{r['mode']:>12} {r['kappa_x']:8.4f} {r['w_max_over_W']:8.4f} {r['fold_angle']:6.3f} "
                  f"{r['seconds']:8.0f}" + ("" if r["stable"] else "  UNSTABLE"))
        print(f"wrote {args.out}/sweep.csv, {tile_shapes(rows, Path(args.out))}")
    return 0 if all(r["status"] != "failed" and r["stable"] for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
