"""Pseudo-arclength continuation through the snap-through of a hinged cylindrical roof."""

import numpy as np
import pytest

from leafshell.solve.continuation import Continuation, ContinuationError, ContinuationOptions, max_deflection
from leafshell.solve.newton import NewtonSolver
from leafshell.verify import roof

STOP = 3.0
OPTS = dict(step=0.1, max_step=0.5, min_step=1e-5, target_its=5, switch=False, progress=False)


def follow(method, checkpoint_dir=None, restart=False, max_steps=1000, **options):
    prob = roof.problem()
    opts = ContinuationOptions(method=method, checkpoint_dir=checkpoint_dir, max_steps=max_steps, **OPTS, **options)
    cont = Continuation(prob, prob.load_factor, options=opts, name="load")
    return prob, cont.run(STOP, restart=restart)


@pytest.fixture(scope="module")
def arclength_path():
    return follow("arclength")


def test_passes_the_limit_points(arclength_path):
    prob, path = arclength_path
    lam = np.array([r.parameter for r in path.records])
    kinds = [c["kind"] for c in path.critical]
    assert kinds[0] == "limit (maximum)" and "limit (minimum)" in kinds
    i_max = int(np.argmax(lam[: len(lam) // 2 + 5]))
    assert lam[i_max + 1] < lam[i_max]  # the load falls after the maximum ...
    assert lam[-1] == pytest.approx(STOP, rel=1e-12)  # ... and the path still reaches the end
    lim = path.critical[0]["parameter"]
    # the estimated limit load is at or just above the largest load on the path near it (0.5 %)
    assert lam[i_max] <= lim * (1 + 1e-9) and lim <= lam[i_max] * 1.005
    # deflection grows monotonically along the path (snap-through in w, not in the load)
    w = np.array([r.max_deflection for r in path.records])
    assert np.all(np.diff(w) > 0)


def test_limit_load_is_where_the_load_controlled_branch_ends(arclength_path):
    """The located load maximum against an independent estimate on the same mesh: the largest
    load at which Newton in the load alone, from the branch below, still finds an equilibrium
    on that branch (bisected to 1e-7: past the maximum Newton fails or jumps onto the far
    branch, with more than 1.5 times the deflection). Measured: [2.2451319, 2.2451321]
    around the located 2.2451320 (2245 N)."""
    _, path = arclength_path
    lim = next(c for c in path.critical if c["kind"] == "limit (maximum)")
    assert lim["located"]
    prob = roof.problem()
    solver = NewtonSolver(prob)
    for load in (0.5, 1.0, 1.5, 2.0, 2.2):  # up the pre-snap branch
        prob.load_factor.value = load
        solver.solve()
    lo, hi = 2.2, 2.3
    q_lo, w_lo = prob.q.x.array.copy(), max_deflection(prob)
    while hi - lo > 1e-7 * hi:
        mid = 0.5 * (lo + hi)
        prob.q.x.array[:] = q_lo
        prob.load_factor.value = mid
        on_branch = solver.solve(check=False).converged and max_deflection(prob) < 1.5 * w_lo
        if on_branch:
            lo, q_lo, w_lo = mid, prob.q.x.array.copy(), max_deflection(prob)
        else:
            hi = mid
    assert lo * (1 - 1e-6) <= lim["parameter"] <= hi * (1 + 1e-6), (lo, lim["parameter"], hi)


def test_stability_along_the_snap_through(arclength_path):
    prob, path = arclength_path
    lam = [r.parameter for r in path.records]
    lim_max = next(c for c in path.critical if c["kind"] == "limit (maximum)")
    lim_min = next(c for c in path.critical if c["kind"] == "limit (minimum)")
    i_max = next(i for i, r in enumerate(path.records) if "limit (maximum)" in r.note)
    i_min = next(i for i, r in enumerate(path.records) if "limit (minimum)" in r.note)
    assert i_max < i_min
    for i, r in enumerate(path.records):
        if i < i_max or i >= i_min:  # rising branches: stable
            assert r.negative == 0 and r.stable, (i, lam[i], r.negative)
        else:  # between the limit points: unstable, never reported stable
            assert r.negative >= 1 and not r.stable, (i, lam[i], r.negative)
    assert lim_min["parameter"] < lim_max["parameter"]


def test_load_control_jumps_and_ends_in_the_same_state(arclength_path):
    prob_a, path_a = arclength_path
    prob_n, path_n = follow("natural")
    # Newton in the load alone jumps over the unstable part: no state with a negative direction
    assert all(r.negative == 0 for r in path_n.records)
    w = np.array([r.max_deflection for r in path_n.records])
    assert np.max(w[1:] / np.maximum(w[:-1], 1e-30)) > 2.0
    # both end at the same equilibrium on the post-snap branch
    assert path_n.records[-1].energy == pytest.approx(path_a.records[-1].energy, rel=1e-8)
    assert np.allclose(prob_n.q.x.array, prob_a.q.x.array, atol=1e-7 * np.max(np.abs(prob_a.q.x.array)))


def test_interrupted_arclength_run_resumes_on_the_same_path(arclength_path, tmp_path):
    prob_a, path_a = arclength_path
    with pytest.raises(ContinuationError):
        follow("arclength", checkpoint_dir=str(tmp_path), max_steps=15)  # stops past the maximum
    prob_r, path_r = follow("arclength", checkpoint_dir=str(tmp_path), restart=True)
    assert len(path_r.records) == len(path_a.records)
    lam_a = [r.parameter for r in path_a.records]
    lam_r = [r.parameter for r in path_r.records]
    assert np.allclose(lam_r, lam_a, rtol=1e-8)
    assert path_r.records[-1].energy == pytest.approx(path_a.records[-1].energy, rel=1e-8)


@pytest.mark.parametrize("method", ["natural", "arclength"])
def test_stations_are_landed_on_exactly(method):
    stations = (0.55, 1.7, 2.95)
    prob = roof.problem()
    opts = ContinuationOptions(method=method, stations=stations, **OPTS)
    path = Continuation(prob, prob.load_factor, options=opts, name="load").run(STOP)
    loads = [r.parameter for r in path.records]
    for s in stations:
        assert min(abs(v - s) for v in loads) <= 1e-12 * s, (s, loads)
    assert loads[-1] == pytest.approx(STOP, rel=1e-12)


@pytest.mark.parametrize("descent_method", ["shifted", "curvature", "flow"])
def test_natural_path_passes_the_snap_by_energy_descent(arclength_path, descent_method):
    # Newton at the first load beyond the maximum (2.7) jumps onto the far branch in 8
    # iterations; the steps before need at most 5 (a cap of 4 fails at 2.2). With a cap of 6
    # Newton fails only at the jump, and the energy descent must carry the path across
    prob, path = follow("natural", newton_max_it=6, descent_method=descent_method)
    assert path.records[-1].parameter == pytest.approx(STOP, rel=1e-12)
    descended = [r for r in path.records if "energy descent" in r.note]
    assert [r.parameter for r in descended] == pytest.approx([2.7]), [r.note for r in path.records]
    # the state descent finds is a stable equilibrium on the far branch, the arclength path's at the end
    assert all(r.negative == 0 and r.stable for r in descended)
    assert path.records[-1].energy == pytest.approx(arclength_path[1].records[-1].energy, rel=1e-8)


def test_arclength_corrector_converges_at_the_residual_round_off(arclength_path):
    # With the residual tolerances at 0 only the update's size can end a corrector, as in
    # Newton (|dq| <= stol |q|): a corrector that also demanded |R| <= rtol |R_0| never
    # converged where the residual's round-off exceeds that (the default leaf near its fold:
    # |R| stalls at 1e-9, rtol |R_0| = 1e-10), and the path ended at its minimum step
    _, path_a = arclength_path
    prob = roof.problem()
    opts = ContinuationOptions(method="arclength", **OPTS)
    cont = Continuation(prob, prob.load_factor, options=opts, name="load",
                        newton_options={"snes_rtol": 0.0, "snes_atol": 0.0})
    path = cont.run(STOP)
    assert path.records[-1].parameter == pytest.approx(STOP, rel=1e-12)
    assert [c["kind"] for c in path.critical] == [c["kind"] for c in path_a.critical]
    assert path.records[-1].energy == pytest.approx(path_a.records[-1].energy, rel=1e-8)


@pytest.mark.mpi
def test_the_curvature_descent_leaves_an_unstable_equilibrium_for_a_stable_one():
    """From an equilibrium between the roof's limit points (|g| at round-off, one negative
    direction) the curvilinear descent along that direction ends, after Newton, in a stable
    state of lower energy at the same load (the shifted descent, with no direction to follow,
    stays at the saddle: 200 iterations, the energy the same to 1e-13)."""
    from leafshell.solve.descent import minimize

    prob = roof.problem()
    opts = ContinuationOptions(method="arclength", max_steps=15, **OPTS)
    cont = Continuation(prob, prob.load_factor, options=opts, name="load")
    with pytest.raises(ContinuationError):
        cont.run(STOP)  # stops past the maximum, on the unstable branch
    hessian = cont.hessian
    assert hessian.inertia().negative >= 1
    energy = prob.energy()
    res = minimize(prob, hessian, max_it=200, negative_curvature=True)
    assert res.converged and res.iterations < 50
    assert res.energy < 1.5 * energy  # -5064.5 against -3165.2 (both negative: work of the load)
    NewtonSolver(prob, hessian=hessian).solve()
    assert hessian.inertia().negative == 0
    assert prob.energy() < energy
    cont.destroy()
