"""Shape mode of a dried leaf from its measures: flat, C-curl, S-curl, folded, folded-wavy."""

from __future__ import annotations

from dataclasses import dataclass

from .centreline import S_CENTRAL, S_FRACTION, centreline_curvature, curvature_sign_changes

MODES = ("flat", "C-curl", "S-curl", "folded", "folded-wavy")


@dataclass(frozen=True)
class Thresholds:
    """Thresholds of ``classify`` (all dimensionless or radians).

    Args:
        flat_w: flat if w_max_overall / W < flat_w. 1e-3 sits well above solver and sampling
            noise (typically <= 1e-6 W) and well below the smallest buckled shapes of interest.
        fold_min: rad; a cross-section fold angle below this is not a fold. 0.02 rad (~1 deg)
            raises the edge by ~W*fold/4 = 5e-3 W, i.e. clearly above flat_w: a fold that the
            flatness test can see at all.
        fold_dominance: folded only if fold_angle >= fold_dominance * curl_angle. Both are
            rotation angles: the fold is the relative rotation of the lamina halves about the
            midvein (measures.fold_angle), curl_angle = integral |kappa| ds the turning of the
            midvein itself (measures.curl_angle). A C-curl carries its lamina along the arc
            with a nearly straight cross-section (fold ~ 0, turning large); a fold keeps the
            midvein nearly straight (turning ~ 0). 1.0 lets the larger rotation decide; it
            also keeps the kink a transition layer can put into a strongly curled
            cross-section from being read as a fold.
        s_fraction: an S needs signed-curvature excursions of both signs, each beyond
            s_fraction (30 %) of the max |kappa| over the central s_central of the midvein --
            small enough to catch an S whose two lobes differ, large enough to ignore ripples
            of a C.
        s_central: the central fraction of the midvein (80 %) where ``s_fraction`` is
            measured; the ends are excluded because free ends carry boundary layers where the
            curvature relaxes and can overshoot.
        wave_amp_min: folded-wavy if the edge-wave amplitude / W exceeds this (1 %): below it
            the waves are invisible next to the fold (an edge raised by ~W*fold/4).
        wave_n_min: and if the edge carries at least this many waves (2): a single "wave" is
            indistinguishable from a smooth bend that the degree-4 trend did not remove.
    """

    flat_w: float = 1e-3
    fold_min: float = 0.02
    fold_dominance: float = 1.0
    s_fraction: float = S_FRACTION
    s_central: float = S_CENTRAL
    wave_amp_min: float = 0.01
    wave_n_min: float = 2.0


def _need(m, *keys):
    missing = [k for k in keys if k not in m]
    if missing:
        raise KeyError(f"classify needs measure_all keys {missing} (or pass the sample)")


def classify(measures: dict, sample=None, thresholds: Thresholds = Thresholds()) -> str:
    """Mode of a leaf from ``measure_all`` output: one of MODES (rules in ``mode_table``).

    With ``sample`` given, curvature_sign_changes is recomputed with the thresholds'
    s_fraction/s_central and W, L are taken from it; otherwise ``measures`` must hold all
    keys of measure_all. The caller must check the measures are finite (NaN fold angles
    come from grids with < 2 columns per lamina half).

    Args:
        measures: dict from ``measure_all``.
        sample: the SurfaceSample they were measured on, or None.
        thresholds: the Thresholds.

    Returns:
        The mode name.

    Raises:
        KeyError: ``measures`` lacks keys the rules need (those a ``sample`` gives excepted).
    """
    t, m = thresholds, dict(measures)
    if sample is not None:
        m["W"], m["L"] = float(sample.W), float(sample.L)
        fit = centreline_curvature(sample)
        m["curvature_sign_changes"] = curvature_sign_changes(fit, t.s_fraction, t.s_central)
        m.setdefault("curl_angle", fit.total_turning)
    _need(m, "W", "w_max_overall", "fold_angle", "curl_angle", "curvature_sign_changes",
          "wave_amplitude", "n_waves")
    if m["w_max_overall"] / m["W"] < t.flat_w:
        return "flat"
    fold = m["fold_angle"]
    if fold >= t.fold_min and fold >= t.fold_dominance * m["curl_angle"]:
        wavy = m["wave_amplitude"] / m["W"] > t.wave_amp_min and m["n_waves"] >= t.wave_n_min
        return "folded-wavy" if wavy else "folded"
    return "S-curl" if m["curvature_sign_changes"] >= 1 else "C-curl"


def mode_table(thresholds: Thresholds = Thresholds()) -> str:
    """Text table of the classification rules, applied top to bottom, first match wins.

    Args:
        thresholds: the Thresholds whose values the table shows.

    Returns:
        The table, lines joined by newlines.
    """
    t = thresholds
    rows = [
        ("flat", f"w_max_overall / W < {t.flat_w:g}"),
        ("folded-wavy", f"fold_angle >= {t.fold_min:g} rad and fold_angle >= "
                        f"{t.fold_dominance:g} * curl_angle, and wave_amplitude / W > "
                        f"{t.wave_amp_min:g} and n_waves >= {t.wave_n_min:g}"),
        ("folded", "fold condition as above, waves below either limit"),
        ("S-curl", f"midvein signed curvature changes sign between excursions beyond "
                   f"{t.s_fraction:.0%} of its max |kappa| over the central "
                   f"{t.s_central:.0%} of the length"),
        ("C-curl", "any other shape: midvein bent one way, cross-section nearly straight"),
    ]
    width = max(len(r[0]) for r in rows)
    lines = [f"{'mode'.ljust(width)}  rule", f"{'-' * width}  {'-' * 4}"]
    lines += [f"{mode.ljust(width)}  {rule}" for mode, rule in rows]
    lines.append("curl_angle = integral of |kappa| ds along the midvein (rad); "
                 "fold_angle = pi - angle between the lamina half-lines at x = 0 (rad).")
    return "\n".join(lines)
