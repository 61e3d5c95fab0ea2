"""koiter's Regge-interpolated membrane strain (leafshell.shell.models.regge).

The interpolant Pi E of the membrane strain E = (a - a0) / 2 of a P2 displacement must be the
canonical Regge_1 interpolant: it keeps each cell's mean of E and the tangential-tangential
moments of E along every edge (so t.Pi E.t is continuous across facets, as t.E.t is), and it
reproduces a strain that already lies in Regge_1 (a constant one). These are checked on a
random P2 displacement of a flat and of a curved (cylinder) reference, with energies that
would be far from zero if any of the nine points, the pull-back or the 9x9 inverse were off.
"""

import numpy as np
import pytest
import ufl

import leafshell  # noqa: F401  (FEniCSx import order)
from leafshell.runtime.compat import dolfinx
from leafshell.meshing.rectangle import rectangle
from leafshell.shell import Material, ReferenceSurface, ShellProblem
from leafshell.shell.models.regge import reference_coordinates, regge_metric
from leafshell.shell.state_fields import random_state
from leafshell.shell.tensors import metric


def _problem(reference, n=3):
    mesh, ft = rectangle((0.0, 0.0), (1.0, 0.8), n, n, diagonal="crossed")
    return ShellProblem(mesh, material=Material(0.01, 1.0, 0.3), model="koiter", reference=reference, facet_tags=ft,
                        model_options={"membrane": "full"})  # the strain forms below use regge_metric itself


def _strains(p):
    """(Pi E, E) at the quadrature points of p's state (2x2 UFL)."""
    ctx = p.ctx
    a_h = regge_metric(ctx, p.u, reference_coordinates(p.mesh), ctx.reference)
    a0 = metric(ctx.F0)
    return (a_h - a0) / 2, (metric(ctx.F0 + ufl.grad(p.u)) - a0) / 2


def _integral(expr, measure):
    return dolfinx.fem.assemble_scalar(dolfinx.fem.form(expr * measure))


def _deformed(reference):
    p = _problem(reference)
    random_state(p, 0.05)
    return p


@pytest.fixture(scope="module")
def deformed():
    return _deformed(ReferenceSurface.plane())


def test_cell_means_are_kept(deformed):
    PiE, E = _strains(deformed)
    V0 = dolfinx.fem.functionspace(deformed.mesh, ("DG", 0))
    v = ufl.TestFunction(V0)
    dx = ufl.dx(metadata={"quadrature_degree": 6})
    for i, j in ((0, 0), (0, 1), (1, 1)):
        diff = dolfinx.fem.assemble_vector(dolfinx.fem.form((PiE[i, j] - E[i, j]) * v * dx)).array
        size = dolfinx.fem.assemble_vector(dolfinx.fem.form(abs(E[i, j]) * v * dx)).array
        assert np.max(size) > 1e-4  # a strain worth checking
        # exact: on the plane E is quadratic on each cell, the rule of degree 2 integrates it
        assert np.max(np.abs(diff)) <= 1e-12 * np.max(size), (i, j)


def test_tangential_components_are_continuous_and_edge_moments_kept(deformed):
    PiE, E = _strains(deformed)
    nu = ufl.FacetNormal(deformed.mesh)
    t = ufl.as_vector([-nu[1], nu[0]])
    dS = ufl.dS(metadata={"quadrature_degree": 6})
    ds = ufl.ds(metadata={"quadrature_degree": 6})

    def tt(T, side):
        return ufl.dot(t(side), T(side) * t(side))

    jump = _integral((tt(PiE, "+") - tt(PiE, "-")) ** 2, dS)
    scale = _integral(tt(E, "+") ** 2, dS)
    assert scale > 1e-8
    assert jump <= 1e-20 * scale
    # the edge moments against P1 (the mean and the first moment along each edge), summed
    # as squares over interior and boundary edges
    moment = _integral((tt(PiE, "+") - tt(E, "+")) ** 2, dS) + _integral(
        (ufl.dot(t, PiE * t) - ufl.dot(t, E * t)) ** 2, ds)
    assert moment > 1e-12 * scale  # Pi E is not E pointwise (E is quadratic along an edge, Pi E linear)
    # the moments against P1 along the edges: tested with every vertex's hat function (each
    # edge's two moments enter the two vertices' rows), on interior and boundary edges
    v = ufl.TestFunction(dolfinx.fem.functionspace(deformed.mesh, ("Lagrange", 1)))
    rows = dolfinx.fem.assemble_vector(dolfinx.fem.form(
        (tt(PiE, "+") - tt(E, "+")) * v("+") * dS + (ufl.dot(t, PiE * t) - ufl.dot(t, E * t)) * v * ds)).array
    size = dolfinx.fem.assemble_vector(dolfinx.fem.form(abs(tt(E, "+")) * v("+") * dS)).array
    assert np.max(size) > 1e-4
    assert np.max(np.abs(rows)) <= 1e-12 * np.max(size)


def test_tangential_components_are_continuous_on_a_cylinder():
    # the reference's slope at the nine points comes from phi0 itself: t.Pi E.t still agrees
    # across facets (t.E.t does, for a C0 displacement on any smooth reference)
    p = _deformed(ReferenceSurface.cylinder(1.5))
    PiE, E = _strains(p)
    nu = ufl.FacetNormal(p.mesh)
    t = ufl.as_vector([-nu[1], nu[0]])
    dS = ufl.dS(metadata={"quadrature_degree": 6})
    tt = [ufl.dot(t(s), T(s) * t(s)) for T, s in ((PiE, "+"), (PiE, "-"), (E, "+"))]
    assert _integral(tt[2] ** 2, dS) > 1e-8
    assert _integral((tt[0] - tt[1]) ** 2, dS) <= 1e-20 * _integral(tt[2] ** 2, dS)


def test_constant_strain_is_reproduced():
    p = _problem(ReferenceSurface.plane())
    A = np.array([[0.02, -0.01], [0.015, 0.03], [0.01, -0.02]])  # u = A x: grad u constant
    p.u.interpolate(lambda x: A @ x[:2])
    PiE, E = _strains(p)
    dx = ufl.dx(metadata={"quadrature_degree": 4})
    err = _integral(ufl.inner(PiE - E, PiE - E), dx)
    assert _integral(ufl.inner(E, E), dx) > 1e-5
    assert err <= 1e-26


def test_refusals():
    from mpi4py import MPI

    from leafshell.leaf import config as lc
    from leafshell.shell import SurfaceForce
    from leafshell.shell.models.koiter import KoiterModel
    from leafshell.shell.models.regge import reference_coordinates

    with pytest.raises(ValueError, match="degree 2"):
        KoiterModel(degree=3, membrane="regge")
    with pytest.raises(ValueError, match="membrane"):
        KoiterModel(membrane="reduced")
    quads = dolfinx.mesh.create_unit_square(MPI.COMM_WORLD, 2, 2, dolfinx.mesh.CellType.quadrilateral)
    with pytest.raises(ValueError, match="affine"):
        reference_coordinates(quads)
    for sets, what in ((["profile=\"tanh\"", "zeta0=0.1"], "tanh"),
                       (["seed=\"C\"", "seed_as=\"geometry\"", "seed_amplitude=0.01"], "geometry")):
        with pytest.raises(ValueError, match=what):
            lc.load(None, sets + ["membrane=\"regge\""])
    with pytest.raises(ValueError, match="three finite"):
        SurfaceForce((0.0, -1.0))
    with pytest.raises(ValueError, match="finite"):
        ReferenceSurface.plane().stretched(float("inf"))


def test_regge_membrane_unlocks_the_semicylinder():
    # the clamped semi-cylinder (R/t = 34) at P = 2000 on 12x12, default penalty: the full
    # membrane strain locks (measured -24.5 % against 1.71505), the Regge-interpolated one
    # is -6.4 % (benchmarks/koiter_membrane.py: -2.8 % on 20x20, -1.7 % on 28x28)
    from leafshell.shell.probe import evaluate, interpolate_vector
    from leafshell.solve.load_loop import load_loop
    from leafshell.verify import semicylinder

    def error(membrane):
        prob = semicylinder.problem("koiter", 12, membrane=membrane)
        load_loop(prob, list(np.linspace(0.1, 1.0, 10)))
        w = -evaluate(interpolate_vector(prob.u, prob.mesh), [[0.0, semicylinder.L]])[0][2]
        return abs(w / semicylinder.W_REFERENCE - 1)

    regge, full = error("regge"), error("full")
    assert regge < 0.07
    assert full > 3 * regge


@pytest.mark.parametrize("discretisation", [["membrane=\"full\""], ["membrane=\"regge\""],
                                            ["membrane=\"blend\"", "bending=\"hhj\""]], ids=["full", "regge", "hhj"])
def test_leaf_meshes_have_no_negative_direction_at_rest(discretisation):
    # the default Fig. 3 leaf and the thinnest corner of the paper's grid (h/W = 1e-3,
    # B_v/B_l = 100), unseeded, at eps0 = 0: coercive with either membrane strain, the six
    # rigid modes removed by the 3-2-1 pins (no zero pivot either); koiter-hhj's count is its
    # energy's (the moment multipliers taken off)
    from leafshell.leaf import config as lc
    from leafshell.leaf.scenario import build_leaf
    from leafshell.solve.stability import Hessian

    thin = ["h=0.01", "midvein=\"strip\"", "strip_thickness=0.07315990943445948", "strip_modulus=153.2257560110617",
            "R=0.25", "mesh_grading=0.5"]
    for sets in ([], thin):
        leaf = build_leaf(lc.load(None, sets + ["seed=\"none\""] + discretisation))
        hessian = Hessian(leaf.problem)
        inertia = hessian.inertia()
        hessian.destroy()
        assert (inertia.negative, inertia.zero) == (0, 0), (sets, inertia)
        assert inertia.positive > 6000
