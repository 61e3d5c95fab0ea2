"""What every shell model shares: the geometric/material context and energy terms."""

from __future__ import annotations

from dataclasses import dataclass, field

import ufl

from leafshell.shell.material import bending_stiffness
from leafshell.shell.tensors import elastic_norm_sq, stress_like


@dataclass
class ShellContext:
    """UFL objects a model needs, built once by ShellProblem.

    phi0: reference surface (3-vector of x); F0 = grad phi0; abar, bbar: targets (2x2);
    h, E, nu: thickness, Young's modulus, Poisson ratio (scalars); J = sqrt(det abar);
    smooth: whether phi0 has continuous slopes (else facet models measure slope jumps from its own);
    reference: the ReferenceSurface (models that evaluate phi0 off the quadrature points);
    joint: None, or (a dS indicator of the joint's facets, its rotational stiffness) set by
    ShellProblem (leafshell.shell.joint).
    """

    mesh: object
    x: object
    phi0: object
    F0: object
    abar: object
    bbar: object
    h: object
    E: object
    nu: object
    shear_factor: float
    flat: bool
    smooth: bool = True  # False: phi0 is only C0 (a Lagrange field), its slope jumps across facets
    joint: object = None
    reference: object = None  # the ReferenceSurface phi0 came from (a callable of x)

    def __post_init__(self):
        self.abar_inv = ufl.inv(self.abar)
        self.J = ufl.sqrt(ufl.det(self.abar))
        self.D = bending_stiffness(self.E, self.h, self.nu)

    def stretching_density(self, a):
        """E h / (8 (1 - nu^2)) |a - abar|^2 per unit parameter area (J included)."""
        return self.E * self.h / (8 * (1 - self.nu**2)) * elastic_norm_sq(a - self.abar, self.abar_inv, self.nu) * self.J

    def bending_density(self, b):
        """E h^3 / (24 (1 - nu^2)) |b - bbar|^2 per unit parameter area (J included)."""
        return 0.5 * self.D * elastic_norm_sq(b - self.bbar, self.abar_inv, self.nu) * self.J

    def psri_share(self):
        """min(1, h^2 / h_cell^2), h_cell the cell's diameter (measured on the reference surface
        unless it is the plane): the share of a membrane energy integrated fully in partial
        selective reduced integration (Arnold & Brezzi), the same for any affine
        reparameterisation."""
        from leafshell.shell.tensors import surface_cell_diameter

        hc = ufl.CellDiameter(self.mesh) if self.flat else surface_cell_diameter(self.mesh, self.F0)
        return ufl.min_value(1.0, self.h**2 / hc**2)

    def moment(self, b):
        """Bending moment tensor dpsi_b/db (contravariant, per unit parameter area)."""
        return self.D * self.J * stress_like(b - self.bbar, self.abar_inv, self.nu)


@dataclass
class CellTerm:
    """kind ('stretching', 'bending', 'shear') of an energy density integrated with a degree;
    report: what the split by kind and region counts instead (a Lagrangian's terms whose sum
    only at equilibrium is the energy report the energy's own density; 0 for the rest)."""

    kind: str
    density: object
    degree: int
    report: object = None  # the density the energy split reports instead (None: density itself)


@dataclass
class FacetTerm:
    """An energy integrand on interior facets ('dS') or tagged boundary facets ('ds', tag).

    scheme: a quadrature rule other than the default ('vertex': the facet's end points);
    region: the name its energy is reported under (default: the regions of its cells)."""

    kind: str
    integrand: object
    measure: str
    degree: int
    tag: int | None = None
    scheme: str | None = None
    region: str | None = None
    report: object = None  # the integrand the energy split reports instead (None: integrand itself)


@dataclass
class ModelTerms:
    """A model's energy: its CellTerms and FacetTerms, which ShellProblem sums and compiles."""

    cells: list = field(default_factory=list)
    facets: list = field(default_factory=list)
