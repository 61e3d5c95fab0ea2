"""The final shapes of finished Fig. 6 sweeps on their grid, captioned with each point's mode,
fold and curl angles and the paper's mode (leafshell.plot.plot_shape_gallery): for sweep
folders already run, without running them again (demos/fig6_phase_diagram.py draws the same
picture, fig6_shapes.png, at the end of a sweep).

    python scripts/shape_gallery.py SWEEP [SWEEP ...] --out PNG [--title TEXT]
"""

from __future__ import annotations

import argparse
from pathlib import Path

W = 10.0  # mm: the Fig. 6 leaves' width, where a row does not give its own


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("sweeps", nargs="+", type=Path, help="sweep folders (each point a sub-folder with summary.json)")
    p.add_argument("--out", required=True, type=Path, help="the picture (PNG)")
    p.add_argument("--title", default="Fig. 6: final shapes")
    args = p.parse_args(argv)
    missing = [str(d) for d in args.sweeps if not d.is_dir()]
    if missing:
        p.error(f"no such folder: {', '.join(missing)}")
    import leafshell  # noqa: F401
    from leafshell.leaf import finished_rows
    from leafshell.leaf.studies import paper_mode
    from leafshell.plot import plot_shape_gallery

    rows = []
    for d in args.sweeps:
        for r in finished_rows(d):
            rows.append(dict(r, run_dir=d / r["run"], h_over_W=float(r["h"]) / float(r.get("W") or W)))
    png = plot_shape_gallery(rows, args.out, paper=lambda r: paper_mode(float(r["B_v_over_B_l"]), r["h_over_W"]),
                             labels={"B_v_over_B_l": "B_v/B_l", "h_over_W": "h/W"}, title=args.title)
    if png is None:
        p.error("no finished point with B_v/B_l and h in these folders")
    print(f"wrote {png} ({len(rows)} finished points)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
