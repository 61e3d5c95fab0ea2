"""NewtonSolver's PETSc options: per-solver overrides take effect, the user's settings win."""

import numpy as np
import pytest
from petsc4py import PETSc

from leafshell.solve.newton import NewtonSolver
from leafshell.verify import cantilever


def _factor_type(solver):
    return solver.snes.getKSP().getPC().getType()


@pytest.fixture
def problem():
    return cantilever.problem("naghdi", 4, 1)


def test_an_override_takes_effect_after_a_default_solver(problem):
    first = NewtonSolver(problem)
    second = NewtonSolver(problem, options={"pc_type": "cholesky"})
    third = NewtonSolver(problem)
    assert (_factor_type(first), _factor_type(second), _factor_type(third)) == ("lu", "cholesky", "lu")
    # the Jacobian is symmetric (an energy Hessian): LDL^T and LU take the same Newton path
    problem.load_factor.value = 0.05
    lu = first.solve()
    q_lu = problem.q.x.array.copy()
    problem.q.x.array[:] = 0.0
    ldlt = second.solve()
    assert ldlt.iterations == lu.iterations
    assert np.abs(problem.q.x.array - q_lu).max() <= 1e-9 * np.abs(q_lu).max()


def test_the_users_option_wins_over_overrides(problem):
    db = PETSc.Options()
    db["leafshell_pc_type"] = "cholesky"
    try:
        assert _factor_type(NewtonSolver(problem, options={"pc_type": "lu"})) == "cholesky"
        assert _factor_type(NewtonSolver(problem)) == "cholesky"
    finally:
        db.delValue("leafshell_pc_type")
    assert _factor_type(NewtonSolver(problem)) == "lu"
