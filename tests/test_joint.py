"""A joint (leafshell.shell.joint): a clamped strip bent by an end moment, with a rotational
spring across its middle, against the exact kinked arc; the refusals."""

import numpy as np
import pytest

from leafshell.runtime.compat import dolfinx
from leafshell.meshing.rectangle import LEFT, RIGHT, rectangle
from leafshell.shell import Clamped, EdgeMoment, Material, ShellProblem
from leafshell.shell.joint import Joint
from leafshell.shell.probe import evaluate
from leafshell.solve.load_loop import load_loop
from leafshell.solve.stability import Hessian

# a strip L x b x t (mm, MPa, nu = 0: cylindrical bending is exact), a joint at x = A
L, B, T, E = 12.0, 1.0, 0.1, 1.2e6
D = E * T**3 / 12
A = L / 2
KAPPA = 1.0 / L  # the curvature of the end moment m = D kappa: one radian over the strip
THETA = 0.4  # the kink: the spring's moment k theta balances m


def halves(mesh):
    """Cell tags 1 (x < A) and 2 (x > A)."""
    tdim = mesh.topology.dim
    n = mesh.topology.index_map(tdim).size_local + mesh.topology.index_map(tdim).num_ghosts
    cells = np.arange(n, dtype=np.int32)
    mid = dolfinx.mesh.compute_midpoints(mesh, tdim, cells)
    return dolfinx.mesh.meshtags(mesh, tdim, cells, np.where(mid[:, 0] < A, 1, 2).astype(np.int32))


def strip(joint=True, model="koiter", nx=24):
    mesh, edges = rectangle((0.0, 0.0), (L, B), nx, 2)
    m = D * KAPPA
    k = m / THETA
    return ShellProblem(mesh, material=Material(T, E, 0.0), model=model, facet_tags=edges, cell_tags=halves(mesh),
                        conditions=[Clamped(LEFT)], loads=[EdgeMoment(RIGHT, axis=(0.0, -1.0, 0.0), moment=m)],
                        joint=Joint((1, 2), k) if joint else None)


def exact_tip(theta):
    """Displacement (x, z) of the tip: arcs of curvature KAPPA, turned by theta beyond x = A."""
    k, a = KAPPA, A
    x = np.sin(k * a) / k + (np.sin(k * L + theta) - np.sin(k * a + theta)) / k
    z = (1 - np.cos(k * a)) / k + (np.cos(k * a + theta) - np.cos(k * L + theta)) / k
    return np.array([x - L, z])


def tip(prob):
    u = evaluate(prob.q, [[L, B / 2]])[0]
    return np.array([u[0], u[2]])


@pytest.mark.mpi
def test_a_joint_kinks_the_bent_strip_by_its_spring_law():
    # exact: uniform curvature m / D on both sides and a kink theta = m / k; measured tip errors
    # 4.2e-3, 1.5e-4, 5.5e-6 of L on 12, 24, 48 cells. A spring on the facets' slope jump
    # (-sin(theta) for unit conormals) would kink by 0.4636 and, letting the conormals shorten
    # at the joint, by more on finer meshes; the strip without a joint ends 2.3 mm away.
    prob = strip()
    load_loop(prob, np.linspace(0.25, 1.0, 4))
    got = tip(prob)
    assert np.allclose(got, exact_tip(THETA), atol=5e-4 * L), (got, exact_tip(THETA))
    assert not np.allclose(got, exact_tip(np.arcsin(2 * THETA) / 2), atol=5e-3 * L)
    plain = strip(joint=False)
    load_loop(plain, np.linspace(0.25, 1.0, 4))
    assert np.allclose(tip(plain), exact_tip(0.0), atol=5e-4 * L)


def test_fvk_kinks_by_its_small_slope_law():
    # fvk at a thousandth of the load: the linear tip height kappa L^2 / 2 + theta (L - A)
    # (measured within 1e-9: P2 holds the exact solution)
    prob = strip(model="fvk")
    load_loop(prob, [1e-3])
    exact = 1e-3 * (KAPPA * L**2 / 2 + THETA * (L - A))
    assert tip(prob)[1] == pytest.approx(exact, rel=1e-4)


def test_a_joint_needs_a_displacement_model_and_its_tags():
    with pytest.raises(ValueError, match="koiter or fvk"):
        strip(model="naghdi")
    mesh, edges = rectangle((0.0, 0.0), (L, B), 4, 1)
    with pytest.raises(ValueError, match="on no cell"):
        ShellProblem(mesh, material=Material(T, E, 0.0), cell_tags=halves(mesh), joint=Joint((1, 3), 1.0))
    with pytest.raises(ValueError, match="needs cell tags"):
        ShellProblem(mesh, material=Material(T, E, 0.0), joint=Joint((1, 2), 1.0))
    with pytest.raises(ValueError, match="positive"):
        Joint((1, 2), 0.0)
    with pytest.raises(ValueError, match="two different"):
        Joint((1, 1), 1.0)


@pytest.mark.mpi
def test_a_hinged_leaf_costs_only_its_spring_to_flap_and_is_coercive_at_rest():
    # a lamina half y > R turned rigidly by delta about the joint line y = R (the strip at rest):
    # no stretching, no bending in the cells, the spring's k delta^2 / 2 per unit length of
    # the line (exact in P2); the rigid joint charges its interior penalty instead. A ridge
    # along the leaf, kinked on facets off the joint, costs the same with either joint.
    from leafshell.leaf.studies.paper import coarse_leaf
    from leafshell.leaf.scenario import build_leaf, midvein_joint

    delta = 0.3
    c = coarse_leaf(midvein_joint="hinged", joint_stiffness=2.0)
    leaf = build_leaf(c)
    prob = leaf.problem
    assert Hessian(prob).inertia().stable
    k = midvein_joint(c).stiffness
    assert k == pytest.approx(2.0 * c.E_l * c.h**3 / (12 * (1 - c.nu**2)) / c.W)

    def flap(x):
        s = np.maximum(x[1] - c.R, 0.0)
        return np.vstack([0 * s, s * (np.cos(delta) - 1), s * np.sin(delta)])

    def ridge(x):  # slope jumps on facets near y = 4 only: linear, so unkinked, at y = +-R
        return np.vstack([0 * x[0], 0 * x[0], 0.01 * np.abs(x[1] - 4.0)])

    rigid = build_leaf(coarse_leaf(bending="penalty")).problem  # the hinged leaf's discretisation
    energies = {}
    for name, state in (("flap", flap), ("ridge", ridge)):
        for p in (prob, rigid):
            p.q.interpolate(state)
            energies[name, p is prob] = p.energies()
    hinged_flap = energies["flap", True]
    assert hinged_flap["stretching"]["total"] == pytest.approx(0.0, abs=1e-12 * k)
    assert hinged_flap["bending"]["total"] == pytest.approx(0.5 * k * delta**2 * c.L, rel=1e-9)
    assert energies["flap", False]["bending"]["total"] > 10 * hinged_flap["bending"]["total"]  # the penalty
    # off the joint the hinged leaf is the rigid one
    ridge_h, ridge_r = (energies["ridge", s]["bending"]["total"] for s in (True, False))
    assert ridge_r > 0 and ridge_h == pytest.approx(ridge_r, rel=1e-12)


@pytest.mark.parametrize("changes, key", [
    (dict(midvein="rod"), "midvein_joint"), (dict(model="naghdi"), "midvein_joint"),
    (dict(joint_stiffness=0.0), "joint_stiffness")])
def test_a_hinged_joint_refuses_what_it_cannot_carry(changes, key):
    from leafshell.leaf.studies.paper import coarse_leaf

    with pytest.raises(ValueError, match=f"config: {key}"):
        coarse_leaf(midvein_joint="hinged", **changes)


def test_a_nearly_free_hinge_turns_the_lamina_and_leaves_the_strip_rigid(tmp_path):
    # the paper's tie, to first order: a midvein strip as stiff as the cylinder (B_v/B_l = 3.1e4
    # here), the lamina hinged at y = +-R with a spring of 0.01 D_l / W, released at eps0 = 0.02
    # (the regular path's switch fails there: a mechanism-like flap). Measured at x = 0, -5:
    # each lamina half turns 1.53 rad against the strip, the strip's cross-section turns 3.9e-4
    # rad, leaves its chord by 1.9e-4 R and changes width by 5.4e-5.
    from leafshell.io.states import load_row, rows_present
    from leafshell.leaf.run import run_leaf
    from leafshell.leaf.scenario import build_leaf
    from leafshell.leaf.studies.paper import coarse_leaf

    c = coarse_leaf(midvein_joint="hinged", joint_stiffness=0.01, eps0_max=0.02, release_eps0=0.02)
    summary = run_leaf(c, tmp_path / "run", progress=False)
    assert summary["stable"] and summary["converged"] and summary["mode"].startswith("folded")
    prob = build_leaf(c).problem
    prob.q.x.array[:] = load_row(tmp_path / "run", rows_present(tmp_path / "run") - 1, prob)
    R = c.R
    ys = np.array([-3 * R, -R - 1e-9, -R + 1e-9, 0.0, R - 1e-9, R + 1e-9, 3 * R])

    def slope(p, q):  # the angle of a cross-section's chord in the y-z plane (rad)
        return np.arctan2(p[2] - q[2], p[1] - q[1])

    for x in (-5.0, 0.0):
        pts = np.column_stack([np.full_like(ys, x), ys])
        X = np.column_stack([pts, 0 * ys]) + evaluate(prob.q, pts)[:, :3]
        left, strip_l, strip_r, right = slope(X[1], X[0]), slope(X[3], X[2]), slope(X[4], X[3]), slope(X[6], X[5])
        hinges = (abs(strip_l - left), abs(right - strip_r))
        assert min(hinges) > 1.0  # the lamina folds at the hinges
        assert abs(strip_r - strip_l) < 1e-3 * min(hinges)  # the strip does not bend across
        chord = X[4] - X[2]
        offset = np.linalg.norm(np.cross(X[3] - X[2], chord)) / np.linalg.norm(chord)
        assert offset < 1e-3 * R and abs(np.linalg.norm(chord) / (2 * R) - 1) < 1e-3
