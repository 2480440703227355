# SPDX-License-Identifier: GPL-2.0-or-later
"""`predict` on known study data: the documented choice (cheapest tier within the tolerance)."""
import json
import subprocess
import sys

import pytest

from workflow.errors import UserError
from workflow.analysis.predict import predict

ROOT = __import__("pathlib").Path(__file__).resolve().parents[2]


def tier(name, wall, xc_ref, xc_dem, prof=0.1, phi=0.2):
    return {"tier": name, "family": "x", "wall_s": wall,
            "error_ref": {"x_c": xc_ref, "phi": phi, "profile": prof},
            "error_dem": {"x_c": xc_dem, "phi": phi, "profile": prof}}


STUDY = {"reference": "full fine", "tiers": [
    tier("analytic drift", 0.001, 0.20, 0.30),
    tier("simplified 100", 0.01, 0.04, 0.12),
    tier("full coarse", 0.1, 0.008, 0.09),
    tier("full fine", 1.0, 0.0, 0.085),
    tier("DEM", 900.0, 0.085, 0.0),
]}


@pytest.mark.parametrize("tol, expected", [(0.5, "analytic drift"), (0.05, "simplified 100"),
                                           (0.01, "full coarse"), (0.001, "full fine")])
def test_cheapest_within_tolerance_vs_reference(tol, expected):
    out = predict(STUDY, tol, "x_c", "reference")
    assert out["tier"] == expected
    assert out["error"] <= tol
    assert expected in out["reason"] and "cheapest" in out["reason"]
    # every cheaper tier was rejected for its error
    assert all(r["error"] > tol for r in out["rejected"] if r["wall_s"] < out["wall_s"])


def test_against_dem_falls_back_to_dem():
    assert predict(STUDY, 0.1, "x_c", "dem")["tier"] == "full coarse"
    assert predict(STUDY, 0.05, "x_c", "dem")["tier"] == "DEM"


def test_nothing_within_tolerance():
    out = predict({"tiers": STUDY["tiers"][:3]}, 0.001, "x_c", "reference")
    assert out["tier"] is None and "full coarse" in out["reason"]


def test_nan_errors_never_chosen():
    st = {"tiers": [tier("broken", 0.0001, float("nan"), 0.1), tier("ok", 1.0, 0.01, 0.1)]}
    assert predict(st, 0.5, "x_c")["tier"] == "ok"


@pytest.mark.parametrize("kw, msg", [(dict(quantity="speed"), "--quantity"), (dict(against="x"), "--against"),
                                     (dict(tolerance=-1), "--tolerance")])
def test_bad_arguments(kw, msg):
    args = dict(study=STUDY, tolerance=0.1, quantity="x_c", against="reference") | kw
    with pytest.raises(UserError, match=msg):
        predict(**args)


def test_cli(tmp_path):
    p = tmp_path / "study.json"
    p.write_text(json.dumps(STUDY))
    cmd = [sys.executable, "-m", "workflow.cli", "predict", "--study", str(p), "--tolerance", "0.05"]
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0 and r.stdout.splitlines()[0] == "simplified 100"
    r = subprocess.run(cmd[:-2] + ["--tolerance", "0", "--quantity", "phi"], capture_output=True, text=True,
                       cwd=ROOT)
    assert r.returncode == 1 and r.stdout.startswith("none")
    r = subprocess.run(cmd[:5] + [str(tmp_path / "nope.json"), "--tolerance", "0.1"], capture_output=True,
                       text=True, cwd=ROOT)
    assert r.returncode == 2 and "nope.json: missing" in r.stderr
