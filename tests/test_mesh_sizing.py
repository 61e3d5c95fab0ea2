"""mesh_sizing = physics: the mesh options bounded by the midvein's boundary layer, the lamina
and (edge-waves) the edge-wave length, scaled by the accuracy aimed at.

The bounds are measured ones (leafshell/leaf/mesh_sizing.py): at accuracy 0.02 they are the
default mesh on the leaves where koiter-hhj met 2 % (h/W = 1e-3 to 1e-2), so those leaves'
meshes must not change; a four times smaller accuracy halves every size (ORDER = 2); a leaf
thinner than those measured gets cells of at most 1.25 boundary-layer widths at its midvein.
"""

import math

import leafshell  # noqa: F401  (orders the FEniCSx imports)
import pytest

from leafshell.leaf import config as lc
from leafshell.leaf.error_estimate import refined_config
from leafshell.leaf.mesh_sizing import boundary_layer_width, changed, sized
from leafshell.leaf.resolution import edge_wavelength

KEYS = ("h_lamina", "mesh_grading", "cells_across_vein", "h_edge")
FIG4_STIFF = dict(h=0.01, R=0.025314, midvein="rod", eps0_max=0.01)


def sizes(c) -> tuple:
    return tuple(getattr(c, k) for k in KEYS)


@pytest.mark.parametrize("leaf", [FIG4_STIFF, {}, dict(h=0.1, R=0.2, midvein="rod"), dict(h=0.025, R=0.05, midvein="rod")])
def test_the_measured_leaves_keep_the_default_mesh(leaf):
    c = lc.from_dict(leaf)
    assert sizes(sized(c)) == sizes(c) and changed(c) == {}


def test_a_four_times_smaller_accuracy_is_the_mesh_refined_once():
    c = lc.from_dict(dict(FIG4_STIFF, accuracy=0.005))
    once = refined_config(lc.from_dict(FIG4_STIFF))
    assert sizes(sized(c)) == pytest.approx(sizes(once))


def test_a_thinner_leaf_resolves_its_boundary_layer():
    c = lc.from_dict(dict(h=0.002, R=0.01, midvein="rod"))  # h/W = 2e-4
    cell = 1.25 * boundary_layer_width(0.002, 10.0)  # 0.0431 mm
    n = sized(c).cells_across_vein
    assert n == math.ceil(0.5 / cell) == 12  # the rod's band, W/40 each side, in cells of at most 'cell'
    assert 0.5 / n <= cell < 0.5 / (n - 1)


def test_options_set_by_the_user_are_taken_as_given():
    c = lc.from_dict(dict(h=0.002, R=0.01, midvein="rod", cells_across_vein=5, h_lamina=2.0))
    s = sized(c)
    assert (s.cells_across_vein, s.h_lamina) == (5, 2.0)
    raw = lc.from_dict(dict(h=0.002, R=0.01, midvein="rod", mesh_sizing="options"))
    assert sizes(sized(raw)) == sizes(raw)


def test_edge_waves_grade_the_edge_from_a_quarter_wavelength():
    c = lc.from_dict(dict(FIG4_STIFF, eps0_max=0.02, mesh_sizing="edge-waves"))
    assert sized(c).h_edge == pytest.approx(edge_wavelength(0.01, 10.0, 0.02) / 4, rel=1e-12)  # 0.177 mm
    assert sized(c).h_lamina == 1.0
    thick = lc.from_dict(dict(h=0.1, R=0.2, midvein="rod", eps0_max=0.001, mesh_sizing="edge-waves"))
    assert sized(thick).h_edge == 0.0  # the waves (14.7 mm) are longer than 4 lamina cells: no edge refinement


def test_the_guard_names_accuracy_when_physics_sized_the_mesh():
    from leafshell.errors import UserError
    from leafshell.leaf.mesh_estimate import check_size

    with pytest.raises(UserError, match="raise accuracy"):
        check_size(lc.from_dict(dict(FIG4_STIFF, accuracy=1e-4, max_dofs=10**6)))
