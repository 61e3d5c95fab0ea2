"""A solved problem gives back what it held: its PETSc objects, its mesh and the MPI
communicators dolfinx and MUMPS hold for them.

MPICH has about 2048 communicators per process. A leak of a few per problem ends a long
process (the test suite, a sweep in one process) in an MPI abort inside some later
factorisation, far from its cause.
"""

import functools
import gc
import weakref

import numpy as np
import pytest
import ufl
from mpi4py import MPI
from petsc4py import PETSc

import leafshell  # noqa: F401  (FEniCSx import order)
from leafshell.meshing.rectangle import rectangle
from leafshell.shell import Clamped, Material, ShellProblem
from leafshell.solve import Continuation, ContinuationOptions
from leafshell.solve.newton import NewtonSolver
from leafshell.solve.stability import Hessian


def _free_communicators(limit: int = 8192) -> int:
    comms = []
    try:
        while len(comms) < limit:
            comms.append(MPI.COMM_SELF.Dup())
    except MPI.Exception:
        pass
    for c in comms:
        c.Free()
    return len(comms)


def _solve_and_check(model):
    mesh, ft = rectangle((0.0, 0.0), (1.0, 1.0), 4, 4)
    prob = ShellProblem(mesh, material=Material(0.01, 1.0, 0.3), model=model, facet_tags=ft,
                        conditions=[Clamped(t) for t in np.unique(ft.values)], abar=(1 + 1e-4) ** 2 * ufl.Identity(2))
    hessian = Hessian(prob)
    result = NewtonSolver(prob, hessian=hessian).solve()
    assert result.converged
    hessian.inertia()
    return weakref.ref(prob)


def test_a_solved_problem_is_freed_with_its_communicators():
    for model in ("koiter", "koiter-hhj", "naghdi"):
        _solve_and_check(model)  # first use: JIT modules and PETSc's own communicators stay
        gc.collect()
        before = _free_communicators()
        assert before > 100
        ref = _solve_and_check(model)
        gc.collect()
        assert ref() is None, f"{model}: the ShellProblem outlived its solve"
        assert _free_communicators() == before, model


def _continue_plate():
    mesh, ft = rectangle((0.0, 0.0), (1.0, 1.0), 4, 4)
    prob = ShellProblem(mesh, material=Material(0.01, 1.0, 0.3), model="koiter", facet_tags=ft,
                        conditions=[Clamped(t) for t in np.unique(ft.values)])
    with Continuation(prob, prob.load_factor, options=ContinuationOptions(step=0.5, progress=False)) as cont:
        assert cont.run(1.0).records[-1].stable
    return weakref.ref(prob)


@pytest.mark.mpi
def test_a_continuation_gives_its_problem_back_under_mpi():
    # on more than one rank PETSc frees an object only when it is destroyed (collectively);
    # the context manager destroys the solver's and the Hessian's and cleans the garbage of
    # the problem's communicator (without it, 24 communicators stay per run on 2 ranks)
    _continue_plate()
    gc.collect()
    PETSc.garbage_cleanup()
    before = _free_communicators()
    refs = [_continue_plate() for _ in range(3)]
    gc.collect()
    PETSc.garbage_cleanup()
    assert all(r() is None for r in refs)
    assert _free_communicators() == before


def test_singledispatchmethod_does_not_keep_its_instances():
    # the cache of Python 3.13.0/3.13.1 keeps every instance that called the method (gh-127750);
    # UFL's derivative rulesets are such instances, each holding every form it differentiated
    # (imported before leafshell turned the cache off: their descriptors were mended in place)
    import ufl.algorithms.apply_derivatives as ad

    for name in ("GenericDerivativeRuleset", "GateauxDerivativeRuleset", "DerivativeRuleDispatcher"):
        assert getattr(getattr(ad, name).__dict__["process"], "_method_cache", None) is None, name
    class Ruleset:
        @functools.singledispatchmethod
        def process(self, x):
            return x

    obj = Ruleset()
    assert obj.process(3) == 3
    ref = weakref.ref(obj)
    del obj
    gc.collect()
    assert ref() is None
