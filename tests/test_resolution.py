"""The edge-wave length the mesh must carry, against the paper's scaling."""

import pytest

from leafshell.leaf.resolution import CELLS_PER_WAVE, Resolution, critical_strain_estimate, edge_wavelength


def test_the_papers_edge_wave_scaling():
    # lambda ~ h^(2/3) eps0^(-1/2) W^(1/3): 1.21 mm for the Fig. 3 leaf at eps0 = 0.1
    assert edge_wavelength(0.075, 10.0, 0.1) == pytest.approx(0.075 ** (2 / 3) * 0.1**-0.5 * 10 ** (1 / 3))
    assert edge_wavelength(0.075, 10.0, 0.1) == pytest.approx(1.2116, rel=1e-4)
    # halving h shortens the waves by 2^(2/3); quartering eps0 doubles them
    assert edge_wavelength(0.0375, 10.0, 0.1) / edge_wavelength(0.075, 10.0, 0.1) == pytest.approx(2 ** (-2 / 3))
    assert edge_wavelength(0.075, 10.0, 0.025) / edge_wavelength(0.075, 10.0, 0.1) == pytest.approx(2.0)
    assert critical_strain_estimate(0.075, 10.0) == pytest.approx(4.5e-3)


def test_coarse_edges_are_warned_about():
    lam = edge_wavelength(0.01, 10.0, 0.02)  # the thin end of Fig. 6 at eps0 = 0.02: 0.71 mm
    assert Resolution(lam, lam / CELLS_PER_WAVE).warnings() == []
    (w,) = Resolution(lam, 1.0).warnings()
    assert "not resolved" in w and f"{lam / CELLS_PER_WAVE:.3g}" in w
