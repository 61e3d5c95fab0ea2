"""scripts/cylinder_section.py: the midvein cylinder's section as a plane-strain disc pulled at
its sides, against the exact solution of a disc under two opposite point loads."""

import importlib.util
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("cylinder_section", ROOT / "scripts" / "cylinder_section.py")
cs = sys.modules.setdefault("cylinder_section", importlib.util.module_from_spec(_spec))
_spec.loader.exec_module(cs)


def test_the_centre_strain_is_the_point_load_disc_s():
    """Two opposite point loads P (per unit thickness) pulling a disc of radius R apart give
    at its centre sigma_xx = 3P / (pi R), sigma_yy = -P / (pi R) (Hondros' solution as the arc
    shrinks; an arc of 0.1 R changes them by 0.2 %); plane strain turns them into eps_xx. The
    section's mean eps_xx within R/10 of the centre (where the stress varies by about 1 %)
    is within 1 % of it (-0.6 % measured)."""
    R, E, nu, P = 1.0, 1.0, 0.3, 1.0
    r = cs.section(R, E, nu, 0.1 * R, P)
    sx, sy = 3 * P / (math.pi * R), -P / (math.pi * R)
    exact = ((1 - nu**2) * sx - nu * (1 + nu) * sy) / E
    assert abs(r["centre_strain"] / exact - 1) < 0.01, (r, exact)
    assert r["stretch"] > 0 and r["largest_strain"] > r["centre_strain"]
