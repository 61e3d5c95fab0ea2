"""The paper's parameter space: the Fig. 6 grid, each leaf through its bifurcation to eps0 = 0.02.

B_v/B_l in {0.3, 1, 3, 10, 30, 100} x h/W in {1e-3, 2.5e-3, 5e-3, 1e-2} (the paper's Fig. 6
grid), each leaf L/W = 2 built as demos/fig6_phase_diagram.py builds it (the paper's cylinder
stiffness on a strip 0.05 W wide), followed with the stability check at every state to
eps0 = 0.02. Every point must end buckled (max |u_z| / W > BUCKLED) and stable; prints and writes
one row per point (dofs, states, eps0_c, mode, failed switch attempts, wall time) to
OUT/parameter_space.csv, the phase diagram and the wall times to OUT/parameter_space.png.
Then the thinnest corner (h/W = 1e-3, both ends of B_v/B_l) on a second mesh level (every
cell size halved) against the first: eps0_c within 2 %, and the same mode of the lowest-energy
stable state each level has. Two paths can end in different stable states (at the thin, soft
corner a C-curl and an S-curl within 0.5 % in energy), so each level's end state is carried
onto the other level's mesh and relaxed there (leafshell.leaf.remesh); each level then knows
both states, and the lower one's mode is compared. Written to OUT/two_levels.csv and
OUT/two_levels.png; --level3 adds a third level (cells halved again: both end states relaxed
there, eps0_c bisected there).

    mpiexec -n 2 python benchmarks/parameter_space.py [--out results/parameter_space]
    python benchmarks/parameter_space.py --thickness 1e-3 --ratios 100   # one point
    mpiexec -n 2 python benchmarks/parameter_space.py --thickness 1e-3 --ratios 0.3 100 --level3
    python benchmarks/parameter_space.py --thickness 1e-3 --ratios 100 --set membrane=regge --out OUT

--set KEY=VALUE (repeatable) changes a leaf option of every point (not the grid's own keys).

A task farm (leafshell.leaf.sweep, one rank per leaf), resumable: rerun to continue.
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

import leafshell  # noqa: F401  (FEniCSx import order)
from mpi4py import MPI

from leafshell.errors import UserError
from leafshell.io import write_csv
from leafshell.leaf import LeafConfig, apply_overrides, from_dict, override_keys, validate
from leafshell.leaf.studies import paper_midvein
from leafshell.leaf import Sweep, run_sweep

RATIOS = (0.3, 1.0, 3.0, 10.0, 30.0, 100.0)
THICKNESS = (1e-3, 2.5e-3, 5e-3, 1e-2)
EPS0_MAX = 0.02
BUCKLED = 0.01  # max |u_z| / W above which a leaf counts as buckled
KEYS = ("h", "strip_thickness", "strip_modulus", "h_lamina", "cells_across_vein")
LEVELS = {1: dict(h_lamina=1.0, cells_across_vein=4), 2: dict(h_lamina=0.5, cells_across_vein=8),
          3: dict(h_lamina=0.25, cells_across_vein=16)}  # each level halves every cell size
LEVEL_RTOL = 0.02  # eps0_c of the two mesh levels


def point(h_over_W: float, ratio: float, level: int = 1) -> dict:
    """The grid point's LeafConfig keys that differ between points."""
    c = paper_midvein(validate(LeafConfig(h=h_over_W * 10.0, R=0.25, mesh_grading=0.5, eps0_max=EPS0_MAX,
                                          **LEVELS[level])), ratio)
    return {k: getattr(c, k) for k in KEYS}


def base(sets=()) -> dict:
    """The LeafConfig keys every point shares, with the ``--set`` items ``sets`` applied."""
    b = LeafConfig(R=0.25, mesh_grading=0.5, eps0_max=EPS0_MAX).as_dict()
    b = {k: v for k, v in b.items() if k not in KEYS}
    b.update(midvein="strip")
    if clash := sorted(override_keys(sets) & set(KEYS)):
        raise ValueError(f"--set cannot change the grid's own keys: {', '.join(clash)}")
    apply_overrides(b, sets)
    from_dict({**b, **point(THICKNESS[0], RATIOS[0])})  # checked before anything runs
    return b


def final_deflection(run_dir) -> float | None:
    """max |u_z| of the run's last state (path.h5), None without one."""
    from leafshell.io import read_path

    try:
        p = read_path(run_dir)
    except OSError:
        return None
    return float(p["max_deflection"][-1]) if p["n_rows"] else None


def table_row(r: dict, level: int, out: Path) -> dict:
    w = final_deflection(out / r["run"])
    return {"h_over_W": r["h"] / 10.0, "B_v_over_B_l": r.get("B_v_over_B_l"), "level": level, "dofs": r.get("dofs"),
            "states": r.get("steps"), "eps0_c": r.get("eps0_c"), "mode": r.get("mode"), "stable": r.get("stable"),
            "w_max_over_W": r.get("w_max_over_W"), "max_uz_over_W": None if w is None else w / 10.0,
            "buckled": bool(w is not None and w / 10.0 > BUCKLED),
            "failed_switch_attempts": r.get("failed_switch_attempts"), "seconds": r.get("seconds"),
            "status": r["status"]}


def level_pairs(rows, pts, thin) -> list:
    """[(B_v/B_l, level-1 sweep row, level-2 sweep row)] at h/W = ``thin`` for every B_v/B_l
    run on both levels, both finished."""
    by = {(hw, b, lv): r for r, (hw, b, lv) in zip(rows, pts) if r["status"] != "failed"}
    return [(b, by[(hw, b, 1)], r) for (hw, b, lv), r in by.items() if lv == 2 and hw == thin and (hw, b, 1) in by]


def two_levels(ratio, r1, r2, out: Path, comm, say, level3=None) -> tuple:
    """The two-level check at one B_v/B_l: eps0_c within LEVEL_RTOL, and the same mode of the
    lowest-energy stable state each level has (its own path's end state, or the other level's
    carried onto its mesh and relaxed there: leafshell.leaf.remesh). ``level3``: None, or the
    LeafConfig of a third level, on which both end states are relaxed and eps0_c is bisected
    (its mode joins the check). Returns (met, csv rows)."""
    from leafshell.leaf import carry, carry_onto
    from leafshell.leaf.studies import critical_strain

    runs = {1: r1, 2: r2}

    def row(lv, state, r, eps0_c, dofs):
        return {"B_v_over_B_l": ratio, "level": lv, "dofs": dofs, "eps0_c": eps0_c, "state": state, "mode": r["mode"],
                "stable": r["stable"], "energy": r["energy"], "kappa_x": r["kappa_x"],
                "w_max_over_W": r["w_max_over_W"]}

    rows = [row(lv, "own path", r, r["eps0_c"], r["dofs"]) for lv, r in runs.items()]

    def carried(src, dst, relax, eps0_c):
        say(f"  B_v/B_l = {ratio:g}: level {src}'s end state relaxed on level {dst}", flush=True)
        try:  # the same outcome on every rank
            c = relax()
        except (UserError, ValueError) as exc:  # recorded, not stable: the check is not met
            say(f"    not relaxed: {exc}")
            c = {"mode": None, "stable": False, "energy": float("nan"), "kappa_x": None, "w_max_over_W": None,
                 "dofs": None}
        else:
            c = {**c.__dict__}
        rows.append(row(dst, f"level {src}'s end state", c, eps0_c, c["dofs"]))

    for src, dst in ((2, 1), (1, 2)):
        carried(src, dst, lambda: carry(out / runs[src]["run"], out / runs[dst]["run"], comm), runs[dst]["eps0_c"])
    if level3 is not None:
        say(f"  B_v/B_l = {ratio:g}: eps0_c on level 3", flush=True)
        e3 = critical_strain(level3, comm=comm).eps0_c
        for src in runs:
            carried(src, 3, lambda: carry_onto(out / runs[src]["run"], level3, comm, target="level 3"), e3)
    rows.sort(key=lambda r: (r["level"], r["state"] != "own path"))
    lowest = {}
    for lv in sorted({r["level"] for r in rows}):
        mine = [r for r in rows if r["level"] == lv]
        stable = [r for r in mine if r["stable"]]
        low = min(stable, key=lambda r: r["energy"]) if stable else None
        for r in mine:
            r["energy_above_lowest"] = None if low is None else r["energy"] / low["energy"] - 1
        lowest[lv] = None if low is None else low["mode"]
    e1, e2 = r1["eps0_c"], r2["eps0_c"]
    change = e2 / e1 - 1 if e1 and e2 else float("nan")
    met = bool(abs(change) <= LEVEL_RTOL and None not in lowest.values() and len(set(lowest.values())) == 1)
    say(f"  mesh levels at B_v/B_l = {ratio:g}: eps0_c {e1 or float('nan'):.5e} / {e2 or float('nan'):.5e} "
        f"({change:+.2%}); paths end {r1['mode']} / {r2['mode']}")
    for r in rows:
        gap = r["energy_above_lowest"]
        say(f"    level {r['level']} ({r['dofs']} dofs, eps0_c {r['eps0_c'] or float('nan'):.5e}), {r['state']:<18} "
            f"{r['mode']!s:<12} stable {r['stable']!s:<5} energy {r['energy']:.6e}"
            + ("" if gap is None else f" ({gap:+.3%})") + f", kappa_x {r['kappa_x'] or 0:.4f}")
    say(f"    lowest-energy stable mode by level: {' / '.join(str(m) for m in lowest.values())}: "
        f"{'met' if met else 'NOT met'}")
    return met, rows


def tile_levels(pairs, out: Path) -> Path:
    """OUT/two_levels.png: the end state of each level's own path (its shape_final.png), one row
    per B_v/B_l."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from leafshell.plot import figure_panels

    fig, axes = plt.subplots(len(pairs), 2, figsize=(8, 2.9 * len(pairs)), squeeze=False)
    for (ratio, *runs), row in zip(pairs, axes):
        for lv, (r, ax) in enumerate(zip(runs, row), start=1):
            png = out / r["run"] / "shape_final.png"
            figure_panels.image(ax, png if png.exists() else None,
                  f"B_v/B_l {ratio:g}, level {lv} ({r['dofs']} dofs): {r['mode']}, kappa_x {r['kappa_x']:.3f}/mm")
    fig.tight_layout()
    png = out / "two_levels.png"
    fig.savefig(png, dpi=90)
    plt.close(fig)
    return png


def plot(rows, png):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from leafshell.plot import MODE_STYLE as STYLE

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4))
    by_h = {}
    for r in rows:
        if r["level"] != 1 or r["B_v_over_B_l"] is None:
            continue
        marker, colour = STYLE.get(r["mode"], ("x", "k"))
        face = colour if r["stable"] else "none"
        ax.scatter(r["B_v_over_B_l"], r["h_over_W"], marker=marker, s=70, edgecolors=colour, facecolors=face)
        by_h.setdefault(r["h_over_W"], []).append((r["B_v_over_B_l"], r["seconds"]))
    for hw, pts in sorted(by_h.items()):
        pts.sort()
        bx.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label=f"h/W = {hw:g}")
    for mode, (marker, colour) in STYLE.items():
        ax.scatter([], [], marker=marker, color=colour, label=mode)
    ax.set(xscale="log", yscale="log", xlabel="$B_v/B_l$", ylabel="h/W",
           title=f"final mode at eps0 = {EPS0_MAX} (hollow: unstable)")
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5))
    bx.set(xscale="log", xlabel="$B_v/B_l$", ylabel="wall time (s, one rank)", title="cost per leaf")
    bx.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/parameter_space")
    ap.add_argument("--ratios", type=float, nargs="+", default=RATIOS)
    ap.add_argument("--thickness", type=float, nargs="+", default=THICKNESS)
    ap.add_argument("--no-level2", action="store_true", help="skip the second mesh level of the thinnest corner")
    ap.add_argument("--level3", action="store_true",
                    help="also relax the two levels' end states on a third level (cells halved again) and bisect "
                         "eps0_c there")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a leaf option of every point (repeatable), e.g. --set membrane=regge")
    args = ap.parse_args(argv)
    if args.level3 and args.no_level2:
        ap.error("--level3 needs the second level (drop --no-level2)")
    comm = MPI.COMM_WORLD
    say = print if comm.rank == 0 else (lambda *a, **k: None)
    out = Path(args.out)
    pts = [(hw, b, 1) for hw in args.thickness for b in args.ratios]
    thin = min(args.thickness)
    if not args.no_level2:
        pts += [(thin, b, 2) for b in sorted({min(args.ratios), max(args.ratios)})]
    try:
        shared = base(args.set)
    except ValueError as exc:
        ap.error(str(exc))
    sweep = Sweep.from_points(shared, [point(hw, b, lv) for hw, b, lv in pts], out, ranks_per_run=1)
    t0 = time.perf_counter()
    rows = run_sweep(sweep, comm=comm, progress=True)
    wall = time.perf_counter() - t0
    table = [table_row(r, lv, out) for r, (_, _, lv) in zip(rows, pts)]
    ok = all(r["status"] != "failed" and r["stable"] and r["buckled"] for r in table)
    if comm.rank == 0:
        with open(out / "parameter_space.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(table[0]))
            w.writeheader()
            w.writerows(table)
        plot(table, out / "parameter_space.png")
        for r in table:
            say(f"  h/W {r['h_over_W']:<7g} B_v/B_l {r['B_v_over_B_l'] or float('nan'):<6.3g} level {r['level']}: "
                f"{r['mode']:<12} stable {r['stable']!s:<5} buckled {r['buckled']!s:<5} eps0_c {r['eps0_c'] or 0:.4e} "
                f"{r['dofs']} dofs {r['states']} states, {r['failed_switch_attempts']} failed switches, "
                f"{r['seconds'] or 0:.0f} s  [{r['status']}]")
    pairs = [] if args.no_level2 else level_pairs(rows, pts, thin)
    third = (lambda b: from_dict({**shared, **point(thin, b, 3)})) if args.level3 else (lambda b: None)
    checks = [two_levels(b, r1, r2, out, comm, say, third(b)) for b, r1, r2 in pairs]
    ok = ok and all(met for met, _ in checks)
    if comm.rank == 0:
        if checks:
            write_csv([row for _, part in checks for row in part], out / "two_levels.csv")
            say(f"wrote {out / 'two_levels.csv'}, {tile_levels(pairs, out)}")
        say(f"wall time of this sweep {wall:.0f} s on {comm.size} rank(s); every point buckled and stable, "
            f"every two-level check met: {ok}")
        say(f"wrote {out / 'parameter_space.csv'}, {out / 'parameter_space.png'}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
