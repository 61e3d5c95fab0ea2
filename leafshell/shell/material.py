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
        h: the thickness, a length (any consistent unit, e.g. mm).
        E: Young's modulus, force / length^2 (e.g. MPa = N/mm^2). A leaf's E_l and E_v
            become the E of its lamina and midvein here (leafshell.leaf.physics).
        nu: Poisson ratio in (-1, 0.5].
        shear_factor: transverse shear correction factor (used by naghdi only).

    Raises:
        ValueError: a thickness or Young's modulus that is not positive, or a Poisson ratio
            outside (-1, 0.5].
    """

    h: Any
    E: Any
    nu: Any
    shear_factor: float = 5.0 / 6.0

    def __post_init__(self):
        for name, lo, hi in (("h", 0.0, None), ("E", 0.0, None)):
            for v in _numbers(getattr(self, name)):
                if not v > lo:
                    raise ValueError(f"{'thickness h' if name == 'h' else 'Young modulus E'} must be positive, got {v}")
        for v in _numbers(self.nu):
            if not -1.0 < v <= 0.5:
                raise ValueError(f"poisson ratio must lie in (-1, 0.5], got {v}")


def _numbers(value):
    if isinstance(value, (int, float)):
        return [float(value)]
    if isinstance(value, dict):
        return [float(v) for v in value.values()]
    return []
