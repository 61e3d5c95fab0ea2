"""NewtonSolver's PETSc options: per-solver overrides take effect, the user's settings win, and
the Krylov-with-a-lagged-factor path agrees with exact Newton."""

import numpy as np
import pytest
from petsc4py import PETSc

from leafshell.solve.newton import NewtonSolver
from leafshell.verify import cantilever


def _max_it(solver):
    return solver.snes.getTolerances()[3]


@pytest.fixture
def problem():
    return cantilever.problem("naghdi", 4, 1)


def test_an_override_takes_effect_after_a_default_solver(problem):
    first = NewtonSolver(problem)
    second = NewtonSolver(problem, options={"snes_max_it": 7})
    third = NewtonSolver(problem)
    assert (_max_it(first), _max_it(second), _max_it(third)) == (40, 7, 40)


def test_the_users_option_wins_over_overrides(problem):
    db = PETSc.Options()
    db["leafshell_snes_max_it"] = 3
    try:
        assert _max_it(NewtonSolver(problem, options={"snes_max_it": 7})) == 3
        assert _max_it(NewtonSolver(problem)) == 3
    finally:
        db.delValue("leafshell_snes_max_it")
    assert _max_it(NewtonSolver(problem)) == 40


def test_lagged_factor_and_exact_newton_reach_the_same_state(problem):
    # the Jacobian is symmetric (an energy Hessian): both paths solve with its LDL^T
    problem.load_factor.value = 0.05
    exact = NewtonSolver(problem)  # the default
    assert exact.snes.getKSP().getType() == "preonly"
    assert exact.hessian.ksp.getPC().getType() == "cholesky"
    res = exact.solve()
    assert exact.hessian.factorisations == res.iterations  # one LDL^T per Newton iteration
    q_exact = problem.q.x.array.copy()
    problem.q.x.array[:] = 0.0
    lagged = NewtonSolver(problem, reuse=True)
    assert lagged.snes.getKSP().getType() == "gmres"
    lagged.solve()
    assert lagged.hessian.factorisations < exact.hessian.factorisations
    assert np.abs(problem.q.x.array - q_exact).max() <= 1e-8 * np.abs(q_exact).max()
