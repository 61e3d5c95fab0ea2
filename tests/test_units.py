"""A thin leaf through its bifurcation is the same leaf at E = 1 and E = 1e6 and in mm and in m:
every decision of the continuation (tolerances, steps, switch points, amplitudes, pins) is
relative to the problem's own scales."""

from dataclasses import replace

import pytest

from leafshell.leaf.config import validate
from leafshell.leaf.studies.paper import coarse_leaf, paper_midvein
from leafshell.leaf.options import continuation_options
from leafshell.leaf.scenario import build_leaf
from leafshell.solve.continuation import Continuation

LENGTHS = ("W", "L", "h", "R", "h_lamina", "strip_thickness")


def thin_leaf(E_l, length_unit):
    """The cheap thin leaf (h/W = 1e-3, B_v/B_l = 100) with moduli scaled to E_l and lengths
    multiplied by length_unit (1e-3: mm -> m)."""
    c = paper_midvein(coarse_leaf(h=0.01, eps0_max=0.002, h_lamina=3.5, vein_cell_aspect=4.0,
                                  mesh_sizing="options"), 100.0)  # the cheap mesh as given (4 cells across)
    f = E_l / c.E_l
    return validate(replace(c, E_l=E_l, E_v=c.E_v * f, strip_modulus=c.strip_modulus * f,
                               **{k: getattr(c, k) * length_unit for k in LENGTHS}))


def follow(E_l, length_unit):
    cfg = thin_leaf(E_l, length_unit)
    leaf = build_leaf(cfg)
    cont = Continuation(leaf.problem, leaf.eps0, options=continuation_options(cfg, progress=False), name="eps0")
    path = cont.run(cfg.eps0_max)
    energy_unit = E_l * length_unit**3
    return path, [(r.kind, r.parameter, r.stable, r.negative, r.max_deflection / cfg.W, r.energy / energy_unit)
                  for r in path.records]


@pytest.fixture(scope="module")
def reference():
    return follow(1.0, 1.0)


@pytest.mark.parametrize("E_l, length_unit", [(1e6, 1.0), (30.0, 1e-3)], ids=["E=1e6", "metres"])
def test_the_same_path_in_other_units(reference, E_l, length_unit):
    ref_path, ref = reference
    path, rows = follow(E_l, length_unit)
    assert any(r[0] == "switch" for r in ref) and all(r[2] for r in ref)  # buckled and stable throughout
    assert len(rows) == len(ref)
    for a, b in zip(rows, ref):
        assert a[0] == b[0] and a[2] == b[2] and a[3] == b[3]
        # the critical point's bracket is placed by regula falsi on eigenvalues of states that
        # Newton converged to snes_rtol = 1e-9 (its Krylov solves to 1e-9): its points agree to
        # that order (measured 1.3e-9 apart on one machine, 0 on another), not to round-off
        assert a[1] == pytest.approx(b[1], rel=1e-7)
        assert a[4] == pytest.approx(b[4], rel=1e-6, abs=1e-12)
        assert a[5] == pytest.approx(b[5], rel=1e-6, abs=1e-15)
    assert path.critical[0]["parameter"] == pytest.approx(ref_path.critical[0]["parameter"], rel=1e-6)
