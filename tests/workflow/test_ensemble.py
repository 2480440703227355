# SPDX-License-Identifier: GPL-2.0-or-later
"""Seed-ensemble aggregation (workflow.analysis.ensemble) on synthetic per-seed records, and the
`wetshear ensemble` command on synthetic calibration files."""
import json

import numpy as np
import pytest

from workflow.analysis.ensemble import aggregate, spread_text
from workflow.cli.main import main
from workflow.layout import ROOT

#: the shipped paper72 calibration, whose estimators the tests replace
SHIPPED = json.loads((ROOT / "validation" / "paper72" / "calibration.json").read_text())


def _cal(field, drain, err=0.001):
    return {"estimators": {"field": {"C_liq": field, "C_liq_err": err},
                           "drain": {"C_liq": drain, "C_liq_err": 2 * err}}}


def test_aggregate_mean_sem_spread():
    cals = {"tiny-s1": _cal(0.04, 0.07), "tiny-s2": _cal(0.05, 0.08), "tiny-s3": _cal(0.06, 0.06)}
    ens = aggregate(cals)
    f = ens["estimators"]["field"]
    assert f["n"] == 3 and f["mean"] == pytest.approx(0.05)
    assert f["std"] == pytest.approx(0.01) and f["sem"] == pytest.approx(0.01 / np.sqrt(3))
    assert (f["min"], f["max"]) == (0.04, 0.06) and f["mean_fit_err"] == pytest.approx(0.001)
    assert ens["estimators"]["drain"]["mean_fit_err"] == pytest.approx(0.002)
    assert "xc" not in ens["estimators"]          # absent from every record
    assert "over 3 seeds" in spread_text(ens, "field") and spread_text(ens, "xc") == ""


def test_single_run_has_no_spread():
    ens = aggregate({"a": _cal(0.04, 0.07)})
    assert np.isnan(ens["estimators"]["field"]["std"]) and spread_text(ens, "field") == "0.04 (1 run)"


def test_ensemble_command(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("WETSHEAR_RUNS", str(tmp_path))
    for s, c in ((1, 0.03), (2, 0.05)):
        d = tmp_path / f"tiny-s{s}" / "calibrate"
        d.mkdir(parents=True)
        (d / "calibration.json").write_text(json.dumps({**SHIPPED, **_cal(c, c)}))   # a whole calibration.json
    assert main(["ensemble", "tiny", "--seeds", "1,2"]) == 0
    ens = json.loads((tmp_path / "tiny-ensemble" / "ensemble.json").read_text())
    assert ens["estimators"]["field"]["mean"] == pytest.approx(0.04)
    assert main(["ensemble", "tiny", "--seeds", "1,3"]) == 2       # tiny-s3 not calibrated
    assert "wetshear calibrate tiny-s3" in capsys.readouterr().err
