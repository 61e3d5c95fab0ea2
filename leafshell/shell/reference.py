"""Reference (stress-free by default) surfaces phi0 over the parameter domain.

A ReferenceSurface maps the mesh's coordinates xi (2D) to a UFL 3-vector. Its own metric
and curvature are the default targets abar, bbar of a shell, so a compatible shell built on
it has zero energy at phi = phi0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import ufl


@dataclass(frozen=True)
class ReferenceSurface:
    """phi0 as a function of the UFL SpatialCoordinate x of the parameter mesh.

    Args:
        name: used in messages.
        phi0: callable x -> UFL 3-vector phi0(x) (lengths in the mesh's unit).
        flat: True when phi0 = (x, y, 0) (required by the fvk model).
        smooth: False when phi0 has slope jumps across cell facets (a Lagrange field).
    """

    name: str
    phi0: Callable
    flat: bool = False
    smooth: bool = True

    def __call__(self, x):
        """The reference position phi0(x) of the parameter point(s) ``x`` (UFL or arrays)."""
        return self.phi0(x)

    @staticmethod
    def plane() -> "ReferenceSurface":
        """phi0(x, y) = (x, y, 0).

        Returns:
            The flat ReferenceSurface 'plane'.
        """
        return ReferenceSurface("plane", lambda x: ufl.as_vector([x[0], x[1], 0.0]), flat=True)

    @staticmethod
    def cylinder(radius: float) -> "ReferenceSurface":
        """phi0(theta, y) = (r sin theta, y, r cos theta): parameter xi_1 is the angle (rad).

        Args:
            radius: r, a length (any consistent unit, e.g. mm).

        Returns:
            The ReferenceSurface 'cylinder(r=...)'.

        Raises:
            ValueError: radius not positive.
        """
        r = _radius("cylinder", radius)
        return ReferenceSurface(
            f"cylinder(r={r:g})", lambda x: ufl.as_vector([r * ufl.sin(x[0]), x[1], r * ufl.cos(x[0])])
        )

    @staticmethod
    def graph(w, name="graph") -> "ReferenceSurface":
        """phi0(x, y) = (x, y, w(x, y)) for a Lagrange Function w (an imperfection; C0, so the
        slope jumps across facets are part of the stress-free shape).

        Args:
            w: scalar Lagrange Function on the mesh, the height (mesh length units).
            name: used in messages.

        Returns:
            A non-smooth ReferenceSurface.
        """
        return ReferenceSurface(name, lambda x: ufl.as_vector([x[0], x[1], w]), smooth=False)

    def stretched(self, factor, axis: int = 0) -> "ReferenceSurface":
        """The same surface on a parameter domain stretched ``factor`` times along ``axis``:
        phi0'(x) = phi0(x with x[axis] / factor). A mesh of the stretched domain (its
        coordinate ``axis`` multiplied by factor) then describes the same shell; the answer
        must not change beyond the mesh error (how the verify suite checks that a model's
        numerics are measured on the surface, not in the parameter domain).

        Args:
            factor: stretch, a positive number (below 1 compresses), or a dolfinx Constant
                holding one (then one compiled form serves every value).
            axis: 0 or 1, the parameter direction stretched.

        Returns:
            A ReferenceSurface, never flat (phi0' = (x / s, y, 0) is not the identity).

        Raises:
            ValueError: factor not positive, axis not 0 or 1, or a graph reference (its
                height is a Function of the mesh, not of x, so it cannot be re-evaluated).
        """
        if not self.smooth:
            raise ValueError(f"{self.name}: a graph reference cannot be stretched (its height is a mesh Function)")
        is_constant = hasattr(factor, "value")
        value = float(factor.value) if is_constant else float(factor)
        if not (value > 0 and math.isfinite(value)):
            raise ValueError(f"stretch factor must be positive and finite, got {value}")
        if axis not in (0, 1):
            raise ValueError(f"stretch axis must be 0 or 1, got {axis}")
        s = factor if is_constant else value
        base = self.phi0

        def phi0(x):
            return base(ufl.as_vector([x[0] / s, x[1]] if axis == 0 else [x[0], x[1] / s]))

        return ReferenceSurface(f"{self.name} stretched {value:g}x along {axis}", phi0)

    @staticmethod
    def sphere(radius: float) -> "ReferenceSurface":
        """Spherical cap as a graph over the plane: phi0 = (x, y, sqrt(r^2 - x^2 - y^2) - r).

        Args:
            radius: r, a length (any consistent unit, e.g. mm); the caller checks that the
                parameter domain lies inside x^2 + y^2 < r^2.

        Returns:
            The ReferenceSurface 'sphere(r=...)'.

        Raises:
            ValueError: radius not positive.
        """
        r = _radius("sphere", radius)
        cap = lambda x: ufl.as_vector([x[0], x[1], ufl.sqrt(r**2 - x[0] ** 2 - x[1] ** 2) - r])  # noqa: E731
        return ReferenceSurface(f"sphere(r={r:g})", cap)


def _radius(kind: str, radius) -> float:
    """radius as a float; ValueError unless it is positive."""
    r = float(radius)
    if not r > 0:
        raise ValueError(f"{kind} radius must be positive, got {radius}")
    return r
