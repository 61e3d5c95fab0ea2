"""Fig. 1D: four elliptical leaves whose dried shapes match species i-iv of the paper.

(i) Gardenia jasminoides, C-curled: soft midvein, C imperfection; (ii) Cyrtophyllum
fragrans, S-curled: soft midvein, a longer leaf (L/W = 3, which the paper finds favours the
S), S imperfection; (iii) Plumeria obtusa, folded: stiff midvein; (iv) Excoecaria
cochinchinensis, folded with wavy edges: stiffer midvein, thinner lamina. Midveins are
strips (full: width 0.05 W; coarse: 0.2 W) with the paper's cylinder stiffness (leafshell.leaf.studies.paper.paper_midvein).

    python demos/fig1d_four_leaves.py [--out results/fig1d]   # full: h/W = 5e-3 (iv: 2.5e-3), eps0 = 0.1
    python demos/fig1d_four_leaves.py --coarse                 # h/W = 1e-2, eps0 = 0.02

Imperfections have amplitude h. Coarse mode asserts that (i) ends C-curled, (ii) S-curled,
(iii) and (iv) folded (waves need the full mode's thinner lamina and finer mesh). Writes fig1d.png and one folder per leaf.
"""

from __future__ import annotations

from pathlib import Path

import leafshell  # noqa: F401  (orders the FEniCSx imports)
from mpi4py import MPI

from leafshell.leaf import LeafConfig, validate
from leafshell.leaf.studies import coarse_leaf, paper_midvein
from _support import Checks, finish, main_exit, parser
from leafshell.leaf import run_leaves

#          name                          B_v/B_l  L/W  seed  h/W scale
SPECIES = (("i_Gardenia_C", 0.3, 2.0, "C", 1.0),
           ("ii_Cyrtophyllum_S", 0.3, 3.0, "S", 1.0),
           ("iii_Plumeria_fold", 100.0, 2.0, "none", 1.0),
           ("iv_Excoecaria_wavy", 300.0, 2.0, "none", 0.5))
W = 10.0


def cases(coarse: bool) -> dict:
    out = {}
    for name, b, aspect, seed, scale in SPECIES:
        hw = (1e-2 if coarse else 5e-3) * (1.0 if coarse else scale)
        seeded = dict(seed=seed, seed_as="geometry", seed_amplitude=hw * W) if seed != "none" else {}
        if coarse:
            base = coarse_leaf(shape="ellipse", L=aspect * W, h=hw * W, eps0_max=0.02, **seeded)
        else:
            base = validate(LeafConfig(shape="ellipse", W=W, L=aspect * W, h=hw * W, R=0.25, mesh_grading=0.5,
                                             h_lamina=0.5 if scale < 1 else 1.0, eps0_max=0.1, **seeded))
        out[name] = paper_midvein(base, b)
    return out


def main(argv=None) -> int:
    args = parser(__doc__, "fig1d").parse_args(argv)
    comm = MPI.COMM_WORLD
    out = Path(args.out)
    runs = run_leaves(cases(args.coarse), out, comm=comm, progress=not args.quiet)
    if comm.rank == 0:
        from matplotlib.figure import Figure

        from leafshell.io import read_path
        from leafshell.plot import figure_panels as fp

        fig = Figure(figsize=(16, 4.2), layout="constrained")
        for k, (name, s) in enumerate(runs.items()):
            data = read_path(out / name)
            png = fp.render_states(data, [s["eps0_final"]], out / name, "shape")[0]
            fp.image(fig.add_subplot(1, 4, k + 1), png, f"{name}: {s['mode']}, B_v/B_l = {s['B_v_over_B_l']:.3g}")
        fp.save_figure(fig, out / "fig1d.png")
        for name, s in runs.items():
            print(f"  {name:>20}: {s['mode']} (stable {s['stable']}), kappa_x {s['kappa_x']:.4g} /mm, "
                  f"fold {s['fold_angle']:.3g} rad, w_max/W {s['w_max_over_W']:.3g}")
        print(f"wrote {out / 'fig1d.png'}")
    checks = Checks()
    modes = {name: s["mode"] for name, s in runs.items()}
    checks.expect(all(s["stable"] for s in runs.values()), "every leaf ends stable")
    for name, want in (("i_Gardenia_C", ("C-curl",)), ("ii_Cyrtophyllum_S", ("S-curl",)),
                       ("iii_Plumeria_fold", ("folded", "folded-wavy")), ("iv_Excoecaria_wavy", ("folded", "folded-wavy"))):
        checks.expect(modes[name] in want, f"{name}: {modes[name]} in {want}")
    return finish(checks, args.coarse, comm)


if __name__ == "__main__":
    main_exit(main)
