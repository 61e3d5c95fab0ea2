"""Hellan-Herrmann-Johnson bending for koiter: a moment field instead of an interior penalty.

The bending energy of a C0 displacement is written with the bending moment as a second
unknown (Neunteufel & Schoeberl 2019, the HHJ method for nonlinear shells):

  L_b(u, m) = sum_T int_T m : (b(u) - bbar) - sum_E int_E m_nn [[s]] - int psi*(m),

where m lies in the HHJ space of degree k - 1 (symmetric 2x2 tensors, piecewise P_{k-1},
normal-normal continuous across facets; double contravariant Piola), [[s]] is the slope jump
across the facet (as in interior_penalty), and psi* the complementary energy of the bending
law, psi*(m) = [tr(S S) - nu/(1+nu) tr(S)^2] / (2 D J (1 - nu)) with S = m abar (the Legendre
dual of bending_density). Eliminating m gives the bending energy of the distributional
curvature lifted into the HHJ space: no penalty, so nothing to tune and nothing that locks
or loses coercivity with the parameterisation. Rotation conditions: on clamped and symmetry
edges m_nn is free and multiplies the edge slope (a Lagrange multiplier); on edges carrying an
EdgeMoment it is free too (the load's work on the rotation makes m_nn = M there); on every
other boundary edge (free, simply supported) m_nn = 0 is imposed on the moment dofs.

Units: the unknown is tau = m / s (a length) with s the shell's mean E h, so that both parts
of the residual are forces in any units. The Hessian of L is a saddle point: its tau-tau block
is -s^2 C^-1 (negative definite), so by Haynsworth's inertia additivity it has exactly
(number of free moment dofs) negative directions more than the Hessian of the reduced energy
(u alone). ``multipliers`` gives that number; leafshell.solve.stability subtracts it.
"""

from __future__ import annotations

import numpy as np
import ufl
from mpi4py import MPI

from leafshell.shell.conditions import Clamped, Symmetry
from leafshell.shell.models.interior_penalty import normal_moment


def element(mesh, degree: int):
    """The mixed element [P_degree]^3 x HHJ_(degree - 1)."""
    import basix.ufl

    cell = mesh.basix_cell()
    P = basix.ufl.element("Lagrange", cell, degree, shape=(3,))
    return basix.ufl.mixed_element([P, basix.ufl.element("HHJ", cell, degree - 1)])


def moment_scale(mesh, E, h):
    """The mean of E h over the parameter domain (force / length), as a Constant: the scale of
    the moment unknown. One number for the whole shell, so that m = scale tau keeps the
    normal-normal continuity of tau where E or h jump (a midvein strip). Collective."""
    from leafshell.runtime.compat import dolfinx, jit_options

    dx = ufl.dx(domain=mesh, metadata={"quadrature_degree": 2})
    opts = jit_options(comm=mesh.comm)
    value, area = (mesh.comm.allreduce(dolfinx.fem.assemble_scalar(dolfinx.fem.form(f * dx, jit_options=opts)))
                   for f in (E * h, dolfinx.fem.Constant(mesh, dolfinx.default_scalar_type(1.0))))
    return dolfinx.fem.Constant(mesh, dolfinx.default_scalar_type(value / area))


def moment(ctx, q, scale):
    """The bending moment m = scale tau (contravariant, per unit parameter area, force units;
    scale from moment_scale)."""
    return scale * ufl.split(q)[1]


def complementary_density(ctx, m):
    """psi*(m): the complementary bending energy per unit parameter area (J included)."""
    S = m * ctx.abar
    return (ufl.tr(S * S) - ctx.nu / (1 + ctx.nu) * ufl.tr(S) ** 2) / (2 * ctx.D * ctx.J * (1 - ctx.nu))


def cell_density(ctx, m, b):
    """m : (b - bbar) - psi*(m)."""
    return ufl.inner(m, b - ctx.bbar) - complementary_density(ctx, m)


def interior_integrand(ctx, m, jump_s):
    """-m_nn [[s]] on interior facets (m_nn is single valued: either side's)."""
    nu_f = ufl.FacetNormal(ctx.mesh)
    return -normal_moment(m("+"), nu_f("+")) * jump_s


def boundary_integrand(ctx, m, slope):
    """-m_nn s on a boundary edge whose rotation is held (s the slope to drive to zero)."""
    return -normal_moment(m, ufl.FacetNormal(ctx.mesh)) * slope


def held_rotation(condition) -> bool:
    """Whether the condition holds the edge's rotation (clamped, symmetry): m_nn stays free there."""
    return isinstance(condition, (Clamped, Symmetry))


def free_moment_facets(mesh, facet_tags, conditions, loads=()) -> np.ndarray:
    """This rank's boundary facets where m_nn = 0: every exterior facet except those on an edge
    whose rotation a condition holds (m_nn multiplies the slope there) and those carrying an
    EdgeMoment (m_nn free: the moment's work on the edge's rotation makes m_nn = M there, a
    natural condition)."""
    from leafshell.runtime.compat import dolfinx
    from leafshell.shell.loads import EdgeMoment

    fdim = mesh.topology.dim - 1
    mesh.topology.create_connectivity(fdim, fdim + 1)
    boundary = dolfinx.mesh.exterior_facet_indices(mesh.topology)
    kept = [facet_tags.find(c.tag) for c in conditions if held_rotation(c)]
    kept += [facet_tags.find(ld.tag) for ld in loads if isinstance(ld, EdgeMoment)]
    if kept:
        boundary = np.setdiff1d(boundary, np.concatenate(kept))
    return boundary.astype(np.int32)


def moment_dirichlet(V, mesh, facet_tags, conditions, loads=()):
    """Dirichlet conditions m_nn = 0 on the free-moment edges (on the moment sub-space V.sub(1))."""
    from leafshell.runtime.compat import dolfinx

    S = V.sub(1)
    C = S.collapse()[0]
    dofs = dolfinx.fem.locate_dofs_topological((S, C), mesh.topology.dim - 1,
                                               free_moment_facets(mesh, facet_tags, conditions, loads))
    return [dolfinx.fem.dirichletbc(dolfinx.fem.Function(C), dofs, S)]


def multipliers(V, moment_bcs, comm) -> int:
    """Global number of free moment dofs (the saddle point's extra negative directions)."""
    S, parent = V.sub(1).collapse()
    imap = S.dofmap.index_map
    total = imap.size_global * S.dofmap.index_map_bs
    owned = V.dofmap.index_map.size_local * V.dofmap.index_map_bs
    fixed = 0
    for bc in moment_bcs:
        idx, n_owned = bc.dof_indices()
        fixed += int(np.count_nonzero(np.asarray(idx[:n_owned]) < owned))
    return total - comm.allreduce(fixed, op=MPI.SUM)
