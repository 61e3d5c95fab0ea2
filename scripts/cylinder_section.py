"""The paper's solid midvein cylinder across its section: how far the lamina's pull deforms it.

The paper ties the S4R lamina's edges to the C3D8R cylinder's sides y = +-R: the tie carries
forces, not moments. If the cylinder's cross-section keeps its shape under those forces, the
solid is, to first order, the rod with a rigid section and a hinge on each side (the hinged
joint of docs/reproduction.md). This script measures how far it does not: the section as a
plane-strain disc of radius R, modulus E_v, Poisson ratio nu (P2 triangles, MUMPS), pulled
outwards at its sides by the largest membrane force the lamina can carry across the tie,
N = E_l h eps0 / (1 - nu^2) (the whole shrinkage eps0 blocked: an upper bound; N acts over an
arc as long as the lamina is thick, h). It prints and writes, per point of the Fig. 6 grid
(R and E_v from leafshell.leaf.studies.paper, as the rod leaves have them):

- stretch: the change of the distance between the loaded arcs over 2R (the section's strain);
- compliance ratio: that change over the lamina's own stretch under N across its half-width,
  eps0 (W/2 - R): the share of the tie's give that the solid section adds;
- strain_ratio: the largest principal strain in the section over eps0;
- mesh_change: the stretch's relative change on cells half as long (its mesh error).

    python scripts/cylinder_section.py [--eps0 0.03] [--out docs/data/cylinder_section.csv]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import ufl
from mpi4py import MPI
from petsc4py import PETSc

from leafshell.io import write_csv
from leafshell.leaf import config as lc
from leafshell.leaf.studies.paper import paper_rod
from leafshell.meshing import disc
from leafshell.runtime.compat import assemble_matrix, dolfinx, expression, petsc_matrix, petsc_vector
from leafshell.solve.direct import mumps_ksp

POINTS = [(1e-2, 12.9), (1e-2, 30.0), (1e-2, 100.0), (1e-3, 12.9), (1e-3, 100.0)]  # (h/W, B_v/B_l)
W = 10.0  # mm, the paper's leaf width
CELLS_PER_ARC = 4  # cells along the loaded arc (length h)
ARC = 2  # facet tag of the loaded arcs
RIGID = 1e-9  # a spring E_v RIGID per unit area on u: removes the free disc's rigid motions


def _plane_strain(E, nu, u):
    """The plane-strain stress of displacement u (MPa)."""
    lam, mu = E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))
    eps = ufl.sym(ufl.grad(u))
    return 2 * mu * eps + lam * ufl.tr(eps) * ufl.Identity(2)


def _integral(mesh, integrand):
    """The global value of a scalar UFL integral (collective)."""
    return mesh.comm.allreduce(dolfinx.fem.assemble_scalar(dolfinx.fem.form(integrand)), op=MPI.SUM)


def section(R, E_v, nu, h, N, cells_per_arc=CELLS_PER_ARC, comm=MPI.COMM_SELF) -> dict:
    """The disc of radius R (mm), plane strain, pulled outwards by N (N/mm) on each side over
    the boundary facets within arcs of length h (mm) at (+-R, 0); cells of h / cells_per_arc
    or R / 8, the smaller.

    Returns:
        stretch: the change of the distance between the arcs' mean displacements over 2R
            (rigid motion removed); largest_strain: the largest principal strain at the cells'
            midpoints; centre_strain: the mean eps_xx within R / 10 of the centre; dofs.
    """
    mesh, _ = disc(R, min(h / cells_per_arc, R / 8), comm=comm)
    x = ufl.SpatialCoordinate(mesh)
    cos_half = math.cos(h / (2 * R))
    arcs = dolfinx.mesh.locate_entities_boundary(mesh, 1, lambda p: np.abs(p[0]) >= R * cos_half * (1 - 1e-9))
    arc_tags = dolfinx.mesh.meshtags(mesh, 1, arcs, np.full(len(arcs), ARC, dtype=np.int32))
    ds = ufl.Measure("ds", domain=mesh, subdomain_data=arc_tags)(ARC)
    right = ufl.conditional(ufl.gt(x[0], 0.0), 1.0, 0.0)
    length = [_integral(mesh, w * ds) for w in (right, 1.0 - right)]  # the two arcs' lengths
    # N on each side, spread over its own facets: the load is self-equilibrated in x
    traction = N * ufl.as_vector((right / length[0] - (1.0 - right) / length[1], 0.0))
    uh = _solve(mesh, E_v, nu, traction, ds)
    # the free disc's rigid motion, left by the spring RIGID, is taken out: the arcs' mean
    # u_x less the rigid translation and rotation (x u_y - y u_x over r^2, the least-squares one)
    dx = ufl.dx(domain=mesh)
    t_x = _integral(mesh, uh[0] * dx) / _integral(mesh, 1.0 * dx)
    theta = _integral(mesh, (x[0] * uh[1] - x[1] * uh[0]) * dx) / _integral(mesh, ufl.dot(x, x) * dx)
    u_x = uh[0] - t_x + theta * x[1]
    side = [_integral(mesh, w * u_x * ds) / n for w, n in zip((right, 1.0 - right), length)]
    eps = ufl.sym(ufl.grad(uh))
    largest = 0.5 * ufl.tr(eps) + ufl.sqrt(((eps[0, 0] - eps[1, 1]) / 2) ** 2 + eps[0, 1] ** 2)
    Q = dolfinx.fem.functionspace(mesh, ("DG", 0))
    e_max = dolfinx.fem.Function(Q)
    e_max.interpolate(expression(largest, Q))
    centre = ufl.conditional(ufl.lt(ufl.dot(x, x), (R / 10) ** 2), 1.0, 0.0)
    return dict(stretch=(side[0] - side[1]) / (2 * R),
                largest_strain=mesh.comm.allreduce(float(np.max(e_max.x.array)), op=MPI.MAX),
                centre_strain=_integral(mesh, centre * eps[0, 0] * dx) / _integral(mesh, centre * dx),
                dofs=uh.function_space.dofmap.index_map.size_global * 2)


def _solve(mesh, E, nu, traction, ds):
    """The P2 plane-strain displacement under ``traction`` on ``ds``, held by the spring RIGID
    (MUMPS LU)."""
    V = dolfinx.fem.functionspace(mesh, ("Lagrange", 2, (2,)))
    u, v = ufl.TrialFunction(V), ufl.TestFunction(V)
    a = dolfinx.fem.form(ufl.inner(_plane_strain(E, nu, u), ufl.sym(ufl.grad(v))) * ufl.dx
                         + RIGID * E * ufl.inner(u, v) * ufl.dx)
    L = dolfinx.fem.form(ufl.inner(traction, v) * ds)
    A = petsc_matrix(a)
    assemble_matrix(A, a)
    A.assemble()
    b = petsc_vector(L)
    dolfinx.fem.petsc.assemble_vector(b, L)
    b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
    uh = dolfinx.fem.Function(V)
    ksp = mumps_ksp(mesh.comm, "lu")
    ksp.setOperators(A)
    ksp.solve(b, uh.x.petsc_vec)
    uh.x.scatter_forward()
    for obj in (A, b, ksp):
        obj.destroy()
    return uh


def rows(eps0):
    """One row per POINTS entry (see the module docstring)."""
    out = []
    for h_over_W, B in POINTS:
        c = paper_rod(lc.LeafConfig(W=W, h=h_over_W * W), B)
        N = c.E_l * c.h * eps0 / (1 - c.nu**2)
        sec = section(c.R, c.E_v, c.nu, c.h, N)
        stretch, e_max, dofs = sec["stretch"], sec["largest_strain"], sec["dofs"]
        finer = section(c.R, c.E_v, c.nu, c.h, N, cells_per_arc=2 * CELLS_PER_ARC)["stretch"]
        lamina = eps0 * (W / 2 - c.R)
        out.append(dict(h_over_W=h_over_W, B_ratio=B, R=c.R, E_v=c.E_v, eps0=eps0, N=N, stretch=stretch,
                        compliance_ratio=stretch * 2 * c.R / lamina, strain_ratio=e_max / eps0, dofs=dofs,
                        mesh_change=abs(finer - stretch) / abs(stretch)))
        print(f"h/W {h_over_W:g} B_v/B_l {B:g}: R {c.R:.4g} mm, N {N:.3g} N/mm, section stretch {stretch:.3g}, "
              f"its give / the lamina's {out[-1]['compliance_ratio']:.2g}, largest strain / eps0 "
              f"{out[-1]['strain_ratio']:.2g} ({dofs} dofs; the stretch changes by {out[-1]['mesh_change']:.1%} "
              "on cells half as long)", flush=True)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--eps0", type=float, default=0.03, help="the shrinkage whose force is bounded (default 0.03)")
    ap.add_argument("--out", type=Path, default=Path("docs/data/cylinder_section.csv"))
    args = ap.parse_args(argv)
    table = rows(args.eps0)
    write_csv(table, args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
