"""All pictures of a finished (or running) run directory."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np

from .curves import plot_curves, plot_edge_profiles
from .render import render_surface


def _summary(run_dir: Path) -> dict:
    try:
        summary = json.loads((run_dir / "summary.json").read_text())
    except (OSError, ValueError):
        return {}
    return summary if isinstance(summary, dict) else {}


def _critical(summary: dict):
    value = summary.get("eps0_c", summary.get("critical_parameter"))  # the latter in older summaries
    return float(value) if isinstance(value, (int, float)) else None


def plot_run(run_dir, *, critical=None, errors=None) -> list[Path]:
    """Write shape_final.png, curves.png and edge_profiles.png into ``run_dir``. Serial.

    Reads ``run_dir``/path.h5. shape_final.png renders the last stored surface of a stable
    state (last stored surface if none is stable); it and edge_profiles.png are skipped
    without stored surfaces, and shape_final.png also when rendering is impossible (warning).
    With no rows in path.h5 nothing is written (RuntimeWarning).

    Args:
        run_dir: the run directory.
        critical: eps0 of the instability drawn on the curves (default summary.json's
            "eps0_c", if any).
        errors: the end state's error estimate drawn on the curves (default summary.json's
            "error_estimate", where it is of the same state).

    Returns:
        The paths of the files written (the caller checks which are there).
    """
    from leafshell.io.run_files import read_path

    run_dir = Path(run_dir)
    data = read_path(run_dir)
    written = []
    if data["n_rows"] == 0:
        warnings.warn(f"{run_dir}: path.h5 has no rows, nothing to plot", RuntimeWarning, stacklevel=2)
        return written
    stable = np.asarray(data["stable"], dtype=bool)
    surfaces = data["surfaces"]
    if surfaces:
        good = [s for s in surfaces if stable[s["row"]]]
        s = (good or surfaces)[-1]
        mode = data["mode"][s["row"]]
        title = f"eps0 = {s['parameter']:.4g}" + (f", {mode}" if mode else "")
        if not stable[s["row"]]:
            title += " (unstable)"
        png = run_dir / "shape_final.png"
        if render_surface(data["x"], data["y"], s["X"], png, title=title):
            written.append(png)
    summary = _summary(run_dir)
    if critical is None:
        critical = _critical(summary)
    if errors is None:
        estimate = summary.get("error_estimate") or {}
        errors = estimate if estimate.get("same_state") else None
    written.append(plot_curves(data, run_dir / "curves.png", critical=critical, errors=errors))
    if surfaces:
        png = plot_edge_profiles(data, run_dir / "edge_profiles.png", stable_only=bool(stable.any()))
        if png is not None:
            written.append(png)
    return written
