"""The quick verification suite (``leafshell verify --quick``), case by case."""

import numpy as np
import pytest

import leafshell  # noqa: F401  (FEniCSx import order)
from leafshell.shell.probe import evaluate, interpolate_vector
from leafshell.solve.load_loop import load_loop
from leafshell.verify import CASE_NAMES, cantilever, consistency, convergence, patch, scordelis_lo, semicylinder, stretched


def assert_all_passed(results):
    assert results, "no results"
    for r in results:
        assert r.passed, f"{r.case} [{r.model}]: value {r.value:.6g}, reference {r.reference:.6g}, " \
                         f"rel_error {r.rel_error:.3e} > {r.tolerance:g} ({r.note})"


@pytest.mark.mpi
@pytest.mark.parametrize("model", ["naghdi", "koiter", "fvk"])
def test_patch(model):
    assert_all_passed(patch.run(model))


@pytest.mark.mpi
@pytest.mark.parametrize("model", ["naghdi", "koiter", "fvk", "koiter-hhj"])
def test_consistency(model):
    assert_all_passed(consistency.run(model))


@pytest.mark.parametrize("model", ["naghdi", "koiter", "koiter-hhj"])
def test_cantilever_rolls_into_circle(model):
    results = cantilever.run(model)
    assert [r.case for r in results][-1].endswith("M/Mmax=1")
    assert_all_passed(results)


@pytest.mark.parametrize("model", ["naghdi", "koiter-hhj"])
def test_cantilever_error_floor_is_the_shells_stretch(model):
    # the exact arc is an inextensible rod's; the shell's centre line shortens as it bends, so
    # M_max turns the end a little past 2 pi and the tip lands (t^2/6)(2 pi/L)^2 L from the
    # clamp (docs/performance.md); halving t at the same E t^3 cuts that by four. 10 %: the
    # leading-order term, the mesh's own error beside it (measured 4.51e-4 and 1.08e-4
    # against 4.57e-4 and 1.14e-4; koiter-hhj 4.52e-4 at t, its moment on the loaded edge free:
    # m_nn = M is the natural condition there)
    for t in (cantilever.T, cantilever.T / 2):
        (err,), _ = cantilever.tip_errors(model, 96, 2, (1.0,), thickness=t)
        assert err == pytest.approx(t**2 / 6 * (2 * np.pi / cantilever.L) ** 2, rel=0.1), t


@pytest.mark.parametrize("model", ["naghdi", "koiter-hhj"])
def test_semicylinder(model):
    # 1.71505 within 0.5 % on 20x20 (naghdi -0.36 %, koiter-hhj +0.20 %: 9923 unknowns against
    # naghdi's 10805), the curve within 2 %, no negative or zero direction at rest
    results = semicylinder.run(model)
    assert results[0].case.endswith("negative or zero directions at rest")
    assert_all_passed(results)


@pytest.mark.parametrize("model", ["naghdi", "koiter", "koiter-hhj"])
def test_scordelis_lo_roof(model):
    # 0.3024 within 2 % on the 16x16 quarter (measured -0.28 % naghdi, -1.07 % koiter, -0.61 %
    # koiter-hhj), and
    # no negative direction at rest on this strongly uneven parameterisation (0.70 x 25)
    results = scordelis_lo.run(model)
    assert [r.case for r in results] == ["Scordelis-Lo: negative or zero directions at rest",
                                        "Scordelis-Lo w(free edge midpoint)"]
    assert_all_passed(results)


def test_navier_series_matches_the_textbook_coefficient():
    # Timoshenko & Woinowsky-Krieger, table 8: w = 0.00406 q a^4 / D at the centre (nu = 0.3)
    D = stretched.E_PLATE * stretched.T_PLATE**3 / (12 * (1 - stretched.NU_PLATE**2))
    assert stretched.navier_centre() * D / stretched.Q_PLATE == pytest.approx(0.00406, abs=5e-6)


def test_naghdi_plate_is_the_same_on_stretched_and_compressed_domains():
    # naghdi's PSRI share h^2 / h_cell^2 with h_cell measured on the surface: the same cells
    # mapped affinely give the same plate (with the parameter-domain diameter: +1.3 % at 4x,
    # +1.5 % at 8x, -0.7 % at 1/4 on 8x8)
    base = stretched.plate_centre(stretched.plate("naghdi", 6))
    for s in (4.0, 8.0, 0.25):
        prob = stretched.plate("naghdi", 6, s)
        assert at_rest_negative(prob) == 0, s
        assert stretched.plate_centre(prob, s) == pytest.approx(base, rel=1e-7), s


@pytest.mark.parametrize("model", ["naghdi", "koiter", "koiter-hhj"])
def test_semicylinder_is_the_same_on_a_stretched_angle(model):
    # the semi-cylinder's angle stretched 8x (domain 25 x 3): the same shell, so at a small
    # load (linear) the same deflection to solver tolerance, and coercive at rest
    def deflection(s):
        prob = semicylinder.problem(model, 8, stretch=s)
        assert at_rest_negative(prob) == 0, s
        load_loop(prob, [1e-3])
        return -evaluate(interpolate_vector(prob.u, prob.mesh), [[0.0, semicylinder.L]])[0][2]

    base = deflection(1.0)
    assert base > 0
    assert deflection(8.0) == pytest.approx(base, rel=1e-7)


def at_rest_negative(prob):
    from leafshell.verify.at_rest import at_rest

    return at_rest("case", "model", prob).value


def test_stretched_reference_refusals():
    from leafshell.shell import ReferenceSurface

    with pytest.raises(ValueError, match="positive"):
        ReferenceSurface.plane().stretched(0.0)
    with pytest.raises(ValueError, match="axis"):
        ReferenceSurface.plane().stretched(2.0, axis=2)
    graph = ReferenceSurface("bump", lambda x: x, smooth=False)
    with pytest.raises(ValueError, match="graph"):
        graph.stretched(2.0)


def test_verify_case_names_are_the_runners():
    from leafshell.verify.runner import CASES

    assert tuple(CASES) == CASE_NAMES


@pytest.mark.parametrize("model", ["naghdi", "koiter"])
def test_mesh_convergence(model):
    assert_all_passed(convergence.run(model))


def test_at_rest_check_of_a_free_body_sees_real_negative_directions():
    # a free plate whose target metric is 1.1^2 I is compressed at phi = phi0 (a < abar) and
    # buckles: the shifted count must see it; the same plate with its own metric has none
    import ufl

    from leafshell.meshing.rectangle import rectangle
    from leafshell.shell import Material, ReferenceSurface, ShellProblem
    from leafshell.verify.at_rest import at_rest

    from leafshell.runtime.compat import dolfinx

    mesh, _ = rectangle((-0.5, 0.0), (0.5, 1.0), 4, 4)
    zero = ufl.as_matrix([[0.0, 0.0], [0.0, 0.0]])
    s = dolfinx.fem.Constant(mesh, dolfinx.default_scalar_type(1.0))  # one compiled form for both

    def negatives(stretch):
        s.value = stretch
        prob = ShellProblem(mesh, material=Material(0.01, 1.0e3, 0.3), model="koiter",
                            reference=ReferenceSurface.plane(), abar=s**2 * ufl.Identity(2), bbar=zero)
        return at_rest("free plate", "koiter", prob, free=True).value

    assert negatives(1.0) == 0
    assert negatives(1.1) > 0


def test_known_failures_are_reported_but_do_not_fail_the_run(capsys):
    from leafshell.verify import runner
    from leafshell.verify.result import compare

    ok = compare("a", "m", 1.0, 1.0, 0.01, 0.0)
    known = compare("b", "m", 2.0, 1.0, 0.01, 0.0, known="docs/models.md")
    regression = compare("c", "m", 2.0, 1.0, 0.01, 0.0)
    assert not known.passed and not known.regressed and regression.regressed and not ok.regressed
    table = runner.format_table([ok, known, regression])
    assert "NO*" in table and "1 of them known" in table
    assert table.splitlines()[-1].startswith("1 passed, 2 failed")
