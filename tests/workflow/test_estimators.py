# SPDX-License-Identifier: GPL-2.0-or-later
"""The C_liq estimators on a coarse-grained synthetic truth (known C) and their plumbing."""
import math
import shutil
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from workflow.analysis.calibrate import calibrate
from workflow.analysis.continuum_setup import build_setup
from workflow.analysis.estimators import parse_names
from workflow.analysis.estimators import run as run_estimators
from workflow.analysis.estimators.model import build_context
from workflow.analysis.inputs import load
from workflow.errors import UserError

sys.path.insert(0, str(Path(__file__).parent))   # works with any pytest --import-mode
from wf_cg_truth import make_cg_run  # noqa: E402

C_TRUE = 0.3          # paper convention


@pytest.fixture(scope="module")
def truth_run(tmp_path_factory):
    return make_cg_run(tmp_path_factory.mktemp("cgtruth") / "syn", C_true=C_TRUE, noise=0.01)


@pytest.fixture(scope="module")
def cal(truth_run):
    return calibrate(load(truth_run)).to_json()          # every estimator: micro cannot run here


def test_each_estimator_recovers_the_truth_within_its_uncertainty(cal):
    # measured (noise 1 % Q0): field 0.3012 +- 0.0041, drain 0.2998 +- 0.0066, xc 0.315 +- 0.009
    assert cal["convention"] == "paper" and cal["smoothing"]["applied"]
    for name in ("field", "drain", "xc"):
        e = cal["estimators"][name]
        assert 0 < e["C_liq_err"] < 0.1 * C_TRUE, name
        assert abs(e["C_liq"] - C_TRUE) < 3 * e["C_liq_err"], (name, e["C_liq"], e["C_liq_err"])
        assert e["C_liq_erf"] == pytest.approx(math.sqrt(2) * e["C_liq"], rel=1e-12)
    assert cal["C_liq"] == cal["estimators"]["field"]["C_liq"]
    # the residual is the noise: the kernel-consistent model describes the coarse-grained truth
    assert cal["fit"]["rms_residual"] < 0.012
    # x_c is the ill-conditioned one: W * 1.1 or 0.9 and a 0.3 d_p shift move it by tens of %
    cond = {n: max(abs(v) for v in cal["estimators"][n]["conditioning"].values()) for n in ("field", "xc")}
    assert set(cal["estimators"]["xc"]["conditioning"]) == {"W*1.1", "W*0.9", "xc+0.3dp", "xc-0.3dp"}
    assert cond["xc"] > 0.3 and cond["xc"] > 5 * cond["field"]
    assert cal["estimators_unavailable"]["micro"].endswith("rerun the DEM)")   # no burst dumps


def test_unsmoothed_fit_is_biased_on_a_coarse_grained_truth(truth_run, cal):
    # like with like matters: without the kernel the continuum's sharp peak and drained band
    # are compared with their blurred CG images (measured: C = 0.129, 57 % low)
    raw = calibrate(load(truth_run), estimators=("field",), smooth=False).to_json()
    assert not raw["smoothing"]["applied"]
    assert abs(raw["C_liq"] - C_TRUE) > 10 * raw["C_liq_err"]
    assert raw["fit"]["rms_residual"] > 3 * cal["fit"]["rms_residual"]


def test_convention_switch_is_exactly_sqrt2(truth_run, cal):
    # only C gdot enters: solved with the erf prefactor, the fitted C is sqrt(2) x the paper one
    erf = calibrate(load(truth_run), estimators=("field",), convention="erf").to_json()
    c_erf, c_paper = erf["estimators"]["field"]["fit"]["C"], cal["estimators"]["field"]["fit"]["C"]
    assert erf["fit_convention"] == "erf" and cal["fit_convention"] == "paper"
    assert c_erf / c_paper == pytest.approx(math.sqrt(2), rel=2e-3)
    assert erf["C_liq"] == pytest.approx(cal["C_liq"], rel=2e-3)     # C_liq is the paper's in both
    assert erf["setup"]["convention"] == "paper"                      # so downstream rebuilds match


def test_prediction_starts_at_the_dem_and_smoothing_needs_the_kernel(truth_run, tmp_path):
    dem = load(truth_run)
    ctx = build_context(dem, truth_run, build_setup(dem, convention="paper"))
    assert [s.size for s in ctx.subtimes] == [5] * 7 and ctx.subtimes[0][0] == 0.0
    assert ctx.Q0_level == pytest.approx(0.01, rel=0.01)      # the truth's uniform level, de-smoothed
    P = ctx.model(1.0).predict(0.3)
    assert np.array_equal(P[0], dem.Q[0]) and P.shape == dem.Q.shape
    # a hand-written field without kernel attributes: compared unsmoothed, and said so
    bare = tmp_path / "bare"
    shutil.copytree(truth_run, bare)
    with h5py.File(bare / "cg" / "fields.h5", "a") as f:
        del f.attrs["kernel_width"]
    ctx2 = build_context(load(bare), bare, build_setup(load(bare)))
    assert not ctx2.smooth and "no CG kernel" in ctx2.smoothing_note


def test_estimator_names_and_a_required_micro(truth_run):
    assert parse_names("field,xc") == ["field", "xc"] and parse_names("all") == ["field", "drain", "xc", "micro"]
    with pytest.raises(UserError, match="unknown estimator"):
        parse_names("field,bogus")
    dem = load(truth_run)
    ctx = build_context(dem, truth_run, build_setup(dem))
    assert run_estimators(ctx, ["micro"])[1]["micro"].startswith(str(truth_run / "dem" / "dumps" / "burst"))
    with pytest.raises(UserError, match="no burst dumps"):
        run_estimators(ctx, ["micro"], required=("micro",))


def test_drain_rate_resolved_only_before_the_plateau():
    """drain.rate_resolved: a D(t) that has done most of its drop by the first window measures
    the plateau height, not a rate (the paper-width run at L_y = 8 d_p fits C* = 11 that way)."""
    import numpy as np

    from workflow.analysis.estimators.drain import FIRST_WINDOW_FRACTION_MAX, rate_resolved

    t = np.arange(41.0)
    slow = 0.63 + 0.3 * np.exp(-t / 10.0)          # the DEM's own curve: a 10-window transient
    fast = 0.67 + 0.27 * np.exp(-t / 0.2)          # the continuum at C* = 11: plateau at once
    ok, frac = rate_resolved(slow)
    assert ok and frac == pytest.approx((1 - np.exp(-0.1)) / (1 - np.exp(-4.0)), rel=1e-12)
    ok, frac = rate_resolved(fast)
    assert not ok and frac > FIRST_WINDOW_FRACTION_MAX
    assert rate_resolved(np.full(5, 0.7)) == (False, pytest.approx(float("nan"), nan_ok=True))
    assert not rate_resolved([0.9, 0.8])[0]        # two points: no rate to speak of
