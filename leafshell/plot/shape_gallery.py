"""The shapes of a sweep on its grid: each point's rendered final state (its run folder's
shape_final.png) where the phase diagram puts a marker, captioned with the mode, both angles
and, where known, the paper's mode, so a reader sees whether shapes or only labels differ."""

from __future__ import annotations

import math
from pathlib import Path

from leafshell.analysis import contradicts
from leafshell.plot.curves import save_figure
from leafshell.plot.phase_diagram import fold_over_curl


def _caption(row, paper) -> str:
    fold, curl = row.get("fold_angle"), row.get("curl_angle")
    angles = ""
    if fold_over_curl(row) is not None:
        angles = f"\nfold {float(fold):.2f}, curl {float(curl):.2f} rad"
    ours = row.get("mode") or row.get("status") or "?"
    if row.get("stable") in (False, "False"):
        ours += " (unstable)"
    return ours + angles + (f"\npaper: {paper}" if paper else "")


def plot_shape_gallery(rows, png, *, x="B_v_over_B_l", y="h_over_W", paper=None, labels=None,
                       title="final shapes") -> Path | None:
    """A grid of the rows' final shapes: columns by ``x`` rising, rows by ``y`` falling (the
    phase diagram's layout). Serial; written atomically.

    Args:
        rows: sweep rows with x, y, "mode", "stable", "status", "fold_angle", "curl_angle"
            (radians; angles are captioned where both are given) and "run_dir" (the run
            folder, holding shape_final.png); a row without the picture is an empty cell with
            its caption, one without x or y (a failed run's summary columns) is left out, and
            of two rows at one point the later is drawn.
        png: the picture's path.
        x: the grid's key along the columns.
        y: the grid's key along the rows.
        paper: row -> 'folds', 'curls' or None, the paper's mode there; a caption whose mode
            contradicts it is red.
        labels: {key: label} of the grid's keys (default: the key).
        title: the figure's title.

    Returns:
        png, or None when no row has both keys.
    """
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    from matplotlib.image import imread

    rows, xs, ys = layout(rows, x, y)
    if not rows:
        return None
    labels = labels or {}
    fig = Figure(figsize=(1.8 * len(xs) + 0.6, 1.7 * len(ys) + 0.6))
    axes = fig.subplots(len(ys), len(xs), squeeze=False)
    for ax in axes.flat:
        ax.set_axis_off()
    for r in rows:
        ax = axes[ys.index(_number(r[y]))][xs.index(_number(r[x]))]
        picture = Path(r.get("run_dir") or "") / "shape_final.png"
        if r.get("run_dir") and picture.is_file():
            image = imread(picture)
            h, w = image.shape[:2]
            ax.imshow(image[int(0.08 * h):, : int(0.86 * w)])  # below its title, left of its colour bar
        said = paper(r) if paper else None
        ax.set_title(_caption(r, said), fontsize=7, color="tab:red" if contradicts(said, r.get("mode")) else "k")
    for i, v in enumerate(xs):
        axes[-1][i].text(0.5, -0.08, f"{labels.get(x, x)} = {v:.3g}", transform=axes[-1][i].transAxes,
                         ha="center", va="top", fontsize=8)
    for j, v in enumerate(ys):
        axes[j][0].text(-0.08, 0.5, f"{labels.get(y, y)} = {v:.3g}", transform=axes[j][0].transAxes,
                        ha="right", va="center", rotation=90, fontsize=8)
    fig.suptitle(title + ("; red: the paper's mode differs" if paper else ""), fontsize=9)
    fig.tight_layout()
    return save_figure(fig, png)


def layout(rows, x, y) -> tuple[list, list[float], list[float]]:
    """The rows that have both keys, the columns' x values rising and the rows' y values
    falling, each to 4 significant digits (0.30000000000000004 and 0.3 share a column)."""
    rows = [r for r in rows if _number(r.get(x)) is not None and _number(r.get(y)) is not None]
    return rows, sorted({_number(r[x]) for r in rows}), sorted({_number(r[y]) for r in rows}, reverse=True)


def _number(value) -> float | None:
    """A grid value to 4 significant digits (points of one column or row share it), None when
    missing or not finite."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    return float(f"{v:.4g}") if math.isfinite(v) else None
