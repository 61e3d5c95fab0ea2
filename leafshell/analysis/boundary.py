"""Where a phase diagram's final mode changes from curling to folding along one key."""

from __future__ import annotations

import math
from dataclasses import dataclass

#: the modes that count as a curl and as a fold (classify's names)
CURLS = ("C-curl", "S-curl")
FOLDS = ("folded", "folded-wavy")


def contradicts(reported: str | None, mode: str | None) -> bool:
    """Whether a mode contradicts a reported 'folds' or 'curls' (e.g. a paper's).

    Args:
        reported: 'folds', 'curls' or None (nothing reported).
        mode: a mode of leafshell.analysis.classify.MODES, or None (none known).

    Returns:
        False where nothing is reported or the mode is unknown; else whether the mode is
        outside FOLDS (reported 'folds') or CURLS (reported 'curls').
    """
    if reported is None or mode is None:
        return False
    return mode not in (FOLDS if reported == "folds" else CURLS)


@dataclass
class Boundary:
    """The curl-to-fold change at one value of the other key.

    Attributes:
        curl: the largest x whose run curls below every folding x (None if none curls).
        fold: the smallest x whose run folds (None if none folds).
        ordered: False when a run curls at an x above ``fold`` (no single boundary).
    """

    curl: float | None
    fold: float | None
    ordered: bool

    @property
    def estimate(self) -> float | None:
        """The geometric mean of the bracket (None unless both ends are known)."""
        if self.curl is None or self.fold is None:
            return None
        return math.sqrt(self.curl * self.fold)


def phase_boundary(rows, x: str, y: str) -> dict[float, Boundary]:
    """For each value of ``y``, the bracket of ``x`` where the final mode turns from a curl
    to a fold. Only rows that ran and end stable count (the caller reports the others).

    Args:
        rows: dicts with keys x, y, "mode", "stable" and "status" (sweep rows).
        x: the key along which the mode changes (e.g. B_v_over_B_l).
        y: the key that labels each line (e.g. h_over_W).

    Returns:
        {y value: Boundary}, sorted by y.
    """
    lines: dict[float, list[tuple[float, str]]] = {}
    for r in rows:
        if r.get("status") == "failed" or not r.get("stable") or r.get("mode") not in (*CURLS, *FOLDS):
            continue
        lines.setdefault(float(r[y]), []).append((float(r[x]), r["mode"]))
    out = {}
    for yv in sorted(lines):
        folds = [xv for xv, m in lines[yv] if m in FOLDS]
        fold = min(folds) if folds else None
        curls = [xv for xv, m in lines[yv] if m in CURLS]
        below = [xv for xv in curls if fold is None or xv < fold]
        out[yv] = Boundary(max(below) if below else None, fold,
                           ordered=not (fold is not None and any(xv > fold for xv in curls)))
    return out
