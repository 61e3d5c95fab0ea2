"""Solvers: Newton (PETSc SNES) for one state; continuation over a parameter elsewhere."""

from leafshell.solve.newton import NewtonResult, NewtonSolver, NotConverged

__all__ = ["NewtonResult", "NewtonSolver", "NotConverged"]
