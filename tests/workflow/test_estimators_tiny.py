# SPDX-License-Identifier: GPL-2.0-or-later
"""The four C_liq estimators on the real tiny run (DEM with the plugin, its burst, CG, fit)."""
import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
WS = [sys.executable, "-m", "workflow.cli"]

pytestmark = pytest.mark.dem


def ws(args, root):
    r = subprocess.run(WS + list(map(str, args)), cwd=ROOT, capture_output=True, text=True, timeout=900,
                       env={**os.environ, "WETSHEAR_RUNS": str(root)})
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    return r


@pytest.fixture(scope="module")
def tiny_estimates(tiny_run, tmp_path_factory):
    root = tmp_path_factory.mktemp("est") / "runs"
    shutil.copytree(tiny_run / "dem", root / "tiny" / "dem")   # private copy: other tests use tiny_run
    ws(["cg", "tiny", "--no-progress"], root)
    ws(["fit", "tiny"], root)
    r = ws(["calibrate", "tiny", "--estimators", "field,drain,xc,micro", "--json"], root)
    return json.loads(r.stdout), json.loads((root / "tiny" / "calibrate" / "calibration.json").read_text())


def test_four_estimators_on_tiny(tiny_estimates):
    # measured on tiny (paper convention, commit 2c2369b): field 0.0363 +- 0.0022, drain 0.0462 +- 0.0045,
    # xc 0.30 +- 0.09, micro 0.0506 +- 0.0065 (docs/workflow.md quotes an older run: 0.0555, 0.0638, 0.22, 0.0603)
    out, cal = tiny_estimates
    assert out["convention"] == "paper" and set(out["estimators"]) == {"field", "drain", "xc", "micro"}
    assert out["estimators"] == cal["estimators"]                 # calibration.json holds the same
    for name, e in out["estimators"].items():
        assert math.isfinite(e["C_liq"]) and e["C_liq"] > 0, name
        assert math.isfinite(e["C_liq_err"]) and 0 < e["C_liq_err"] < e["C_liq"], name
        assert {"W*1.1", "W*0.9"} <= set(e["conditioning"]), name
    assert {"xc+0.3dp", "xc-0.3dp"} <= set(out["estimators"]["xc"]["conditioning"])
    C = {n: out["estimators"][n]["C_liq"] for n in ("field", "drain", "micro")}
    # field and drain fit the same continuum model to the same CG fields (the whole field, the band
    # centre): they differ by the model's misfit only, drain 10-27 % above field on every shipped
    # run (validation/*/calibration.json), so within 1.5 here
    assert 1 / 1.5 < C["drain"] / C["field"] < 1.5, C
    # micro measures another thing (the hops of the burst at the run's end); the mobility falls with
    # the shear time, so it meets the whole-run fits only on a run as short as tiny's 6 s (docs/workflow.md,
    # "Is C_liq constant?": 0.060 vs 0.055 here, 0.0033 vs 0.013 on paper72's 200 s): within 2
    assert 0.5 < C["micro"] / C["field"] < 2, C
    cond = {n: max(abs(v) for v in out["estimators"][n]["conditioning"].values()) for n in ("field", "xc")}
    assert cond["xc"] > cond["field"]                              # x_c(t) is the ill-conditioned one
    assert cal["C_liq"] == out["estimators"]["field"]["C_liq"] and cal["smoothing"]["applied"]


def test_micro_hop_statistics_on_tiny(tiny_estimates):
    m = tiny_estimates[0]["estimators"]["micro"]
    # measured: nu 0.69 per unit strain of the CG shear rate, <dx^2> 0.178 d_p^2, ~all to bridges,
    # C_hop 0.062, C_self 0.028 (both per unit CG strain), 51 burst snapshots 0.01 s apart
    assert m["snapshots"] == 51 and m["interval_s"] == pytest.approx(0.01, rel=0.01) and m["ruptures"] > 20
    assert 0.2 < m["nu"] < 2 and 0.05 < m["dx2"] < 0.5 and m["bridge_fraction"] > 0.9
    assert m["C_hop"] == pytest.approx(m["nu"] * m["dx2"] / 2)
    assert 0 < m["C_self"] < 0.2 and m["C_sum"] == pytest.approx(m["C_hop"] + m["C_self"])
    # the CG shear rate is below the paper-convention (2.2) rate: C_liq (paper) < C_sum
    assert m["C_liq"] == pytest.approx(m["C_sum"] / m["gdot"]["paper_over_cg"])
    assert 1 < m["gdot"]["paper_over_cg"] < 2.5
