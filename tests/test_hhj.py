"""koiter with HHJ bending (leafshell.shell.models.hhj): the moment unknown and its saddle point.

The complementary energy must be the Legendre dual of the bending law; the multiplier count
must be the free moment dofs, so that the saddle point's inertia minus that count is the
energy's (checked on a plate whose flat state is stable below and unstable above its
buckling growth, against the interior-penalty koiter on the same mesh); and the plate must
meet Navier's series on any affine reparameterisation.
"""

import numpy as np
import pytest
import ufl

import leafshell  # noqa: F401  (FEniCSx import order)
from leafshell.runtime.compat import dolfinx
from leafshell.meshing.rectangle import rectangle
from leafshell.shell import Clamped, Material, ReferenceSurface, ShellProblem
from leafshell.shell.models import hhj
from leafshell.solve.stability import FactorisationFailed, Hessian, factor_inertia
from leafshell.verify import stretched


def _integral(expr, mesh):
    return mesh.comm.allreduce(dolfinx.fem.assemble_scalar(dolfinx.fem.form(expr * ufl.dx(degree=4))))


def test_complementary_energy_is_the_legendre_dual():
    # on a cylinder (abar not the identity) and nu = 0.45: psi*(M(k)) = psi(k) and
    # d psi*/dM at M(k) is k, for a curvature change k with every component nonzero
    mesh, ft = rectangle((0.0, 0.0), (1.0, 2.0), 2, 2)
    p = ShellProblem(mesh, material=Material(0.02, 7.0, 0.45), model="koiter-hhj",
                     reference=ReferenceSurface.cylinder(0.7), facet_tags=ft)
    ctx = p.ctx
    x = ufl.SpatialCoordinate(mesh)
    kappa = ufl.as_matrix([[0.3 + x[0], -0.2], [-0.2, 0.5 * x[1] - 1.1]])
    b = ctx.bbar + kappa
    M = ufl.variable(ctx.moment(b))
    dual = hhj.complementary_density(ctx, M)
    psi = _integral(ctx.bending_density(b), mesh)
    assert psi > 0
    assert _integral(dual, mesh) == pytest.approx(psi, rel=1e-12)
    grad = ufl.diff(dual, M)
    assert _integral(ufl.inner(grad - kappa, grad - kappa), mesh) < 1e-24 * _integral(ufl.inner(kappa, kappa), mesh)


def _plate(model, n, conditions=True, growth=0.0):
    mesh, ft = rectangle((0.0, 0.0), (1.0, 1.0), n, n, diagonal="crossed")
    abar = (1 + growth) ** 2 * ufl.Identity(2)
    conds = [Clamped(t) for t in np.unique(ft.values)] if conditions else []
    return ShellProblem(mesh, material=Material(0.01, 1.0, 0.3), model=model, facet_tags=ft, conditions=conds,
                        abar=abar)


def test_multipliers_are_the_free_moment_dofs():
    # HHJ_1: two dofs per edge, three per cell; m_nn = 0 on free edges, free on clamped ones
    n = 3
    edges = 2 * n * (n + 1) + 4 * n * n  # crossed: the grid's edges and four half-diagonals per square
    cells, boundary = 4 * n * n, 4 * n
    total = 2 * edges + 3 * cells
    assert _plate("koiter-hhj", n, conditions=False).multipliers == total - 2 * boundary
    assert _plate("koiter-hhj", n, conditions=True).multipliers == total
    assert _plate("koiter", n).multipliers == 0


def _raw_and_counted(prob):
    h = Hessian(prob)
    counted = h.inertia()
    raw = factor_inertia(h.ksp, h.assemble())
    h.destroy()
    return raw, counted


@pytest.mark.parametrize("growth,negative", [(2.5e-4, 0), (4.5e-4, 1)])
def test_saddle_inertia_minus_multipliers_is_the_energys(growth, negative):
    # a clamped square plate (h = 0.01, 6x6 crossed) grown isotropically: its flat state buckles
    # at a growth of about 3.4e-4 (biaxial k = 5.3 for a clamped square; measured between 3.2e-4
    # and 3.6e-4 with hhj, 3.6e-4 and 4.5e-4 with the stiffer penalty 10). The saddle point has
    # exactly (multipliers) more negative pivots than the reduced energy, and that count is the
    # penalty discretisation's: none below, the first mode alone at 4.5e-4
    prob = _plate("koiter-hhj", 6, growth=growth)
    raw, counted = _raw_and_counted(prob)
    assert (counted.negative, counted.zero) == (negative, 0)
    assert raw.negative == negative + prob.multipliers
    _, penalty = _raw_and_counted(_plate("koiter", 6, growth=growth))
    assert (penalty.negative, penalty.zero) == (negative, 0)


def test_a_count_below_the_multipliers_is_refused():
    prob = _plate("koiter-hhj", 2)
    h = Hessian(prob)
    A = h.assemble()
    with pytest.raises(FactorisationFailed, match="multipliers"):
        factor_inertia(h.ksp, A, multipliers=A.getSize()[0])
    h.destroy()


def test_plate_meets_navier_on_any_affine_reparameterisation():
    # the simply supported plate under pressure (stretched.py) on 8x8: HHJ has no penalty, so
    # no penalty stiffness (koiter's penalty 10 is 15.8 % stiff on this mesh); and its moment
    # space maps by the double contravariant Piola, so the stretched domains are the same shell
    prob = stretched.plate("koiter-hhj", 8)
    raw, counted = _raw_and_counted(prob)  # simply supported: m_nn = 0 rows on every edge
    assert raw.negative == prob.multipliers and (counted.negative, counted.zero) == (0, 0)
    base = stretched.plate_centre(prob)
    assert base == pytest.approx(stretched.navier_centre(), rel=1e-3)  # measured -1.2e-4
    for s in (4.0, 0.25):
        assert stretched.plate_centre(stretched.plate("koiter-hhj", 8, s), s) == pytest.approx(base, rel=1e-7), s


def test_refusals():
    from leafshell.shell.joint import Joint
    from leafshell.shell.models.koiter import KoiterModel

    with pytest.raises(ValueError, match="penalty"):
        KoiterModel(bending="hhj", penalty=10.0)
    with pytest.raises(ValueError, match="bending"):
        KoiterModel(bending="morley")
    with pytest.raises(ValueError, match="degree 2"):
        KoiterModel(degree=3, membrane="blend")
    with pytest.raises(ValueError, match="linesearch"):
        from leafshell.solve.newton import NewtonSolver

        NewtonSolver(_plate("koiter-hhj", 2), options={"snes_linesearch_type": "bt"})
    mesh, ft = rectangle((0.0, 0.0), (1.0, 1.0), 2, 2)
    cells = mesh.topology.index_map(2).size_local
    ct = dolfinx.mesh.meshtags(mesh, 2, np.arange(cells, dtype=np.int32), 1 + np.arange(cells, dtype=np.int32) % 2)
    with pytest.raises(ValueError, match="joint"):
        ShellProblem(mesh, material=Material(0.01, 1.0, 0.3), model="koiter-hhj", facet_tags=ft, cell_tags=ct,
                     joint=Joint((1, 2), 1.0))


def test_modes_and_shifts_are_the_energys():
    # the grown plate past its first buckling growth (one negative direction): the pencil
    # (H, diag(mask)) gives that one negative eigenpair, K v = lambda mask v to solver
    # tolerance; a shift of the displacement dofs alone by more than |lambda| removes it
    prob = _plate("koiter-hhj", 6, growth=4.5e-4)
    h = Hessian(prob)
    assert h.inertia().negative == 1
    modes = h.lowest_modes(2, n_negative=1)
    lam, v = modes[0]
    assert lam < 0 < modes[1][0]
    A = h.assemble()
    x, Kx = A.createVecs()
    n = len(x.array)
    x.array[:] = v[:n]
    A.mult(x, Kx)
    Bx = x.copy()
    Bx.pointwiseMult(Bx, h.multiplier_mask())
    Kx.axpy(-lam, Bx)
    assert Kx.norm() < 1e-6 * abs(lam) * Bx.norm()  # measured 1.4e-8; a wrong pencil is O(1) off
    ones = x.duplicate()
    ones.set(1.0)
    assert h.shifted_inertia(0.5 * abs(lam), ones).negative == 1
    assert h.shifted_inertia(2.0 * abs(lam), ones).negative == 0
    h.destroy()


def _tau_residual(prob, tau):
    r = prob.assemble_residual()
    out = float(np.abs(r.array[tau]).max())
    r.destroy()
    return out


def test_relaxed_multipliers_maximise_the_lagrangian():
    # away from equilibrium, relax_multipliers sets tau to its optimum for u: the tau part of
    # the residual vanishes, the Lagrangian (concave in tau) is at its largest, and a second
    # relaxation changes nothing
    from leafshell.shell.state_fields import random_state
    from leafshell.solve.saddle import multiplier_dofs

    prob = _plate("koiter-hhj", 4, conditions=False)
    random_state(prob, 0.05)
    rng = np.random.default_rng(3)
    fixed = np.concatenate([bc.dof_indices()[0] for bc in prob.bcs])
    tau = np.setdiff1d(multiplier_dofs(prob), fixed)  # a state keeps m_nn = 0 on the free edges
    h = Hessian(prob)
    prob.q.x.array[tau] += 1e-3 * rng.standard_normal(len(tau))
    prob.q.x.scatter_forward()
    before, r_before = prob.energy(), _tau_residual(prob, tau)
    h.relax_multipliers()
    relaxed = prob.energy()
    assert r_before > 0
    assert _tau_residual(prob, tau) < 1e-9 * r_before  # measured 1e-12 of it: round-off
    q1 = prob.q.x.array.copy()
    h.relax_multipliers()
    assert np.allclose(prob.q.x.array, q1, rtol=0, atol=1e-12 * np.abs(q1).max())
    assert relaxed > before
    prob.q.x.array[tau] += 1e-4 * rng.standard_normal(len(tau))
    prob.q.x.scatter_forward()
    assert prob.energy() < relaxed
    h.destroy()


def test_the_same_plate_in_any_units(monkeypatch):
    # E x 1e9 with the pressure x 1e9: the same deflection (the moment unknown is scaled by the
    # shell's mean E h, so both parts of the residual are forces and Newton's tolerances hold)
    base = stretched.plate_centre(stretched.plate("koiter-hhj", 4))
    monkeypatch.setattr(stretched, "E_PLATE", stretched.E_PLATE * 1e9)
    monkeypatch.setattr(stretched, "Q_PLATE", stretched.Q_PLATE * 1e9)
    assert stretched.plate_centre(stretched.plate("koiter-hhj", 4)) == pytest.approx(base, rel=1e-9)


def test_degree_three_converges_to_navier():
    # P3 displacement with HHJ_2 moments (full membrane: a flat plate does not lock): -1.2e-5 on
    # 4x4 and -4.5e-7 on 8x8 (measured), a rate above 4
    errors = []
    for n in (4, 8):
        prob = stretched.plate("koiter", n, degree=3, bending="hhj")
        errors.append(abs(stretched.plate_centre(prob) / stretched.navier_centre() - 1))
    assert errors[1] < 2e-6
    assert errors[0] / errors[1] > 2**4


def test_energy_split_is_the_energy_at_equilibrium():
    # the split reports psi*(m) as the bending energy: at an equilibrium it sums with the
    # stretching and the loads' work to the total (the Lagrangian's bending terms are int psi*)
    prob = stretched.plate("koiter-hhj", 4)
    stretched.plate_centre(prob)
    parts = prob.energies()
    assert parts["bending"]["total"] > 0
    total = sum(parts[k]["total"] for k in parts)
    assert total == pytest.approx(prob.energy(), rel=1e-9)
    assert prob.elastic_energy() == pytest.approx(parts["bending"]["total"] + parts["stretching"]["total"], rel=1e-12)


def test_relaxation_follows_the_target_metric():
    # the multipliers' block depends on abar through psi*: after the target changes (a Constant,
    # as the leaf's shrinkage), a relaxation must use the new block (the tau residual vanishes)
    from leafshell.runtime.compat import dolfinx as dfx
    from leafshell.shell.state_fields import random_state
    from leafshell.solve.saddle import multiplier_dofs

    mesh, ft = rectangle((0.0, 0.0), (1.0, 1.0), 4, 4, diagonal="crossed")
    g = dfx.fem.Constant(mesh, dfx.default_scalar_type(1.0))
    prob = ShellProblem(mesh, material=Material(0.01, 1.0, 0.3), model="koiter-hhj", facet_tags=ft,
                        conditions=[Clamped(t) for t in np.unique(ft.values)], abar=g * ufl.Identity(2))
    random_state(prob, 0.05)
    fixed = np.concatenate([bc.dof_indices()[0] for bc in prob.bcs])
    tau = np.setdiff1d(multiplier_dofs(prob), fixed)
    h = Hessian(prob)
    h.relax_multipliers()
    g.value = 1.3
    before = _tau_residual(prob, tau)
    h.relax_multipliers()
    assert _tau_residual(prob, tau) < 1e-9 * before
    h.destroy()
