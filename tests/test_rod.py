"""A stiff rod tied to a shell along a line (leafshell.shell.rod): bent by end moments against
the exact arc, its vertex terms against C0 hinges, the unloaded state's inertia."""

import numpy as np
import pytest

from leafshell.runtime.compat import dolfinx
from leafshell.meshing.rectangle import rectangle
from leafshell.shell import Material, ShellProblem
from leafshell.shell.conditions import FreeFloating
from leafshell.shell.loads import RodMoment
from leafshell.shell.probe import evaluate, interpolate_vector
from leafshell.shell.rod import Rod
from leafshell.solve.load_loop import load_loop
from leafshell.solve.stability import Hessian

# a soft strip L x W (E = 1, t = 0.05, nu = 0) with a rod 1000 times stiffer in bending on y = 0
L, W, T, E = 10.0, 1.0, 0.05, 1.0
B_STRIP = E * T**3 * W / 12
EI = 1000 * B_STRIP
B = EI + B_STRIP  # cylindrical bending (nu = 0) of strip and rod together
TURN = np.pi / 2  # end-to-end turning of the arc at load factor 1
M = B * TURN / L


def strip_with_rod(nx, hinges=True, contrast=1.0):
    """The strip and its rod (bending stiffness ``contrast`` x EI) with the end moments M x the
    load factor (0: unloaded)."""
    mesh, ft = rectangle((-L / 2, -W / 2), (L / 2, W / 2), nx, 2, diagonal="right")
    K = contrast * EI
    rod = Rod(EA=1e3 * K, EI_out=K, EI_in=K, GJ=K / 1.5, hinges=hinges)
    loads = [RodMoment((L / 2, 0.0), (0.0, -1.0, 0.0), M), RodMoment((-L / 2, 0.0), (0.0, -1.0, 0.0), -M)]
    support = FreeFloating(origin=(0.0, 0.0), axis_point=(L / 4, 0.0), side_point=(0.0, W / 2))
    return ShellProblem(mesh, material=Material(T, E, 0.0), model="koiter", facet_tags=ft, rod=rod,
                        conditions=[support], loads=loads)


def chord_error(nx):
    """|chord - exact| / L of the rod bent to TURN, and the rod's bending energy."""
    prob = strip_with_rod(nx)
    load_loop(prob, np.linspace(0, 1, 5)[1:])
    u = interpolate_vector(prob.u, prob.mesh)
    ends = evaluate(u, [[L / 2, 0.0], [-L / 2, 0.0]]) + np.array([[L / 2, 0, 0], [-L / 2, 0, 0]])
    exact = 2 * np.sin(TURN / 2) * L / TURN
    return abs(np.linalg.norm(ends[0] - ends[1]) - exact) / L, prob.energies()["bending"]["midvein"]


@pytest.mark.mpi
def test_rod_bent_by_end_moments_converges_to_the_arc():
    # a quarter circle on 4, 8, 16 rod edges; measured chord errors 2.17e-3, 1.32e-4, 7.36e-6
    # (rate 4.0, 4.2): a hinge at the 15 interior vertices would make the rod as soft as the strip
    errs, energies = zip(*(chord_error(nx) for nx in (4, 8, 16)))
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(rates > 3.5), (errs, rates)
    assert errs[-1] < 1e-5
    kappa = TURN / L
    assert energies[-1] == pytest.approx(0.5 * EI * kappa**2 * L, rel=2e-4)


def _arc_fields(prob, kappa, x_kink, theta):
    """(state, kink): the exact arc of curvature kappa (rotated so the support pins hold) and a
    turn by theta about y of everything beyond x = x_kink (a hinge there), both interpolated."""
    g = kappa * L / 8  # the chord from x = 0 to L/4 is level

    def arc(x):
        px, pz = np.sin(kappa * x[0]) / kappa, (1 - np.cos(kappa * x[0])) / kappa
        return np.cos(g) * px + np.sin(g) * pz, -np.sin(g) * px + np.cos(g) * pz

    def state(x):
        px, pz = arc(x)
        return np.vstack([px - x[0], 0 * x[0], pz])

    def kink(x):
        px, pz = arc(x)
        qx, qz = arc(np.array([[x_kink], [0.0]]))
        beyond = x[0] > x_kink + 1e-12
        return np.vstack([theta * (pz - qz) * beyond, 0 * x[0], -theta * (px - qx) * beyond])

    out = []
    for f in (state, kink):
        v = dolfinx.fem.Function(prob.V)
        v.interpolate(f)
        out.append(v)
    return out


def kink_response(nx, hinges, theta=1e-2):
    """(first variation of the energy along a hinge at an interior rod vertex / (moment x
    theta), energy change for +theta, for -theta) at the exact arc, loaded to match it."""
    prob = strip_with_rod(nx, hinges)
    lam = 0.3
    prob.load_factor.value = lam
    q, k = _arc_fields(prob, lam * TURN / L, L / 4, theta)
    prob.q.x.array[:] = q.x.array
    prob.q.x.scatter_forward()
    e0 = prob.energy()
    r = prob.assemble_residual()
    first = r.dot(k.x.petsc_vec) / (lam * M * theta)
    r.destroy()
    changes = []
    for s in (1, -1):
        prob.q.x.array[:] = q.x.array + s * k.x.array
        prob.q.x.scatter_forward()
        changes.append(prob.energy() - e0)
    return first, changes


@pytest.mark.mpi
def test_a_kink_never_lowers_the_energy_of_the_smooth_arc():
    # with the vertex terms the exact arc is stationary against a hinge at a rod vertex up to
    # its interpolation error (measured 1.38e-3 and 3.44e-4 of moment x turn on 8 and 16
    # edges: h^2) and the hinge costs energy either way; without them the hinge is driven by
    # the full moment (measured 0.9990) and lowers the energy one way: the rod would bend at
    # its vertices
    (first8, changes), (first16, _) = kink_response(8, True), kink_response(16, True)
    assert abs(first8) < 3e-3 and abs(first8 / first16) > 3.5, (first8, first16)
    assert min(changes) > 0, changes
    first, changes = kink_response(8, False)
    assert abs(first) == pytest.approx(1.0, abs=0.02)
    assert min(changes) < 0 < max(changes)


@pytest.mark.mpi
@pytest.mark.parametrize("contrast", [1.0, 1e3])
def test_unloaded_rod_and_strip_have_no_negative_direction(contrast):
    # coercivity of the vertex terms (alpha 10) up to a rod 1e6 times stiffer in bending than
    # the strip (the leaf's rods are 1e2 - 1e4 times the lamina); rigid modes are pinned
    prob = strip_with_rod(8, contrast=contrast)
    assert Hessian(prob).inertia().stable


def test_rod_input_errors():
    with pytest.raises(ValueError, match="stiffness EA"):
        Rod(EA=-1.0, EI_out=1.0, EI_in=1.0, GJ=1.0)
    with pytest.raises(ValueError, match="penalty"):
        Rod(EA=1.0, EI_out=1.0, EI_in=1.0, GJ=1.0, penalty=0.0)
    mesh, ft = rectangle((-1.0, -0.5), (1.0, 0.5), 4, 3, diagonal="right")  # y = 0 is not a mesh line
    with pytest.raises(ValueError, match="no mesh edges on the rod's line"):
        ShellProblem(mesh, material=Material(0.1, 1.0, 0.0), model="koiter", facet_tags=ft,
                     rod=Rod(EA=1.0, EI_out=1.0, EI_in=1.0, GJ=1.0))
    mesh, ft = rectangle((-1.0, -0.5), (1.0, 0.5), 4, 2, diagonal="crossed")  # 4 cells a side at a vertex
    with pytest.raises(ValueError, match="touch no cell with a line edge"):
        ShellProblem(mesh, material=Material(0.1, 1.0, 0.0), model="koiter", facet_tags=ft,
                     rod=Rod(EA=1.0, EI_out=1.0, EI_in=1.0, GJ=1.0))
    mesh, ft = rectangle((-1.0, -0.5), (1.0, 0.5), 4, 2, diagonal="right")
    with pytest.raises(ValueError, match="models koiter, fvk"):
        ShellProblem(mesh, material=Material(0.1, 1.0, 0.0), model="naghdi", facet_tags=ft,
                     rod=Rod(EA=1.0, EI_out=1.0, EI_in=1.0, GJ=1.0))


def test_rod_serial_equals_two_ranks(mpirun):
    import json
    from pathlib import Path

    script = str(Path(__file__).with_name("scripts") / "rod_numbers.py")
    serial = json.loads(mpirun(1, script).strip().splitlines()[-1])
    parallel = json.loads(mpirun(2, script).strip().splitlines()[-1])
    for key in ("energy", "rod_bending"):
        assert parallel[key] == pytest.approx(serial[key], rel=1e-8), key
    np.testing.assert_allclose(parallel["ends"], serial["ends"], rtol=1e-8, atol=1e-8 * L)
    # eps0_c is located by regula falsi on the Hessian's eigenvalue, which carries the
    # round-off of the rank count (measured 2.7e-9 relative)
    assert parallel["eps0_c"] == pytest.approx(serial["eps0_c"], rel=1e-7)
