"""Residual vectors and norms used by the verification cases."""

from __future__ import annotations



def assemble_residual(problem):
    """Residual vector at the current state (see ShellProblem.assemble_residual)."""
    return problem.assemble_residual()


def residual_norm(problem):
    b = assemble_residual(problem)
    n = b.norm()
    b.destroy()
    return n
