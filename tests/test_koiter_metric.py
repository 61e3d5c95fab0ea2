"""koiter's interior penalty is measured on the reference surface, not in the parameter domain.

A clamped plate under pressure meshed on [0, 1/s] x [0, 1] with phi0 = (s x, y, 0) is the
same plate on the same (affinely mapped) mesh for every s, so the P2 solution must be the
same to solver tolerance. With the penalty measured in the parameter domain it was not
(8x8 mesh: centre deflection -0.77 % at s = 4, -29 % at s = 1/4 where the unloaded plate
had 18 negative Hessian directions).
"""

import numpy as np
import pytest
import ufl

import leafshell  # noqa: F401  (FEniCSx import order)
from leafshell.runtime.compat import dolfinx
from leafshell.meshing.rectangle import BOTTOM, LEFT, RIGHT, TOP, rectangle
from leafshell.shell import Clamped, Material, Pressure, ReferenceSurface, ShellProblem
from leafshell.shell.probe import evaluate, interpolate_vector
from leafshell.solve.load_loop import load_loop
from leafshell.solve.stability import Hessian


def plate(s: float, n: int = 6):
    """(centre deflection, negative directions at rest) of the plate parameterised with stretch s."""
    mesh, ft = rectangle((0.0, 0.0), (1.0 / s, 1.0), n, n)
    stretch = dolfinx.fem.Constant(mesh, dolfinx.default_scalar_type(s))  # one compiled form for every s
    ref = ReferenceSurface("stretched plane", lambda x: ufl.as_vector([stretch * x[0], x[1], 0.0]))
    p = ShellProblem(mesh, material=Material(0.01, 1e4, 0.3), model="koiter", reference=ref, facet_tags=ft,
                     conditions=[Clamped(t) for t in (LEFT, RIGHT, BOTTOM, TOP)], loads=[Pressure(1e-4)])
    negative = Hessian(p).inertia().negative
    load_loop(p, [1.0])
    w = evaluate(interpolate_vector(p.u, p.mesh), [[0.5 / s, 0.5]])[0][2]
    return float(w), negative


@pytest.fixture(scope="module")
def reference():
    return plate(1.0)


@pytest.mark.parametrize("s", [4.0, 8.0, 0.25])
def test_stretched_parameterisation_gives_the_same_plate(s, reference):
    w, negative = plate(s)
    assert negative == 0, f"stretch {s}: {negative} negative directions at rest"
    assert reference[1] == 0
    assert abs(reference[0]) > 0
    np.testing.assert_allclose(w, reference[0], rtol=1e-7)  # Newton converges the deflection to ~3e-9 here
