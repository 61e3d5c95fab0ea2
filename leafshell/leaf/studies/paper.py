"""The paper's midvein physics as leaf configurations: stiffness ratios of its cylinder
midvein, strips that carry a thin cylinder's stiffness on a coarse mesh, the coarse leaf
the figures' coarse modes and the tests use, and the paper's Fig. 6 modes.

Units: lengths in mm, moduli in MPa (any consistent units work; the ratios are unitless).
"""

from __future__ import annotations

import math
from dataclasses import replace

from leafshell.leaf.config import LeafConfig, validate
from leafshell.leaf.physics import stiffness_ratio

# the paper's Fig. 3 leaf moduli: E_v / E_l = 1000 / 30
E_L = 30.0
E_RATIO = 1000.0 / E_L
#: the paper's folds: B_v/B_l = 12.9 folds at h/W = 1e-3 (its Fig. 4) and its Fig. 6 boundary
#: falls as h/W grows; it curls below B_v/B_l = 1
PAPER_FOLDS_FROM, PAPER_CURLS_BELOW = 12.89, 1.0


def paper_mode(ratio: float, h_over_W: float) -> str | None:
    """What the paper reports at (B_v/B_l, h/W).

    Args:
        ratio: B_v/B_l, compared to 6 significant digits (a grid's 1 is 1 at every h/W).
        h_over_W: the lamina's thickness over the leaf's width.

    Returns:
        'folds' from B_v/B_l = 12.89 on at h/W >= 1e-3 (its Fig. 4 fold and Fig. 6), 'curls'
        below 1 (Fig. 6's curling regime), None between (not read off its figure here).
    """
    ratio, h_over_W = float(f"{ratio:.6g}"), float(f"{h_over_W:.6g}")
    if ratio >= PAPER_FOLDS_FROM and h_over_W >= 1e-3:
        return "folds"
    return "curls" if ratio < PAPER_CURLS_BELOW else None


def with_ratio(c: LeafConfig, ratio: float) -> LeafConfig:
    """``c`` with E_v chosen so that its cylinder midvein has B_v/B_l = ratio (R, h, W, E_l kept).

    Args:
        c: a leaf with midvein = cylinder (or rod: the same B_v).
        ratio: the bending stiffness ratio (E_v pi R^4/4) / (E_l h^3 W/12) wanted.

    Returns:
        The validated LeafConfig.

    Raises:
        ValueError: the new configuration fails :func:`leafshell.leaf.validate`.
    """
    return validate(replace(c, E_v=c.E_v * ratio / stiffness_ratio(R=c.R, E_v=c.E_v, E_l=c.E_l, h=c.h, W=c.W)))


def cylinder_ratios(R_over_h: float, h_over_W: float, E_ratio: float = E_RATIO) -> tuple[float, float]:
    """Stiffness ratios of a cylinder midvein (radius R, modulus E_v = E_ratio E_l) in a lamina h x W.

    Args:
        R_over_h: the cylinder's radius over the lamina thickness.
        h_over_W: the lamina thickness over its width.
        E_ratio: E_v / E_l (default the paper's 1000 / 30).

    Returns:
        (B_v/B_l, S_v/S_l): bending (E_v pi R^4/4)/(E_l h^3 W/12), stretching (E_v pi R^2)/(E_l h W).
    """
    B = E_ratio * 3 * math.pi * R_over_h ** 4 * h_over_W
    S = E_ratio * math.pi * R_over_h ** 2 * h_over_W
    return B, S


def matched_strip(c: LeafConfig, B_ratio: float, S_ratio: float) -> LeafConfig:
    """c with an explicit midvein strip (width 2R of c) of the given stiffness ratios.

    The strip's thickness t and modulus E solve E t^3 2R/12 = B_ratio B_l and E t 2R =
    S_ratio S_l (B_l = E_l h^3 W/12, S_l = E_l h W): a coarse mesh (a wide strip) carries a
    thin cylinder's stiffness; the non-shrinking band is then 2R wide, not the cylinder's.

    Args:
        c: the leaf (its R, h, W and E_l are kept).
        B_ratio: the strip's bending stiffness over the lamina's, B_v / B_l.
        S_ratio: its stretching stiffness over the lamina's, S_v / S_l.

    Returns:
        The validated LeafConfig (midvein = strip).
    """
    B_v = B_ratio * c.E_l * c.h ** 3 * c.W / 12
    S_v = S_ratio * c.E_l * c.h * c.W
    t = math.sqrt(12 * B_v / S_v)
    return validate(replace(c, midvein="strip", strip_thickness=t, strip_modulus=S_v / (t * 2 * c.R)))


def paper_midvein(c: LeafConfig, B_ratio: float, E_ratio: float = E_RATIO) -> LeafConfig:
    """c with a strip (c's width 2R) carrying the stiffness of the paper's cylinder midvein of B_v/B_l = B_ratio.

    The paper varies B_v/B_l through R at E_v = E_ratio E_l, so its cylinder has
    R_cyl/h = (B_ratio / (3 pi E_ratio h/W))^(1/4); the strip gets that cylinder's bending
    and stretching stiffness (matched_strip).

    Args:
        c: the leaf (its R, h, W and E_l are kept).
        B_ratio: the cylinder's B_v / B_l.
        E_ratio: E_v / E_l of the cylinder (default the paper's 1000 / 30).

    Returns:
        The validated LeafConfig (midvein = strip).
    """
    hw = c.h / c.W
    return matched_strip(c, *cylinder_ratios(cylinder_r_over_h(B_ratio, hw, E_ratio), hw, E_ratio))


def cylinder_r_over_h(B_ratio: float, h_over_W: float, E_ratio: float = E_RATIO) -> float:
    """R/h of the paper's cylinder midvein of B_v/B_l = B_ratio at E_v = E_ratio E_l:
    (B_ratio / (3 pi E_ratio h/W))^(1/4)."""
    return (B_ratio / (3 * math.pi * E_ratio * h_over_W)) ** 0.25


def paper_rod(c: LeafConfig, B_ratio: float, E_ratio: float = E_RATIO) -> LeafConfig:
    """c with the paper's cylinder midvein of B_v/B_l = B_ratio as a rod (midvein = rod).

    The rod has the cylinder's radius R = cylinder_r_over_h(...) h and modulus E_v = E_ratio
    E_l; the mesh does not depend on R, so one mesh serves every B_ratio.

    Args:
        c: the leaf (its h, W and E_l are kept; R and E_v are replaced).
        B_ratio: the cylinder's B_v / B_l.
        E_ratio: E_v / E_l (default the paper's 1000 / 30).

    Returns:
        The validated LeafConfig (midvein = rod).
    """
    r = cylinder_r_over_h(B_ratio, c.h / c.W, E_ratio) * c.h
    return validate(replace(c, midvein="rod", R=r, E_v=E_ratio * c.E_l))


def coarse_leaf(**changes) -> LeafConfig:
    """A leaf cheap enough for the tests and the figures' coarse modes.

    L/W = 2, h/W = 0.01, R/W = 0.1 (a wide midvein band: 4 cells across the strip, isotropic
    cells, mesh grading 1): about 7e3 unknowns with the penalty koiter, twice that with
    koiter-hhj; no error estimate (error_estimate = none; pass error_estimate="refine" for one).

    Args:
        **changes: override any LeafConfig key.

    Returns:
        The validated LeafConfig.

    Raises:
        TypeError: an unknown key.
        ValueError: a value that fails :func:`leafshell.leaf.validate`.
    """
    base = dict(W=10.0, L=20.0, h=0.1, R=1.0, E_l=E_L, E_v=1000.0, h_lamina=2.0, mesh_grading=1.0,
                vein_cell_aspect=1.0,
                step=0.004, max_step=0.01, bisect_rtol=0.02, sample_nx=41, sample_ny=21, error_estimate="none")
    return validate(LeafConfig(**{**base, **changes}))
