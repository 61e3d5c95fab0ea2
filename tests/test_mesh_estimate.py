"""The mesh-size guard's estimate of the unknowns, against the real count of gmsh's meshes.

Tolerance: within 20 % (the guard only needs to tell a 10^4-unknown leaf from a 10^8 one).
``PYTHONPATH=. python tests/test_mesh_estimate.py`` prints estimate, real count and ratio per leaf.
Marked mpi: the counts are global.
"""

import leafshell  # noqa: F401  (orders the FEniCSx imports)
import pytest
from mpi4py import MPI

from leafshell.leaf.geometry.outline import ovate_outline
from leafshell.leaf import config as lc
from leafshell.leaf.mesh_estimate import estimate_dofs

LEAVES = {
    "coarse koiter": dict(R=0.5, h_lamina=2.0),
    "default": {},
    "coarse naghdi": dict(model="naghdi", R=0.5, h_lamina=2.0),
    "isotropic strip, fvk": dict(model="fvk", h=0.1, R=1.0, h_lamina=2.0, mesh_grading=1.0, vein_cell_aspect=1.0),
    "ellipse": dict(shape="ellipse", R=0.5, h_lamina=1.0),
    "graded": dict(R=0.5, h_lamina=0.5, mesh_grading=1.0),
    "ovate outline": dict(shape="outline", outline=ovate_outline(10, 20).tolist(), R=0.5, h_lamina=1.5),
    "tapered": dict(R=0.5, taper_tip=0.1, h_lamina=1.5),
    "refined edge": dict(R=0.5, h_lamina=2.0, h_edge=0.5, mesh_grading=0.5),
    "ellipse, refined edge": dict(shape="ellipse", R=0.5, h_lamina=2.0, h_edge=0.6, mesh_grading=0.5),
    "steep refined edge": dict(R=0.5, h_lamina=2.0, h_edge=0.25, mesh_grading=1.0),
    "physics, thin strip": dict(h=0.005, R=0.5, h_lamina=2.0, mesh_grading=0.5),  # 13 cells across the strip
    "edge waves": dict(h=0.05, R=0.5, h_lamina=2.0, mesh_grading=0.5, eps0_max=0.05, mesh_sizing="edge-waves"),
}


def real_dofs(c) -> int:
    from leafshell.runtime.compat import dolfinx
    from leafshell.leaf.geometry.leaf_mesh import leaf_mesh
    from leafshell.leaf.scenario import mesh_arguments, model_options
    from leafshell.shell.models import get_model

    lm = leaf_mesh(**mesh_arguments(c), comm=MPI.COMM_WORLD)
    V = dolfinx.fem.functionspace(lm.mesh, get_model(c.model)(**model_options(c)).element(lm.mesh))
    return V.dofmap.index_map.size_global * V.dofmap.index_map_bs


@pytest.mark.mpi
@pytest.mark.parametrize("name", LEAVES)
def test_estimate_is_within_20_percent(name):
    c = lc.from_dict(LEAVES[name])
    estimate, real = estimate_dofs(c), real_dofs(c)
    assert real == pytest.approx(estimate, rel=0.20), (estimate, real)


def test_the_guard_refuses_before_meshing_and_max_dofs_raises_it():
    from leafshell.errors import UserError
    from leafshell.leaf.mesh_estimate import check_size

    tiny = lc.from_dict(dict(h_lamina=0.002))
    with pytest.raises(UserError, match="about 1,464,913,029 unknowns"):
        check_size(tiny)
    assert check_size(lc.from_dict(dict(h_lamina=0.002, max_dofs=2 * 10**9))) == 1464913029
    assert check_size(lc.from_dict({})) == estimate_dofs(lc.from_dict({}))


if __name__ == "__main__":
    print(f"{'leaf':24s} {'estimate':>9s} {'real':>7s} real/estimate")
    for name, values in LEAVES.items():
        c = lc.from_dict(values)
        e, r = estimate_dofs(c), real_dofs(c)
        print(f"{name:24s} {e:9d} {r:7d} {r / e:.3f}")
