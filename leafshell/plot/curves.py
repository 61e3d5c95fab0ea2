"""Curves of a run against the shrinkage eps0 (matplotlib, Agg; no pyplot state)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure


def _data(path_data) -> dict:
    if isinstance(path_data, (str, os.PathLike)):
        from leafshell.io.run_files import read_path

        return read_path(path_data)
    return path_data


def save_figure(fig, path_png) -> Path:
    """Save a matplotlib Figure (Agg, 150 dpi) atomically: a temporary file, then renamed. Serial.

    Args:
        fig: the matplotlib Figure.
        path_png: the picture's path (its folder is created).

    Returns:
        ``path_png`` as a Path.
    """
    path_png = Path(path_png)
    path_png.parent.mkdir(parents=True, exist_ok=True)
    tmp = path_png.with_name("." + path_png.stem + ".tmp.png")
    FigureCanvasAgg(fig)
    try:
        fig.savefig(tmp, dpi=150)
        os.replace(tmp, path_png)
    finally:
        tmp.unlink(missing_ok=True)
    return path_png


def _w_over_W(data, W):
    m = data["measures"]
    if "w_max_over_W" in m:
        return np.asarray(m["w_max_over_W"], dtype=float)
    W = W or data.get("W")
    if not W:
        raise ValueError("no w_max_over_W measure and no W to scale w_max_overall/max_deflection")
    base = m.get("w_max_overall", data.get("max_deflection"))
    return np.asarray(base, dtype=float) / W


def plot_curves(path_data, path_png, *, W=None, critical=None, title=None, errors=None) -> Path:
    """Two panels against eps0: w_max / W (left) and midvein curvature kappa_x (right). Serial.

    Stable states filled markers, unstable ones open red markers, rows joined in order by a
    thin line. kappa_x is in 1/length of the run's units.

    Args:
        path_data: the dict of :func:`leafshell.io.read_path`, or a run directory / path.h5.
        path_png: the picture's path.
        W: leaf width (length), only needed when the data has no w_max_over_W measure (then
            w_max_overall / W; default the data's W).
        critical: eps0 of the instability, drawn dashed (None or NaN: not drawn).
        title: the figure's title.
        errors: summary.json's ``error_estimate`` (its relative errors of w_max_over_W and
            kappa_x are drawn as error bars on the last state), or None.

    Returns:
        The PNG path.

    Raises:
        ValueError: no w_max_over_W measure and no W.
    """
    data = _data(path_data)
    eps = np.asarray(data["parameter"], dtype=float)
    stable = np.asarray(data["stable"], dtype=bool)
    panels = [("$w_{max}/W$", _w_over_W(data, W)),
              (r"$\kappa_x$", np.asarray(data["measures"].get("kappa_x", np.full(eps.size, np.nan)),
                                         dtype=float))]
    crossing = np.asarray(data["measures"].get("self_intersecting", np.zeros(eps.size)), dtype=float) == 1.0
    fig = Figure(figsize=(10, 4.2), layout="constrained")
    for k, (label, val) in enumerate(panels):
        ax = fig.add_subplot(1, 2, k + 1)
        ax.plot(eps, val, "-", color="0.6", lw=0.8, zorder=1)
        ax.plot(eps[stable], val[stable], "o", color="#1f4e9c", ms=5, label="stable", zorder=3)
        if (~stable).any():
            ax.plot(eps[~stable], val[~stable], "o", mfc="none", mec="red", ms=6, mew=1.2,
                    label="unstable", zorder=2)
        if crossing.any():
            ax.plot(eps[crossing], val[crossing], "x", color="darkorange", ms=8, mew=1.5, zorder=4,
                    label="passes through itself")
        rel = (errors or {}).get(("w_max_over_W", "kappa_x")[k])
        if rel is not None and eps.size and np.isfinite(val[-1]):
            ax.errorbar(eps[-1:], val[-1:], yerr=[abs(val[-1]) * rel], fmt="none", ecolor="k", capsize=4, zorder=5,
                        label=f"estimated mesh error {rel:.1%}")
        if critical is not None and np.isfinite(critical):
            ax.axvline(critical, ls="--", color="k", lw=1, label=rf"$\epsilon_0^c$ = {critical:.4g}")
        ax.set_xlabel(r"$\epsilon_0$")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(frameon=False, fontsize=8)
    if title:
        fig.suptitle(title)
    return save_figure(fig, path_png)


def edge_profile(x, y, X, W=None):
    """Edge profile of one surface: (x (m,), Z - Z_mid (m,)) along the edge y > 0.

    Uses the grid row nearest y = W/2 (``W`` given) or, per x, the outermost valid node with
    y > 0 (same thing on a rectangle; a staircase on curved outlines). Z_mid is Z at the
    valid edge point nearest x = 0. The caller aligns the shape (Z out of plane).
    """
    x, y, X = np.asarray(x, float), np.asarray(y, float), np.asarray(X, float)
    ok = np.isfinite(X).all(axis=-1)
    if W is not None:
        j = int(np.argmin(np.abs(y - W / 2)))
        sel = ok[:, j]
        xs, Z = x[sel], X[sel, j, 2]
    else:
        xs, Z = [], []
        for i in range(x.size):
            js = np.flatnonzero(ok[i] & (y > 0))
            if js.size:
                xs.append(x[i])
                Z.append(X[i, js[-1], 2])
        xs, Z = np.array(xs), np.array(Z)
    if xs.size == 0:
        return xs, Z
    return xs, Z - Z[np.argmin(np.abs(xs))]


def plot_edge_profiles(path_data, png, *, n_profiles=5, stable_only=True, W=None, title=None):
    """Edge profiles Z - Z_mid against x (length) for up to ``n_profiles`` stored surfaces. Serial.

    Surfaces are picked evenly in row order among the stable ones (all with
    ``stable_only=False``), always including the last.

    Args:
        path_data: the dict of :func:`leafshell.io.read_path`, or a run directory / path.h5.
        png: the picture's path.
        n_profiles: the largest number of profiles drawn.
        stable_only: pick among the surfaces of stable states only.
        W: leaf width (length): the profile follows the grid row nearest y = W/2 (default
            the data's W; None there: the outermost valid node at each x).
        title: the axes' title.

    Returns:
        The PNG path, or None when there is no stored surface (to pick from).
    """
    data = _data(path_data)
    surfaces = data["surfaces"]
    if stable_only:
        stable = np.asarray(data["stable"], dtype=bool)
        surfaces = [s for s in surfaces if s["row"] < stable.size and stable[s["row"]]]
    if not surfaces:
        return None
    W = W if W is not None else data.get("W")
    pick = np.unique(np.round(np.linspace(0, len(surfaces) - 1, min(n_profiles, len(surfaces)))).astype(int))
    fig = Figure(figsize=(7, 4.2), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    import matplotlib

    colours = matplotlib.colormaps["viridis"](np.linspace(0, 0.9, len(pick)))
    for c, k in zip(colours, pick):
        s = surfaces[k]
        xs, dz = edge_profile(data["x"], data["y"], s["X"], W)
        ax.plot(xs, dz, "-", color=c, lw=1.6, label=rf"$\epsilon_0$ = {s['parameter']:.4g}")
    ax.set_xlabel("x")
    ax.set_ylabel(r"$Z - Z_{mid}$ at the edge")
    ax.grid(alpha=0.3)
    ax.legend(frameon=False, fontsize=9)
    if title:
        ax.set_title(title)
    return save_figure(fig, png)
