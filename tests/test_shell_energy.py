"""Energy of the incompatible shell against closed forms (fields, regions, split)."""

import numpy as np
import pytest
import ufl

from leafshell.runtime.compat import dolfinx
from leafshell.meshing.rectangle import rectangle
from leafshell.shell import Material, ShellProblem


def two_region_mesh():
    mesh, ft = rectangle((0.0, 0.0), (2.0, 1.0), 8, 4)
    tdim = mesh.topology.dim
    n = mesh.topology.index_map(tdim).size_local + mesh.topology.index_map(tdim).num_ghosts
    mid = dolfinx.mesh.compute_midpoints(mesh, tdim, np.arange(n, dtype=np.int32))
    values = np.where(mid[:, 0] < 1.0, 1, 2).astype(np.int32)
    ct = dolfinx.mesh.meshtags(mesh, tdim, np.arange(n, dtype=np.int32), values)
    return mesh, ct


def uniform_mismatch_energy(E, nu, h, s, area):
    """abar = (1 + s)^2 I at a = I: E h / (8 (1 - nu^2)) * 2 (1 + nu) c^2 / (1 + s)^2 * area."""
    c = 1 - (1 + s) ** 2
    return E * h / (8 * (1 - nu**2)) * 2 * (1 + nu) * c**2 / (1 + s) ** 2 * area


@pytest.mark.mpi
@pytest.mark.parametrize("model", ["koiter", "naghdi", "fvk"])
def test_region_fields_and_split(model):
    mesh, ct = two_region_mesh()
    s, E, nu = 0.05, 3.0, 0.3
    prob = ShellProblem(mesh, material=Material({1: 0.1, 2: 0.3}, E, nu), model=model, cell_tags=ct,
                        region_names={1: "left", 2: "right"}, abar=(1 + s) ** 2 * ufl.Identity(2))
    e = prob.energies()
    assert e["stretching"]["left"] == pytest.approx(uniform_mismatch_energy(E, nu, 0.1, s, 1.0), rel=1e-12)
    assert e["stretching"]["right"] == pytest.approx(uniform_mismatch_energy(E, nu, 0.3, s, 1.0), rel=1e-12)
    assert abs(e["bending"]["total"]) < 1e-14
    assert prob.energy() == pytest.approx(e["stretching"]["total"], rel=1e-12)


def test_thickness_varying_in_space():
    mesh, _ = rectangle((0.0, 0.0), (2.0, 1.0), 8, 4)
    x = ufl.SpatialCoordinate(mesh)
    s, E, nu, h0 = 0.02, 5.0, 0.25, 0.1
    prob = ShellProblem(mesh, material=Material(h0 * (1 + x[0]), E, nu), model="koiter",
                        abar=(1 + s) ** 2 * ufl.Identity(2))
    # integral of h0 (1 + x) over [0, 2] x [0, 1] = h0 * 4
    assert prob.energy() == pytest.approx(uniform_mismatch_energy(E, nu, h0, s, 4.0), rel=1e-12)


def test_bad_material_is_refused():
    with pytest.raises(ValueError, match="poisson"):
        Material(0.1, 1.0, 0.7)
    with pytest.raises(ValueError, match="thickness"):
        Material(-0.1, 1.0, 0.3)


def test_unknown_model_is_refused():
    mesh, _ = rectangle((0.0, 0.0), (1.0, 1.0), 2, 2)
    with pytest.raises(ValueError, match="unknown model 'kirchhoff'"):
        ShellProblem(mesh, material=Material(0.1, 1.0, 0.3), model="kirchhoff")


def _plate_bending(facet_quadrature):
    """fvk bending energy of a fixed P2 state whose slopes jump across every facet."""
    from leafshell.shell.state_fields import interpolate_state

    mesh, _ = rectangle((0.0, 0.0), (2.0, 1.0), 6, 3)
    prob = ShellProblem(mesh, material=Material(0.1, 3.0, 0.3), model="fvk",
                        model_options={"facet_quadrature": facet_quadrature})
    # a cubic w: its P2 interpolant has slopes that jump across the facets
    interpolate_state(prob, lambda x, k, n: np.stack([0 * x[0], 0 * x[0], 0.1 * x[0] ** 3 + 0.2 * x[0] * x[1] ** 2]))
    return prob.energies()["bending"]["total"]


@pytest.mark.mpi
def test_two_points_per_facet_are_exact_for_p2_plate_bending():
    # the facet terms of P2 fvk are polynomials of degree 2 along a facet: degree 3 (the
    # default, two Gauss points) and degree 4 (three points) agree; one point does not
    e3, e4, e1 = (_plate_bending(d) for d in (3, 4, 1))
    assert e3 == pytest.approx(e4, rel=1e-12)
    assert abs(e1 - e4) > 1e-6 * abs(e4)


def test_bad_quadrature_is_refused():
    mesh, _ = rectangle((0.0, 0.0), (1.0, 1.0), 2, 2)
    with pytest.raises(ValueError, match="facet_quadrature must be a positive degree"):
        ShellProblem(mesh, material=Material(0.1, 1.0, 0.3), model="koiter", model_options={"facet_quadrature": 0})
