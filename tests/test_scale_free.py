"""Numerics relative to the problem's own scale: the same answers at E = 1 and E = 1e6 and in
any length unit, and the guards that keep a wrong state from being reported."""

import numpy as np
import pytest

from leafshell.meshing.rectangle import BOTTOM, LEFT, RIGHT, TOP, rectangle
from leafshell.shell import Clamped, Material, Pressure, ShellProblem
from leafshell.solve import branch_switch
from leafshell.solve.continuation import Continuation, ContinuationOptions, DiscretisationError
from leafshell.solve.newton import NewtonSolver
from leafshell.solve.stability import Hessian


def plate(E, size=1.0, pressure_over_E=1.5e-6, penalty=None, n=6):
    """A clamped koiter plate size x size, h = size / 100, under a pressure proportional to E
    (so the deflection / size depends on nothing else)."""
    mesh, ft = rectangle((0.0, 0.0), (size, size), n, n)
    options = {} if penalty is None else {"penalty": penalty}
    return ShellProblem(mesh, material=Material(0.01 * size, E, 0.3), model="koiter", model_options=options,
                        facet_tags=ft, conditions=[Clamped(t) for t in (LEFT, RIGHT, BOTTOM, TOP)],
                        loads=[Pressure(pressure_over_E * E)])


def test_hessian_of_a_shell_whose_stiffness_is_below_one():
    # E = 1, h = 0.01: every diagonal entry is below 1 (the Dirichlet diagonal once recursed)
    prob = plate(1.0)
    h = Hessian(prob)
    inertia = h.inertia()
    assert (inertia.negative, inertia.zero) == (0, 0)
    assert 0 < h.diag < 1.0


def _deflection(prob):
    prob.load_factor.value = 1.0
    res = NewtonSolver(prob).solve()
    return res, np.abs(prob.q.x.array).max()


def test_newton_gives_the_same_deflection_at_e_1_and_e_1e6():
    # an absolute residual tolerance of 1e-10 stopped the E = 1 solve after one iteration
    res_1, w_1 = _deflection(plate(1.0))
    res_6, w_6 = _deflection(plate(1e6))
    assert res_1.iterations == res_6.iterations > 2  # nonlinear: w ~ h
    assert w_1 > 0.5 * 0.01
    assert w_1 == pytest.approx(w_6, rel=1e-9)


def test_newton_gives_the_same_shape_in_mm_and_in_m():
    res_mm, w_mm = _deflection(plate(30.0, size=1000.0))
    res_m, w_m = _deflection(plate(30.0, size=1.0))
    assert res_mm.iterations == res_m.iterations
    assert w_mm / 1000.0 == pytest.approx(w_m, rel=1e-9)


def test_a_stress_free_start_with_negative_directions_is_an_error():
    # a far too small interior penalty: the unloaded plate is not coercive
    prob = plate(1.0, penalty=0.01, n=8)
    assert Hessian(prob).inertia().negative > 0
    cont = Continuation(prob, prob.load_factor, options=ContinuationOptions(progress=False))
    with pytest.raises(DiscretisationError, match="not coercive"):
        cont.run(1.0)


def test_negative_elastic_energy_and_non_finite_states_are_never_recorded():
    prob = plate(1.0, penalty=0.01, n=8)
    cont = Continuation(prob, prob.load_factor, options=ContinuationOptions(progress=False))
    cont.start = 0.0
    value, mode = Hessian(prob).lowest_modes(1)[0]
    assert value < 0
    prob.q.x.array[:] = 1e-4 * mode  # down the non-coercive direction (h / 100: bending only)
    prob.q.x.scatter_forward()
    assert prob.elastic_energy() < -cont.energy_tol
    with pytest.raises(DiscretisationError, match="negative elastic energy"):
        cont.record("step", 1, None)
    prob.q.x.array[:] = np.nan
    with pytest.raises(DiscretisationError, match="non-finite"):
        cont.record("step", 1, None)


def test_a_non_finite_energy_along_a_mode_is_never_the_best_amplitude(monkeypatch):
    monkeypatch.setattr(branch_switch, "energy_along", lambda p, q, v, amps, relax=None: np.array([1.0, np.nan, 0.5, -np.inf]))
    a, e = branch_switch.best_amplitude(None, None, None, 1.0, 8.0)
    assert (a, e) == (4.0, 0.5)
