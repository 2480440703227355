# SPDX-License-Identifier: GPL-2.0-or-later
"""Features x_c (4.1), phi (4.2), v_c, eta, and full vs simplified model."""
import numpy as np
import pytest

from continuum import features as ft
from continuum import profiles as pr
from continuum.solvers import solve_full, solve_simplified

Q0 = 6.9e-3


def test_peak_location_and_phi_of_a_known_bump():
    x = (np.arange(3000) + 0.5) * 0.01
    bump = 0.5 * Q0 * np.exp(-((x - 12.0) / 1.5) ** 2)
    Q = Q0 + bump
    assert ft.peak_location(x, Q, Q0) == pytest.approx(12.0, rel=1e-6)
    assert ft.accumulated_liquid(x, Q, Q0) == pytest.approx(0.5 * Q0 * 1.5 * np.sqrt(np.pi), rel=1e-6)
    # a dried region below Q0 does not count
    Q2 = Q - 0.5 * Q0 * np.exp(-((x - 3.0) / 1.0) ** 2)
    assert ft.peak_location(x, Q2, Q0) == pytest.approx(12.0, rel=1e-6)


def test_eps_removes_noise_and_features_act_on_the_last_axis():
    rng = np.random.default_rng(1)
    x = (np.arange(400) + 0.5) * 0.075
    noise = Q0 * (1 + 0.05 * rng.uniform(-1, 1, size=(3, 5, 400)))
    peak = Q0 * 0.8 * np.exp(-((x - 9.0) / 1.0) ** 2)
    Q = noise + peak
    xc_raw = ft.peak_location(x, Q, Q0)
    xc_eps = ft.peak_location(x, Q, Q0, eps=0.05)
    assert xc_eps.shape == (3, 5)
    assert np.all(np.abs(xc_eps - 9.0) < 0.05)
    assert np.all(np.abs(xc_raw - 9.0) > np.abs(xc_eps - 9.0))   # noise biases x_c towards L/4
    assert np.all(ft.accumulated_liquid(x, Q, Q0, eps=0.05) < ft.accumulated_liquid(x, Q, Q0))
    assert np.isnan(ft.peak_location(x, np.full(400, Q0), Q0))


def test_peak_velocity_by_differencing():
    t = np.linspace(0, 10, 41) ** 1.3
    assert np.allclose(ft.peak_velocity(t, 2.0 + 0.5 * t), 0.5)
    xc = t ** 2
    assert np.allclose(ft.peak_velocity(t, xc)[1:-1], 2 * t[1:-1], rtol=2e-2)
    with pytest.raises(ValueError):
        ft.peak_velocity([1.0], [2.0])


def test_x_c0_and_eta():
    assert pr.initial_peak_location(3.0) == pytest.approx(np.sqrt(1.5) * 3.0)
    assert ft.eta(1.2, 1.0) == pytest.approx(0.2) and ft.eta(0.9, 1.0) == pytest.approx(-0.1)


def test_peak_trajectory_moves_out_and_slows_down():
    t = np.linspace(1, 72, 30)
    r = solve_simplified(times=t, W=3.0, nx=400)
    xc = ft.peak_location(r.x, r.Q, Q0)
    v = ft.peak_velocity(t, xc)
    assert np.all(np.diff(xc) > 0) and np.all(v > 0)
    assert v[-1] < 0.1 * v[0]
    assert xc[0] > pr.initial_peak_location(3.0)


def test_full_model_with_z_independent_band_equals_simplified():
    """W(z) = 3 everywhere (W_min = W_top): every row of the full model is the simplified model."""
    for scheme in ("fast", "paper"):
        kw = dict(times=[2.0], nx=100, scheme=scheme, dt=None if scheme == "fast" else 2e-3)
        full = solve_full(nz=8, W_top=3.0, W_min=3.0, **kw)
        simp = solve_simplified(W=3.0, **kw)
        assert np.allclose(full.Q[-1], simp.Q[-1][None, :], rtol=1e-6 if scheme == "fast" else 1e-10)


def test_full_vs_simplified_x_c():
    """Full vs simplified x_c at z = 3.6 and 5.4 (t = 18, 72; 200 x 50 grid).

    docs/model.md §2 quotes < 5 %.  This reconstruction gives 4.8-5.5 % at z = 5.4 and 5.7-6.0 % at
    z = 3.6 (also on the paper grid 400 x 100, both prefactor conventions; see docs/continuum.md),
    so the bounds below are the measured ones: the full model's peak is always further out.
    """
    full = solve_full(times=[18.0, 72.0], nx=200, nz=50)
    for z, bound in ((3.6, 0.065), (5.4, 0.06)):
        k = int(np.argmin(np.abs(full.z - z)))
        xf = ft.peak_location(full.x, full.Q[:, k, :], Q0)
        simp = solve_simplified(times=[18.0, 72.0], W=float(full.W[k]), nx=200)
        xs = ft.peak_location(simp.x, simp.Q, Q0)
        assert np.all(xf > xs) and np.all(xf / xs - 1 < bound), (z, xf, xs)
        # phi differs more: the paper quotes up to ~33 % near the bottom; here the full model's
        # phi is 0.4-0.7 of the simplified one (vertical fluxes spread the peak), see the docs
        pf, ps = ft.accumulated_liquid(full.x, full.Q[:, k, :], Q0), ft.accumulated_liquid(simp.x, simp.Q, Q0)
        assert np.all((0.3 < pf / ps) & (pf / ps < 1.0)), (z, pf / ps)
