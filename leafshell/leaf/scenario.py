"""Build the drying-leaf shell problem from a LeafConfig (mesh, fields, support, seeds)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from leafshell.geometry.leaf_mesh import leaf_mesh
from leafshell.leaf.config import LeafConfig
from leafshell.leaf.physics import leaf_physics, stiffness_ratio
from leafshell.shell import ShellProblem
from leafshell.shell.conditions import FreeFloating
from leafshell.shell.state_fields import coordinate_noise, interpolate_state


@dataclass
class Leaf:
    config: LeafConfig
    mesh: object  # LeafMesh
    physics: object  # LeafPhysics
    problem: ShellProblem

    @property
    def eps0(self):
        return self.physics.eps0

    @property
    def stiffness_ratio(self) -> float:
        c = self.config
        return stiffness_ratio(R=c.R, E_v=c.E_v, E_l=c.E_l, h=c.h, W=c.W)


def build_leaf(config: LeafConfig, comm=None) -> Leaf:
    """Mesh the leaf, set up its targets and fields, and the free-floating shell problem."""
    from mpi4py import MPI

    c = config
    comm = comm or MPI.COMM_WORLD
    shape = c.shape if c.shape != "outline" else "rectangle"
    kw = dict(h_lamina=c.h_lamina, cells_across_vein=c.cells_across_vein, comm=comm)
    if c.shape == "outline":
        kw.update(outline=np.asarray(c.outline, dtype=float))
    else:
        kw.update(W=c.W, L=c.L, shape=shape)
    if c.taper_tip >= 0:
        kw.update(taper=(c.R, c.taper_tip))
    else:
        kw.update(R=c.R)
    lm = leaf_mesh(**kw)
    strip = {} if c.midvein == "cylinder" else dict(strip_thickness=c.strip_thickness, strip_modulus=c.strip_modulus)
    phys = leaf_physics(lm.mesh, lm.cell_tags, h=c.h, E_l=c.E_l, nu=c.nu, R=c.R,
                        E_v=c.E_v if c.midvein == "cylinder" else None, profile=c.profile,
                        zeta0=c.zeta0 or None, **strip)
    support = FreeFloating(origin=(0.0, 0.0), axis_point=(lm.L / 4, 0.0), side_point=(0.0, lm.W / 4))
    prob = ShellProblem(lm.mesh, material=phys.material, model=c.model, cell_tags=lm.cell_tags,
                        facet_tags=lm.facet_tags, region_names=lm.region_names, abar=phys.abar, bbar=phys.bbar,
                        conditions=[support])
    leaf = Leaf(c, lm, phys, prob)
    if c.seed != "none":
        apply_seed(leaf, c.seed, c.seed_amplitude)
    return leaf


def seed_shape(kind: str, x, W, L, seed=7):
    """Out-of-plane seed w(x, y) (mm per unit amplitude): C = (2x/L)^2 (one arc), S = sin(2 pi x / L)
    (curvature of both signs), random = coordinate noise (the same for any number of ranks)."""
    if kind == "C":
        return (2 * x[0] / L) ** 2
    if kind == "S":
        return np.sin(2 * np.pi * x[0] / L)
    if kind == "random":
        return coordinate_noise(x, 1, seed)[0]
    raise ValueError(f"unknown seed {kind!r}")


def apply_seed(leaf: Leaf, kind: str, amplitude: float):
    """Perturb the state by amplitude * seed_shape in u_z (other components unchanged)."""
    c = leaf.config
    prob = leaf.problem

    def values(x, k, n):
        out = np.zeros((n, x.shape[1]))
        if k == 0:
            out[2] = amplitude * seed_shape(kind, x, c.W, c.L)
        return out

    interpolate_state(prob, values)
