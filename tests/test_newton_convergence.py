"""NewtonSolver's convergence test: PETSc's default criteria, plus an update at round-off."""

import numpy as np
import pytest

from leafshell.solve import newton
from leafshell.solve.newton import NewtonSolver
from leafshell.verify import cantilever, semicylinder


@pytest.mark.parametrize("load, options, reason", [
    (0.05, {}, "CONVERGED_FNORM_RELATIVE"),
    (0.3, {"snes_divergence_tolerance": 100.0}, "DIVERGED_DTOL"),  # too far in one step
    (0.3, {"snes_max_it": 5}, "DIVERGED_MAX_IT"),
])
def test_the_default_criteria_take_petscs_own_path(load, options, reason):
    # the same solve under PETSc's built-in test and under ours: same reason, iterations, state
    # (exact Newton, a factorisation per iteration)
    prob = cantilever.problem("naghdi", 8, 1)
    prob.load_factor.value = load
    results, states = [], []
    for builtin in (True, False):
        prob.q.x.array[:] = 0.0
        solver = NewtonSolver(prob, options=options)
        if builtin:
            solver.snes.setConvergenceTest("default")
        results.append(solver.solve(check=False))
        states.append(prob.q.x.array.copy())
    assert results[0].reason_name == results[1].reason_name == reason
    assert results[0].iterations == results[1].iterations > 0
    assert np.abs(states[0] - states[1]).max() <= 1e-12 * np.abs(states[0]).max()


@pytest.mark.mpi
@pytest.mark.parametrize("roundoff_step", [newton.ROUNDOFF_STEP, 0.0])
def test_an_unloaded_stiff_shell_is_converged_at_rest(monkeypatch, roundoff_step):
    # the undeformed semi-cylinder (E = 2.07e7) without load: its residual is round-off; with
    # no absolute tolerance to stop at, only the round-off step ends the solve
    monkeypatch.setattr(newton, "ROUNDOFF_STEP", roundoff_step)
    prob = semicylinder.problem("koiter", 10)
    solver = NewtonSolver(prob, options={"snes_atol": 0.0, "snes_max_it": 6})
    res = solver.solve(check=False)
    assert res.residual > 0.0
    if roundoff_step:
        assert (res.converged, res.reason_name, res.iterations) == (True, "CONVERGED_SNORM_RELATIVE", 1)
        assert np.abs(prob.q.x.array).max() <= 1e-12 * semicylinder.L
    else:
        assert (res.converged, res.reason_name) == (False, "DIVERGED_MAX_IT")


def _stall_point(history, stall):
    """The first iteration at which ``stall`` iterations in a row brought no new smallest residual."""
    for k in range(1, len(history)):
        if k - int(np.argmin(history[: k + 1])) >= stall:
            return k
    return None


@pytest.mark.parametrize("load, stall, fires", [(0.3, 3, True), (0.3, 5, True), (0.05, 1, True), (0.05, 5, False)])
def test_the_stall_test_ends_a_solve_where_its_residual_stops_falling(load, stall, fires):
    # the same solve without the test gives the residual history; with it the solve must end
    # exactly where the rule says (DIVERGED_STALLED), or run as before where the rule never
    # fires (at load 0.05 the residual rises for two iterations, then falls to convergence)
    def solve(**kwargs):
        prob = cantilever.problem("naghdi", 8, 1)
        prob.load_factor.value = load
        solver = NewtonSolver(prob, options={"snes_max_it": 30}, **kwargs)
        solver.snes.setConvergenceHistory()
        res = solver.solve(check=False)
        return res, np.array(solver.snes.getConvergenceHistory()[0])

    free, history = solve()
    stalled, _ = solve(stall=stall)
    k = _stall_point(history, stall)
    assert (k is not None) == fires, history
    if k is None:
        assert (stalled.reason_name, stalled.iterations) == (free.reason_name, free.iterations)
        assert stalled.converged
    else:
        assert (stalled.converged, stalled.reason_name, stalled.iterations) == (False, "DIVERGED_STALLED", k)
    with pytest.raises(ValueError, match="stall must be"):
        NewtonSolver(cantilever.problem("naghdi", 8, 1), stall=0)
