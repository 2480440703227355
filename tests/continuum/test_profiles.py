# SPDX-License-Identifier: GPL-2.0-or-later
"""Profiles (2.1), (2.2) and the docs/model.md §6 numbers."""
import numpy as np
import pytest

from continuum import profiles as pr
from continuum.solvers import solve_full, solve_simplified


def test_reference_shear_rate_and_velocity_scale():
    gc = pr.reference_shear_rate(0.018, 8.9e-3)          # V = 0.018 m/s, W_top = 8.9 mm
    assert gc == pytest.approx(0.360, abs=5e-4)
    assert 0.018 / (2.2e-3 * gc) == pytest.approx(22.73, abs=0.01)   # V* = V/(d_p gdot_c^s)


def test_gdot_max_12089_at_the_floor():
    # sqrt(2/pi) V/W_min; the quoted 12.089 lies between V* = 22.727 (unrounded) and 22.73
    V = 0.018 / (2.2e-3 * pr.reference_shear_rate(0.018, 8.9e-3))
    assert pr.gdot_max(V=V) == pytest.approx(12.089, abs=2.5e-3)
    assert pr.gdot_max() == pytest.approx(12.089, abs=2e-3)
    z = np.linspace(0, 8, 101)
    g = pr.shear_rate(0.0, pr.band_width(z))
    assert g.max() == pytest.approx(12.089, abs=2e-3)


def test_paper_cfl_0585():
    # C_liq gdot_max dt / h^2 with h = 0.08 (dz of the paper grid)
    assert pr.cfl_number(3.099, pr.gdot_max(), 1e-4, 0.08) == pytest.approx(0.585, abs=5e-4)
    r = solve_full(times=[2e-4], scheme="paper")           # two paper steps on 400 x 100
    assert r.info["cfl_z"] == pytest.approx(0.585, abs=5e-4)
    assert r.info["cfl_x"] == pytest.approx(0.5850 * (0.08 / 0.075) ** 2, rel=1e-3)
    assert r.info["substeps"] == 1 and r.info["positivity_number"] <= 1


def test_band_width_shape_and_floor():
    z = np.linspace(0, 8, 801)
    W = pr.band_width(z)
    assert W[0] == 1.5 and W[-1] == pytest.approx(4.0)
    assert np.all(np.diff(W) >= 0) and W.min() == 1.5
    assert pr.band_width(3.6) == pytest.approx(3.0, abs=0.15)
    assert pr.band_width(5.4) == pytest.approx(3.5, abs=0.15)
    assert pr.band_width(0.0, W_min=0.1) == 0.1


def test_conventions_paper_is_sqrt2_times_erf_derivative():
    x = np.linspace(-10, 10, 20001)
    W, V = 2.5, 22.73
    from scipy.special import erf
    vy = 0.5 * V * erf(x / W)
    num = np.gradient(vy, x)
    assert np.allclose(pr.shear_rate(x, W, V, "erf"), num, atol=1e-6)
    assert np.allclose(pr.shear_rate(x, W, V, "paper"), np.sqrt(2) * pr.shear_rate(x, W, V, "erf"))
    with pytest.raises(ValueError, match="convention"):
        pr.shear_rate(x, W, V, "bogus")


@pytest.mark.parametrize("W", [1.5, 3.0, 4.0])
def test_initial_peak_sqrt15_W_is_argmax_of_gdot_curvature(W):
    x = np.linspace(0, 5 * W, 200001)
    g2 = np.gradient(np.gradient(pr.shear_rate(x, W), x), x)
    assert x[np.argmax(g2[10:-10]) + 10] == pytest.approx(np.sqrt(1.5) * W, rel=1e-4)
    assert pr.initial_peak_location(W) == pytest.approx(np.sqrt(1.5) * W)


def test_centroid_after_one_step_is_sqrt2_W_not_x_c0():
    from continuum.features import peak_location
    W = 3.0
    r = solve_simplified(times=[1e-4], W=W, nx=1600, scheme="paper", dt=1e-5)
    xc = peak_location(r.x, r.Q[-1], 6.9e-3)
    assert xc == pytest.approx(np.sqrt(2.0) * W, rel=5e-3)
    assert abs(xc - np.sqrt(1.5) * W) > 0.1 * W
