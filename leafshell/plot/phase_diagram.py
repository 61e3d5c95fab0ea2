"""Phase diagram of a sweep: one marker per run, placed by two grid keys, styled by mode."""

from __future__ import annotations

from pathlib import Path

from leafshell.analysis.classify import MODES
from leafshell.plot.curves import save_figure

STYLE = {"flat": ("o", "0.6"), "C-curl": ("s", "tab:blue"), "S-curl": ("D", "tab:purple"),
         "folded": ("^", "tab:orange"), "folded-wavy": ("*", "tab:red")}


def plot_phase_diagram(rows, keys, png, *, title="final mode of each run", labels=None) -> Path | None:
    """Scatter of the rows over keys[0] (x) and keys[1] (y, or a single line). Serial.

    Marker and colour by final mode, hollow when the final state is unstable and a cross for
    failed runs (where their keys are known). Log axes when a key's values are positive and
    span 10x or more. Written atomically.

    Args:
        rows: sweep rows (dicts with the keys, "mode", "stable" and "status").
        keys: one or two row fields (grid keys or summary columns such as B_v_over_B_l).
        png: the picture's path.
        title: the axes' title.
        labels: {key: axis label} (default: the key).

    Returns:
        The PNG path, or None when ``rows`` is empty.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if r.get("status") != "failed"]
    if not rows:
        return None
    xkey = keys[0]
    ykey = keys[1] if len(keys) > 1 else None
    fig, ax = plt.subplots(figsize=(7, 4))
    for mode in MODES:
        pts = [r for r in ok if r.get("mode") == mode]
        if not pts:
            continue
        marker, colour = STYLE[mode]
        for stable in (True, False):
            sel = [r for r in pts if bool(r.get("stable")) == stable]
            if sel:
                ax.scatter([r[xkey] for r in sel], [r[ykey] if ykey else 0 for r in sel], marker=marker, s=70,
                           facecolors=colour if stable else "none", edgecolors=colour,
                           label=mode if stable else f"{mode} (unstable)")
    # a failed run has no summary: it is drawn only where its position is known (grid keys)
    failed = [r for r in rows if r.get("status") == "failed" and r.get(xkey) is not None
              and (ykey is None or r.get(ykey) is not None)]
    if failed:
        ax.scatter([r[xkey] for r in failed], [r[ykey] if ykey else 0 for r in failed], marker="x", c="k",
                   label="failed")
    for key, set_scale in ((xkey, ax.set_xscale), (ykey, ax.set_yscale)):
        if key is None:
            continue
        vals = [r[key] for r in rows if isinstance(r.get(key), (int, float))]
        if vals and min(vals) > 0 and max(vals) >= 10 * min(vals) * (1 - 1e-9):
            set_scale("log")
    labels = labels or {}
    ax.set_xlabel(labels.get(xkey, xkey))
    ax.set_ylabel(labels.get(ykey, ykey or ""))
    if ykey is None:
        ax.set_yticks([])
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)  # never over a point
    ax.set_title(title)
    fig.tight_layout()
    try:
        return save_figure(fig, png)  # atomic: never a half-written picture
    finally:
        plt.close(fig)
