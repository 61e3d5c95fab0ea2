"""Solvers: Newton for one state, continuation of a path over a parameter with stability checks."""

from leafshell.solve.continuation import Continuation, ContinuationError, ContinuationOptions, Path
from leafshell.solve.newton import NewtonResult, NewtonSolver, NotConverged

__all__ = ["Continuation", "ContinuationError", "ContinuationOptions", "NewtonResult", "NewtonSolver", "NotConverged",
           "Path"]
