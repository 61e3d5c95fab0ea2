"""Thickness, Young's modulus and Poisson ratio of a shell, as UFL fields."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass
class Material:
    """Material and thickness of the shell, each a number, a UFL expression or a {cell_tag: value} dict.

    thickness: h (length units); young: E (force / length^2); poisson: nu in (-1, 0.5].
    Numbers are checked here; expressions and fields are the caller's responsibility.
    """

    thickness: Any
    young: Any
    poisson: Any
    shear_factor: float = 5.0 / 6.0

    def __post_init__(self):
        for name, lo, hi in (("thickness", 0.0, None), ("young", 0.0, None)):
            for v in _numbers(getattr(self, name)):
                if not v > lo:
                    raise ValueError(f"{name} must be positive, got {v}")
        for v in _numbers(self.poisson):
            if not -1.0 < v <= 0.5:
                raise ValueError(f"poisson ratio must lie in (-1, 0.5], got {v}")


def _numbers(value):
    if isinstance(value, (int, float)):
        return [float(value)]
    if isinstance(value, dict):
        return [float(v) for v in value.values()]
    return []
