# SPDX-License-Identifier: GPL-2.0-or-later
"""C_liq calibration on a synthetic continuum truth (known C_liq) and its uncertainty."""
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from continuum.grid import interp_matrix, regrid
from workflow.analysis.calibrate import calibrate
from workflow.analysis.continuum_setup import ScaledSolution
from coarse_grain.smoothing import fold
from workflow.analysis.inputs import load

sys.path.insert(0, str(Path(__file__).parent))   # works with any pytest --import-mode
from wf_synthetic import make_run  # noqa: E402


@pytest.mark.parametrize("C_erf", [0.7, 2.0])
def test_recovers_c_liq_within_1_percent(tmp_path, C_erf):
    run = make_run(tmp_path / "syn", C_true=C_erf, noise=0.003)     # a truth in the erf convention
    dem = load(run)
    cal = calibrate(dem, nx=60, nz=24, estimators=("field",))
    C_true = C_erf / math.sqrt(2)                                    # C_liq is the paper's convention
    assert cal.convention == "paper" and cal.C_liq_erf == pytest.approx(math.sqrt(2) * cal.C_liq)
    assert not cal.smoothing["applied"]               # a hand-written field (no kernel): compared as is
    assert abs(cal.C_liq - C_true) / C_true < 0.01
    # a real uncertainty: positive, small, and covering the truth within 5 sigma
    assert 0 < cal.C_liq_err < 0.05 * C_true
    assert abs(cal.C_liq - C_true) < 5 * cal.C_liq_err + 1e-3 * C_true
    assert cal.C_liq_m2 == pytest.approx(cal.C_liq * 1e-6)
    assert cal.scales["time_scale_s"] > 0 and not cal.fit.at_bound


def test_noise_raises_the_uncertainty(tmp_path):
    # the Gauss-Newton error grows with the noise (~ linearly); the reported error is never below it
    lo = calibrate(load(make_run(tmp_path / "a", noise=0.01)), nx=60, nz=24, estimators=("field",))
    hi = calibrate(load(make_run(tmp_path / "b", noise=0.05)), nx=60, nz=24, estimators=("field",))
    assert hi.C_liq_err_jacobian > 3 * lo.C_liq_err_jacobian
    for c in (lo, hi):
        assert c.C_liq_err >= c.C_liq_err_jacobian and c.C_liq_err_bootstrap > 0


def test_scaled_time_identity():
    # Q(t; C) = Q(C t; 1): interpolation in s reproduces the grid values exactly
    s = np.array([0.0, 1.0, 2.0, 4.0])
    F = np.arange(8.0).reshape(4, 2) ** 2
    m = ScaledSolution(s=s, F=F)
    assert np.allclose(m.at([2.0, 4.0]), F[2:])
    assert np.allclose(m.at([3.0]), 0.5 * (F[2] + F[3]))
    with pytest.raises(ValueError, match="beyond the solved range"):
        m.at([5.0])


def test_interpolation_and_folding():
    src = np.linspace(0, 1, 5)
    M = interp_matrix(src, np.array([0.0, 0.125, 1.0, 2.0]))
    assert np.allclose(M.sum(axis=1), 1)
    assert np.allclose(M @ (3 * src + 1), [1, 1.375, 4, 4])     # linear exact, clamped outside
    F = np.outer(np.linspace(0, 1, 3), np.linspace(0, 2, 4))
    assert np.allclose(regrid(F, np.linspace(0, 2, 4), np.linspace(0, 1, 3), np.linspace(0, 2, 4),
                              np.linspace(0, 1, 3)), F)
    x = np.array([-1.5, -0.5, 0.5, 1.5])
    xh, Fh = fold(x, np.array([[1.0, 2.0, 4.0, 8.0]]))
    assert np.allclose(xh, [0.5, 1.5]) and np.allclose(Fh, [[3.0, 4.5]])
