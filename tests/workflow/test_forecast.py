# SPDX-License-Identifier: GPL-2.0-or-later
"""Forecasts from a short calibration (workflow.analysis.forecast, `wetshear forecast`): on the
shipped paper-width run (validation/paper72, no DEM needed) and on the real tiny run."""
import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from workflow import layout
from workflow.analysis.forecast import calibrate_until, forecast
from workflow.analysis.windows import run_windows
from workflow.analysis.inputs import load
from workflow.reference.rederive import stage_reference

sys.path.insert(0, str(Path(__file__).parent))   # works with any pytest --import-mode
from bad_input import env_runs, refused  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
REF = ROOT / "validation" / "paper72"
WS = [sys.executable, "-m", "workflow.cli"]


@pytest.fixture(scope="module")
def ref_run(tmp_path_factory):
    """validation/paper72 laid out as a run, its fields.h5 a private copy (tests change it)."""
    run = stage_reference(tmp_path_factory.mktemp("fc"), REF)
    f = layout.cg_file(run)
    target = f.resolve()
    f.unlink()
    shutil.copyfile(target, f)
    return run


@pytest.fixture(scope="module")
def cal20(ref_run):
    return calibrate_until(ref_run, 20.0, n_boot=20)


def test_calibration_on_the_whole_run_is_the_pipeline_calibration(ref_run):
    """T = the run's end selects every window and fits W(z) on all of them: the shipped
    calibration.json's whole-run fit (`wetshear calibrate` beside its default, the first 20 s)
    comes back to the float32 check's tolerance (workflow.reference.rederive.TOLERANCES)."""
    dem = load(ref_run)
    end = float(run_windows(ref_run, dem).end_s[-1])
    cal = calibrate_until(ref_run, end, n_boot=0)
    shipped = json.loads((REF / "calibration.json").read_text())
    fit = json.loads((REF / "fit.json").read_text())
    assert cal.windows == dem.t.size - 1
    assert cal.fit["W_top"] == pytest.approx(fit["W_top"], rel=1e-6)
    assert cal.C_liq == pytest.approx(shipped["C_liq_whole_run"], rel=1e-4)


def test_nothing_after_T_enters_the_calibration(ref_run, cal20, tmp_path):
    """Doubling the liquid and the momentum of every window after T changes neither W(z) nor C."""
    run = tmp_path / "paper72"
    shutil.copytree(ref_run, run, symlinks=False)
    win = run_windows(run, load(run))
    late = np.nonzero(win.end_s > 20.0 + 1e-6)[0]
    with h5py.File(layout.cg_file(run), "r+") as f:
        offset = f["t"].size - win.end_s.size            # windows before the shear start, if any
        for name in ("Q", "py"):
            d = f[name]
            d[offset + late[0]:] = 2.0 * d[offset + late[0]:]
    cal = calibrate_until(run, 20.0, n_boot=20)
    assert cal.windows == cal20.windows == 3
    assert cal.C_liq == cal20.C_liq and cal.fit["W_top"] == cal20.fit["W_top"]
    whole = calibrate_until(run, float(win.end_s[-1]), n_boot=0)
    assert whole.C_liq != pytest.approx(cal20.C_liq, rel=0.1)      # the change is seen once T covers it


def test_forecast_conserves_liquid_and_scores_from_t10(ref_run, cal20):
    fc = forecast(ref_run, cal20).record
    assert fc["continuum"]["mass_drift_max_rel"] < 1e-12
    assert fc["score_window_star"][0] == 10.0 and fc["t_end_star"] == pytest.approx(72.19, abs=0.01)
    assert set(fc["x_c_error"]) == {"z=3.6", "z=5.4"} and fc["extrapolated"] is False
    t = np.asarray(fc["curves"]["t_star"])
    assert fc["scored_windows"] == int(np.sum(t[1:] >= 10.0))
    for k, e in fc["x_c_error"].items():
        xd, xf = (np.asarray(fc["curves"][c][k]) for c in ("x_c_dem", "x_c_forecast"))
        m = t >= 10.0
        assert e == pytest.approx(np.mean(np.abs(xf[m] - xd[m]) / xd[m]), rel=1e-12)
    # a shorter calibration moves the peak faster than the whole-run one (C falls with T)
    assert cal20.C_liq > 2 * json.loads((REF / "calibration.json").read_text())["C_liq_whole_run"]


def test_calibrate_until_is_the_forecast_calibration_with_the_runs_band(ref_run, tmp_path, monkeypatch):
    """`wetshear calibrate --calibrate-until 20` (paper72's default, workflow/pipeline.mk) is the
    forecast's calibration on the first 20 s with the whole run's W(z) (band "run"), and the
    shipped calibration.json holds it."""
    monkeypatch.setenv("WETSHEAR_RUNS", str(ref_run.parent))
    from workflow.cli.main import main

    assert main(["calibrate", str(ref_run), "--calibrate-until", "20", "--estimators", "field", "--bootstrap", "0"]) == 0
    cal = json.loads(layout.calibration_file(ref_run).read_text())
    fc = calibrate_until(ref_run, 20.0, n_boot=0, band="run")
    assert cal["until_s"] == 20.0 and cal["C_liq"] == pytest.approx(fc.C_liq, rel=1e-9)
    shipped = json.loads((REF / "calibration.json").read_text())
    assert shipped["until_s"] == 20.0 and shipped["C_liq"] == pytest.approx(cal["C_liq"], rel=1e-6)
    assert shipped["C_liq_whole_run"] < shipped["C_liq"] / 2


def test_extrapolation_is_flagged_and_not_scored(ref_run, cal20):
    a = forecast(ref_run, cal20).record
    b = forecast(ref_run, cal20, until_star=90.0).record
    assert b["extrapolated"] and b["until_star"] == pytest.approx(90.0)
    assert min(b["extrapolation"]["t_star"]) > a["t_end_star"]
    for k, e in a["x_c_error"].items():      # the adaptive steps (rtol 1e-3) differ with the output times
        assert b["x_c_error"][k] == pytest.approx(e, rel=1e-2)
    x = b["extrapolation"]["x_c"]["z=5.4"]
    assert x[-1] > a["curves"]["x_c_forecast"]["z=5.4"][-1]          # the peak keeps moving out


def test_shipped_forecast_is_rederived_from_the_shipped_fields(ref_run):
    doc = json.loads((REF / "forecast.json").read_text())
    row = next(r for r in doc["forecasts"] if r["kind"] == "own" and r["estimator"] == "field"
               and r["band"] == "window" and r["target"] == "paper72" and r["T_s"] == 20.0)
    cal = calibrate_until(ref_run, 20.0, n_boot=100)
    fc = forecast(ref_run, cal).record
    assert fc["C_liq"] == pytest.approx(row["C_liq"], rel=1e-6)
    for k, e in row["x_c_error"].items():
        assert fc["x_c_error"][k] == pytest.approx(e, rel=1e-6)


def test_predict_forecast_on_the_shipped_trade(capsys):
    from workflow.cli.main import main

    assert main(["predict", "--quantity", "forecast", "--tolerance", "1", str(REF), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    cands = out["candidates"]
    assert out["route"] == min(cands, key=lambda c: (c["particle_steps"], c["error"]))["route"]
    assert main(["predict", "--quantity", "forecast", "--tolerance", "0", str(REF)]) == 1
    assert capsys.readouterr().out.startswith("none")


# ---- bad input: exit 2, one line, nothing written ------------------------------------------
@pytest.fixture
def copies(tmp_path, monkeypatch, ref_run):
    root = env_runs(monkeypatch, tmp_path / "runs")
    tampered = tmp_path / "tampered"
    shutil.copytree(REF, tampered)
    cal = tampered / "calibration.json"
    cal.write_text(json.dumps({**json.loads(cal.read_text()), "C_liq": 3.099}, indent=2))
    no_manifest = tmp_path / "no_manifest"
    shutil.copytree(REF, no_manifest)
    (no_manifest / "export.json").unlink()
    no_cg = root / "nocg"
    for p in (layout.run_json(no_cg), layout.dem_complete(no_cg)):
        p.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(layout.run_json(ref_run) if p.name == "run.json" else layout.dem_complete(ref_run), p)
    return root, tampered, no_manifest, tmp_path


CASES = [
    (["--calibrate-until", "0"], ["must be > 0"]),
    (["--calibrate-until", "-3"], ["must be > 0"]),
    (["--calibrate-until", "500"], ["beyond the run", "201"]),
    (["--calibrate-until", "10"], ["needs >= 2"]),
    (["--calibrate-until", "20", "--until", "50"], ["--until 50", "before the end"]),
    (["--calibrate-until", "20", "--estimator", "micro"], ["invalid choice"]),
    (["--calibrate-until", "20", "--bootstrap", "-1"], ["--bootstrap"]),
]


@pytest.mark.parametrize("extra,words", CASES)
def test_forecast_bad_options(capsys, copies, extra, words):
    root, _, _, base = copies
    refused(capsys, ["forecast", str(REF), *extra], words, root, REF)


def test_forecast_bad_runs(capsys, copies):
    root, tampered, no_manifest, base = copies
    refused(capsys, ["forecast", str(tampered), "--calibrate-until", "20"],
            ["calibration.json", "SHA-256 differs"], root, tampered)
    refused(capsys, ["forecast", str(no_manifest), "--calibrate-until", "20"], ["export.json: missing"], root)
    refused(capsys, ["forecast", "nocg", "--calibrate-until", "20"], ["fields.h5: missing"], root)
    refused(capsys, ["forecast", str(REF), "--calibrate-until", "20", "--calibrate-on", str(tampered)],
            ["SHA-256 differs"], root)
    refused(capsys, ["predict", "--quantity", "forecast", "--tolerance", "0.03", str(tampered)],
            ["SHA-256 differs"], root)


# ---- the real tiny run ----------------------------------------------------------------------
@pytest.mark.dem
def test_forecast_of_the_tiny_run(tiny_run, tmp_path):
    root = tmp_path / "runs"
    shutil.copytree(tiny_run / "dem", root / "tiny" / "dem")       # private copy: other tests use tiny_run
    env = {**os.environ, "WETSHEAR_RUNS": str(root)}

    def ws(*args):
        r = subprocess.run(WS + [str(a) for a in args], cwd=ROOT, capture_output=True, text=True, timeout=600, env=env)
        assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
        return r.stdout

    ws("cg", "tiny", "--no-progress")
    ws("fit", "tiny")
    own = json.loads(ws("forecast", "tiny", "--calibrate-until", "3", "--bootstrap", "20", "--json"))
    assert own["calibration"]["windows"] == 2 and own["calibration"]["shear_s_used"] <= 3 + 1e-6
    assert own["C_liq"] > 0 and own["calibration"]["resolved"]
    assert own["continuum"]["mass_drift_max_rel"] < 1e-12
    saved = json.loads((root / "tiny" / "forecast" / "forecast_T3.json").read_text())
    assert {k: v for k, v in saved.items() if k != "curves"} == own
    t = saved["curves"]["t_star"]
    assert own["score_window_star"][0] == pytest.approx(0.25 * t[-1])     # a short run: its last 3/4
    assert all(math.isfinite(v) for v in own["x_c_error"].values())
    same = json.loads(ws("forecast", "tiny", "--calibrate-until", "3", "--bootstrap", "20",
                         "--calibrate-on", str(root / "tiny"), "--json"))
    assert same["C_liq"] == own["C_liq"] and same["x_c_error"] == own["x_c_error"]


@pytest.mark.parametrize("extra,words", [
    (["--calibrate-until", "0"], ["must be > 0"]),
    (["--calibrate-until", "500"], ["beyond the run", "201"]),
    (["--calibrate-until", "10"], ["needs >= 2"]),
    (["--calibrate-until", "20", "--t-range", "0,20"], ["either --t-range or --calibrate-until"]),
])
def test_calibrate_until_bad_input(capsys, monkeypatch, tmp_path, ref_run, extra, words):
    root = env_runs(monkeypatch, tmp_path / "runs")
    run = root / "paper72"
    shutil.copytree(ref_run, run, symlinks=True)
    refused(capsys, ["calibrate", "paper72", *extra], words, root)


def test_trade_on_one_seed_reproduces_the_shipped_rows(ref_run):
    """forecast_trade.trade on the shipped seed alone: its own-seed rows (first 20 s and the whole
    run, field) are the shipped trade's, and a single seed has no cross-seed score or spread."""
    from workflow.analysis.forecast_trade import trade

    doc = trade([(ref_run, "paper72", 1)], [10.0, 20.0], ["field"], n_boot=100, band_check=False,
                progress=lambda *_: None)
    shipped = json.loads((REF / "forecast.json").read_text())

    def row(d, whole):
        return next(r for r in d["forecasts"] if r["kind"] == "own" and r["estimator"] == "field"
                    and r["band"] == "window" and r["target"] == "paper72" and r["whole_run"] == whole
                    and (whole or r["T_s"] == 20.0))
    # to 1e-6: the fit stops at its optimiser's tolerance, and OpenBLAS picks its kernels by CPU, so
    # another machine with the same pinned packages differs in the 9th digit (measured: 1.3e-9)
    for whole in (False, True):
        a, b = row(doc, whole), row(shipped, whole)
        assert a["C_liq"] == pytest.approx(b["C_liq"], rel=1e-6)
        for k, e in b["x_c_error"].items():
            assert a["x_c_error"][k] == pytest.approx(e, rel=1e-6)
    assert doc["x_c_error"]["field"]["10"] is None and doc["cross_seed"]["field"]["20"] is None
    assert doc["seed_spread"] == {} and [s["T_s"] for s in doc["skipped"]] == [10.0]
