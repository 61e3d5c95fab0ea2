"""Phase diagram of a sweep: one marker per run, placed by two grid keys, styled by mode; and
optionally beside it the continuous measure behind the mode, the fold angle over the curl angle."""

from __future__ import annotations

import math
from pathlib import Path

from leafshell.analysis.classify import MODES
from leafshell.plot.curves import save_figure

STYLE = {"flat": ("o", "0.6"), "C-curl": ("s", "tab:blue"), "S-curl": ("D", "tab:purple"),
         "folded": ("^", "tab:orange"), "folded-wavy": ("*", "tab:red")}
#: the fold-over-curl panel's colours saturate this many decades either side of fold = curl
RATIO_DECADES = 1.0


def fold_over_curl(row) -> float | None:
    """log10(fold_angle / curl_angle) of a sweep row: classify's fold test (fold_dominance 1)
    is this >= 0, so the sign tells fold from curl and the size how far the point is from
    the boundary.

    Args:
        row: a sweep row or summary (dict with "fold_angle" and "curl_angle", radians).

    Returns:
        The base-10 logarithm, or None for a flat leaf (both angles are noise there) and when
        an angle is missing, not finite or not positive (a run that failed, or one written
        before the summary carried curl_angle).
    """
    if row.get("mode") == "flat":
        return None
    try:
        fold, curl = float(row.get("fold_angle")), float(row.get("curl_angle"))
    except (TypeError, ValueError):
        return None
    if not (math.isfinite(fold) and math.isfinite(curl) and fold > 0 and curl > 0):
        return None
    return math.log10(fold / curl)


def plot_phase_diagram(rows, keys, png, *, title="final mode of each run", labels=None, angles=None) -> Path | None:
    """Scatter of the rows over keys[0] (x) and keys[1] (y, or a single line). Serial.

    Marker and colour by final mode, hollow when the final state is unstable and a cross for
    failed runs (where their keys are known). With ``angles`` a second panel places the same
    points, marker by mode, coloured by log10(fold_angle / curl_angle) (``fold_over_curl``:
    above 0 the fold angle exceeds the curl angle, classify's fold test) on a diverging scale
    centred at 0 and saturating RATIO_DECADES either side, each labelled with fold / curl;
    points without both angles are hollow. Log axes when a key's values are positive and
    span 10x or more. Written atomically.

    Args:
        rows: sweep rows (dicts with the keys, "mode", "stable" and "status"; for the second
            panel "fold_angle" and "curl_angle").
        keys: one or two row fields (grid keys or summary columns such as B_v_over_B_l).
        png: the picture's path.
        title: the axes' title.
        labels: {key: axis label} (default: the key).
        angles: draw the second panel; None: when any row carries both angles.

    Returns:
        The PNG path, or None when ``rows`` is empty.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not rows:
        return None
    if angles is None:
        angles = any(fold_over_curl(r) is not None for r in rows)
    keys = (keys[0], keys[1] if len(keys) > 1 else None)
    fig, axes = plt.subplots(1, 2 if angles else 1, figsize=(13, 4) if angles else (7, 4), squeeze=False)
    _mode_panel(axes[0, 0], rows, keys)
    _axes(axes[0, 0], rows, keys, labels or {}, title)
    if angles:
        _angle_panel(fig, axes[0, 1], rows, keys)
        _axes(axes[0, 1], rows, keys, labels or {}, "log10(fold angle / curl angle): > 0 folds")
    fig.tight_layout()
    try:
        return save_figure(fig, png)  # atomic: never a half-written picture
    finally:
        plt.close(fig)


def _xy(sel, keys):
    xkey, ykey = keys
    return [r[xkey] for r in sel], [r[ykey] if ykey else 0 for r in sel]


def _mode_panel(ax, rows, keys):
    """Markers and colours by mode, hollow if unstable; crosses for failed runs."""
    ok = [r for r in rows if r.get("status") != "failed"]
    for mode in MODES:
        marker, colour = STYLE[mode]
        for stable in (True, False):
            sel = [r for r in ok if r.get("mode") == mode and bool(r.get("stable")) == stable]
            if sel:
                ax.scatter(*_xy(sel, keys), marker=marker, s=70, facecolors=colour if stable else "none",
                           edgecolors=colour, label=mode if stable else f"{mode} (unstable)")
    # a failed run has no summary: it is drawn only where its position is known (grid keys)
    failed = [r for r in rows if r.get("status") == "failed" and all(r.get(k) is not None for k in keys if k)]
    if failed:
        ax.scatter(*_xy(failed, keys), marker="x", c="k", label="failed")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)  # never over a point


def _angle_panel(fig, ax, rows, keys):
    """Each finished point's mode marker filled by log10(fold / curl), with the ratio written beside it."""
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    ok = [r for r in rows if r.get("status") != "failed"]
    norm, cmap = Normalize(-RATIO_DECADES, RATIO_DECADES), "coolwarm"
    for mode in MODES:
        sel = [r for r in ok if r.get("mode") == mode]
        known = [r for r in sel if fold_over_curl(r) is not None]
        if known:
            ax.scatter(*_xy(known, keys), marker=STYLE[mode][0], s=70, c=[fold_over_curl(r) for r in known],
                       cmap=cmap, norm=norm, edgecolors="k", linewidths=0.5)
        if len(known) < len(sel):
            unknown = [r for r in sel if fold_over_curl(r) is None]
            ax.scatter(*_xy(unknown, keys), marker=STYLE[mode][0], s=70, facecolors="none", edgecolors="0.5",
                       label=f"{mode}, no angles")
    for r in ok:
        if fold_over_curl(r) is not None:
            (x,), (y,) = _xy([r], keys)
            ax.annotate(f"{10 ** fold_over_curl(r):.2g}", (x, y), textcoords="offset points", xytext=(6, 5),
                        fontsize=7)
    fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=ax, extend="both", label="log10(fold angle / curl angle)")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="upper right", bbox_to_anchor=(1.0, -0.12), frameon=False)  # below, never over a point


def _axes(ax, rows, keys, labels, title):
    """Log scales where a key spans 10x or more, labels and the title."""
    for key, set_scale in zip(keys, (ax.set_xscale, ax.set_yscale)):
        if key is None:
            continue
        vals = [r[key] for r in rows if isinstance(r.get(key), (int, float))]
        if vals and min(vals) > 0 and max(vals) >= 10 * min(vals) * (1 - 1e-9):
            set_scale("log")
    xkey, ykey = keys
    ax.set_xlabel(labels.get(xkey, xkey))
    ax.set_ylabel(labels.get(ykey, ykey or ""))
    if ykey is None:
        ax.set_yticks([])
    ax.set_title(title)
