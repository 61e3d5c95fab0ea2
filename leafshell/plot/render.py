"""Off-screen rendering of a deformed surface sample with pyvista.

Headless use: with no DISPLAY, VTK builds that render through EGL or OSMesa (the PyPI
``vtk`` wheel) work directly; an X-only VTK (e.g. Debian's) would abort the process when it
opens a window, so then Xvfb is started through ``pyvista.start_xvfb`` if it is installed,
and otherwise no picture is made. Failures give a warning and a False return value,
never an exception.
"""

from __future__ import annotations

import os
import shutil
import warnings
from pathlib import Path

import numpy as np

_STATUS: dict = {}


def _window_class() -> str:
    import vtk  # noqa: F401  (the pyvista dependency)

    try:
        from vtkmodules.vtkRenderingCore import vtkRenderWindow
        import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (registers the OpenGL factories)
    except ImportError:
        return ""
    return vtkRenderWindow().GetClassName()


def can_render() -> tuple[bool, str]:
    """Whether off-screen rendering is possible here. Serial.

    May start Xvfb (once per process) and set DISPLAY. The answer is cached.

    Returns:
        (True, "") if it is, else (False, reason), reason a sentence for a warning.
    """
    if "ok" in _STATUS:
        return _STATUS["ok"], _STATUS["reason"]
    ok, reason = True, ""
    try:
        import pyvista  # noqa: F401

        if not os.environ.get("DISPLAY"):
            cls = _window_class()
            if cls in ("vtkXOpenGLRenderWindow", ""):
                if shutil.which("Xvfb"):
                    pyvista.start_xvfb()
                else:
                    ok, reason = False, (f"no DISPLAY, VTK renders through X ({cls or 'unknown window'}) "
                                         "and Xvfb is not installed (run under xvfb-run)")
    except Exception as exc:  # noqa: BLE001  (pictures are optional)
        ok, reason = False, f"pyvista/VTK unavailable: {exc}"
    _STATUS.update(ok=ok, reason=reason)
    return ok, reason


def surface_mesh(x, y, X, scalars=None):
    """pyvista mesh of the sampled surface X (nx, ny, 3), with point data "w" = ``scalars``.

    Without NaN a StructuredGrid; with NaN (points outside the domain) a PolyData made of
    the grid quads whose 4 corners are valid plus a triangle for each quad with 3 valid
    corners (a smoother outline). ``scalars`` defaults to Z. Raises ValueError if fewer
    than one quad or triangle is valid.
    """
    import pyvista

    X = np.asarray(X, dtype=float)
    nx, ny = len(x), len(y)
    if X.shape != (nx, ny, 3):
        raise ValueError(f"X has shape {X.shape}, expected {(nx, ny, 3)}")
    s = X[..., 2] if scalars is None else np.asarray(scalars, dtype=float)
    ok = np.isfinite(X).all(axis=-1) & np.isfinite(s)
    if ok.all():
        grid = pyvista.StructuredGrid(X[..., 0], X[..., 1], X[..., 2])
        grid.point_data["w"] = s.ravel(order="F")
        return grid
    idx = np.arange(nx * ny).reshape(nx, ny)
    corners = np.stack([idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]], axis=-1).reshape(-1, 4)
    flat_ok = ok.ravel()
    n_ok = flat_ok[corners].sum(axis=1)
    faces = [np.hstack([np.full((int((n_ok == 4).sum()), 1), 4), corners[n_ok == 4]])]
    tri = corners[n_ok == 3]
    if len(tri):
        keep = flat_ok[tri]
        faces.append(np.hstack([np.full((len(tri), 1), 3), tri[keep].reshape(-1, 3)]))
    if not sum(len(f) for f in faces):
        raise ValueError("no valid cell in the sample")
    pts = np.where(ok[..., None], X, 0.0).reshape(-1, 3)
    mesh = pyvista.PolyData(pts, np.concatenate([f.ravel() for f in faces]))
    mesh.point_data["w"] = np.where(ok, s, 0.0).ravel()
    return mesh.clean()


def _outline(mesh, X):
    """Boundary lines of the surface mesh (decoration)."""
    import pyvista

    if isinstance(mesh, pyvista.StructuredGrid):
        rim = np.concatenate([X[:, 0], X[-1, 1:], X[-2::-1, -1], X[0, -2::-1]])
        return [pyvista.lines_from_points(rim)]
    edges = mesh.extract_feature_edges(boundary_edges=True, feature_edges=False,
                                       manifold_edges=False, non_manifold_edges=False)
    return [edges] if edges.n_points else []


def render_surface(x, y, X, path_png, *, title=None, W=None, cmap="jet",
                   window_size=(1200, 800)) -> bool:
    """Render the deformed surface X (NaN outside the domain) to ``path_png``. Serial.

    Coloured by w = Z (out-of-plane displacement, length; the caller aligns the shape so
    that Z is out of plane), blue = min to red = max, scalar bar "w"; with ``W`` the colour
    is w / W and the bar says so. Isometric view, white background. The PNG is written
    atomically (a temporary file, then renamed).

    Args:
        x: (nx,) parameter coordinates (length).
        y: (ny,) parameter coordinates (length).
        X: (nx, ny, 3) deformed positions (length), NaN outside the domain.
        path_png: the picture's path (its folder is created).
        title: text at the upper left (None: none).
        W: leaf width (length) to colour by w / W (None: by w).
        cmap: a matplotlib colour map name.
        window_size: (width, height) of the picture in pixels.

    Returns:
        True if the PNG was written; on any failure it warns (RuntimeWarning) and returns
        False, never raises: the caller checks the result.
    """
    ok, reason = can_render()
    if not ok:
        warnings.warn(f"no picture {path_png}: {reason}", RuntimeWarning, stacklevel=2)
        return False
    path_png = Path(path_png)
    tmp = path_png.with_name("." + path_png.stem + ".tmp.png")
    plotter = None
    try:
        import pyvista

        pyvista.OFF_SCREEN = True
        X = np.asarray(X, dtype=float)
        w = X[..., 2] / W if W else X[..., 2]
        mesh = surface_mesh(x, y, X, w)
        plotter = pyvista.Plotter(off_screen=True, window_size=list(window_size))
        plotter.set_background("white")
        lo, hi = np.nanmin(w), np.nanmax(w)
        if not hi > lo:
            lo, hi = lo - 0.5 * (abs(lo) or 1.0) * 1e-3, hi + 0.5 * (abs(hi) or 1.0) * 1e-3
        bar = dict(title="w / W" if W else "w", color="black", vertical=True, n_labels=5,
                   fmt="%.3g", position_x=0.88, position_y=0.2, height=0.6, width=0.06,
                   title_font_size=22, label_font_size=18)
        plotter.add_mesh(mesh, scalars="w", cmap=cmap, clim=(lo, hi), smooth_shading=True,
                         show_edges=False, scalar_bar_args=bar, specular=0.2)
        try:
            for edge in _outline(mesh, X):
                plotter.add_mesh(edge, color="#333333", line_width=1.5)
        except Exception:  # noqa: BLE001  (the outline is decoration)
            pass
        if title:
            plotter.add_text(str(title), position="upper_left", font_size=14, color="black")
        plotter.view_isometric()
        plotter.reset_camera()
        plotter.camera.zoom(1.15)
        path_png.parent.mkdir(parents=True, exist_ok=True)
        plotter.screenshot(str(tmp))
        os.replace(tmp, path_png)
        return True
    except Exception as exc:  # noqa: BLE001  (a run must not fail because of a picture)
        warnings.warn(f"rendering {path_png} failed: {exc}", RuntimeWarning, stacklevel=2)
        return False
    finally:
        if plotter is not None:
            try:
                plotter.close()
            except Exception:  # noqa: BLE001
                pass
        if tmp.exists():
            tmp.unlink()
