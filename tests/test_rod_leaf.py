"""The leaf with its midvein as a rod (midvein = rod): one mesh for every R, the narrow-strip
limit of the resolved midvein, fvk against koiter at the onset, configuration errors."""

import math

import numpy as np
import pytest

from leafshell.demo_support import coarse_leaf
from leafshell.leaf.config import from_dict
from leafshell.leaf.critical import critical_strain
from leafshell.leaf.scenario import build_leaf

R_ROD = 0.5  # B_v/B_l = 1963 on the coarse leaf (h/W = 1e-2)


def rod_leaf(**changes):
    return coarse_leaf(**{"midvein": "rod", "R": R_ROD, "vein_cell_aspect": 4.0, "bisect_rtol": 1e-3,
                          "eps0_max": 0.03, **changes})


def eps0_c(config) -> float:
    r = critical_strain(config)
    assert r.eps0_c is not None, config
    return r.eps0_c


@pytest.mark.mpi
def test_rod_leaf_has_one_mesh_for_every_R():
    # R only enters the rod's stiffness: the same mesh, and eps0_c grows with R (measured
    # 0.007330, 0.011207, 0.013743 at R = 0.3, 0.4, 0.5); a mesh band twice as wide (cells
    # twice as wide along the rod) moves eps0_c by less than 1 % (measured 0.3 %)
    a, b = build_leaf(rod_leaf(R=0.3)), build_leaf(rod_leaf(R=0.5))
    assert a.problem.num_dofs == b.problem.num_dofs
    np.testing.assert_array_equal(a.mesh.mesh.geometry.x, b.mesh.mesh.geometry.x)
    values = [eps0_c(rod_leaf(R=R)) for R in (0.3, 0.4, 0.5)]
    assert values[0] < values[1] < values[2], values
    assert eps0_c(rod_leaf(rod_band=0.5)) == pytest.approx(values[2], rel=0.01)


@pytest.mark.mpi
def test_rod_is_the_narrow_strip_limit():
    # the resolved strip (width 2 Rs, thickness sqrt(3) R and modulus keeping the rod's EA and
    # EI) buckles later the wider it is: measured +14.9 % at Rs = R/2 and +6.8 % at R/4 over the
    # rod's 0.013743, halving with the width; extrapolated linearly to zero width it lands
    # within 1.4 % of the rod
    rod = eps0_c(rod_leaf())
    t = math.sqrt(3) * R_ROD
    modulus = lambda Rs: 1000.0 * math.pi * R_ROD**2 / (t * 2 * Rs)  # noqa: E731
    strips = [eps0_c(rod_leaf(midvein="strip", R=Rs, strip_thickness=t, strip_modulus=modulus(Rs)))
              for Rs in (R_ROD / 2, R_ROD / 4)]
    wide, narrow = (s / rod - 1 for s in strips)
    assert wide > narrow > 0 and 1.6 < wide / narrow < 2.6, (rod, strips)
    assert 2 * strips[1] - strips[0] == pytest.approx(rod, rel=0.02)


def test_rod_leaf_fvk_matches_koiter_at_onset():
    # slopes are zero at the onset: the two models' rod measures agree there (measured 0.07 %)
    assert eps0_c(rod_leaf(model="fvk")) == pytest.approx(eps0_c(rod_leaf()), rel=5e-3)


@pytest.mark.parametrize("changes, key", [
    ({"model": "naghdi"}, "midvein"),
    ({"profile": "tanh", "zeta0": 0.1}, "profile"),
    ({"shape": "outline", "outline": [[-10, -5], [10, -5], [10, 5], [-10, 5]]}, "shape"),
    ({"rod_band": 5.0}, "rod_band"),
])
def test_rod_leaf_config_errors(changes, key):
    with pytest.raises(ValueError, match=f"config: {key}"):
        from_dict({"midvein": "rod", **changes})
