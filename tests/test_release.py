"""The paper's path (release_eps0): the flat branch held past its instabilities, then let go by
a tiny perturbation and the pseudo-transient flow of leafshell.solve.release.

The coarse leaf (penalty koiter, 6783 unknowns) first loses stability at eps0_c = 0.0274; at
eps0 = 0.05 its flat state has two negative directions in the mass metric (H v = lambda M v),
lambda_1 = -1.71e-3 and lambda_2 = -7.7e-4, and the first critical mode (the null vector at
eps0_c) lies mostly along v_2 (|cos| 0.74, against 0.41 along v_1). The flow from a noise of
1e-3 h leaves the flat state along v_1, the steepest descent, not along the first critical mode.
"""

import numpy as np
import pytest

from leafshell.io.run_files import read_path
from leafshell.leaf import config as lc
from leafshell.leaf.run import run_leaf
from leafshell.leaf.scenario import build_leaf
from leafshell.leaf.studies.paper import coarse_leaf
from leafshell.solve.newton import NewtonSolver
from leafshell.solve.release import flow, mass_metric, perturbation
from leafshell.solve.saddle import mask_matrix

RELEASE = 0.05
BENDING = "penalty"  # no moment multipliers: the pencil (H, M) is definite in M


def mass_modes(hessian, metric, n):
    """The n generalised eigenpairs (H v = lambda M v, M = diag(metric)) nearest zero, sorted,
    vectors normalised to v . M v = 1 (SLEPc shift-invert at 0)."""
    from slepc4py import SLEPc

    A = hessian.assemble()
    B = mask_matrix(A, metric)
    eps = SLEPc.EPS().create(A.getComm())
    eps.setOperators(A, B)
    eps.setProblemType(SLEPc.EPS.ProblemType.GHEP)
    eps.setDimensions(n, 2 * n + 8)
    eps.setWhichEigenpairs(SLEPc.EPS.Which.TARGET_MAGNITUDE)
    eps.setTarget(0.0)
    st = eps.getST()
    st.setType(SLEPc.ST.Type.SINVERT)
    st.getKSP().setType("preonly")
    st.getKSP().getPC().setType("cholesky")
    st.getKSP().getPC().setFactorSolverType("mumps")
    eps.setTolerances(1e-10, 300)
    eps.solve()
    v = A.createVecRight()
    modes = []
    for i in range(eps.getConverged()):
        value = eps.getEigenpair(i, v).real
        modes.append((value, v.array / np.sqrt(np.sum(v.array**2 * metric.array))))
    for obj in (eps, B, v):
        obj.destroy()
    return sorted(modes, key=lambda m: m[0])[:n]


def cosine(a, b, metric):
    """cos of the angle between dof arrays a and b in the metric M."""
    m = metric.array
    n = len(m)
    a, b = a[:n], b[:n]
    return float(np.sum(a * b * m) / np.sqrt(np.sum(a * a * m) * np.sum(b * b * m)))


def test_release_leaves_along_the_most_negative_mode():
    leaf = build_leaf(coarse_leaf(bending=BENDING))
    prob = leaf.problem
    solver = NewtonSolver(prob)
    hessian = solver.hessian
    lo, hi = 0.02, 0.03  # the flat state's first critical strain, by the inertia (plain Newton stays flat)
    while hi - lo > 1e-3 * hi:
        mid = leaf.eps0.value = 0.5 * (lo + hi)
        solver.solve()
        lo, hi = (mid, hi) if hessian.inertia().negative == 0 else (lo, mid)
    assert 0.025 < lo < hi < 0.03
    leaf.eps0.value = hi
    solver.solve()
    metric = mass_metric(prob, hessian)
    critical_value, critical = mass_modes(hessian, metric, 3)[0]
    assert critical_value < 0 and hessian.inertia().negative == 1

    leaf.eps0.value = RELEASE
    solver.solve()
    flat, flat_energy = prob.q.x.array.copy(), prob.energy()
    assert hessian.inertia().negative == 2
    (l1, v1), (l2, v2), (l3, _) = mass_modes(hessian, metric, 3)
    assert l1 < 2 * l2 < 0 < l3  # lambda_1 = -1.71e-3, lambda_2 = -7.7e-4
    # the first critical mode is not the steepest direction: it lies mostly along v_2
    assert abs(cosine(critical, v1, metric)) < 0.5 < abs(cosine(critical, v2, metric))

    h = leaf.config.h
    escape = []

    def watch(steps, energy, gradient_norm, shift, accepted):
        d = prob.q.x.array - flat
        if accepted and not escape and np.abs(d).max() > 0.1 * h:  # grown 100-fold, still linear
            escape.append(d.copy())

    prob.q.x.array[:] += perturbation(prob, 1e-3 * h)
    prob.q.x.scatter_forward()
    result = flow(prob, hessian, metric, max_update=0.025 * leaf.config.W, report=watch)
    assert result.converged and escape
    assert cosine(escape[0], v1, metric) ** 2 > 0.99  # measured 1.000
    assert abs(cosine(escape[0], critical, metric)) < 0.5  # measured 0.41
    assert solver.solve(divergence_test=False).converged
    assert hessian.inertia().stable and prob.energy() < flat_energy
    for obj in (metric, solver, hessian):
        obj.destroy()


def test_leaf_run_holds_the_flat_branch_then_releases(tmp_path):
    out = tmp_path / "released"
    summary = run_leaf(coarse_leaf(bending=BENDING, eps0_max=RELEASE, release_eps0=RELEASE), out, progress=False)
    path = read_path(out)
    kinds, eps0 = list(path["kind"]), np.asarray(path["parameter"])
    assert kinds[-1] == "release" and eps0[-1] == RELEASE and kinds.count("release") == 1
    assert not {"bisect", "switch"} & set(kinds) and summary["critical"] == []
    held = range(len(kinds) - 1)
    assert all(path["mode"][i] == "flat" for i in held)  # no state left the flat branch before the release
    unstable = [i for i in held if path["negative"][i] > 0]
    assert unstable and all(not path["stable"][i] and "UNSTABLE: held" in path["note"][i] for i in unstable)
    assert eps0[len(kinds) - 2] == RELEASE  # the held state at release_eps0 is reported too
    assert summary["stable"] and summary["converged"] and summary["energy"] < path["energy"][-2]


def test_a_release_out_of_budget_fails_and_names_the_option(tmp_path):
    """A flow that spends descent_max_it without coming to rest is no state: the run fails and
    says which option to raise."""
    from leafshell.solve import ContinuationError

    config = coarse_leaf(bending=BENDING, eps0_max=RELEASE, release_eps0=RELEASE, descent_max_it=3)
    with pytest.raises(ContinuationError, match="descent_max_it = 3: raise it"):
        run_leaf(config, tmp_path / "out", progress=False)


@pytest.mark.parametrize("changes, message", [
    ({"release_eps0": 0.2}, "must lie in (eps0_start = 0.0, eps0_max = 0.1]"),
    ({"release_eps0": 0.02, "eps0_start": 0.03}, "must lie in (eps0_start = 0.03"),
    ({"release_eps0": -0.01}, "must be in [0, 1)"),
    ({"release_eps0": 0.05, "continuation": "arclength"}, "use continuation = natural"),
    ({"release_eps0": 0.05, "seed": "C", "seed_amplitude": 0.1, "eps0_start": 0.01}, "no seed"),
])
def test_bad_release_values_are_refused(changes, message):
    with pytest.raises(ValueError) as info:
        lc.from_dict(changes)
    assert str(info.value).startswith("config: release_eps0: ") and message in str(info.value)


@pytest.mark.slow
def test_killed_before_the_release_restarts_it(tmp_path):
    """A kill after the checkpoint that holds the pending release (the last one written
    before the flow ends: a kill during the flow resumes from it too) resumes on two ranks
    to the serial uninterrupted run."""
    from test_restart import assert_same_run, leafshell_run

    from leafshell.leaf.option_table import BY_NAME, format_value

    c = coarse_leaf(bending=BENDING, eps0_max=RELEASE, release_eps0=RELEASE).as_dict()
    sets = [f"{k}={format_value(v)}" for k, v in c.items() if v != BY_NAME[k].default]
    args = [a for s in sets for a in ("--set", s)] + ["--quiet"]
    ref = tmp_path / "reference"
    assert leafshell_run(ref, args=args).returncode == 0
    held = read_path(ref)["n_rows"] - 2  # the held state at release_eps0, its checkpoint the release's
    out = tmp_path / "killed"
    res = leafshell_run(out, kill_at=f"checkpoint:{held}", args=args, ranks=2)
    assert res.returncode in (9, 137, -9), res.stderr
    assert not (out / "summary.json").exists() and read_path(out)["n_rows"] == held + 1
    res = leafshell_run(out, "--restart", args=args, ranks=2)
    assert res.returncode == 0, res.stderr
    assert_same_run(out, ref)
