"""Panels the figure demos compose: renders of chosen states, edge profiles, curves.

All functions take the dict of :func:`leafshell.io.run_files.read_path` and draw into a
matplotlib Axes (or write PNGs); serial (call on rank 0).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from leafshell.plot.curves import edge_profile, save_figure  # noqa: F401 (demos save with it)
from leafshell.plot.render import render_surface


def surfaces_at(data: dict, targets, rtol=1e-6) -> list:
    """The stored surface of a stable state at each eps0 in ``targets``.

    Args:
        data: the dict of :func:`leafshell.io.read_path`.
        targets: eps0 values; run with eps0_stations at them so that the path lands on them.
        rtol: relative tolerance on eps0.

    Returns:
        One entry per target: the surface dict of ``data["surfaces"]`` (the last one that
        matches), or None where no stable state's surface lies within ``rtol``.
    """
    stable = np.asarray(data["stable"], dtype=bool)
    out = []
    for t in targets:
        hit = [s for s in data["surfaces"] if abs(s["parameter"] - t) <= rtol * max(abs(t), 1e-300)
               and stable[s["row"]]]
        out.append(hit[-1] if hit else None)
    return out


def render_states(data: dict, targets, out_dir, stem: str) -> list:
    """Render the surfaces at ``targets`` to out_dir/STEM_eps0=....png.

    Args:
        data: the dict of :func:`leafshell.io.read_path`.
        targets: eps0 values (as in :func:`surfaces_at`).
        out_dir: the folder of the pictures.
        stem: the start of each file name.

    Returns:
        One entry per target: the PNG path, or None where there was no state or no renderer.
    """
    paths = []
    for t, s in zip(targets, surfaces_at(data, targets)):
        png = Path(out_dir) / f"{stem}_eps0={t:g}.png"
        mode = data["mode"][s["row"]] if s is not None else ""
        ok = s is not None and render_surface(data["x"], data["y"], s["X"], png,
                                              title=f"eps0 = {t:g}, {mode}", window_size=(900, 600))
        paths.append(png if ok else None)
    return paths


def image(ax, png, title=None) -> None:
    """Show a PNG in ``ax`` without axes.

    Args:
        ax: the matplotlib Axes.
        png: the picture's path (None: a note "no state / no render" instead).
        title: the Axes' title.
    """
    import matplotlib.image as mpimg

    ax.set_axis_off()
    if png is None:
        ax.text(0.5, 0.5, "no state / no render", ha="center", va="center", transform=ax.transAxes)
    else:
        ax.imshow(mpimg.imread(png))
    if title:
        ax.set_title(title, fontsize=9)


def edge_profiles(ax, data: dict, targets, W) -> None:
    """Edge profiles z/W against x/W at y = W/2 for the states at ``targets``.

    Args:
        ax: the matplotlib Axes.
        data: the dict of :func:`leafshell.io.read_path`.
        targets: eps0 values (as in :func:`surfaces_at`; targets without a state are left out).
        W: leaf width (length), the scale of both axes.
    """
    import matplotlib

    colours = matplotlib.colormaps["viridis"](np.linspace(0, 0.9, max(1, len(targets))))
    for c, t, s in zip(colours, targets, surfaces_at(data, targets)):
        if s is None:
            continue
        xs, dz = edge_profile(data["x"], data["y"], s["X"], W)
        ax.plot(xs / W, dz / W, "-", color=c, lw=1.5, label=rf"$\epsilon_0$ = {t:g}")
    ax.set_xlabel("x / W")
    ax.set_ylabel("z / W at y = W/2")
    ax.grid(alpha=0.3)
    ax.legend(frameon=False, fontsize=8)


def curve(ax, data: dict, measure: str, *, label=None, ylabel=None, critical=None, **style) -> None:
    """A measure against eps0: stable states joined, unstable ones as open red circles.

    Args:
        ax: the matplotlib Axes.
        data: the dict of :func:`leafshell.io.read_path`.
        measure: a key of ``data["measures"]`` (e.g. "kappa_x").
        label: the legend label of the stable curve.
        ylabel: the y-axis label (default: ``measure``).
        critical: eps0 drawn as a dashed vertical line (None: none).
        **style: matplotlib line keywords of the stable curve.
    """
    eps = np.asarray(data["parameter"], dtype=float)
    val = np.asarray(data["measures"][measure], dtype=float)
    stable = np.asarray(data["stable"], dtype=bool)
    ax.plot(eps[stable], val[stable], "o-", ms=3, label=label, **style)
    if (~stable).any():
        ax.plot(eps[~stable], val[~stable], "o", mfc="none", mec="red", ms=5)
    if critical is not None:
        ax.axvline(critical, ls="--", color="0.4", lw=0.8)
    ax.set_xlabel(r"$\epsilon_0$")
    ax.set_ylabel(ylabel or measure)
    ax.grid(alpha=0.3)
