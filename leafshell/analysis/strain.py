"""Mid-surface strains and membrane stresses of a sampled leaf (paper Fig. 3C, D).

From the deformed positions X (nx, ny, 3) on the structured parameter grid (x, y) of a
SurfaceSample, by central differences: the metric a = grad(X)^T grad(X) and

- the stretch strain along x, eps_x = sqrt(a_11) - 1 (dimensionless; -eps0 in a lamina
  that shrank freely, 0 in an unstretched midvein),
- the elastic membrane strain e = (a - eta^2 I) / (2 eta^2) against the target metric
  eta^2 I (eta = 1 - eps0 in the lamina, 1 in the midvein |y| < R),
- the plane-stress membrane stress sigma = E / (1 - nu^2) ((1 - nu) e + nu tr(e) I) in
  the units of E (MPa for the leaf), positive in tension.

Accuracy is that of the grid (second order in its spacing): a field varying over less than
two grid spacings (the midvein boundary layer) is smeared. NaN where the grid leaves the
domain, and the stresses are NaN on grid rows whose y-difference stencil straddles the
midvein edge |y| = R (the target metric jumps there, so the difference means nothing).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class MembraneFields:
    """The strain along x and the membrane stresses on the sample grid.

    Attributes:
        x: (nx,) parameter coordinates along the midvein (length).
        y: (ny,) parameter coordinates across (length).
        eps_x: (nx, ny) stretch strain along x (dimensionless).
        sigma_xx: (nx, ny) membrane stress along x (units of E, e.g. MPa; positive in tension).
        sigma_yy: (nx, ny) membrane stress across (units of E).
    """

    x: np.ndarray
    y: np.ndarray
    eps_x: np.ndarray
    sigma_xx: np.ndarray
    sigma_yy: np.ndarray


def metric(x, y, X) -> np.ndarray:
    """The metric a_ij of the deformed grid over the parameters (x, y), by central differences.

    Args:
        x: (nx,) parameter coordinates (length).
        y: (ny,) parameter coordinates (length).
        X: (nx, ny, 3) deformed positions (length).

    Returns:
        a, an array (nx, ny, 2, 2) (dimensionless).
    """
    dX = np.gradient(np.asarray(X, float), np.asarray(x, float), np.asarray(y, float), axis=(0, 1))
    g = np.stack(dX, axis=-1)  # (nx, ny, 3, 2): columns dX/dx, dX/dy
    return np.einsum("...ki,...kj->...ij", g, g)


def membrane_fields(x, y, X, *, eps0, R, E_lamina, E_vein, nu) -> MembraneFields:
    """Strain along x and membrane stresses of a leaf with a step shrinkage profile
    (eta = 1 - eps0 for |y| >= R, 1 inside).

    Args:
        x: (nx,) parameter coordinates of the sample grid (as in :func:`metric`, length).
        y: (ny,) parameter coordinates of the sample grid (length).
        X: (nx, ny, 3) deformed positions (length).
        eps0: lamina shrinkage (dimensionless).
        R: midvein half-width (length).
        E_lamina: Young's modulus of the lamina |y| >= R (stress units, e.g. MPa).
        E_vein: Young's modulus of the midvein |y| < R (same units).
        nu: Poisson ratio.

    Returns:
        MembraneFields: eps_x (dimensionless), sigma_xx and sigma_yy (units of E), NaN where
        described in the module docstring.
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    a = metric(x, y, X)
    vein = np.abs(y)[None, :] < R
    eta = np.where(vein, 1.0, 1.0 - eps0) * np.ones((x.size, 1))
    e = (a - (eta ** 2)[..., None, None] * np.eye(2)) / (2 * eta ** 2)[..., None, None]
    E = np.where(vein, E_vein, E_lamina) * np.ones((x.size, 1))
    c = E / (1 - nu ** 2)
    tr = e[..., 0, 0] + e[..., 1, 1]
    sxx = c * ((1 - nu) * e[..., 0, 0] + nu * tr)
    syy = c * ((1 - nu) * e[..., 1, 1] + nu * tr)
    inside = np.abs(y) < R
    straddle = np.zeros(y.size, dtype=bool)
    straddle[1:-1] = (inside[:-2] != inside[1:-1]) | (inside[2:] != inside[1:-1])
    straddle[0], straddle[-1] = inside[0] != inside[1], inside[-1] != inside[-2]
    sxx[:, straddle] = np.nan
    syy[:, straddle] = np.nan
    return MembraneFields(x, y, np.sqrt(a[..., 0, 0]) - 1.0, sxx, syy)
