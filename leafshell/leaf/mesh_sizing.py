"""The leaf's cell sizes from its physics and the accuracy aimed at (option ``mesh_sizing``).

``mesh_sizing = physics`` (the default) lowers each mesh option left at its default value to
what the scene needs at the relative error ``accuracy`` (an option set to another value is
taken as given), with s = (accuracy / REFERENCE_ACCURACY)^(1 / ORDER) (cell sizes scale as
the error to the power 1/ORDER):

- the midvein's boundary layer, of width ell = W^(1/3) h^(2/3) (the paper's transition zone
  beside the midvein): cells across the midvein strip, or across a rod's band, no larger than
  BOUNDARY_LAYER_CELLS * ell * s;
- the lamina: cells no larger than LAMINA_CELLS * W * s, growing from the midvein by no more
  than GRADING * s per unit distance;
- ``mesh_sizing = edge-waves`` also grades the outer edge from lambda(eps0_max) /
  CELLS_PER_WAVE * s (leafshell.leaf.resolution.edge_wavelength: the paper's edge-wave length
  at the largest strain).

The constants are measured, not derived (docs/models.md, "Meshes sized from the physics"):
at accuracy 0.02 the bounds are the default mesh options (h_lamina W/10, mesh_grading 0.2,
and the rod band's 0.125 mm cells = 1.25 ell at h/W = 1e-3, the thinnest leaf measured), on
which koiter-hhj's energy and kappa_x are within 2 % of the mesh limit at h/W = 1e-3 to 1e-2.
Thinner leaves or a smaller ``accuracy`` give finer cells; the bounds never coarsen a
default, and ``mesh_sizing = options`` takes every option as it is. ORDER = 2 is the
smallest rate measured per halving of the cells (the penalty koiter's energy, 2.3 to 2.5).
"""

from __future__ import annotations

import dataclasses
import math

REFERENCE_ACCURACY = 0.02  # the accuracy at which the bounds are the measured default mesh
ORDER = 2.0  # relative error ~ cell size^ORDER (the smallest rate measured)
BOUNDARY_LAYER_CELLS = 1.25  # midvein cells / ell at REFERENCE_ACCURACY (h/W = 1e-3 rod leaves, within 2 %)
LAMINA_CELLS = 0.1  # h_lamina / W at REFERENCE_ACCURACY
GRADING = 0.2  # mesh_grading at REFERENCE_ACCURACY
SIZINGS = ("physics", "edge-waves", "options")


def boundary_layer_width(h: float, W: float) -> float:
    """Width of the lamina's boundary layer beside the midvein.

    Args:
        h: lamina thickness (length, e.g. mm).
        W: lamina width (same unit).

    Returns:
        W^(1/3) h^(2/3), in the unit of h and W.
    """
    return W ** (1.0 / 3.0) * h ** (2.0 / 3.0)


def accuracy_scale(accuracy: float) -> float:
    """The factor on every bound for a relative error ``accuracy`` (1 at REFERENCE_ACCURACY).

    Args:
        accuracy: relative discretisation error aimed at, in (0, 1).

    Returns:
        (accuracy / REFERENCE_ACCURACY)^(1 / ORDER).
    """
    return (accuracy / REFERENCE_ACCURACY) ** (1.0 / ORDER)


def _midvein_width(c) -> float:
    """Width the cells_across_vein cells span: a rod's band, else the strip at its widest."""
    from leafshell.leaf.scenario import ROD_BAND_FRACTION

    if c.midvein == "rod":
        return 2.0 * (c.rod_band or c.W / ROD_BAND_FRACTION)
    return 2.0 * max(c.R, c.taper_tip)


def sized(c):
    """``c`` with its mesh options replaced by the sizes ``c.mesh_sizing`` asks for.

    Args:
        c: a LeafConfig (checked).

    Returns:
        A LeafConfig with mesh_sizing = options whose h_lamina, mesh_grading,
        cells_across_vein and h_edge are the bounded ones (``c`` itself for options).
    """
    if c.mesh_sizing == "options":
        return c
    from leafshell.leaf.resolution import CELLS_PER_WAVE, critical_strain_estimate, edge_wavelength

    from leafshell.leaf.option_table import BY_NAME

    s = accuracy_scale(c.accuracy)
    cell = BOUNDARY_LAYER_CELLS * boundary_layer_width(c.h, c.W) * s
    bound = {"h_lamina": min(c.h_lamina, LAMINA_CELLS * c.W * s), "mesh_grading": min(c.mesh_grading, GRADING * s),
             "cells_across_vein": max(c.cells_across_vein, math.ceil(_midvein_width(c) / cell - 1e-9))}
    if c.mesh_sizing == "edge-waves":
        eps = max(c.eps0_max, critical_strain_estimate(c.h, c.W))
        wave = edge_wavelength(c.h, c.W, eps) / CELLS_PER_WAVE * s
        lamina = bound["h_lamina"] if c.h_lamina == BY_NAME["h_lamina"].default else c.h_lamina
        bound["h_edge"] = wave if wave < lamina else 0.0  # no finer than the lamina: no edge refinement
    # an option set to another value than its default is taken as given
    bound = {k: v for k, v in bound.items() if getattr(c, k) == BY_NAME[k].default}
    return dataclasses.replace(c, mesh_sizing="options", **bound)


def changed(c) -> dict:
    """The mesh options that ``c.mesh_sizing`` changes, {name: (option, used)} (for the run's report).

    Args:
        c: a LeafConfig (checked).

    Returns:
        {option name: (the option's value, the value the mesh uses)}; empty when none changes.
    """
    s = sized(c)
    keys = ("h_lamina", "mesh_grading", "cells_across_vein", "h_edge")
    return {k: (getattr(c, k), getattr(s, k)) for k in keys if getattr(c, k) != getattr(s, k)}
