"""Residual norms used by the verification cases."""

from __future__ import annotations


def residual_norm(problem):
    """Euclidean norm of the residual at the current state (collective)."""
    b = problem.assemble_residual()
    n = b.norm()
    b.destroy()
    return n
