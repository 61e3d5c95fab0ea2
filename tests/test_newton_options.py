"""NewtonSolver's PETSc options: per-solver overrides take effect, the user's settings win, and
every Newton iteration factors the Hessian."""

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


def test_exact_newton_factors_the_hessian_once_per_iteration(problem):
    # the Jacobian is symmetric (an energy Hessian): every Newton iteration solves with its LDL^T
    problem.load_factor.value = 0.05
    solver = NewtonSolver(problem)
    assert solver.snes.getKSP().getType() == "preonly"
    assert solver.hessian.ksp.getPC().getType() == "cholesky"
    res = solver.solve()
    assert res.iterations > 1 and solver.hessian.factorisations == res.iterations
