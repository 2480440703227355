# SPDX-License-Identifier: GPL-2.0-or-later
"""Issue 29, items 4-7 ("Reliability, round 3"): each case ends with one line and exit 2, or a
correct result, with nothing half-written.

- the sweep (workflow/sweep/, workflow/cli/sweep.py; docs/workflow.md "Sensitivity sweeps"): a
  value equal to the base's, a --vary that varies nothing, point names that collide,
  --emit-slurm '', a run of another scene without its state.json, --partial with a point never
  run, a refused --analyse-only, initial_film on a monodisperse bed;
- the forecast trade (docs/workflow.md "How much DEM is enough"): trades of two scenes merged,
  an impossible error, --T inf, a --cheap cell that is a target;
- seeds and ensembles (docs/workflow.md "Seeds and ensembles"): one seed counted twice,
  `dem export --seed` beyond MAX_SEED;
- one measurement, one builder: the sweep's estimator scores from the registry, the band-centre
  row mean beside the drain estimator's D(t), the CG window groups built once.
"""
from __future__ import annotations

import dataclasses
import importlib
import json
import math
import shutil
import sys
import tomllib
from pathlib import Path

import h5py
import numpy as np
import pytest

from bad_input import env_runs, refused, snapshot
from workflow.cli.main import main
from workflow.errors import UserError
from workflow.layout import ROOT
from workflow.sweep import points as pt

sys.path.insert(0, str(Path(__file__).parent))   # works with any pytest --import-mode
from wf_cg_truth import make_cg_run  # noqa: E402

TINY_FRICTION = 0.5           # tiny.toml [contact] friction (checked below)


# ---- item 4: the sweep ---------------------------------------------------------------------------
def test_tiny_friction_is_the_value_the_tests_take_for_the_base():
    from workflow.dem.scene import load_scene
    assert load_scene("tiny").friction == TINY_FRICTION


def test_a_value_equal_to_the_base_is_the_base_point_with_the_base_scene_file(tmp_path, monkeypatch, capsys):
    """The point friction=0.5 is the base: its scene file is base.toml naming the run 'base' (it
    named the run friction-0.5, which was then looked for as base-s1)."""
    points = pt.make_points("tiny", [pt.parse_vary(f"friction=0.3,{TINY_FRICTION}")], 2.0)
    assert [p.name for p in points] == ["base", "friction-0.3", "base"]
    assert points[2].raw["name"] == "base" and points[2].scene.digest() == points[0].scene.digest()
    runs = env_runs(monkeypatch, tmp_path / "runs")
    assert main(["sweep", "tiny", "--vary", f"friction=0.3,{TINY_FRICTION}", "--shear-s", "2",
                 "--emit-slurm", str(tmp_path / "slurm")]) == 0
    scene = tomllib.loads((runs / "tiny-sweep" / "scenes" / "base.toml").read_text())
    assert scene["name"] == "base"
    jobs = (tmp_path / "slurm" / "jobs.txt").read_text().splitlines()
    assert sorted(Path(j.split()[5]).name for j in jobs) == ["base.toml", "friction-0.3.toml"]


BAD = [
    (["--vary", f"friction={TINY_FRICTION}"], ["--vary contact.friction=0.5", "every value gives the base scene",
                                              "vary nothing"]),
    (["--vary", "friction=0.3", "--vary", "restitution=0.5"], ["--vary contact.restitution=0.5", "vary nothing"]),
    (["--vary", "friction=\uff10.\uff13,\uff10.\uff14"], ["friction-_._", "is the name of contact.friction=",
                                                         "ASCII"]),
    (["--vary", "friction=0.3", "--emit-slurm", ""], ["--emit-slurm ''", "give the folder"]),
    (["--vary", "friction=0.3", "--emit-slurm", " "], ["--emit-slurm ''"]),
    (["--vary", "friction=0.3", "--emit-slurm", "x", "--analyse-only"], ["--emit-slurm and --analyse-only"]),
    (["--vary", "initial_film=surface"], ["--vary liquid.initial_film=surface", "initial_film changes nothing",
                                          "size_distribution = mono", "polydisperse"]),
]


@pytest.mark.parametrize("extra,words", BAD, ids=[" ".join(c[0]) for c in BAD])
def test_sweeps_that_vary_nothing_or_collide_are_refused(tmp_path, monkeypatch, capsys, extra, words):
    runs = env_runs(monkeypatch, tmp_path / "runs")
    refused(capsys, ["sweep", "tiny", "--shear-s", "2", *extra], words, runs)
    assert not (runs / "tiny-sweep").exists()


def test_a_sweep_that_varies_nothing_does_not_replace_an_earlier_sweep_json(tmp_path, monkeypatch, capsys):
    runs = env_runs(monkeypatch, tmp_path / "runs")
    sweep = runs / "tiny-sweep"
    sweep.mkdir()
    (sweep / "sweep.json").write_text('{"earlier": true}')
    refused(capsys, ["sweep", "tiny", "--vary", f"friction={TINY_FRICTION}", "--shear-s", "2", "--analyse-only"],
            ["vary nothing"], runs)


def test_initial_film_is_a_point_of_a_polydisperse_bed():
    points = pt.make_points("paper72_poly", [pt.parse_vary("initial_film=surface")], None)
    assert [p.name for p in points] == ["base", "initial_film-surface"]
    assert points[1].scene.initial_film == "surface" and points[1].scene.digest() != points[0].scene.digest()


def test_a_refused_analyse_only_writes_nothing(tmp_path, monkeypatch, capsys):
    """--analyse-only before any run: one line, and no scenes/, no logs/, no sweep folder."""
    runs = env_runs(monkeypatch, tmp_path / "runs")
    refused(capsys, ["sweep", "tiny", "--vary", "friction=0.3", "--shear-s", "2", "--analyse-only"],
            ["2 of 2 DEM runs are not finished", "base-s1", "friction-0.3-s1"], runs)
    assert not (runs / "tiny-sweep").exists()
    refused(capsys, ["sweep", "tiny", "--vary", "friction=0.3", "--shear-s", "2", "--analyse-only", "--partial"],
            ["none of the sweep's DEM runs has finished"], runs)
    assert not (runs / "tiny-sweep").exists()


def _fake_finished_run(sweep: Path, name: str, scene, **change) -> Path:
    """A finished run folder without state.json: the run.json the runner writes for ``scene``
    (with ``change`` applied to its contact table) and a complete.json."""
    from workflow.dem.deck import plan_chunks, stage_bounds
    from workflow.dem.runner import run_record

    run = sweep / name
    (run / "dem").mkdir(parents=True)
    chunks = plan_chunks(scene)
    rec = run_record(scene, run, {}, chunks, stage_bounds(chunks)).to_json()
    rec["contact"].update(change)
    (run / "dem" / "run.json").write_text(json.dumps(rec))
    (run / "dem" / "complete.json").write_text(json.dumps({"wall_time_s": 1.0, "atoms": 10,
                                                           "liquid_drift_max_rel": 0.0, "seed": 1}))
    return run


def test_a_run_of_another_scene_without_its_state_is_refused(tmp_path, monkeypatch, capsys):
    """The runner's state.json is gone: run.json's values of the scene tell the run is of another
    friction (it was scored as the point's); with the same values it is not refused for that."""
    from workflow.sweep import jobs

    runs = env_runs(monkeypatch, tmp_path / "runs")
    sweep = runs / "tiny-sweep"
    points = pt.make_points("tiny", [pt.parse_vary("friction=0.3")], 2.0)
    scene = dataclasses.replace(points[1].scene, seed=1, name="friction-0.3-s1")
    _fake_finished_run(sweep, "friction-0.3-s1", scene, friction=0.2)
    refused(capsys, ["sweep", "tiny", "--vary", "friction=0.3", "--shear-s", "2", "--analyse-only", "--partial"],
            ["friction-0.3-s1", "made from another scene", "run.json differs in contact", "state.json is gone"], runs)
    assert not (sweep / "scenes").exists()
    shutil.rmtree(sweep / "friction-0.3-s1")
    _fake_finished_run(sweep, "friction-0.3-s1", scene)
    jobs.check_same_scene(sweep, "friction-0.3-s1", scene)                        # its own scene
    with pytest.raises(UserError, match="differs in seed"):
        jobs.check_same_scene(sweep, "friction-0.3-s1", dataclasses.replace(scene, seed=2))
    other = pt.make_points("tiny", [pt.parse_vary("friction=0.3")], 4.0)[1].scene
    with pytest.raises(UserError, match="differs in steps, dump_steps"):
        jobs.check_same_scene(sweep, "friction-0.3-s1", dataclasses.replace(other, seed=1))
    (sweep / "friction-0.3-s1" / "dem" / "run.json").unlink()          # no record at all: cannot be checked
    with pytest.raises(UserError, match="without its state.json and run.json"):
        jobs.check_same_scene(sweep, "friction-0.3-s1", scene)


def _doc_with_a_point_never_run():
    from workflow.sweep.scores import SCORES
    from workflow.sweep.summary import build, point_summary

    def run(name, seed, C, W):
        return {"run": f"{name}-s{seed}", "seed": seed, **{k: None for k in SCORES}, "C_liq_field": C, "W_top": W,
                "direction": "outward", "saturation_direction": "outward", "unresolved": {},
                "cost": {"wall_s": 10.0, "particle_steps": 1e6, "load_avg_1_5_15": [1.0, 1.0, 1.0], "ranks": 1}}
    base = {"name": "base", "parameter": None, "value": None, "token": None,
            **point_summary([run("base", 1, 0.05, 3.0), run("base", 2, 0.06, 3.2)])}
    low = {"name": "friction-0.3", "parameter": "contact.friction", "value": 0.3, "token": "0.3",
           **point_summary([run("friction-0.3", 1, 0.04, 2.9), run("friction-0.3", 2, 0.045, 2.8)])}
    never = {"name": "friction-1", "parameter": "contact.friction", "value": 1, "token": "1",
             **point_summary([]), "seeds_not_finished": [1, 2]}
    return build("tiny", 2.0, [1, 2], [base, low, never], {"contact.friction": 0.5}, {"command": "test"})


def test_a_point_never_run_is_listed_and_the_tables_and_figure_take_it(tmp_path):
    from workflow.report.sweep_figure import fig_sweep
    from workflow.report.sweep_tables import TABLES

    doc = _doc_with_a_point_never_run()
    never = doc["points"][2]
    assert never["runs"] == [] and never["seeds_not_finished"] == [1, 2]
    assert all(v is None for v in never["scores"].values()) and set(never["n"].values()) == {0}
    assert doc["elasticities"]["contact.friction"]["C_liq_field"]["points"] == 2     # base and 0.3 only
    table = TABLES["points"](doc)
    assert "| friction | 1 |  | not run (seeds 1,2) |" in table
    assert table.count("\n") == 4 and "None" not in table
    for kind in ("elasticities", "cost"):
        TABLES[kind](doc)
    out = fig_sweep(doc, tmp_path / "sweep.png")
    assert out.stat().st_size > 10_000


@pytest.mark.dem
def test_a_real_sweep_with_the_base_value_and_a_partial_analysis(tmp_path, monkeypatch, capsys, liggghts, plugin_lib):
    """`sweep tiny --vary friction=0.3,0.5`: both DEM jobs run (base-s1 and friction-0.3-s1) and the
    analysis takes them (it refused base-s1, which had run as friction-0.5-s1); then --partial with
    a run gone lists its point as not finished; a run of another scene whose state.json is gone is
    refused; a refused --analyse-only rewrites no scene file."""
    runs = env_runs(monkeypatch, tmp_path / "runs")
    argv = ["sweep", "tiny", "--vary", f"friction=0.3,{TINY_FRICTION}", "--seeds", "1", "--shear-s", "2",
            "--jobs", "2"]
    assert main(argv) == 0, capsys.readouterr().err[-3000:]
    sweep = runs / "tiny-sweep"
    assert sorted(p.name for p in sweep.iterdir() if p.name.endswith("-s1")) == ["base-s1", "friction-0.3-s1"]
    doc = json.loads((sweep / "sweep.json").read_text())
    assert [p["name"] for p in doc["points"]] == ["base", "friction-0.3"]
    assert all(p["scores"]["C_liq_field"] is not None or "C_liq_field" in p["unresolved"] for p in doc["points"])
    # --partial: a point whose run is gone is listed, without scores, its seed not finished
    shutil.rmtree(sweep / "friction-0.3-s1" / "dem")
    capsys.readouterr()
    assert main(argv + ["--analyse-only", "--partial"]) == 0, capsys.readouterr().err[-2000:]
    doc = json.loads((sweep / "sweep.json").read_text())
    assert [p["name"] for p in doc["points"]] == ["base", "friction-0.3"]
    gone = doc["points"][1]
    assert gone["seeds_not_finished"] == [1] and gone["runs"] == [] and gone["scores"]["C_liq_field"] is None
    assert doc["points"][0]["runs"] == ["base-s1"]
    from workflow.report.sweep_tables import TABLES
    assert "not run (seeds 1)" in TABLES["points"](doc)
    # without --partial: refused, naming the run, and nothing written (the scene files neither)
    shutil.rmtree(sweep / "scenes")
    refused(capsys, argv + ["--analyse-only"], ["1 of 2 DEM runs are not finished (friction-0.3-s1)"], sweep)
    assert not (sweep / "scenes").exists()
    # base-s1 made of another scene, its state.json gone: refused before it is scored again
    rj = sweep / "base-s1" / "dem" / "run.json"
    rec = json.loads(rj.read_text())
    rec["contact"]["friction"] = 0.2
    rj.write_text(json.dumps(rec))
    (sweep / "base-s1" / "dem" / "state.json").unlink()
    refused(capsys, argv + ["--analyse-only", "--partial"], ["base-s1", "run.json differs in contact"], sweep)


# ---- item 5: the forecast trade --------------------------------------------------------------------
TRADE72 = ROOT / "validation" / "paper72" / "forecast.json"
TRADE_DEMO = ROOT / "validation" / "demo_forecast" / "forecast.json"


def _edited(tmp_path, src: Path, name: str, edit) -> Path:
    doc = json.loads(src.read_text())
    edit(doc)
    out = tmp_path / name
    out.write_text(json.dumps(doc))
    return out


def test_predict_refuses_trades_of_two_scenes(tmp_path, capsys):
    refused(capsys, ["predict", "--quantity", "forecast", "--tolerance", "0.1", TRADE72, TRADE_DEMO],
            ["the trades forecast different scenes", "paper72", "demo"])
    nameless = _edited(tmp_path, TRADE72, "nameless.json", lambda d: d.pop("runs"))
    refused(capsys, ["predict", "--quantity", "forecast", "--tolerance", "0.1", TRADE72, nameless],
            ["nameless.json: field 'runs'", "which scene"])


def test_trades_of_one_scene_merge_with_their_d_scores(tmp_path, capsys):
    """Two trades of one scene give the single trade's route (the D(t) rows are merged too: without
    them no merged route passed) and the worse error of the two."""
    copy = _edited(tmp_path, TRADE72, "copy.json", lambda d: None)
    for tol in ("0.2", "0.3"):
        capsys.readouterr()
        assert main(["predict", "--quantity", "forecast", "--tolerance", tol, str(TRADE72), "--json"]) == 0
        one = json.loads(capsys.readouterr().out)
        assert main(["predict", "--quantity", "forecast", "--tolerance", tol, str(TRADE72), str(copy), "--json"]) == 0
        both = json.loads(capsys.readouterr().out)
        assert both["route"] == one["route"] and both["error"] == one["error"]

    def worse(d):
        d["x_c_error"]["field"]["20"] = 0.5
    bad = _edited(tmp_path, TRADE72, "worse.json", worse)
    capsys.readouterr()
    main(["predict", "--quantity", "forecast", "--tolerance", "0.3", str(TRADE72), str(bad), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert out["route"] != "first 20 s, field"
    assert next(c for c in out["candidates"] if c["route"] == "first 20 s, field")["error"] == 0.5


IMPOSSIBLE = [
    (lambda d: d["x_c_error"]["field"].__setitem__("20", -5), "field 'x_c_error.field.20' is -5"),
    (lambda d: d["cross_seed"]["drain"].__setitem__("20", float("nan")), "field 'cross_seed.drain.20' is nan"),
    (lambda d: d["x_c_error"]["field"].__setitem__("soon", 0.1), "field 'x_c_error.field.soon'"),
    (lambda d: d["cost"]["20"]["paper72"].__setitem__("particle_steps", -1.0),
     "field 'cost.20.paper72.particle_steps' is -1.0"),
    (lambda d: d["cheap_cell"][0].__setitem__("x_c_error_worst", -0.1), "field 'cheap_cell[0].x_c_error_worst'"),
    (lambda d: d["forecasts"][0].__setitem__("drain_mean_abs_error", -1), "field 'forecasts[0].drain_mean_abs_error'"),
    (lambda d: d["seed_spread"].__setitem__("z=3.6", -0.01), "field 'seed_spread.z=3.6'"),
]


@pytest.mark.parametrize("edit,words", IMPOSSIBLE, ids=[w for _, w in IMPOSSIBLE])
def test_predict_refuses_an_impossible_value_naming_file_and_field(tmp_path, capsys, edit, words):
    bad = _edited(tmp_path, TRADE72, "bad.json", edit)
    for argv in ([bad], [TRADE72, bad]):
        refused(capsys, ["predict", "--quantity", "forecast", "--tolerance", "0.1", *argv],
                [f"{bad}: {words}", "not a forecast trade"])


@pytest.mark.parametrize("T", ["inf", "10,inf", "nan", "1e400"])
def test_forecast_trade_refuses_a_length_that_is_not_finite(tmp_path, capsys, T):
    out = tmp_path / "trade.json"
    refused(capsys, ["forecast-trade", ROOT / "validation" / "paper72", "--T", T, "--out", out],
            ["--T", "positive finite numbers"], tmp_path)


def test_forecast_trade_refuses_a_cheap_cell_that_is_a_target(tmp_path, capsys):
    out = tmp_path / "trade.json"
    ref = ROOT / "validation" / "paper72"
    refused(capsys, ["forecast-trade", ref, "--T", "20", "--cheap", ref, "--out", out],
            ["--cheap paper72 is the target paper72", "out of sample"], tmp_path)
    refused(capsys, ["forecast-trade", ref, "--T", "20", "--cheap", f"{ref},{ref}", "--out", out],
            ["--cheap paper72 is the target paper72"], tmp_path)


# ---- item 6: seeds and ensembles --------------------------------------------------------------------
SHIPPED_CAL = json.loads((ROOT / "validation" / "paper72" / "calibration.json").read_text())


def _calibrated(root: Path, name: str, seed: int | None, C: float, ranks: int = 1) -> None:
    (root / name / "calibrate").mkdir(parents=True)
    (root / name / "calibrate" / "calibration.json").write_text(json.dumps(
        {**SHIPPED_CAL, "estimators": {"field": {"C_liq": C, "C_liq_err": 0.001}}}))
    if seed is not None:
        (root / name / "dem").mkdir()
        (root / name / "dem" / "run.json").write_text(json.dumps({"scene": name, "seed": seed}))
        (root / name / "dem" / "complete.json").write_text(json.dumps(
            {"wall_time_s": 1.0, "atoms": 10, "liquid_drift_max_rel": 0.0, "seed": seed, "ranks": ranks}))


def test_an_ensemble_counts_each_seed_once(tmp_path, monkeypatch, capsys):
    """tiny (the scene's seed 1) and tiny-s1 are one seed: refused, naming both; distinct seeds
    are aggregated."""
    runs = env_runs(monkeypatch, tmp_path / "runs")
    _calibrated(runs, "tiny-s1", 1, 0.03)
    _calibrated(runs, "tiny-s2", 2, 0.05)
    _calibrated(runs, "tiny", 1, 0.04, ranks=2)
    _calibrated(runs, "tiny-old", None, 0.04)
    refused(capsys, ["ensemble", "tiny", "--seeds", "1,2", "--extra", "tiny"],
            ["runs tiny-s1 and tiny are both seed 1", "on 1 and 2 ranks", "counts each seed once"], runs)
    refused(capsys, ["ensemble", "tiny", "--seeds", "1", "--extra", "tiny-old"],
            ["run tiny-old: its seed is unknown"], runs)
    assert main(["ensemble", "tiny", "--seeds", "1,2"]) == 0
    ens = json.loads((runs / "tiny-ensemble" / "ensemble.json").read_text())
    assert ens["estimators"]["field"]["n"] == 2 and ens["estimators"]["field"]["mean"] == pytest.approx(0.04)


@pytest.mark.parametrize("seed", ["100001", "99999999", "0", "-3"])
def test_dem_export_takes_the_seeds_dem_run_takes(tmp_path, capsys, seed):
    from workflow.dem.scene import MAX_SEED

    out = tmp_path / "deck"
    line = refused(capsys, ["dem", "export", "tiny", "--out", out, "--seed", seed],
                   [f"--seed {seed}", f"1 .. {MAX_SEED}"], tmp_path)
    assert not out.exists()
    run_line = refused(capsys, ["dem", "run", "tiny", "--seed", seed], [f"--seed {seed}"])
    assert line == run_line                                   # the same check, the same words


def test_export_deck_refuses_a_seed_set_past_the_scene_checks(tmp_path):
    from workflow.dem.export import export_deck
    from workflow.dem.scene import MAX_SEED, load_scene

    with pytest.raises(UserError, match=f"1 .. {MAX_SEED}"):
        export_deck(dataclasses.replace(load_scene("tiny"), seed=MAX_SEED + 2), tmp_path / "d")
    assert not (tmp_path / "d").exists()


# ---- item 7: one measurement, one name, one builder ---------------------------------------------
def test_the_sweep_scores_every_estimator_of_the_registry(monkeypatch):
    """A fifth estimator in the registry is a score of the sweep and a column of its tables (the
    lists were spelled by hand, so it would have been scored and then dropped from sweep.json)."""
    import workflow.analysis.estimators as est
    from workflow.report import sweep_tables
    from workflow.sweep import scores

    assert {f"C_liq_{n}" for n in est.NAMES} <= set(scores.SCORES)
    assert scores.SCORES.index("C_liq_field_early") == scores.SCORES.index("C_liq_field") + 1
    try:
        monkeypatch.setattr(est, "NAMES", est.NAMES + ("fifth",))
        fresh = importlib.reload(scores)
        assert "C_liq_fifth" in fresh.SCORES and fresh.SCORES.index("C_liq_fifth") > fresh.SCORES.index("C_liq_xc")
        assert fresh.C_SCORES[-1] == "C_liq_fifth"
    finally:
        monkeypatch.undo()
        importlib.reload(scores)
    doc = _doc_with_a_point_never_run()
    doc["score_keys"] = doc["score_keys"] + ["C_liq_fifth"]
    for p in doc["points"]:
        p["scores"]["C_liq_fifth"], p["spread"]["C_liq_fifth"] = 0.07, None
        p["n"]["C_liq_fifth"] = 1
    assert "C_liq_fifth" in sweep_tables.points_table(doc).splitlines()[0]
    assert "0.07" in sweep_tables.points_table(doc)
    assert "C_liq_fifth" in sweep_tables.elasticity_table(doc).splitlines()[0]


def test_the_band_centre_row_mean_is_the_drain_curve_at_one_height_and_not_over_the_bulk():
    """dem_scores.band_centre_liquid (the sweep's and the DEM trade's drain_late) weighs rows
    equally; the drain estimator's curve weighs every point of its region: one height, one number;
    over rows of different widths, two (the estimator's is named D(t), this one the row mean)."""
    from workflow.analysis.dem_scores import band_centre_liquid
    from workflow.analysis.estimators.drain import centre_mask, curve

    x = np.linspace(-5, 5, 41)
    z = np.array([0.5, 1.5, 2.5, 3.5])
    W = np.array([1.0, 1.0, 3.0, 3.0])
    Q = np.ones((2, 4, 41))
    Q[:, 2, :] = 2.0                     # the wide row holds more liquid
    for r in (1, 2):
        m = np.zeros((4, 41), bool)
        m[r] = np.abs(x) < W[r] / math.sqrt(2)
        assert band_centre_liquid(Q, x, z, W, 1.0, [r]) == pytest.approx(curve(Q, m, 1.0), rel=1e-15)
    rows = band_centre_liquid(Q, x, z, W, 1.0, [1, 2])
    points = curve(Q, centre_mask(np.abs(x), z, W, 4.0, 1.0), 1.0)
    assert rows == pytest.approx([1.5, 1.5]) and points == pytest.approx([39 / 22, 39 / 22])


@pytest.fixture(scope="module")
def truth(tmp_path_factory):
    run = make_cg_run(tmp_path_factory.mktemp("truth") / "truth")
    rj = json.loads((run / "dem" / "run.json").read_text())
    s0 = rj["shear_start_time"] / rj["dt"]
    rj["dump_times_since_shear_start"] = [(s - s0) * rj["dt"] for s in rj["dump_steps"]]
    (run / "dem" / "run.json").write_text(json.dumps(rj))
    return run


def _context(run):
    from workflow.analysis.continuum_setup import build_setup
    from workflow.analysis.estimators.model import build_context
    from workflow.analysis.inputs import load

    dem = load(run)
    return build_context(dem, run, build_setup(dem, convention="paper"), n_boot=0)


def test_the_window_groups_are_built_once(truth):
    """run_windows (the forecast's first T s) and the estimators' window subtimes take the same
    dumps for every window: each window's last subtime is its end."""
    from workflow.analysis.inputs import load
    from workflow.analysis.windows import run_windows

    dem = load(truth)
    win = run_windows(truth, dem)
    ctx = _context(truth)
    assert [s.size for s in ctx.subtimes] == [5] * 7
    ends = [float(dem.scales.time_to_si(s[-1])) for s in ctx.subtimes]
    assert ends == pytest.approx(win.end_s.tolist(), abs=1e-9)


@pytest.mark.parametrize("damage,words", [
    ("n_snapshots", ["scalars/n_snapshots", "coarse-grain the run again"]),
    ("step", ["CG window 2 is centred on step", "coarse-grain the run again"]),
    ("window", ["CG windows, but run.json's 35 dumps in windows of 4 make 9"]),
])
def test_damaged_windows_are_refused_by_both_readers(truth, tmp_path, damage, words):
    """Where the fields' windows and run.json's dumps disagree, the estimators' subtimes raise as
    run_windows does (they fell back to the window centres silently)."""
    from workflow.analysis.inputs import load
    from workflow.analysis.windows import run_windows

    run = tmp_path / "truth"
    shutil.copytree(truth, run)
    with h5py.File(run / "cg" / "fields.h5", "a") as f:
        if damage == "n_snapshots":
            n = f["scalars/n_snapshots"][()]
            n[0] -= 1
            f["scalars/n_snapshots"][...] = n
        elif damage == "step":
            s = f["step"][()]
            s[2] += 7
            f["step"][...] = s
        else:
            f.attrs["window"] = 4
    for read in (lambda: run_windows(run, load(run)), lambda: _context(run)):
        with pytest.raises(UserError) as exc:
            read()
        for w in words:
            assert w in str(exc.value), (w, str(exc.value))


def test_a_run_json_without_dump_steps_is_refused_not_averaged_at_the_centres(truth, tmp_path):
    run = tmp_path / "truth"
    shutil.copytree(truth, run)
    rj = json.loads((run / "dem" / "run.json").read_text())
    del rj["dump_steps"]
    (run / "dem" / "run.json").write_text(json.dumps(rj))
    with pytest.raises(UserError, match="has no dump_steps"):
        _context(run)
