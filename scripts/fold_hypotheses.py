"""Where the leaf turns from curl to fold, under each hypothesis for the gap to the paper.

Reads the measured points of each hypothesis (docs/data/ CSVs: the final mode of every leaf
at its (h/W, B_v/B_l)) and brackets the curl-to-fold boundary at each h/W: the largest
B_v/B_l that curls below the smallest that folds ("folded" or "folded-wavy"; with no fold,
the largest that curls is a lower bound). The paper's bracket is its Fig. 4 fold at 12.9 and
its curls below 1 (leafshell.leaf.studies.paper_mode). Writes
docs/data/fold_hypotheses.csv (one row per hypothesis and h/W) and
docs/images/fold_hypotheses.png (the brackets against h/W).

    python scripts/fold_hypotheses.py [--out docs/data/fold_hypotheses.csv] [--png docs/images/fold_hypotheses.png]
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "docs" / "data"
W = 10.0  # mm: every leaf of these studies
FOLDS = ("folded", "folded-wavy")
CURLS = ("C-curl", "S-curl")
PAPER = (1.0, 12.89)  # the paper: curls below 1, folds from 12.89 (its Fig. 4) at h/W >= 1e-3


def _rows(name: str, keep=lambda r: True) -> list[tuple[float, float, str]]:
    """(h/W, B_v/B_l, mode) of the rows of docs/data/``name`` that ``keep`` keeps; where a
    table has a ``level`` column (a point on several mesh levels), the finest level's."""
    found = {}  # (h/W, B_v/B_l) -> (level, mode)
    for k, r in enumerate(csv.DictReader((DATA / name).open())):
        if not keep(r) or r.get("status") == "failed" or not r.get("mode"):
            continue
        hw = float(r["h_over_W"]) if "h_over_W" in r else float(r["h"]) / W
        key, level = (round(hw, 12), round(float(r["B_v_over_B_l"]), 3)), int(r.get("level") or 0)
        if "level" not in r:
            key += (k,)  # no levels: every row counts
        if key not in found or level > found[key][0]:
            found[key] = (level, r["mode"])
    return [(key[0], key[1], mode) for key, (_, mode) in found.items()]


def _release(name: str) -> list[tuple[float, float, str]]:
    """The Fig. 4 stiff leaf (h/W = 1e-3, B_v/B_l = 12.9) released at each strain."""
    return [(1e-3, 12.9, r["mode"]) for r in csv.DictReader((DATA / name).open()) if float(r["release_eps0"]) > 0]


def _release_strain(folder: str) -> float:
    """E of a folder release_E (0 for the regular path and for a name that is not a number)."""
    try:
        return float(folder.removeprefix("release_"))
    except ValueError:
        return 0.0


def _released_rows() -> list[tuple[float, float, str]]:
    """The Fig. 6 rows released at each strain E > 0 and labelled at eps0 = 0.03
    (docs/data/release_fig6_*/release_E/sweep.csv)."""
    names = sorted(p.relative_to(DATA) for p in DATA.glob("release_fig6_*/release_*/sweep.csv"))
    at_003 = lambda r: math.isclose(float(r.get("eps0_final") or "nan"), 0.03)  # noqa: E731
    return [pt for n in names if _release_strain(n.parent.name) > 0 for pt in _rows(str(n), at_003)]


def _rigid(r) -> bool:
    return r["midvein_joint"] == "rigid"


def _hinged(k: float):
    return lambda r: r["midvein_joint"] == "hinged" and math.isclose(float(r["joint_stiffness"]), k)


#: label -> the measured points (h/W, B_v/B_l, mode)
HYPOTHESES = {
    "rods, eps0 0.1 (penalty koiter)": lambda: _rows("fig6/sweep.csv") + _rows("fig6_stiff/sweep.csv")
    + _rows("fig6_stiff_mid/sweep.csv"),
    "strips, eps0 0.02 (penalty koiter)": lambda: _rows("parameter_space.csv") + _rows("shear/koiter/parameter_space.csv"),
    "transverse shear: strips, eps0 0.02 (naghdi)": lambda: _rows("shear/naghdi/parameter_space.csv"),
    "rods, eps0 0.02 (koiter-hhj)": lambda: _rows("fig6_thin_hhj/sweep.csv"),
    "resolved strip, eps0 0.1": lambda: _rows("strip_vs_rod.csv", lambda r: r["midvein"] == "strip")
    + _rows("midvein_joint/sweep.csv", _rigid) + _rows("midvein_joint_1e-3/sweep.csv", _rigid),
    **{f"hinged strip k = {k:g} D_l/W, eps0 0.1": (lambda k=k: _rows("midvein_joint/sweep.csv", _hinged(k))
                                                   + _rows("midvein_joint_1e-3/sweep.csv", _hinged(k)))
       for k in (10.0, 1.0, 0.1, 0.01, 0.001)},
    "the paper's path (released at 1e-3 to 2e-2), eps0 0.03": lambda: _release("release_fig4.csv") + _released_rows(),
}


def bracket(points) -> dict[float, tuple[float | None, float | None]]:
    """h/W -> (the largest curling B_v/B_l below the first fold, the first folding one or None)."""
    out = {}
    for hw in sorted({p[0] for p in points}):
        here = [(b, m) for h, b, m in points if math.isclose(h, hw, rel_tol=1e-6)]
        folds = [b for b, m in here if m in FOLDS]
        first = min(folds) if folds else None
        curls = [b for b, m in here if m in CURLS and (first is None or b < first)]
        out[hw] = (max(curls) if curls else None, first)
    return out


def table() -> list[dict]:
    """One row per hypothesis and h/W: the bracket and its geometric mean (None where open)."""
    rows = []
    for label, points in HYPOTHESES.items():
        pts = points()
        for hw, (lo, hi) in bracket(pts).items():
            mid = math.sqrt(lo * hi) if lo and hi else None
            rows.append({"hypothesis": label, "h_over_W": hw, "last_curl": lo, "first_fold": hi, "boundary": mid,
                         "points": sum(1 for p in pts if math.isclose(p[0], hw, rel_tol=1e-6))})
    for hw in (1e-3, 2.5e-3, 5e-3, 1e-2):
        rows.append({"hypothesis": "the paper", "h_over_W": hw, "last_curl": PAPER[0], "first_fold": PAPER[1],
                     "boundary": None, "points": 0})
    return rows


def plot(rows: list[dict], png: Path) -> None:
    """The brackets against h/W: a bar from last curl to first fold, an arrow where no fold was met."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    labels = list(dict.fromkeys(r["hypothesis"] for r in rows))
    tab20 = matplotlib.colormaps["tab20"]
    fig = Figure(figsize=(10.5, 5))
    ax = fig.subplots()
    for i, label in enumerate(labels):
        colour = "k" if label == "the paper" else tab20((2 * i + (i >= 10)) % 20)  # dark shades, then light ones
        dx = 1 + 0.025 * (i - len(labels) / 2)
        for r in (r for r in rows if r["hypothesis"] == label):
            x, lo, hi = r["h_over_W"] * dx, r["last_curl"], r["first_fold"]
            if lo and hi:
                ax.plot([x, x], [lo, hi], color=colour, lw=3, solid_capstyle="butt")
            elif lo:
                ax.annotate("", (x, lo * 3), (x, lo), arrowprops=dict(arrowstyle="->", color=colour, lw=2))
            elif hi:
                ax.annotate("", (x, hi / 3), (x, hi), arrowprops=dict(arrowstyle="->", color=colour, lw=2))
        ax.plot([], [], color=colour, lw=3, label=label)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("h/W")
    ax.set_ylabel("B_v/B_l: last curl to first fold (arrow: no fold met above it)")
    ax.set_ylim(0.3, 1e4)
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(png, dpi=110)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default=str(DATA / "fold_hypotheses.csv"))
    p.add_argument("--png", default=str(ROOT / "docs" / "images" / "fold_hypotheses.png"))
    args = p.parse_args(argv)
    rows = table()
    with open(args.out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    plot(rows, Path(args.png))
    for r in rows:
        print(f"{r['hypothesis']:42s} h/W {r['h_over_W']:<7g} last curl {r['last_curl']} first fold {r['first_fold']}")
    print(f"wrote {args.out} and {args.png}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
