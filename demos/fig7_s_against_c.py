"""Fig. 7: elastic energy of the S-curled against the C-curled leaf at eps0 = 0.05.

Each leaf (L/W = 2) gets a geometric imperfection (a stress-free reference surface) of C or
S shape, amplitude h, and is shrunk to eps0 = 0.05; the total elastic energy E (N mm)
of both is compared as the midvein stiffens. The paper varies R (and, on one curve, E_v); here
the midvein is the strip of width 0.05 W carrying the paper's cylinder stiffness of each
B_v/B_l (leafshell.leaf.studies.paper.paper_midvein), and the E_v curve scales a cylinder of
R/W = 0.025 (E_v varied).

    python demos/fig7_s_against_c.py [--out results/fig7]   # full
    python demos/fig7_s_against_c.py --coarse

Full mode: h/W = 0.01 and 0.005, B_v/B_l in {0.1, 0.3, 1, 3, 10, 30}, both seeds (24 leaves)
plus the E_v series at h/W = 0.005 (12 more). Coarse mode: h/W = 0.01, B_v/B_l = 0.3 and 30,
eps0 = 0.03, asserting: every leaf ends stable in its seed's mode (else the comparison says
nothing), and the relative energy gap (E_S - E_C)/E_C is positive at the stiff midvein and
larger there than at the soft one (the paper: the C-mode is preferred, increasingly so with
B_v/B_l). Each leaf follows its seed's branch (branch_switch off): at B_v/B_l = 30 the
S-branch is unstable over part of the path (about eps0 = 0.007-0.024 on the coarse mesh), where a
switch would land on the C-branch and leave nothing to compare; those states are reported
UNSTABLE, and only the final states, which must be stable, are compared. Failed steps are
halved before an energy descent is tried (descent_step), so that no leaf is rolled from its
seed's branch into the other mode by a descent.
Writes fig7.png and fig7.csv.
"""

from __future__ import annotations

from pathlib import Path

import leafshell  # noqa: F401  (orders the FEniCSx imports)
import numpy as np
from mpi4py import MPI

from leafshell.leaf import LeafConfig, validate
from leafshell.leaf.studies import coarse_leaf, paper_midvein, with_ratio
from _support import Checks, finish, main_exit, parser
from leafshell.leaf import run_leaves
from leafshell.io import write_csv

RATIOS = (0.1, 0.3, 1.0, 3.0, 10.0, 30.0)
# each leaf must stay on its seed's branch: no branch switch, and a failed step is halved
# before an energy descent (which could roll an S-leaf into the C-mode) is tried
BRANCH_DESCENT_STEP = 0.00125
COARSE_RATIOS = (0.3, 30.0)


def cases(coarse: bool) -> dict:
    """{(series, B_v/B_l, seed): LeafConfig}."""
    out = {}
    seeds = ("C", "S")
    if coarse:
        for b in COARSE_RATIOS:
            for seed in seeds:
                base = coarse_leaf(eps0_max=0.03, seed=seed, seed_as="geometry", seed_amplitude=0.1,
                                     descent_step=BRANCH_DESCENT_STEP, branch_switch=False)
                out[("hW=0.01", b, seed)] = paper_midvein(base, b)
        return out
    for hw in (0.01, 0.005):
        for b in RATIOS:
            for seed in seeds:
                base = validate(LeafConfig(h=hw * 10.0, R=0.25, mesh_grading=0.5, eps0_max=0.05, seed=seed,
                                                 seed_as="geometry", seed_amplitude=hw * 10.0,
                                                 descent_step=BRANCH_DESCENT_STEP, branch_switch=False))
                out[(f"hW={hw:g}", b, seed)] = paper_midvein(base, b)
                if hw == 0.005:
                    out[("E_v, hW=0.005", b, seed)] = with_ratio(base, b)
    return out


def name(key) -> str:
    series, b, seed = key
    return f"{series.replace(', ', '_').replace('E_v', 'Ev')}_B={b:g}_{seed}"


def main(argv=None) -> int:
    args = parser(__doc__, "fig7").parse_args(argv)
    comm = MPI.COMM_WORLD
    out = Path(args.out)
    cs = cases(args.coarse)
    runs = run_leaves({name(k): c for k, c in cs.items()}, out, comm=comm, progress=not args.quiet)
    rows = []
    for series in dict.fromkeys(k[0] for k in cs):
        for b in dict.fromkeys(k[1] for k in cs if k[0] == series):
            sc, ss = runs[name((series, b, "C"))], runs[name((series, b, "S"))]
            rows.append(dict(series=series, B_v_over_B_l=sc["B_v_over_B_l"], E_C=sc["energy"], E_S=ss["energy"],
                             gap=(ss["energy"] - sc["energy"]) / sc["energy"], mode_C=sc["mode"], mode_S=ss["mode"],
                             stable=bool(sc["stable"] and ss["stable"])))
    if comm.rank == 0:
        write_csv(rows, out / "fig7.csv")
        figure(out, rows)
        for r in rows:
            print(f"  {r['series']:>14} B_v/B_l {r['B_v_over_B_l']:7.3g}: E_C {r['E_C']:.5g} ({r['mode_C']}), "
                  f"E_S {r['E_S']:.5g} ({r['mode_S']}), (E_S - E_C)/E_C = {r['gap']:+.3e}")
        print(f"wrote {out / 'fig7.png'}")
    checks = Checks()
    checks.expect(all(r["stable"] for r in rows), "every leaf ends stable")
    for r in rows:
        checks.expect(r["mode_C"] == "C-curl" and r["mode_S"] == "S-curl",
                      f"B_v/B_l {r['B_v_over_B_l']:.3g}: the seeds keep their modes (C: {r['mode_C']}, S: {r['mode_S']})")
    rows_c = sorted(rows, key=lambda r: r["B_v_over_B_l"])
    soft, stiff = rows_c[0], rows_c[-1]
    checks.expect(stiff["gap"] > 0, f"stiff midvein prefers C: (E_S - E_C)/E_C = {stiff['gap']:+.3e} > 0")
    checks.expect(stiff["gap"] > soft["gap"], f"the gap grows with B_v/B_l: {soft['gap']:+.3e} -> {stiff['gap']:+.3e}")
    return finish(checks, args.coarse, comm)


def figure(out, rows):
    from matplotlib.figure import Figure

    from leafshell.plot import figure_panels as fp

    fig = Figure(figsize=(6.5, 4.5), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    for series in dict.fromkeys(r["series"] for r in rows):
        sel = [r for r in rows if r["series"] == series]
        b = np.array([r["B_v_over_B_l"] for r in sel])
        ax.semilogx(b, [r["gap"] for r in sel], "*-" if series.startswith("E_v") else "o-", label=series)
    ax.axhline(0, color="0.5", lw=0.8)
    ax.set(xlabel="$B_v/B_l$", ylabel="$(E_S - E_C)/E_C$ at the last eps0", title="Fig. 7: S- against C-curled energy")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, frameon=False)
    fp.save_figure(fig, out / "fig7.png")


if __name__ == "__main__":
    main_exit(main)
