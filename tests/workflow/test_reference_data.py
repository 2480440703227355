# SPDX-License-Identifier: GPL-2.0-or-later
"""The shipped reference data of the paper-width run (validation/paper72, workflow/reference):
a regression test of the analysis chain on real DEM data.

- fit.json and calibration.json re-derived from the shipped float32 fields match the shipped
  ones (which the pipeline computed from the float64 fields) to the report's digits;
- the files are the ones export.json lists (sizes, SHA-256), within the 20 MB budget, and
  hold no absolute paths;
- exporting the shipped data again reproduces it (the exporter on real data);
- the report rebuilt from the shipped data alone (no DEM) gives the shipped metrics.
Skipped, with the reason, when validation/paper72 is absent.
"""
from __future__ import annotations

import hashlib
import json
import math

import pytest

from workflow import layout

REF = layout.validation_dir("paper72")
pytestmark = pytest.mark.skipif(not (REF / "export.json").exists(),
                                reason=f"{REF}: no shipped reference data (make validate SCENE=paper72, then "
                                       "make export-reference)")


def _json(name):
    return json.loads((REF / name).read_text())


def test_fit_and_calibration_rederived_from_shipped_fields(tmp_path):
    from workflow.reference.rederive import rederive_and_compare

    res = rederive_and_compare(tmp_path, "paper72", {"fields.h5": REF / "fields.h5", "run.json": REF / "run.json"},
                               _json("fit.json"), _json("calibration.json"))
    assert set(res) >= {"fit.W_top", "fit.H", "fit.alpha", "calibration.C_liq"}
    bad = {k: v for k, v in res.items() if not v["ok"]}
    assert not bad, f"re-derived numbers differ from the shipped ones: {bad}"


def test_shipped_files_match_manifest_and_budget():
    m = _json("export.json")
    for f in m["files"]:
        p = REF / f["name"]
        assert p.stat().st_size == f["bytes"], f["name"]
        assert hashlib.sha256(p.read_bytes()).hexdigest() == f["sha256"], f["name"]
    total = sum(p.stat().st_size for p in REF.rglob("*") if p.is_file())
    assert total <= 20_000_000
    for name in ("fit.json", "calibration.json", "metrics.json", "run.json", "complete.json", "export.json"):
        text = (REF / name).read_text()
        assert '"/' not in text, f"{name} holds an absolute path"
    assert "/tmp" not in (REF / "README.md").read_text()


def test_shipped_fields_are_float32_on_a_coarse_grid():
    import h5py

    rj = _json("run.json")
    with h5py.File(REF / "fields.h5", "r") as f:
        assert f["Q"].dtype == "float32" and f["vy"].dtype == "float32"
        assert f["Q"].compression == "gzip"
        dx = float(f["x"][1] - f["x"][0])
    # no finer than needed for the 1 d_p kernel: about 4 points per d_p
    assert 3.5 <= rj["d_p"] / dx <= 6.5


def test_paper_comparison_recorded():
    pc = _json("metrics.json")["paper_comparison"]
    assert pc["width_dp"] == 60
    assert pc["t_max"] == pytest.approx(72, abs=1.0)
    # the paper's own model, solved by wetshear's continuum code, gives the paper's x_c(72)
    for k, want in (("z=3.6", 8.86), ("z=5.4", 10.50)):
        assert pc["paper_model_check"][k]["x_c72"] == pytest.approx(want, abs=0.01)
        times = [t for t, _ in pc["x_c_dem"][k]]
        assert times == [t for t, _ in pc["x_c_paper_model"][k]] == [t for t, _ in pc["x_c_calibrated"][k]]
        assert times[-1] == pytest.approx(pc["t_max"])
    # every verdict is its rule applied to its recorded number: re-derived from the recorded
    # per-height numbers and the locus they equal the shipped ones, and paper72 measures them all
    from workflow.analysis.paper_comparison import criteria
    from workflow.atomic import json_safe
    assert json_safe(criteria(pc)) == pc["criteria"]
    assert len(pc["criteria"]) == 8 * len(pc["per_height"]) + 2
    for name, v in pc["criteria"].items():
        assert isinstance(v["holds"], bool) and isinstance(v["value"], float) and v["rule"], (name, v)
    # the calibrated model follows the DEM's x_c(t) within XC_TOL at both heights (docs/model.md §5)
    assert all(pc["criteria"][f"x_c_agrees_with_calibrated_{k}"]["holds"] for k in pc["per_height"])


def test_export_of_the_shipped_data_reproduces_it(tmp_path):
    from workflow.reference.export import export_run
    from workflow.reference.rederive import stage_run

    names = [n for n in layout.reference_files(tmp_path)]
    run = stage_run(tmp_path / "runs", "paper72", {n: REF / n for n in names}, timings=REF / "timings")
    m = export_run(run, tmp_path / "out", limit_bytes=20_000_000)
    assert all(v["ok"] for v in m["float32_check"].values())
    for n in ("fit.json", "calibration.json", "run.json", "complete.json"):
        assert json.loads((tmp_path / "out" / n).read_text()) == _json(n), n


def test_report_rebuilt_from_shipped_data(tmp_path):
    from workflow.reference.rebuild import rebuild_report

    r = rebuild_report(REF, tmp_path / "paper72", study=False, variants=False)
    new = json.loads(r["metrics"].read_text())
    old = _json("metrics.json")
    assert new["C_liq"] == old["C_liq"]
    # the shipped metrics come from the float64 fields, the rebuilt ones from the float32 copy
    for k in old["x_c_rel_error"]:
        assert math.isclose(new["x_c_rel_error"][k], old["x_c_rel_error"][k], rel_tol=1e-4)
    pn, po = new["paper_comparison"], old["paper_comparison"]
    for k, v in po["per_height"].items():
        for q in ("x_c_tmax_dem", "x_c_tmax_calibrated", "x_c_tmax_paper_model"):
            assert math.isclose(pn["per_height"][k][q], v[q], rel_tol=1e-4), (k, q)


def test_shipped_run_uses_a_setting_the_dem_trade_supports():
    """docs/scenes.md measured L_y = 4 d_p outside the seed spread (C* 77-80 % lower) and t_c/10
    within it: the reference data must come from L_y >= 8 d_p at a time step <= 0.1 t_c, the
    paper's L = 60 d_p and H = 8 d_p, and a shear to t* = 72 (200 s)."""
    rj = _json("run.json")
    assert rj["L_y"] / rj["d_p"] >= 8 - 1e-9
    assert rj["timestep_fraction_tc"] <= 0.1 + 1e-12
    assert rj["L"] / rj["d_p"] == pytest.approx(60) and rj["H"] / rj["d_p"] == pytest.approx(8)
    assert rj["dump_times_since_shear_start"][-1] == pytest.approx(200, abs=1.0)


def test_export_cites_the_commit_the_dem_runner_recorded():
    """provenance.code_commit prefers complete.json's "code" (recorded at the DEM's start) over
    guessing from `git worktree list` or this checkout's HEAD."""
    from workflow.code_version import code_record
    from workflow.reference.provenance import code_commit

    here = code_record()
    old = "0" * 40
    c = code_commit("dem_inputs/scenes/paper72.toml", {"commit": old, "tree_clean": False})
    assert c["dem_commit"] == old and "recorded by the DEM runner" in c["dem_commit_source"]
    assert "local changes" in c["dem_commit_source"] and c["export_head"] == here["commit"]
    c = code_commit("dem_inputs/scenes/paper72.toml", None)          # an older run: no record
    assert c["dem_commit_source"] != "" and "recorded" not in c["dem_commit_source"]
