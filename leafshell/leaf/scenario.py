"""Build the drying-leaf shell problem from a LeafConfig (mesh, fields, support, seeds)."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from leafshell.leaf.geometry.leaf_mesh import leaf_mesh
from leafshell.leaf.geometry.line_mesh import line_mesh
from leafshell.leaf.geometry.spec import LAMINA, MIDVEIN
from leafshell.leaf.config import LeafConfig
from leafshell.leaf.physics import leaf_physics, leaf_rod, stiffness_ratio, strip_stiffness_ratio
from leafshell.shell import ReferenceSurface, ShellProblem
from leafshell.shell.conditions import FreeFloating
from leafshell.shell.joint import Joint
from leafshell.shell.material import bending_stiffness
from leafshell.shell.state_fields import coordinate_noise

ROD_BAND_FRACTION = 40  # a rod midvein's mesh band is W / 40 wide on each side unless rod_band is set


@dataclass
class Leaf:
    """The built drying leaf: its options, mesh, physics and shell problem.

    Attributes:
        config: the LeafConfig it was built from.
        mesh: the LeafMesh (or the line mesh of a rod midvein).
        physics: the LeafPhysics (targets, material, the eps0 Constant).
        problem: the free-floating ShellProblem.
        imperfection: the P2 Function z = w0(x, y) of an imperfect reference (length), or None.
        seed_eigenvalue: the Hessian eigenvalue of an eigenmode seed, or None.
    """

    config: LeafConfig
    mesh: object  # LeafMesh
    physics: object  # LeafPhysics
    problem: ShellProblem
    imperfection: object = None  # P2 Function z = w0(x, y) of an imperfect reference (mm), or None
    seed_eigenvalue: float | None = None  # Hessian eigenvalue of an eigenmode seed

    @property
    def eps0(self):
        """The shrinkage, a dolfinx Constant: the continuation parameter (set its ``value``)."""
        return self.physics.eps0

    @property
    def stiffness_ratio(self) -> float:
        """B_v/B_l of the midvein (cylinder or explicit strip), see stiffness_formula."""
        c = self.config
        if c.midvein == "strip":
            return strip_stiffness_ratio(R=c.R, strip_thickness=c.strip_thickness, strip_modulus=c.strip_modulus,
                                         E_l=c.E_l, h=c.h, W=c.W)
        return stiffness_ratio(R=c.R, E_v=c.E_v, E_l=c.E_l, h=c.h, W=c.W)

    @property
    def stiffness_formula(self) -> str:
        """The formula of :attr:`stiffness_ratio`, as text for reports."""
        if self.config.midvein == "strip":
            return "(E_strip t^3 2R/12) / (E_l h^3 W/12)"
        return "(E_v pi R^4/4) / (E_l h^3 W/12)"


def mesh_arguments(c: LeafConfig) -> dict:
    """The keyword arguments of geometry.leaf_mesh (and leaf_spec) for ``c``, without comm. A rod
    midvein: R is the half-width of the line mesh's structured band (see build_leaf), not the rod's.
    The sizes are those c.mesh_sizing asks for (leafshell.leaf.mesh_sizing.sized)."""
    from leafshell.leaf.mesh_sizing import sized

    c = sized(c)
    kw = dict(h_lamina=c.h_lamina, cells_across_vein=c.cells_across_vein, mesh_grading=c.mesh_grading,
              vein_cell_aspect=c.vein_cell_aspect, h_edge=c.h_edge or None)
    if c.midvein == "rod":
        return kw | dict(W=c.W, L=c.L, shape=c.shape, R=c.rod_band or c.W / ROD_BAND_FRACTION)
    if c.shape == "outline":
        kw.update(outline=np.asarray(c.outline, dtype=float))
    else:
        kw.update(W=c.W, L=c.L, shape=c.shape)
    if c.taper_tip >= 0:
        kw.update(taper=(c.R, c.taper_tip))
    else:
        kw.update(R=c.R)
    return kw


def model_options(c: LeafConfig) -> dict:
    """The shell model's keyword arguments for ``c`` (ShellProblem's model_options)."""
    from leafshell.leaf.config import discretisation

    out = {"penalty": c.penalty} if c.penalty > 0 else {}
    bending, membrane = discretisation(c)
    if membrane != "full":
        out["membrane"] = membrane
    if bending != "penalty":
        out["bending"] = bending
    return out


def _mesh(c: LeafConfig, comm):
    kw = mesh_arguments(c)
    if c.midvein != "rod":
        return leaf_mesh(**kw, comm=comm)
    band, cells = kw.pop("R"), kw.pop("cells_across_vein")
    return line_mesh(band=band, cells_across_band=cells, **kw, comm=comm)


def midvein_joint(c: LeafConfig):
    """The Joint of a hinged midvein strip (spring joint_stiffness D_l / W per unit length), or None."""
    if c.midvein_joint != "hinged":
        return None
    return Joint((LAMINA, MIDVEIN), c.joint_stiffness * bending_stiffness(c.E_l, c.h, c.nu) / c.W)


def build_leaf(config: LeafConfig, comm=None, *, rod_options=None) -> Leaf:
    """Mesh the leaf, set up its targets and fields, and the free-floating shell problem.

    Collective on ``comm`` (gmsh meshes on its rank 0; the forms are compiled). An eigenmode
    seed also solves the flat leaf at seed_eps0 and resets state and eps0 to zero.

    Args:
        config: the LeafConfig, already checked (:func:`leafshell.leaf.config.validate`);
            lengths in mm and moduli in MPa by convention.
        comm: MPI communicator of the mesh (None: COMM_WORLD).
        rod_options: fields of leafshell.shell.rod.Rod (penalty, hinges) for a rod midvein.

    Returns:
        The Leaf, its state zero (plus a state seed, seed_as = "state") and eps0 = 0.

    Raises:
        ValueError: parameters the mesh recipe or the shell problem cannot take.
        RuntimeError: gmsh failed (on every rank), or a seed without an out-of-plane part.
    """
    from mpi4py import MPI

    c = config
    comm = comm or MPI.COMM_WORLD
    lm = _mesh(c, comm)
    strip = {} if c.midvein == "cylinder" else dict(strip_thickness=c.strip_thickness, strip_modulus=c.strip_modulus)
    support = FreeFloating(origin=(0.0, 0.0), axis_point=(lm.L / 4, 0.0), side_point=(0.0, lm.W / 4))

    def make(reference=None):
        rod = None
        if c.midvein == "rod":
            taper = (c.R, c.taper_tip) if c.taper_tip >= 0 else None
            phys, rod = leaf_rod(lm.mesh, h=c.h, E_l=c.E_l, nu=c.nu, R=c.R, E_v=c.E_v, taper=taper,
                                 x_range=(-lm.L / 2, lm.L / 2), reference=reference)
            rod = replace(rod, **(rod_options or {}))
        else:
            phys = leaf_physics(lm.mesh, lm.cell_tags, h=c.h, E_l=c.E_l, nu=c.nu, R=c.R,
                                E_v=c.E_v if c.midvein == "cylinder" else None, profile=c.profile,
                                zeta0=c.zeta0 or None, reference=reference, **strip)
        prob = ShellProblem(lm.mesh, material=phys.material, model=c.model, model_options=model_options(c),
                            cell_tags=lm.cell_tags, facet_tags=lm.facet_tags, region_names=lm.region_names,
                            abar=phys.abar, bbar=phys.bbar, conditions=[support], reference=reference, rod=rod,
                            joint=midvein_joint(c))
        return Leaf(c, lm, phys, prob)

    leaf = make()
    if c.seed == "none":
        return leaf
    shape = seed_field(leaf, c.seed, c.seed_eps0 or c.step)  # P2 scalar w per unit amplitude
    if c.seed_as == "geometry":
        shape.x.array[:] *= c.seed_amplitude
        leaf = make(ReferenceSurface.graph(shape, name=f"{c.seed} imperfection"))
        leaf.imperfection = shape
    else:
        apply_seed(leaf, shape, c.seed_amplitude)
    return leaf


def seed_shape(kind: str, x, W, L, seed=7):
    """Out-of-plane seed w(x, y) (mm per unit amplitude): C = (2x/L)^2 (one arc), S = sin(2 pi x / L)
    (curvature of both signs), fold = |2y/W| (two flat halves hinged at the midvein), random =
    coordinate noise (the same for any number of ranks)."""
    if kind == "C":
        return (2 * x[0] / L) ** 2
    if kind == "fold":
        return np.abs(2 * x[1] / W)
    if kind == "S":
        return np.sin(2 * np.pi * x[0] / L)
    if kind == "random":
        return coordinate_noise(x, 1, seed)[0]
    raise ValueError(f"unknown seed {kind!r}")


def seed_field(leaf: Leaf, kind: str, eps0: float):
    """The seed's out-of-plane shape as a P2 scalar Function, normalised to max |w| = 1.

    'eigenmode': u_z of the softest Hessian mode of the flat leaf at ``eps0`` (the state and
    eps0 are reset to zero afterwards); otherwise seed_shape."""
    from mpi4py import MPI

    from leafshell.runtime.compat import dolfinx, expression

    c, prob = leaf.config, leaf.problem
    S = dolfinx.fem.functionspace(leaf.mesh.mesh, ("Lagrange", 2))
    w = dolfinx.fem.Function(S, name="seed")
    if kind == "eigenmode":
        from leafshell.solve.newton import NewtonSolver

        leaf.eps0.value = eps0
        solver = NewtonSolver(prob)
        solver.solve()
        value, mode = solver.hessian.lowest_modes(1)[0]
        solver.destroy()
        solver.hessian.destroy()
        prob.q.x.array[:] = mode
        prob.q.x.scatter_forward()
        w.interpolate(expression(prob.u[2], S))
        leaf.seed_eigenvalue = value
        prob.q.x.array[:] = 0.0
        leaf.eps0.value = 0.0
    else:
        w.interpolate(lambda x: seed_shape(kind, x, c.W, c.L))
    peak = prob.comm.allreduce(float(np.max(np.abs(w.x.array))) if w.x.array.size else 0.0, op=MPI.MAX)
    if not peak > 0:
        raise RuntimeError(f"the {kind} seed has no out-of-plane component")
    w.x.array[:] /= peak
    return w


def apply_seed(leaf: Leaf, shape, amplitude: float):
    """Add amplitude * shape (a scalar Function, mm) to u_z of the state; Dirichlet dofs kept."""
    from leafshell.runtime.compat import dolfinx, expression

    prob = leaf.problem
    Sz = prob.model.displacement_subspace(prob.V, 2)
    Vz, dofs = Sz.collapse()
    g = dolfinx.fem.Function(Vz)
    g.interpolate(expression(shape, Vz))
    prob.q.x.array[np.asarray(dofs)] += amplitude * g.x.array
    for bc in prob.bcs:
        bc.set(prob.q.x.array)
    prob.q.x.scatter_forward()
