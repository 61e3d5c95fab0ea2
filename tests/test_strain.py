"""Mid-surface strain and membrane stress of sampled surfaces against exact values."""

import numpy as np
import pytest

from leafshell.analysis.strain import membrane_fields

X_GRID = np.linspace(-10, 10, 81)
Y_GRID = np.linspace(-5, 5, 41)
R, E_L, E_V, NU = 0.25, 30.0, 900.0, 0.48


def grid():
    return np.meshgrid(X_GRID, Y_GRID, indexing="ij")


def test_uniform_shrink_is_stress_free_in_the_lamina_and_strains_the_vein():
    eta = 0.9
    x, y = grid()
    X = np.stack([eta * x, eta * y, 0 * x], axis=-1)
    f = membrane_fields(X_GRID, Y_GRID, X, eps0=1 - eta, R=R, E_lamina=E_L, E_vein=E_V, nu=NU)
    vein = np.abs(Y_GRID) < R
    assert np.allclose(f.eps_x, eta - 1, atol=1e-12)
    lam = ~vein & np.isfinite(f.sigma_xx[0])
    assert np.allclose(f.sigma_xx[:, lam], 0, atol=1e-10) and np.allclose(f.sigma_yy[:, lam], 0, atol=1e-10)
    e = (eta ** 2 - 1) / 2  # equibiaxial Green strain of the vein (target eta = 1)
    stencil_ok = np.isfinite(f.sigma_xx[0])
    assert np.allclose(f.sigma_xx[:, vein & stencil_ok], E_V / (1 - NU) * e, rtol=1e-12)
    # rows whose y-differences straddle the midvein edge are masked, the others are not
    assert 0 < np.count_nonzero(~stencil_ok) <= 4


@pytest.mark.parametrize("radius", [5.0, 20.0])
def test_rolling_into_a_cylinder_does_not_stretch(radius):
    x, y = grid()
    X = np.stack([radius * np.sin(x / radius), y, radius * (1 - np.cos(x / radius))], axis=-1)
    f = membrane_fields(X_GRID, Y_GRID, X, eps0=0.0, R=R, E_lamina=E_L, E_vein=E_V, nu=NU)
    h = X_GRID[1] - X_GRID[0]
    # central differences: sqrt(a_11) = sinc-like error ~ h^2 / (6 radius^2) inside, first order at the ends
    inside = slice(1, -1)
    assert np.max(np.abs(f.eps_x[inside])) <= 1.01 * h ** 2 / (6 * radius ** 2)
    assert np.max(np.abs(f.eps_x[inside])) >= 0.99 * h ** 2 / (6 * radius ** 2)  # the exact difference error
    # membrane stress from that strain only: E nu / (1 - nu^2) h^2 / (6 radius^2), the vein the stiffer
    assert np.nanmax(np.abs(f.sigma_yy[inside])) <= E_V / (1 - NU ** 2) * NU * h ** 2 / (6 * radius ** 2) * 1.01


def test_uniaxial_stretch_gives_the_plane_stress_law():
    lam = 1.02
    x, y = grid()
    X = np.stack([lam * x, y, 0 * x], axis=-1)
    f = membrane_fields(X_GRID, Y_GRID, X, eps0=0.0, R=R, E_lamina=E_L, E_vein=E_V, nu=NU)
    e11 = (lam ** 2 - 1) / 2
    lamina = (np.abs(Y_GRID) >= R) & np.isfinite(f.sigma_xx[0])
    assert np.allclose(f.sigma_xx[:, lamina], E_L / (1 - NU ** 2) * e11, rtol=1e-12)
    assert np.allclose(f.sigma_yy[:, lamina], E_L / (1 - NU ** 2) * NU * e11, rtol=1e-12)
    assert np.allclose(f.eps_x, lam - 1, atol=1e-12)
