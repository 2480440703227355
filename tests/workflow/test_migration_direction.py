# SPDX-License-Identifier: GPL-2.0-or-later
"""Migration into the band, or none, is a result (the demo cell at friction 0.01 wetted its band
centre from 1.14 to 1.30 Q0 and the field fit pinned at its lower bound): calibrate says which
way the liquid goes and whether C_liq is resolved."""
import sys
from pathlib import Path

import h5py
import numpy as np

from workflow import layout
from workflow.analysis.calibrate import calibrate
from workflow.analysis.estimators.drain import direction
from workflow.analysis.inputs import load

sys.path.insert(0, str(Path(__file__).parent))   # works with any pytest --import-mode
from wf_synthetic import make_run  # noqa: E402


def test_direction_of_the_band_centre_liquid():
    rng = np.random.default_rng(0)
    t = np.linspace(0, 1, 17)
    noise = 0.005 * rng.standard_normal(t.size)
    assert direction(1.0 - 0.4 * t + noise)["direction"] == "outward"
    assert direction(1.14 + 0.16 * t + noise)["direction"] == "inward"
    assert direction(1.0 + noise)["direction"] == "none"
    assert direction([1.0, 0.9])["direction"] == "none"          # too few windows to tell


def test_calibrate_reports_the_direction(tmp_path):
    out = calibrate(load(make_run(tmp_path / "out")), estimators=("field",), n_boot=0)
    assert out.migration["direction"] == "outward" and out.C_liq_resolved and not out.C_liq_note
    run = make_run(tmp_path / "in")
    with h5py.File(layout.cg_file(run), "r+") as f:            # wet the band centre instead of draining it
        Q = f["Q"][()]
        x = f["x"][()]
        centre = np.abs(x) < 2.5e-3
        ramp = np.linspace(0.0, 0.3, Q.shape[0])[:, None, None]
        Q[:, :, centre] = Q[:1, :, centre] * (1 + ramp)
        f["Q"][...] = Q
    inward = calibrate(load(run), estimators=("field",), n_boot=0)
    assert inward.migration["direction"] == "inward"
    assert inward.C_liq_resolved is False and "into the band" in inward.C_liq_note
