"""Solvers: Newton for one state, continuation of a path over a parameter with a stability check at every state.

:class:`NewtonSolver` solves one state (check ``NewtonResult.converged``; :class:`NotConverged`
is raised where asked); :class:`Continuation` follows a parameter (a dolfinx Constant) and
returns a :class:`Path` of :class:`StepRecord` with each state's stability, telling its
observers (:class:`ContinuationObserver`) of every state, checkpoint and decision; :class:`Hessian`
assembles and factors (MUMPS LDL^T) the energy's Hessian and gives its inertia;
:func:`load_loop` is a plain load stepping without stability checks; :mod:`release` lets an
unstable state go along its fastest-growing direction (a pseudo-transient flow).
"""

from leafshell.solve import checkpoint, release
from leafshell.solve.continuation import Continuation, ContinuationError, ContinuationOptions, Path
from leafshell.solve.factor_clock import FactorClock
from leafshell.solve.load_loop import load_loop
from leafshell.solve.newton import NewtonResult, NewtonSolver, NotConverged
from leafshell.solve.observer import ContinuationObserver
from leafshell.solve.path import StepRecord
from leafshell.solve.factorisation import Inertia, setup_factor
from leafshell.solve.stability import Hessian

__all__ = ["Continuation", "ContinuationError", "ContinuationOptions", "ContinuationObserver", "Path", "StepRecord",
           "NewtonResult", "NewtonSolver", "NotConverged", "Hessian", "Inertia", "setup_factor", "FactorClock",
           "load_loop", "checkpoint", "release"]
