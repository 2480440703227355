# SPDX-License-Identifier: GPL-2.0-or-later
"""`wetshear sweep`: the points it makes, its bad input, the SLURM array, the summary's
elasticities, and a real two-point sweep of a short tiny run end to end (DEM, cg, fit,
calibrate, scores, sweep.json, figure; resumed without running anything again)."""
from __future__ import annotations

import json
import math
import os
import tomllib

import pytest

from bad_input import env_runs, refused
from workflow.cli.main import main
from workflow.dem.scene import load_scene
from workflow.sweep import points as pt
from workflow.sweep.summary import elasticity, point_summary


# ---- points ------------------------------------------------------------------------------------
def test_points_vary_one_key_at_a_time_around_the_base():
    varies = [pt.parse_vary("friction=0.1,x2"), pt.parse_vary("liquid.contact_angle_deg=0,40")]
    points = pt.make_points("tiny", varies, shear_s=2.0)
    base = load_scene("tiny")
    assert [p.name for p in points] == ["base", "friction-0.1", "friction-x2", "contact_angle_deg-0",
                                        "contact_angle_deg-40"]
    b = points[0].scene
    assert b.shear_duration_s == 2.0 and b.friction == base.friction
    assert points[1].scene.friction == 0.1 and points[2].scene.friction == 2 * base.friction
    for p in points[1:]:   # everything but the varied key is the base's
        diff = {k for k, v in p.scene.to_dict().items() if v != b.to_dict()[k]} - {"name", "source"}
        assert diff == ({"friction"} if "friction" in p.name else {"contact_angle_deg"}), (p.name, diff)
        assert p.base_value == (base.friction if "friction" in p.name else base.contact_angle_deg)


def test_a_scene_file_of_a_point_reads_back_as_the_same_scene(tmp_path):
    points = pt.make_points("tiny", [pt.parse_vary("max_bridge_volume_dp3=0.014")], shear_s=None)
    for p in points:
        path = tmp_path / f"{p.name}.toml"
        path.write_text(pt.toml_text(p.raw, "header\nline 2"))
        assert load_scene(str(path)).digest() == p.scene.digest()
        assert tomllib.loads(path.read_text())["name"] == p.name


def test_a_value_equal_to_the_base_is_the_base_point():
    base = load_scene("tiny")
    points = pt.make_points("tiny", [pt.parse_vary(f"friction={base.friction},0.2")], None)
    assert [p.name for p in points] == ["base", "base", "friction-0.2"]


def test_radius_ratio_makes_the_bed_uniform_radius():
    points = pt.make_points("tiny", [pt.parse_vary("radius_ratio=2")], None)
    assert points[1].scene.size_distribution == "uniform_radius" and points[1].scene.radius_ratio == 2.0
    assert points[1].base_value == 1.0          # a monodisperse bed: ratio 1


BAD = [
    (["--vary", "fricton=0.1"], ["--vary fricton", "not a scene key"]),
    (["--vary", "contact.velocity_m_s=1"], ["not a scene key"]),
    (["--vary", "friction="], ["empty value list"]),
    (["--vary", "friction=0.1,,0.2"], ["empty value"]),
    (["--vary", "friction"], ["expected KEY=v1,v2"]),
    (["--vary", "friction=0.1,0.1"], ["given twice"]),
    (["--vary", "friction=-1"], ["--vary contact.friction=-1", "negative"]),
    (["--vary", "restitution=1.5"], ["restitution = 1.5 must lie in (0, 1)"]),
    (["--vary", "radius_ratio=0.5"], ["radius_ratio = 0.5 must be >= 1"]),
    (["--vary", "contact_angle_deg=95"], ["must be < 90"]),
    (["--vary", "friction=x-1"], ["negative"]),
    (["--vary", "friction=lots"], ["must be a number"]),
    (["--vary", "seed=3"], ["seeds are given with --seeds"]),
    (["--vary", "dump_interval_s=1"], ["[time] keys"]),
    (["--vary", "friction=0.1", "--vary", "contact.friction=0.2"], ["a key is given twice"]),
    ([], ["give at least one --vary"]),
    (["--vary", "friction=0.1", "--jobs", "0"], ["--jobs 0: must be >= 1"]),
    (["--vary", "friction=0.1", "--seeds", "0"], ["--seeds '0'"]),
    (["--vary", "friction=0.1", "--seeds", "1,1"], ["distinct"]),
    (["--vary", "friction=0.1", "--shear-s", "-2"], ["--shear-s"]),
    (["--vary", "friction=0.1", "--partial"], ["--partial goes with --analyse-only"]),
    (["--vary", "friction=0.1", "--shear-s", "0.3"], ["point base (seed 1)", "time.shear_duration_s = 0.3 s becomes"]),
]


def test_the_shipped_tiny_scene_takes_a_short_shear(tmp_path, monkeypatch, capsys):
    """tiny's fill and settle are whole dump intervals (its own rule), so a 2 s sweep is accepted."""
    runs = env_runs(monkeypatch, tmp_path / "runs")
    assert main(["sweep", "tiny", "--vary", "friction=0.3", "--seeds", "1", "--shear-s", "2",
                 "--emit-slurm", str(tmp_path / "slurm")]) == 0
    assert len((tmp_path / "slurm" / "jobs.txt").read_text().splitlines()) == 2


def test_every_shipped_scene_fits_its_dump_interval():
    """Fill, settle and shear of the scenes that tests and sweeps shorten are whole dump intervals."""
    from workflow.dem.scene import load_scene

    s = load_scene("tiny")
    for key in ("fill_duration_s", "settle_duration_s", "shear_duration_s"):
        n = getattr(s, key) / s.dump_interval_s
        assert abs(n - round(n)) < 1e-9, key


@pytest.mark.parametrize("extra,words", BAD, ids=[" ".join(c[0]) or "none" for c in BAD])
def test_bad_sweeps_are_refused_before_anything_starts(tmp_path, monkeypatch, capsys, extra, words):
    runs = env_runs(monkeypatch, tmp_path / "runs")
    refused(capsys, ["sweep", "tiny", *extra], words, runs)
    assert not (runs / "tiny-sweep").exists()


def test_an_unknown_base_is_refused(tmp_path, monkeypatch, capsys):
    runs = env_runs(monkeypatch, tmp_path / "runs")
    refused(capsys, ["sweep", "no_such_scene", "--vary", "friction=0.1"], ["no_such_scene", "not found"], runs)


def test_more_jobs_than_cores_warns_and_slurm_gets_one_task_per_run(tmp_path, monkeypatch, capsys):
    runs = env_runs(monkeypatch, tmp_path / "runs")
    out = tmp_path / "slurm"
    rc = main(["sweep", "tiny", "--vary", "friction=0.1,0.3", "--seeds", "1,2", "--jobs", str(4 * os.cpu_count()),
               "--emit-slurm", str(out)])
    err = capsys.readouterr().err
    assert rc == 0 and "warning: --jobs" in err and "more than the" in err
    jobs = (out / "jobs.txt").read_text().splitlines()
    assert len(jobs) == 6                               # (base + 2 points) x 2 seeds
    assert all("--np 1 --resume" in j and "dem run" in j for j in jobs)
    script = (out / "sweep.sbatch").read_text()
    assert "#SBATCH --array=0-5" in script and "#SBATCH --ntasks=1" in script
    assert f"WETSHEAR_RUNS={(runs / 'tiny-sweep').resolve()}" in script
    assert sorted(p.name for p in (runs / "tiny-sweep" / "scenes").glob("*.toml")) == [
        "base.toml", "friction-0.1.toml", "friction-0.3.toml"]
    assert not any((runs / "tiny-sweep").glob("*-s1"))    # nothing was run


# ---- summary -----------------------------------------------------------------------------------
def test_elasticity_of_a_power_law_and_when_it_is_resolved():
    v = [0.1, 0.3, 1.0]
    m = [2.0 * x ** 0.7 for x in v]
    e = elasticity(v, m, [0.01 * y for y in m])
    assert e["elasticity"] == pytest.approx(0.7, rel=1e-10) and e["resolved"]
    flat = elasticity(v, [1.0, 1.01, 0.99], [0.05, 0.05, 0.05])
    assert not flat["resolved"] and abs(flat["elasticity"]) < 2 * flat["err"]
    # zero or negative values, unresolved means and points without a spread do not enter
    e2 = elasticity([0.0, 0.3, 1.0, 2.0], [1.0, None, 2.0, 4.0], [0.1, 0.1, float("nan"), 0.1])
    assert e2["points"] == 1 and e2["elasticity"] is None


def test_point_summary_means_over_seeds_and_keeps_unresolved_apart():
    runs = [{"run": "p-s1", "seed": 1, "C_liq_field": 0.04, "W_top": 2.0, "direction": "outward",
             "unresolved": {}},
            {"run": "p-s2", "seed": 2, "C_liq_field": None, "W_top": 3.0, "direction": "inward",
             "unresolved": {"C_liq_field": "C_liq* = 1e-4 at the search bound"}}]
    s = point_summary(runs)
    assert s["scores"]["W_top"] == 2.5 and s["spread"]["W_top"] == pytest.approx(math.sqrt(0.5))
    assert s["scores"]["C_liq_field"] == 0.04 and s["n"]["C_liq_field"] == 1 and s["spread"]["C_liq_field"] is None
    assert s["unresolved"]["C_liq_field"] == ["C_liq* = 1e-4 at the search bound"]
    assert s["direction"].startswith("mixed")


# ---- a real sweep ------------------------------------------------------------------------------
@pytest.mark.dem
def test_a_real_sweep_runs_analyses_and_resumes(tmp_path, monkeypatch, capsys, liggghts, plugin_lib):
    runs = env_runs(monkeypatch, tmp_path / "runs")
    argv = ["sweep", "tiny", "--vary", "friction=0.2", "--seeds", "1", "--shear-s", "4", "--jobs", "2"]
    assert main(argv) == 0, capsys.readouterr().err[-3000:]
    sweep = runs / "tiny-sweep"
    doc = json.loads((sweep / "sweep.json").read_text())
    assert doc["base"] == "tiny" and doc["shear_s"] == 4.0 and doc["seeds"] == [1]
    assert [p["name"] for p in doc["points"]] == ["base", "friction-0.2"]
    base, low = doc["points"]
    for p in doc["points"]:
        assert set(p["scores"]) == set(doc["score_keys"]) | {"direction"}
        assert p["scores"]["wet_contacts_per_particle"] > 1.0 and 0.5 < p["scores"]["W_z3.6"] < 10
        assert p["direction"] in ("outward", "inward", "none")
        assert p["scores"]["band_solid_fraction_change"] is not None
    assert doc["base_values"]["contact.friction"] == load_scene("tiny").friction
    assert low["value"] == 0.2
    # the runs are the scenes' runs: friction and shear as asked
    rj = json.loads((sweep / "friction-0.2-s1" / "dem" / "run.json").read_text())
    assert rj["contact"]["friction"] == 0.2 and rj["dump_times_since_shear_start"][-1] == pytest.approx(4.0, rel=0.02)
    assert (sweep / "sweep.png").stat().st_size > 10_000
    # resumed: nothing is run or analysed again, sweep.json is rewritten with the same points
    stamps = {p: p.stat().st_mtime_ns for p in sweep.rglob("calibration.json")}
    capsys.readouterr()
    assert main(argv) == 0
    assert "0 to run" in capsys.readouterr().out
    assert {p: p.stat().st_mtime_ns for p in sweep.rglob("calibration.json")} == stamps
    # another shear length over the same sweep folder: refused before a scene file is rewritten
    scenes = {p: p.read_text() for p in (sweep / "scenes").glob("*.toml")}
    other = [a if a != "4" else "5" for a in argv]
    capsys.readouterr()
    assert main(other) == 2 and "made from another scene" in capsys.readouterr().err
    assert {p: p.read_text() for p in (sweep / "scenes").glob("*.toml")} == scenes
    # --analyse-only --partial: a point whose run is gone is listed as not finished, the rest summarised
    import shutil
    shutil.rmtree(sweep / "friction-0.2-s1" / "dem")
    assert main(argv + ["--analyse-only", "--partial"]) == 0
    doc2 = json.loads((sweep / "sweep.json").read_text())
    assert [p["name"] for p in doc2["points"]] == ["base", "friction-0.2"]
    assert doc2["points"][1]["seeds_not_finished"] == [1] and doc2["points"][1]["runs"] == []
    capsys.readouterr()
    assert main(argv + ["--analyse-only"]) == 2           # without --partial: refused, naming the run
    assert "friction-0.2-s1" in capsys.readouterr().err


def test_paper_regime_names_the_nearest_sound_point_and_the_value_a_paper_c_needs():
    from workflow.sweep.summary import paper_regime

    def pt(name, par, value, W36, W54, C, dphi=0.0):
        return {"name": name, "parameter": par, "value": value,
                "scores": {"W_z3.6": W36, "W_z5.4": W54, "C_liq_field": C, "band_solid_fraction_change": dphi}}
    points = [pt("base", None, None, 2.7, 3.0, 0.05),
              pt("f-1", "contact.friction", 1.0, 2.8, 3.5, 0.1),
              pt("f-0.1", "contact.friction", 0.1, 2.9, 3.62, None, dphi=0.06),   # compacting: not sound
              pt("f-2", "contact.friction", 2.0, 1.0, 1.0, 0.2)]
    r = paper_regime(points, {"contact.friction": 0.5}, {"contact.friction": {"C_liq_field": {"resolved": True}}})
    assert r["paper_W"]["W_z3.6"] == pytest.approx(2.91, abs=0.01) and r["paper_W"]["W_z5.4"] == pytest.approx(3.63, abs=0.01)
    assert [p["name"] for p in r["nearest"]][0] == "f-1"          # f-0.1 is nearer but compacts
    need = r["C_liq_needed"]["contact.friction"]
    assert need["slope_of_means"] == pytest.approx(1.0, rel=1e-9)  # C = 0.1 * friction exactly
    assert need["value_for_paper_C"] == pytest.approx(0.5 * 3.099 / 0.05, rel=1e-9)
    assert r["largest_C_liq_field"]["name"] == "f-2"
