# SPDX-License-Identifier: GPL-2.0-or-later
"""erf fits of v_y(x) -> W(z) and the (2.1) fit, on data with known answers."""
import math

import numpy as np
import pytest

from cg_synth import atoms_cols, lattice, snapshot_text, write
from coarse_grain.fields import CGConfig
from coarse_grain.fits import (band_width_model, erf_profile, fit_band_width, fit_erf_profile,
                               fit_shear_band, fitted_shear_rate)
from coarse_grain.pipeline import coarse_grain


def test_erf_fit_recovers_W_within_its_uncertainty():
    rng = np.random.default_rng(11)
    x = np.linspace(-0.03, 0.03, 201)
    W, U, sigma = 4e-3, 0.018, 1e-3
    pulls = []
    for _ in range(40):
        v = erf_profile(x, 0.0005, U, 0.0003, W) + rng.normal(0, sigma, x.size)
        f = fit_erf_profile(x, v)
        assert f.ok
        pulls.append((f.W - W) / f.W_err)
    pulls = np.array(pulls)
    assert np.all(np.abs(pulls) < 4)
    assert 0.5 < np.mean(np.abs(pulls) < 1) < 0.9   # ~68 % within one sigma: errors are honest
    assert abs(np.mean(pulls)) < 0.6


def test_erf_fit_is_robust_to_outliers():
    rng = np.random.default_rng(5)
    x = np.linspace(-0.03, 0.03, 201)
    W, U = 4e-3, 0.018
    v = erf_profile(x, 0.0, U, 0.0, W) + rng.normal(0, 5e-4, x.size)
    bad = rng.choice(x.size, 10, replace=False)
    v[bad] += rng.choice([-1, 1], 10) * 0.05   # 5 % wild points
    v[::37] = np.nan                            # and some holes
    f = fit_erf_profile(x, v)
    assert f.ok and abs(f.W - W) < 4 * f.W_err and abs(f.W - W) < 0.05 * W


def test_flat_or_short_profiles_are_reported_not_fitted():
    x = np.linspace(0, 1, 50)
    assert not fit_erf_profile(x, np.ones(50)).ok
    assert not fit_erf_profile(x[:5], x[:5]).ok


def test_band_width_fit_recovers_parameters():
    rng = np.random.default_rng(2)
    z = np.linspace(0.3, 8.0, 40) * 2.2e-3
    truth = dict(W_top=4 * 2.2e-3, H=8 * 2.2e-3, alpha=0.88)
    Wz = band_width_model(z, **truth)
    err = 0.02 * Wz + 1e-5
    b = fit_band_width(z, Wz + rng.normal(0, err), err)
    assert b.ok
    for k in truth:
        assert abs(getattr(b, k) - truth[k]) < 4 * getattr(b, k + "_err"), (k, getattr(b, k), truth[k])
    # the paper's numbers: W(3.6) ~ 3, W(5.4) ~ 3.5 (in d_p) for (4, 8, 0.88)
    assert band_width_model(3.6, 4, 8, 0.88) == pytest.approx(3.0, abs=0.1)
    assert band_width_model(5.4, 4, 8, 0.88) == pytest.approx(3.6, abs=0.1)


def test_a_band_that_does_not_narrow_is_not_a_fit():
    """A W(z) that grows linearly, slowly, has no filling height: the fit converges to a huge H
    with a huge error (H = 37 m +- 1.4e5 here, 36 m +- 1.5e5 on a real run), which must not be ok."""
    rng = np.random.default_rng(3)
    z = np.linspace(0.3, 8.0, 40) * 2.2e-3
    W = (2.5 + 0.02 * z / 2.2e-3) * 2.2e-3
    err = 0.02 * W
    b = fit_band_width(z, W + rng.normal(0, err), err)
    assert not b.ok
    assert "not determined" in b.reason or "does not narrow" in b.reason


def _erf_dumps(tmp_path, W, U, noise, w, n_snap=4, seed=0):
    rng = np.random.default_rng(seed)
    box = [(-0.03, 0.03), (0.0, 0.01), (0.0, 0.016)]
    for s in range(n_snap):
        p = lattice(box, 1.0e-3, jitter=0.3e-3, rng=rng)
        vy = erf_profile(p[:, 0], 0.0, U, 0.0, W) + rng.normal(0, noise, len(p))
        write(tmp_path / f"atoms.{s * 100}.txt", snapshot_text(s * 100, box, atoms_cols(
            p[:, 0], p[:, 1], p[:, 2], vy=vy, radius=0.45e-3)))
    cfg = CGConfig(width=w, nx=120, nz=16, window=n_snap)
    return coarse_grain(sorted(map(str, tmp_path.glob("atoms.*.txt"))), None, cfg, progress=False)


def test_erf_velocity_field_of_particles_W_recovered_within_uncertainty(tmp_path):
    W, U, w = 5e-3, 0.02, 1.0e-3
    cg = _erf_dumps(tmp_path, W, U, noise=0.004, w=w)
    raw = fit_shear_band(cg, bed_fraction=0.5)
    dec = fit_shear_band(cg, bed_fraction=0.5, deconvolve=True)
    assert len(dec.z) >= 8
    smeared = math.sqrt(W ** 2 + 2 * w ** 2)   # erf smoothed by a Gaussian of std w
    inner = [i for i, z in enumerate(raw.z) if 3 * w < z < 0.016 - 3 * w]  # away from the plates
    for i in inner:
        assert abs(raw.W[i] - smeared) < 3 * raw.W_err[i], (raw.z[i], raw.W[i], smeared, raw.W_err[i])
    for i in [i for i, z in enumerate(dec.z) if 3 * w < z < 0.016 - 3 * w]:
        assert abs(dec.W[i] - W) < 3 * dec.W_err[i]
        assert dec.U[i] == pytest.approx(U, rel=0.05)
    gd = fitted_shear_rate(cg.x, np.array(dec.z), dec, use_model=False)
    assert gd.shape == (len(dec.z), cg.x.size)
    # the fitted shear rate is the derivative of the fitted profile, peak U/(sqrt(pi) W)
    assert gd.max() == pytest.approx(np.mean(np.abs(dec.U)) / (math.sqrt(math.pi) * min(dec.W)), rel=0.05)


def test_fitted_shear_rate_forms():
    from coarse_grain.fits import BandFit, ShearBandFit
    fit = ShearBandFit(z=[1.0], W=[2.0], W_err=[0.1], U=[1.0], xc=[0.0], rows=[0],
                       band=BandFit(True, 4.0, 8.0, 0.88), z0=0.0, kernel_width=1.0, deconvolved=False)
    x = np.linspace(-5, 5, 101)
    g_erf = fitted_shear_rate(x, np.array([8.0]), fit, V=1.0)
    g_pap = fitted_shear_rate(x, np.array([8.0]), fit, V=1.0, convention="paper")
    assert g_erf[0, 50] == pytest.approx(1.0 / (math.sqrt(math.pi) * 4.0))
    assert g_pap[0, 50] / g_erf[0, 50] == pytest.approx(math.sqrt(2.0))
    # the erf form integrates to V over x (wide domain)
    xw = np.linspace(-60, 60, 4001)
    assert np.trapezoid(fitted_shear_rate(xw, np.array([8.0]), fit, V=1.0)[0], xw) == pytest.approx(1.0, rel=1e-6)
    floor = fitted_shear_rate(x, np.array([0.0]), fit, V=1.0, W_floor=1.5)
    assert floor[0, 50] == pytest.approx(1.0 / (math.sqrt(math.pi) * 1.5))
