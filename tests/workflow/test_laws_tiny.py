# SPDX-License-Identifier: GPL-2.0-or-later
"""Transport laws on the real tiny run (DEM with the plugin, CG, fit): a law's second parameter is
fitted with its error and correlation, a parameter the windows do not determine is refused by
name, bad laws and parameters exit 2 with one line, the law trial selects and scores D(t)."""
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
WS = [sys.executable, "-m", "workflow.cli"]

pytestmark = pytest.mark.dem


def ws(args, root, ok=True):
    r = subprocess.run(WS + list(map(str, args)), cwd=ROOT, capture_output=True, text=True, timeout=900,
                       env={**os.environ, "WETSHEAR_RUNS": str(root)})
    if ok:
        assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    return r


@pytest.fixture(scope="module")
def root(tiny_run, tmp_path_factory):
    root = tmp_path_factory.mktemp("laws") / "runs"
    shutil.copytree(tiny_run / "dem", root / "tiny" / "dem")   # private copy: other tests use tiny_run
    ws(["cg", "tiny", "--no-progress"], root)
    ws(["fit", "tiny"], root)
    return root


def cal(root):
    return json.loads((root / "tiny" / "calibrate" / "calibration.json").read_text())


def test_second_parameter_fitted_with_error_and_correlation(root):
    ws(["calibrate", "tiny", "--law", "immobile", "--estimators", "field,drain"], root)
    c = cal(root)
    f = c["law_fit"]["f_immobile"]
    assert f["determined"] and 0 < f["value"] < 0.95 and 0 < f["err"] < f["value"]
    assert -1 <= f["correlation_with_C"] <= 1
    assert c["setup"]["law"] == "immobile" and c["setup"]["law_params"]["f_immobile"] == f["value"]
    prof = f["profile"]
    k = min(range(len(prof["rss"])), key=prof["rss"].__getitem__)
    assert 0 < k < len(prof["rss"]) - 1                  # an interior minimum of the misfit profile
    assert set(c["estimators"]) == {"field", "drain"}     # the field and drain estimators of the law


def test_fixed_parameter_is_not_fitted_and_zero_is_the_paper_law(root):
    ws(["calibrate", "tiny", "--estimators", "field"], root)
    paper = cal(root)["C_liq"]
    ws(["calibrate", "tiny", "--law", "grain", "--param", "r_grain=0", "--estimators", "field"], root)
    c = cal(root)
    assert "law_fit" not in c and c["setup"]["law_params"] == {"r_grain": 0.0}
    assert c["C_liq"] == pytest.approx(paper, rel=1e-6)


@pytest.mark.parametrize("args,words", [
    (["--law", "nope"], ["unknown law 'nope'", "paper"]),
    (["--law", "immobile", "--param", "f_immobile=1.5"], ["f_immobile", "outside its range"]),
    (["--law", "immobile", "--param", "kappa=1"], ["no parameter kappa"]),
    (["--law", "grain", "--param", "r_grain"], ["NAME=VALUE"]),
    (["--law", "aging"], ["parameter t_age is not determined", "--param t_age="]),
    (["--law", "auto"], ["laws.json missing"]),
])
def test_bad_law_input_exits_2_with_one_line(root, args, words):
    before = (root / "tiny" / "calibrate" / "calibration.json").read_bytes() \
        if (root / "tiny" / "calibrate" / "calibration.json").exists() else None
    r = ws(["calibrate", "tiny", "--estimators", "field", *args], root, ok=False)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and all(w in lines[0] for w in words), lines
    after = (root / "tiny" / "calibrate" / "calibration.json").read_bytes() \
        if (root / "tiny" / "calibrate" / "calibration.json").exists() else None
    assert before == after                               # nothing written


def test_law_trial_scores_x_c_and_D_and_selects(root):
    r = ws(["laws", "tiny", "--calibrate-until", "3", "--laws", "paper,immobile", "--bootstrap", "20", "--json"], root)
    doc = json.loads((root / "tiny" / "laws" / "laws.json").read_text())
    sel = json.loads(r.stdout)
    assert sel == doc["selection"] and sel["reason"]
    for law in ("paper", "immobile"):
        e = doc["entries"][law]
        w = e["whole_run"]["tiny"]
        assert w["x_c_error"] is not None and w["D_error"] is not None and w["D_error"] >= 0
        assert "tiny" in e["own_seed"]
    # the immobile law's profile passes through the paper's law at f = 0: the same C there
    prof = doc["entries"]["immobile"]["whole_run"]["tiny"]["law_fit"]["f_immobile"]["profile"]
    assert prof["values"][0] == 0.0
    assert prof["C_liq"][0] == pytest.approx(doc["entries"]["paper"]["whole_run"]["tiny"]["C_liq"], rel=1e-4)
    if sel["law"] is not None:
        assert doc["entries"][sel["law"]]["held_out"]["passes"]
    ws(["calibrate", "tiny", "--estimators", "field"] + (["--law", "auto"] if sel["law"] else []), root,
       ok=sel["law"] is not None)


def test_forecast_takes_an_undetermined_parameter_from_a_named_prior(root, tmp_path):
    prior = tmp_path / "laws.json"
    prior.write_text(json.dumps({"entries": {"aging": {"whole_run": {
        "tiny": {"params": {"t_age": 999.0}},                     # the forecast's own run: never its own prior
        "tiny-s2": {"params": {"t_age": 4.0}}, "tiny-s3": {"params": {"t_age": 8.0}}}}}}))
    r = ws(["forecast", "tiny", "--calibrate-until", "3", "--law", "aging", "--bootstrap", "20"], root, ok=False)
    assert r.returncode == 2 and "t_age is not determined" in r.stderr
    ws(["forecast", "tiny", "--calibrate-until", "3", "--law", "aging", "--bootstrap", "20", "--prior", prior], root)
    rec = json.loads((root / "tiny" / "forecast" / "forecast_T3_law-aging.json").read_text())
    assert rec["law_prior"]["params"] == {"t_age": 6.0} and rec["law_prior"]["from"] == ["tiny-s2", "tiny-s3"]
    assert rec["law_params"] == {"t_age": 6.0} and "not determined" in rec["law_prior"]["why"]
    assert rec["drain"]["mean_abs_error"] is not None             # D(t) scored beside x_c
