"""Thickness, Young's modulus and Poisson ratio of a shell, as UFL fields."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


def bending_stiffness(E, h, nu):
    """Plate bending stiffness D = E h^3 / (12 (1 - nu^2)) (force x length); numbers or UFL."""
    return E * h**3 / (12 * (1 - nu**2))


@dataclass
class Material:
    """Material and thickness of the shell, each a number, a UFL expression or a {cell_tag: value} dict.

    Numbers (also a dict's values) are checked here; expressions and fields are the caller's
    responsibility. A dict needs the cell tags of the ShellProblem it is used in.

    Args:
        thickness: h, a length (any consistent unit, e.g. mm).
        young: Young's modulus E, force / length^2 (e.g. MPa = N/mm^2).
        poisson: Poisson ratio nu in (-1, 0.5].
        shear_factor: transverse shear correction factor (used by naghdi only).

    Raises:
        ValueError: a thickness or Young's modulus that is not positive, or a Poisson ratio
            outside (-1, 0.5].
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
