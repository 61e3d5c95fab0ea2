"""The leaf with its midvein as a rod (midvein = rod): one mesh for every R, the narrow-strip
limit of the resolved midvein (eps0_c and the folded shape), fvk against koiter at the onset,
configuration errors."""

import math

import numpy as np
import pytest

from leafshell.leaf.studies.paper import coarse_leaf
from leafshell.leaf.config import from_dict
from leafshell.leaf.studies.critical import critical_strain
from leafshell.leaf.mesh_estimate import estimate_dofs
from leafshell.leaf.scenario import build_leaf
from leafshell.leaf.studies.stations import shape_at

R_ROD = 0.5  # B_v/B_l = 1963 on the coarse leaf (h/W = 1e-2)
MEASURES = ("kappa_x", "w_max_over_W", "fold_angle")


def rod_leaf(**changes):
    return coarse_leaf(**{"midvein": "rod", "R": R_ROD, "vein_cell_aspect": 4.0, "bisect_rtol": 1e-3,
                          "eps0_max": 0.03, **changes})


def eps0_c(config) -> float:
    r = critical_strain(config)
    assert r.eps0_c is not None, config
    return r.eps0_c


def _global_points(mesh):
    """Every rank's owned geometry points, sorted: the same for any partition of the mesh
    (dolfinx 0.9 may partition the same mesh differently in two builds)."""
    n = mesh.geometry.index_map().size_local
    x = np.concatenate(mesh.comm.allgather(mesh.geometry.x[:n]))
    return x[np.lexsort(x.T[::-1])]


@pytest.mark.mpi
def test_rod_leaf_has_one_mesh_for_every_R():
    # R only enters the rod's stiffness: the same mesh, and eps0_c grows with R (measured
    # 0.007330, 0.011207, 0.013743 at R = 0.3, 0.4, 0.5); a mesh band twice as wide (cells
    # twice as wide along the rod) moves eps0_c by less than 1 % (measured 0.3 %)
    a, b = build_leaf(rod_leaf(R=0.3)), build_leaf(rod_leaf(R=0.5))
    assert a.problem.num_dofs == b.problem.num_dofs
    np.testing.assert_array_equal(_global_points(a.mesh.mesh), _global_points(b.mesh.mesh))
    # the size guard's estimate knows the line mesh (measured 4196 against 4635 dofs)
    assert estimate_dofs(rod_leaf()) == pytest.approx(b.problem.num_dofs, rel=0.2)
    values = [eps0_c(rod_leaf(R=R)) for R in (0.3, 0.4, 0.5)]
    assert values[0] < values[1] < values[2], values
    assert eps0_c(rod_leaf(rod_band=0.5)) == pytest.approx(values[2], rel=0.01)


def narrow_strip(Rs):
    """The resolved strip |y| < Rs with the rod's EA and EI (thickness sqrt(3) R_ROD, modulus
    scaled by R_ROD / Rs)."""
    t = math.sqrt(3) * R_ROD
    return rod_leaf(midvein="strip", R=Rs, strip_thickness=t, strip_modulus=1000.0 * math.pi * R_ROD**2 / (t * 2 * Rs))


@pytest.mark.slow  # three paths past the buckling (measured 320 s on the loaded 2-core machine)
def test_rod_is_the_narrow_strip_limit():
    # the resolved strip is a non-shrinking band 2 Rs wide, the rod a line: they differ by the
    # band's width, and the difference shrinks with it. Measured at Rs = R/2 and R/4 against
    # the rod (fold angle of every model from the lamina halves |y| > R_ROD): eps0_c +14.9 %,
    # +6.7 % (rod 0.013747); at eps0 = 0.03 (folded, stable) w_max/W -10.7 %, -5.2 % (rod
    # 0.2245), fold angle -9.5 %, -4.9 % (rod 1.2235 rad): each difference halves with the
    # width (ratios 2.2, 2.0, 1.9) and the linear extrapolation to zero width lands within
    # 1.5 %, 0.2 %, 0.3 % of the rod. kappa_x barely depends on the width: +2.1 %, +1.8 %
    # (rod 0.004277 /mm), extrapolated +1.5 %
    rod, wide, narrow = (shape_at(c, (0.03,), sample_R=R_ROD)
                         for c in (rod_leaf(), narrow_strip(R_ROD / 2), narrow_strip(R_ROD / 4)))
    for r in (rod, wide, narrow):
        assert r.stations[0.03]["stable"] and r.stations[0.03]["mode"] == "folded", r.stations
    values = lambda r: {"eps0_c": r.eps0_c, **{k: r.stations[0.03]["measures"][k] for k in MEASURES}}  # noqa: E731
    a, b, c = values(rod), values(wide), values(narrow)
    for name in ("eps0_c", "w_max_over_W", "fold_angle"):
        d_wide, d_narrow = b[name] / a[name] - 1, c[name] / a[name] - 1
        assert 1.6 < d_wide / d_narrow < 2.6, (name, a, b, c)
        assert 2 * c[name] - b[name] == pytest.approx(a[name], rel=0.02), (name, a, b, c)
    assert b["kappa_x"] == pytest.approx(a["kappa_x"], rel=0.025), (a, b)
    assert c["kappa_x"] == pytest.approx(a["kappa_x"], rel=0.02), (a, c)
    assert 2 * c["kappa_x"] - b["kappa_x"] == pytest.approx(a["kappa_x"], rel=0.02), (a, b, c)


def test_rod_leaf_fvk_matches_koiter_at_onset():
    # slopes are zero at the onset: the two models' rod measures agree there (measured 0.07 %),
    # compared with the same bending discretisation (fvk's is the penalty koiter's)
    assert eps0_c(rod_leaf(model="fvk")) == pytest.approx(eps0_c(rod_leaf(bending="penalty")), rel=5e-3)


@pytest.mark.parametrize("changes, key", [
    ({"model": "naghdi"}, "midvein"),
    ({"profile": "tanh", "zeta0": 0.1}, "profile"),
    ({"shape": "outline", "outline": [[-10, -5], [10, -5], [10, 5], [-10, 5]]}, "shape"),
    ({"rod_band": 5.0}, "rod_band"),
])
def test_rod_leaf_config_errors(changes, key):
    with pytest.raises(ValueError, match=f"config: {key}"):
        from_dict({"midvein": "rod", **changes})
