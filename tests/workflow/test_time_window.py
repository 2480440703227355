# SPDX-License-Identifier: GPL-2.0-or-later
"""Windowed calibration (--t-range): restrict() re-bases a run at the window start, and a fit on
a late window of a constant-C truth recovers the same C as the whole run."""
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from workflow.analysis.calibrate import calibrate
from workflow.analysis.inputs import load
from workflow.analysis.time_window import parse_range, restrict
from workflow.errors import UserError

sys.path.insert(0, str(Path(__file__).parent))   # works with any pytest --import-mode
from wf_synthetic import make_run  # noqa: E402

C_ERF = 2.0           # the truth, erf convention; paper convention C_ERF / sqrt(2)


@pytest.fixture(scope="module")
def dem(tmp_path_factory):
    return load(make_run(tmp_path_factory.mktemp("win") / "syn", C_true=C_ERF, times=np.linspace(0, 12, 9)))


def test_restrict_rebases_at_the_last_snapshot_before_t0(dem):
    ts = dem.scales.time_to_si(dem.t)
    w = restrict(dem, 0.5 * (ts[3] + ts[4]), ts[7])
    assert w.t[0] == 0 and w.t.size == 5                       # snapshots 3..7
    assert np.allclose(w.t, dem.t[3:8] - dem.t[3])
    assert np.array_equal(w.Q[0], dem.Q[3]) and w.Q0 == dem.Q0   # Q0 stays the run's
    assert w.raw["t_shear_s"] == pytest.approx(dem.raw["t_shear_s"] + ts[3])
    with pytest.raises(UserError, match="--t-range"):
        restrict(dem, ts[7], ts[8])                              # one snapshot after the start


def test_parse_range_errors():
    assert parse_range("40,100") == (40.0, 100.0)
    for bad in ("40", "100,40", "-1,3", "a,b"):
        with pytest.raises(UserError, match="--t-range"):
            parse_range(bad)


def test_late_window_of_a_constant_C_truth_recovers_C(dem):
    ts = dem.scales.time_to_si(dem.t)
    late = calibrate(dem, smooth=False, estimators=("field", "drain"), n_boot=20,
                     t_range=(ts[4], ts[8])).to_json()
    assert late["t_range"] == [ts[4], ts[8]] and len(late["t"]) == 5
    for name in ("field", "drain"):
        c = late["estimators"][name]["C_liq"]
        assert c == pytest.approx(C_ERF / math.sqrt(2), rel=0.1), name
