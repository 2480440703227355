# SPDX-License-Identifier: GPL-2.0-or-later
"""The shipped seed-2 run (validation/paper72_s2, re-run with the current code) reproduces the
seed-2 run of the forecast trade (validation/paper72/forecast.json, an earlier code): the same
C* on its whole run and on its first 20 s (validation/paper72_s2/README.md says so)."""
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def shipped(folder: str, name: str) -> dict:
    from workflow.reference.verify import verify
    verify(ROOT / "validation" / folder)
    return json.loads((ROOT / "validation" / folder / name).read_text())


def test_seed_2_rerun_reproduces_the_trade_seed_2():
    cal = shipped("paper72_s2", "calibration.json")
    trade = shipped("paper72", "forecast.json")
    whole = [r for r in trade["whole_run"] if r["calibrated_on"] == "paper72-s2" and r["kind"] == "own"]
    first = [r for r in trade["forecasts"] if r["calibrated_on"] == "paper72-s2" and r["kind"] == "own"
             and r["T_s"] == cal["until_s"] and r["estimator"] == "field" and r["band"] == "run"]
    assert len(whole) == 1 and len(first) == 1
    assert cal["C_liq_whole_run"] == pytest.approx(whole[0]["C_liq"], rel=1e-8)
    assert cal["estimators"]["field"]["C_liq"] == pytest.approx(first[0]["C_liq"], rel=1e-8)
    assert cal["C_liq"] == cal["estimators"]["field"]["C_liq"]
