"""Residual vectors and norms used by the verification cases."""

from __future__ import annotations

from petsc4py import PETSc

from leafshell.compat import dolfinx, petsc_vector


def assemble_residual(problem):
    """Residual vector at the current state (point forces included, no Dirichlet rows)."""
    b = petsc_vector(problem.residual_form)
    with b.localForm() as bl:
        bl.set(0.0)
    dolfinx.fem.petsc.assemble_vector(b, problem.residual_form)
    b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
    problem.add_point_forces(b)
    return b


def residual_norm(problem):
    b = assemble_residual(problem)
    n = b.norm()
    b.destroy()
    return n
