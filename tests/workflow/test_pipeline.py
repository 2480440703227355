# SPDX-License-Identifier: GPL-2.0-or-later
"""The validation workflow end to end: synthetic run (seconds) and the real tiny scene
(real LIGGGHTS run of the session fixture), resume after a killed stage, clear errors."""
from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))   # works with any pytest --import-mode
from wf_synthetic import make_run  # noqa: E402
from test_report_html import check_report_html  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
WS = [sys.executable, "-m", "workflow.cli"]
REQUIRED = ("C_liq", "C_liq_err", "x_c_rel_error", "profile_l2_error", "liquid_drift", "stage_wall_s", "study")


def ws(args, root, check=True):
    r = subprocess.run(WS + list(map(str, args)), cwd=ROOT, capture_output=True, text=True, timeout=600,
                       env={**os.environ, "WETSHEAR_RUNS": str(root)})
    if check:
        assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    return r


def make(args, root, **kw):
    return subprocess.run(["make", "--no-print-directory", *args], cwd=ROOT, capture_output=True, text=True,
                          env={**os.environ, "WETSHEAR_RUNS": str(root)}, **kw)


def numbers(obj):
    if isinstance(obj, dict):
        for v in obj.values():
            yield from numbers(v)
    elif isinstance(obj, list):
        for v in obj:
            yield from numbers(v)
    elif isinstance(obj, (int, float)) and not isinstance(obj, bool):
        yield obj


def check_metrics(run: Path):
    rep = run / "report"
    m = json.loads((rep / "metrics.json").read_text())
    for k in REQUIRED:
        assert k in m and m[k] is not None, k
    assert m["C_liq"] > 0 and 0 < m["C_liq_err"] < math.inf
    assert len(m["x_c_rel_error"]) >= 2 and len(m["profile_l2_error"]) >= 2
    for group in ("x_c_rel_error", "profile_l2_error", "stage_wall_s"):
        assert all(isinstance(v, float) and math.isfinite(v) for v in m[group].values()), (group, m[group])
    assert {"calibrate", "continuum", "report"} <= set(m["stage_wall_s"])
    assert all(math.isfinite(v) for v in numbers(m))            # NaN/inf never reach the file
    assert m["study"] and all({"tier", "wall_s", "x_c_rel_error"} <= set(t) for t in m["study"])
    page = (rep / "index.html").read_text()
    assert "data:image/png;base64," in page and "http://" not in page and "https://" not in page
    assert "<script" not in page                               # renders offline, nothing to fetch
    for png in ("velocity_W.png", "Q_fields.png", "profiles.png", "trajectories.png", "split.png",
                "peak_locus.png", "speed_accuracy.png"):
        assert (rep / png).stat().st_size > 1000, png
    # the page as a reader gets it: images decode, links stay inside the report, <= 4 digits
    check_report_html(rep)
    assert "What this run shows." in page and m["headline"]["C_liq"] == m["C_liq"]
    return m


def _dem_settings_file(tmp_path):
    """A dem_settings.json of synthetic scored runs (tests/workflow/test_dem_settings.py's table)."""
    from tests.workflow.test_dem_settings import table
    from workflow.analysis import dem_settings as ds
    from workflow.atomic import json_safe

    p = tmp_path / "dem_settings.json"
    p.write_text(json.dumps(json_safe(ds.build(table(ly4_C=0.0160, np2_C=0.019)))))
    return p


def test_synthetic_chain(tmp_path):
    root = tmp_path / "runs"
    run = make_run(root / "syn", C_true=1.5, noise=0.003)
    ws(["calibrate", "syn", "--profile", "measured"], root)       # the erf-fit W(z) of fit.json ...
    m_meas = json.loads((run / "calibrate" / "calibration.json").read_text())
    C_paper = 1.5 / math.sqrt(2)      # the truth's C = 1.5 is in the erf convention; C_liq is the paper's
    assert m_meas["profile"] == "measured" and abs(m_meas["C_liq"] - C_paper) / C_paper < 0.02
    ws(["calibrate", "syn"], root)                                  # ... and the (2.1) fit (auto)
    r = ws(["continuum", "syn", "--nx", "50"], root, check=False)  # the stage takes no solver option
    assert r.returncode == 2 and "--nx" in r.stderr and len(r.stderr.splitlines()) == 1
    r = ws(["continuum", "syn"], root)                              # the pipeline's continuum stage
    assert r.stdout.strip().endswith("continuum/calibrated.h5")
    import h5py
    with h5py.File(run / "continuum" / "calibrated.h5") as f:           # units and scales recorded
        assert f.attrs["scale_length_scale_m"] == pytest.approx(1e-3)
        assert f.attrs["scale_time_scale_s"] > 0 and "non-dimensional" in f.attrs["units"]
    shutil.copytree(run, root / "syn2")            # a second 'DEM size' identical to the first
    dsf = _dem_settings_file(tmp_path)              # the DEM's own trade, carried by the study
    ws(["study", "syn", "--quick", "--dem-runs", "syn2", "--dem-settings", str(dsf)], root)
    ws(["variants", "syn"], root)
    # a corrupt timing file is reported (path and reason), not dropped in silence
    (run / "timings").mkdir()
    (run / "timings" / "cg.json").write_text('{"wall_s": 1.25}\n')
    (run / "timings" / "fit.json").write_text('{"wall_s": ')                # a half-written file
    ws(["report", "syn"], root)
    m = check_metrics(run)
    assert m["stage_wall_s"]["cg"] == 1.25 and "fit" not in m["stage_wall_s"]
    (bad,) = m["stage_wall_unreadable"]
    assert bad["stage"] == "fit" and bad["path"] == str(run / "timings" / "fit.json") and "JSON" in bad["reason"]
    # the page names it inside the run folder (no machine path); metrics.json keeps the full path
    assert "Unreadable timing files (left out of the table): syn/timings/fit.json: not valid JSON" \
        in (run / "report" / "index.html").read_text()
    assert abs(m["C_liq"] - C_paper) / C_paper < 0.01
    # the continuum truth is reproduced by the calibrated full model at both heights
    assert max(m["x_c_rel_error"].values()) < 0.02
    st = json.loads((run / "continuum" / "study.json").read_text())
    by = {t["tier"]: t for t in st["tiers"]}
    assert by[st["reference"]]["error_ref"]["x_c"] == 0
    # the identical second DEM run: no error against this run's DEM, the same one against the reference
    assert by["DEM syn2"]["error_dem"]["x_c"] < 1e-9 and by["DEM syn2"]["error_dem"]["profile"] < 1e-9
    assert by["DEM syn2"]["error_ref"]["x_c"] == pytest.approx(by["DEM (this run)"]["error_ref"]["x_c"])
    # grid convergence of the fast full model towards the reference, and 2D beats 1D
    fast = [t for t in st["tiers"] if t["family"] == "full-fast" and not t["is_reference"]]
    errs = [t["error_ref"]["profile"] for t in fast]
    assert errs == sorted(errs, reverse=True)
    assert min(errs) < by["simplified-1D 400"]["error_ref"]["profile"]
    # no gravity in the truth: the gravity variant must not win
    v = json.loads((run / "continuum" / "variants.json").read_text())
    assert v["variants"]["gravity flux"]["relative_error_reduction"] < 0.01
    assert m["variants"] == v["variants"]
    r = ws(["predict", "syn", "--tolerance", "0.05", "--quantity", "x_c", "--json"], root)
    pick = json.loads(r.stdout)
    assert pick["tier"] and pick["error"] <= 0.05
    # the study chooses DEM settings too: the same answer as predict --dem-settings on the file
    assert st["dem_settings"]["source"] == str(dsf) and "runs" not in st["dem_settings"]
    r = ws(["predict", "syn", "--tolerance", "0.06", "--quantity", "C_liq"], root)
    r2 = ws(["predict", "--dem-settings", str(dsf), "--tolerance", "0.06", "--quantity", "C_liq"], root)
    assert r.stdout.splitlines()[0] == r2.stdout.splitlines()[0] == "demo-np2"
    page = (run / "report" / "index.html").read_text()
    assert "The DEM&#x27;s own settings" in page or "The DEM's own settings" in page
    assert "Cheapest within 10 % in C<sub>liq</sub>*: " in page


def test_missing_stages_and_bad_names(tmp_path):
    root = tmp_path / "runs"
    run = make_run(root / "syn")
    r = ws(["report", "syn"], root, check=False)
    assert r.returncode == 2 and "calibrated.h5: missing" in r.stderr
    r = ws(["study", "syn"], root, check=False)
    assert r.returncode == 2 and "calibration.json: missing" in r.stderr
    r = ws(["study", "syn", "--dem-settings", str(tmp_path / "none.json")], root, check=False)
    assert r.returncode == 2 and f"{tmp_path / 'none.json'}: missing (DEM settings" in r.stderr
    (run / "cg" / "fit.json").unlink()
    r = ws(["calibrate", "syn"], root, check=False)
    assert r.returncode == 2 and "fit.json: missing" in r.stderr and len(r.stderr.splitlines()) == 1
    r = ws(["calibrate", "no_such_scene"], root, check=False)
    assert r.returncode == 2 and "no run of scene 'no_such_scene'" in r.stderr
    r = ws(["calibrate", "syn", "--c-range", "5,1"], root, check=False)
    assert r.returncode == 2
    # the stages continuum and variants are commands of their own, not calibrate options
    for flag in ("--continuum", "--variants"):
        r = ws(["calibrate", "syn", flag], root, check=False)
        assert r.returncode == 2 and "unrecognized arguments" in r.stderr
    for cmd in ("continuum", "variants"):
        r = ws([cmd, "syn"], root, check=False)
        assert r.returncode == 2 and "calibration.json: missing" in r.stderr and len(r.stderr.splitlines()) == 1
    r = ws(["calibrate", "syn", "--convention", "gauss"], root, check=False)
    assert r.returncode == 2 and "--convention" in r.stderr and "gauss" in r.stderr
    r = make(["validate", "SCENE=no_such_scene"], root, timeout=60)
    assert r.returncode != 0 and "unknown scene 'no_such_scene'" in r.stdout + r.stderr


def test_bad_cg_file(tmp_path):
    import h5py

    root = tmp_path / "runs"
    run = make_run(root / "syn")
    with h5py.File(run / "cg" / "fields.h5", "a") as f:
        del f["Q"]
    r = ws(["calibrate", "syn"], root, check=False)
    assert r.returncode == 2 and "fields.h5: missing dataset(s) Q" in r.stderr


@pytest.mark.dem
@pytest.mark.slow
def test_tiny_pipeline_resumes_after_kill(tiny_run, tmp_path):
    """Real tiny DEM run -> CG -> fit -> calibration -> continuum -> study -> report via
    `make validate`; the pipeline is SIGKILLed right after calibration and resumed."""
    root = tmp_path / "runs"
    shutil.copytree(tiny_run / "dem", root / "tiny" / "dem")   # private copy: other tests use tiny_run
    run = root / "tiny"
    args = ["validate", "SCENE=tiny", "NP=1", "STUDY_FLAGS=--quick"]
    env = {**os.environ, "WETSHEAR_RUNS": str(root)}
    p = subprocess.Popen(["make", "--no-print-directory", *args], cwd=ROOT, env=env, start_new_session=True,
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    marker = run / "timings" / "calibrate.json"
    t0 = time.time()
    while not marker.exists() and p.poll() is None and time.time() - t0 < 400:
        time.sleep(0.05)
    os.killpg(p.pid, signal.SIGKILL)
    log = p.communicate()[0]
    assert marker.exists(), log[-3000:]
    assert not (run / "report" / "index.html").exists(), "killed too late to test resuming"
    done = {f: (run / f).stat().st_mtime_ns for f in ("cg/fields.h5", "cg/fit.json", "calibrate/calibration.json")}
    r = make(args, root, timeout=900)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    # resumed: the finished stages were not redone
    assert {f: (run / f).stat().st_mtime_ns for f in done} == done
    m = check_metrics(run)
    assert m["liquid_drift"] < 1e-6
    # the continuum and variants stages ran as `wetshear continuum RUN` / `wetshear variants RUN`
    # (make records a stage's time only when its command succeeded)
    assert {"continuum", "variants"} <= set(m["stage_wall_s"])
    for stage in ("continuum", "variants"):
        assert (run / "timings" / f"{stage}.json").exists(), stage
    import h5py
    with h5py.File(run / "continuum" / "calibrated.h5") as f:
        assert f.attrs["C_liq"] == pytest.approx(m["C_liq"]) and f["Q"].shape[0] >= 2
    v = json.loads((run / "continuum" / "variants.json").read_text())
    assert {"baseline", "C_liq(depth)", "gravity flux"} <= set(v["variants"])   # tiny is wet: N_c(z) measured
    assert all(math.isfinite(x["field_l2_error"]) for x in v["variants"].values())
    # a second make is a no-op, and so is a stage target of a finished run
    r = make(args, root, timeout=120)
    assert r.returncode == 0 and "wetshear" not in r.stdout.replace("validate tiny", "")
    r = make(["continuum", "SCENE=tiny", "NP=1"], root, timeout=120)
    assert r.returncode == 0 and "wetshear" not in r.stdout, r.stdout + r.stderr


@pytest.mark.parametrize("var", ["SCENE=x`date>{f}`", "SCENE=x;date>{f}", "SCENE=$(shell date>{f})",
                                 "SCENE=two words", "SCENE=.hidden", "NP=2;date>{f}",
                                 "CG_FLAGS=--grid 1,2;date>{f}", "STUDY_FLAGS=--quick`date>{f}`",
                                 "DEM_SIZES=a$(shell date>{f})", "RUNS_ROOT=/tmp/a;date>{f}"])
def test_make_refuses_unsafe_variables_before_any_shell(tmp_path, var):
    """A make variable that reaches a recipe is checked on its unexpanded text: one line, exit 2,
    and the injected command never runs (the hostile-input probe ran `date` through SCENE)."""
    flag = tmp_path / "ran"
    r = make(["validate", var.format(f=flag)], tmp_path / "runs", timeout=60)
    assert r.returncode == 2, r.stdout[-500:] + r.stderr[-500:]
    assert len(r.stderr.strip().splitlines()) == 1 and "***" in r.stderr, r.stderr
    assert not flag.exists()


def test_every_recipe_runs_in_makes_runs_root(tmp_path):
    """`make ... RUNS_ROOT=x` is the runs root of every command a recipe runs (WETSHEAR_RUNS,
    workflow/layout.py): the DEM stage, which names its run by scene, wrote into runs/ before."""
    show = ["--eval", 'show-runs: ; @echo "$$WETSHEAR_RUNS"', "show-runs"]
    given = make([*show, f"RUNS_ROOT={tmp_path / 'mine'}"], tmp_path / "env")
    assert given.stdout.strip() == str(tmp_path / "mine"), given.stderr
    from_env = make(show, tmp_path / "env")                  # no RUNS_ROOT: $WETSHEAR_RUNS itself
    assert from_env.stdout.strip() == str(tmp_path / "env"), from_env.stderr
