# SPDX-License-Identifier: GPL-2.0-or-later
"""The DEM's speed-accuracy trade on synthetic score tables (workflow.analysis.dem_settings):
grouping by setting, the seed spread, the within-the-spread decision, the error estimate, the
cheapest setting within a tolerance (`predict --dem-settings`), and the band-centre and bridge
measurements of workflow.analysis.dem_scores on synthetic fields."""
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from workflow.analysis import dem_settings as ds
from workflow.analysis.dem_scores import band_centre_liquid, bridge_counts
from workflow.analysis.predict import predict_dem_setting
from workflow.atomic import json_safe
from workflow.errors import UserError

ROOT = Path(__file__).resolve().parents[2]
BASE = {"scene": "demo", "ranks": 1, "timestep_fraction_tc": 0.1, "L_dp": 30.0, "L_y_dp": 8.0, "H_dp": 8.0,
        "shear_s": 40.0, "V_m_s": 0.018}
ATOMS = {8.0: 2632, 4.0: 1316, 16.0: 5264}


def run(name, seed, C, W=2.8, drain=0.7, **setting):
    """One scored run; cost = atoms(L_y) x steps(dt), wall = cost / rate(ranks)."""
    p = dict(BASE, **setting)
    steps = 6.0e5 * 0.1 / p["timestep_fraction_tc"]
    work = ATOMS[p["L_y_dp"]] * steps
    return {"run": name, "seed": seed, "setting": p, "W_top": W, "H": 7.3, "alpha": 0.33, "C_liq": C,
            "drain_late": drain, "bridge_volume_dp3": 0.0024, "wet_contacts_per_particle": 4.8,
            "liquid_drift_max_rel": 1e-14, "particle_steps": work, "wall_s": work / (2e6 * p["ranks"]),
            "particle_steps_per_s": 2e6 * p["ranks"], "load_avg_1_5_15": [1.0, 1.0, 1.0]}


def table(ly4_C=0.0185, dt50_C=0.0200, ly16_C=0.0190, np2_C=0.0182):
    """Baseline demo-np1 with seeds C* = 0.018, 0.019, 0.020 (std 0.001); one seed elsewhere."""
    runs = [run("demo-s1", 1, 0.018), run("demo-s2", 2, 0.019), run("demo-s3", 3, 0.020),
            run("demo_dt50-s1", 1, dt50_C, scene="demo_dt50", timestep_fraction_tc=0.02),
            run("demo_dt20-s1", 1, 0.0195, scene="demo_dt20", timestep_fraction_tc=0.05),
            run("demo_ly4-s1", 1, ly4_C, scene="demo_ly4", L_y_dp=4.0),
            run("demo_ly16-s1", 1, ly16_C, scene="demo_ly16", L_y_dp=16.0),
            run("demo", 1, np2_C, ranks=2)]
    return runs


def test_spread():
    s = ds.spread([1.0, 2.0, 3.0])
    assert s["mean"] == 2.0 and s["std"] == pytest.approx(1.0) and s["se"] == pytest.approx(1 / math.sqrt(3))
    assert s["n"] == 3 and s["values"] == [1.0, 2.0, 3.0]
    one = ds.spread([5.0])
    assert one["mean"] == 5.0 and math.isnan(one["std"]) and math.isnan(one["se"])


def test_grouping_by_setting_with_ranks_a_setting():
    g = ds.group(table())
    assert set(g) == {"demo-np1", "demo-np2", "demo_dt50-np1", "demo_dt20-np1", "demo_ly4-np1", "demo_ly16-np1"}
    assert g["demo-np1"]["seeds"] == [1, 2, 3] and g["demo-np2"]["runs"] == ["demo"]


def test_grouping_refuses_changed_scene_and_repeated_seed():
    bad = [run("a-s1", 1, 0.02), run("a-s2", 2, 0.02, shear_s=20.0)]
    with pytest.raises(UserError, match="shear_s"):
        ds.group(bad)
    with pytest.raises(UserError, match="seed 1 twice"):
        ds.group([run("a", 1, 0.02), run("b", 1, 0.02)])


def test_axes_baseline_and_finest():
    doc = ds.build(table())
    assert doc["baseline"] == "demo-np1"                       # the setting with most seeds
    assert doc["axes"]["dt"]["reference"] == "demo_dt50-np1"   # finest time step: t_c/50
    assert doc["axes"]["dt"]["settings"] == ["demo_dt50-np1", "demo_dt20-np1", "demo-np1"]
    assert doc["axes"]["L_y"]["reference"] == "demo_ly16-np1"  # finest length: the longest
    assert doc["axes"]["ranks"]["reference"] == "demo-np1"
    assert doc["settings"]["demo_ly4-np1"]["axis"] == "L_y"
    # a setting changing two things at once is not placed on an axis
    mixed = table() + [run("odd", 1, 0.02, scene="odd", L_y_dp=4.0, timestep_fraction_tc=0.05)]
    doc = ds.build(mixed)
    assert doc["settings"]["odd-np1"]["axis"].startswith("other")
    assert "error_estimate" not in doc["settings"]["odd-np1"]


def test_within_seed_spread_decision():
    # seed std 0.001 of the baseline; a one-seed setting against a one-seed reference:
    # sigma = 0.001 sqrt(2) = 0.00141, band 2 sigma = 0.00283
    doc = ds.build(table(ly4_C=0.0190 + 0.0020, ly16_C=0.0190))        # 0.0020 < 0.00283: negligible
    c = doc["settings"]["demo_ly4-np1"]["comparisons"]["L_y"]["scores"]["C_liq"]
    assert c["sigma"] == pytest.approx(0.001 * math.sqrt(2))
    assert c["diff"] == pytest.approx(0.0020) and c["within_seed_spread"] is True
    doc = ds.build(table(ly4_C=0.0190 + 0.0040, ly16_C=0.0190))        # 0.0040 > 0.00283: an effect
    c = doc["settings"]["demo_ly4-np1"]["comparisons"]["L_y"]["scores"]["C_liq"]
    assert c["within_seed_spread"] is False and c["rel"] == pytest.approx(0.004 / 0.019)
    # the baseline (3 seeds, mean 0.019) against t_c/50 (one seed, 0.0200): sigma = 0.001 sqrt(1/3 + 1)
    b = doc["settings"]["demo-np1"]["comparisons"]["dt"]["scores"]["C_liq"]
    assert b["sigma"] == pytest.approx(0.001 * math.sqrt(4 / 3)) and b["diff"] == pytest.approx(-0.001)
    # a score identical in every run has zero spread: any difference is an effect
    assert doc["settings"]["demo-np1"]["comparisons"]["dt"]["scores"]["alpha"]["within_seed_spread"] is True


def test_undetermined_without_seeds():
    runs = [run("demo-s1", 1, 0.018), run("demo_ly16-s1", 1, 0.03, scene="demo_ly16", L_y_dp=16.0)]
    doc = ds.build(runs, baseline="demo-np1")
    assert doc["settings"]["demo-np1"]["comparisons"]["L_y"]["scores"]["C_liq"]["within_seed_spread"] is None


def test_error_estimate_adds_the_axes():
    doc = ds.build(table())
    est = doc["settings"]
    rel_dt = abs(0.019 - 0.0200) / 0.0200          # baseline (t_c/10) against t_c/50
    rel_ly = abs(0.019 - 0.0190) / 0.0190          # baseline (L_y = 8) against L_y = 16
    assert est["demo-np1"]["error_estimate"]["C_liq"]["rel_error"] == pytest.approx(rel_dt + rel_ly)
    # L_y = 4 at t_c/10: its own L_y difference plus the baseline's time-step one
    assert est["demo_ly4-np1"]["error_estimate"]["C_liq"]["rel_error"] == pytest.approx(
        abs(0.0185 - 0.0190) / 0.0190 + rel_dt)
    # t_c/50 is the finest time step: only the baseline's L_y difference remains
    assert est["demo_dt50-np1"]["error_estimate"]["C_liq"]["rel_error"] == pytest.approx(rel_ly)


@pytest.mark.parametrize("tol, expected", [(0.25, "demo_ly4-np1"), (0.06, "demo-np2"),
                                           (0.01, "demo_dt50-np1")])
def test_predict_cheapest_within_tolerance(tol, expected):
    # C*: baseline 0.019 (5 % from t_c/50's 0.0200), L_y = 4 0.0160 (16 % from L_y = 16's 0.0190,
    # so 21 % in all), 2 ranks 0.019: estimated errors 0.05 (np1, np2), 0.208 (L_y = 4), 0 (t_c/50)
    doc = json.loads(json.dumps(json_safe(ds.build(table(ly4_C=0.0160, np2_C=0.019)))))   # as read back
    out = predict_dem_setting(doc, tol, "C_liq")
    assert out["setting"] == expected
    assert out["error"] <= tol
    # every cheaper setting was rejected for its error
    for r in out["rejected"]:
        if r["cost_particle_steps"] < out["cost_particle_steps"]:
            assert r["error"] > tol
    # demo on 2 ranks costs the same work as on 1: the measured wall time (half) breaks the tie
    if expected == "demo-np2":
        assert "demo-np1" not in [r["setting"] for r in out["rejected"]]


def test_predict_none_within_and_bad_quantity():
    doc = ds.build(table(ly16_C=0.0200))   # now even t_c/50 inherits the baseline's 5 % L_y difference
    assert ds.choose(doc, 0.06, "C_liq")["setting"] == "demo_ly16-np1"    # 0.05, cheaper than t_c/50
    out = ds.choose(doc, 0.01, "C_liq")
    assert out["setting"] is None and "no DEM setting" in out["reason"]
    with pytest.raises(UserError, match="--quantity 'x_c'"):
        ds.choose(doc, 0.1, "x_c")


def test_noise_flag():
    runs = table()
    runs[2] = run("demo-s3", 3, 0.040)              # a wide seed spread: 2 sigma / C of order 1
    out = ds.choose(ds.build(runs), 2.0, "C_liq")
    assert out["setting"] == "demo_ly4-np1"
    assert out["resolved"] is False and "more seeds" in out["reason"]


def _cli(args):
    return subprocess.run([sys.executable, "-m", "workflow.cli", "predict", *args], capture_output=True,
                          text=True, cwd=ROOT)


def test_cli_predict_dem_settings(tmp_path):
    p = tmp_path / "dem_settings.json"
    p.write_text(json.dumps(json_safe(ds.build(table(ly4_C=0.0160, np2_C=0.019)))))
    r = _cli(["--dem-settings", str(p), "--tolerance", "0.06", "--quantity", "C_liq"])
    assert r.returncode == 0 and r.stdout.splitlines()[0] == "demo-np2", r.stderr
    r = _cli(["--dem-settings", str(p), "--tolerance", "0.1", "--json"])         # C_liq is the default
    assert r.returncode == 0 and json.loads(r.stdout)["quantity"] == "C_liq"


@pytest.mark.parametrize("content, msg", [
    ("{not json", "not valid JSON"),
    (json.dumps({"schema": "other"}), "field 'schema'"),
    (json.dumps({"schema": ds.SCHEMA, "settings": {}}), "field 'settings'"),
    (json.dumps({"schema": ds.SCHEMA, "settings": {"a": {"cost": {}}}}), "settings.a.cost"),
    (None, "missing"),
])
def test_cli_bad_dem_settings_file(tmp_path, content, msg):
    p = tmp_path / "ds.json"
    if content is not None:
        p.write_text(content)
    r = _cli(["--dem-settings", str(p), "--tolerance", "0.1", "--quantity", "C_liq"])
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("wetshear predict: error: ") and msg in lines[0]
    assert str(p) in lines[0] and r.stdout == ""


def test_band_centre_liquid_synthetic():
    # Q = Q0 outside the band centre, Q0/2 inside |x| < W/sqrt(2); W = 2 on row 0, 4 on row 1
    x = np.linspace(-10, 10, 2001)
    z = np.array([1.0, 2.0, 3.0])
    W = np.array([2.0, 4.0, 6.0])
    Q0 = 0.007
    inside = np.abs(x)[None, :] < W[:, None] / np.sqrt(2)
    Q = np.where(inside, Q0 / 2, Q0)[None].repeat(2, axis=0)
    Q[1] *= 0.5                                         # second time window: everything halved
    out = band_centre_liquid(Q, x, z, W, Q0, [0, 1])
    assert out == pytest.approx([0.5, 0.25])
    # the band centre is what is measured: raising Q outside it changes nothing
    Q2 = np.where(inside, Q0 / 2, 3 * Q0)[None]
    assert band_centre_liquid(Q2, x, z, W, Q0, np.array([True, True, False])) == pytest.approx([0.5])


def test_bridge_counts():
    free = np.array([1, 2, 3])
    id_i = np.array([1, 1, 2, 10, 3])
    id_j = np.array([2, 10, 3, 11, 1])
    vb = np.array([2.0, 4.0, 0.0, 6.0, 0.0])            # two dry contacts
    vol, n, ends = bridge_counts(free, id_i, id_j, vb)
    # wet: (1,2) 2 free ends, (1,10) 1 free end, (10,11) none
    assert (vol, n, ends) == (12.0, 3, 3)


def test_cost_projection():
    from workflow.analysis.dem_cost import fit_ghost_cost, ghost_ratio, grid, project

    assert grid(16, 60, 20) == (8, 2) and grid(64, 60, 20) == (16, 4) and grid(2, 60, 20) == (2, 1)
    # a 10 x 10 subdomain inside the grid with a 1 d_p shell on all four sides: 12 x 12 - 100
    assert ghost_ratio(9, 30, 30, 1.0) == pytest.approx(44 / 100)
    work, rate1 = 1.8e11, 4.0e6
    rows = {r["ranks"]: r for r in project(work, rate1, 1.8, [1, 2, 16, 64], 60, 20, 1.5)}
    assert rows[1]["wall_s_constant"] == pytest.approx(work / rate1) == pytest.approx(rows[1]["wall_s_ghost"])
    # both models reproduce the measured 1 -> 2 speed-up
    for key in ("wall_s_constant", "wall_s_ghost"):
        assert rows[1][key] / rows[2][key] == pytest.approx(1.8)
    assert rows[16]["wall_s_constant"] == pytest.approx(work / (rate1 * 16 * 0.9))
    # the ghost model loses efficiency as subdomains shrink; never better than the constant one
    e = [rows[p]["efficiency_ghost"] for p in (2, 16, 64)]
    assert e[0] > e[1] > e[2] > 0 and rows[64]["wall_s_ghost"] >= rows[64]["wall_s_constant"]
    with pytest.raises(ValueError):
        fit_ghost_cost(1.2, 60, 20, 1.5)


def test_fit_error_widens_the_band_and_unresolved_rejections():
    # L_y = 4 differs by 0.004 (> 2 sigma of the seeds, 0.00283) ...
    runs = table(ly4_C=0.0190 + 0.0040, ly16_C=0.0190)
    assert ds.build(runs)["settings"]["demo_ly4-np1"]["comparisons"]["L_y"]["scores"]["C_liq"][
        "within_seed_spread"] is False
    # ... but with a fit error of 0.003 on that run the difference is within sqrt(0.003^2 + 0.001^2) x 2
    for r in runs:
        r["C_liq_err"] = 0.003 if r["run"] == "demo_ly4-s1" else 0.0005
    c = ds.build(runs)["settings"]["demo_ly4-np1"]["comparisons"]["L_y"]["scores"]["C_liq"]
    assert c["sigma"] == pytest.approx(math.sqrt(0.003 ** 2 + 0.001 ** 2))
    assert c["within_seed_spread"] is True
    # a rejection within the seed noise is reported as not resolved
    out = ds.choose(ds.build(table(ly4_C=0.0160)), 0.1, "C_liq")
    ly4 = next(r for r in out["rejected"] if r["setting"] == "demo_ly4-np1")
    assert ly4["error"] > 0.1 and ("not resolved" in ly4["why"]) is (not ly4["resolved"])
    # L_y = 4 alone: 0.0160 against 0.0190, |rel| 0.158; noise 2 x 0.001 sqrt(2) / 0.019 = 0.149
    assert ly4["resolved"] is False                       # 0.158 - 0.149 < 0.1
    out = ds.choose(ds.build(table(ly4_C=0.0100)), 0.1, "C_liq")
    ly4 = next(r for r in out["rejected"] if r["setting"] == "demo_ly4-np1")
    assert ly4["resolved"] is True                        # 0.474 - 0.149 > 0.1


SHIPPED = ROOT / "validation" / "dem_settings" / "dem_settings.json"


@pytest.mark.skipif(not SHIPPED.exists(), reason="no shipped dem_settings.json")
def test_shipped_measurement():
    """The measured trade of docs/scenes.md: L_y = 4 changes C* beyond the seed spread of L_y = 16
    (a resolved rejection), L_y = 8 and the time step do not; at 10 % no measured setting
    qualifies (the finest, t_c/50 at L_y = 16, was not run), at 20 % L_y = 16 at t_c/10 does,
    unresolved by the seed noise."""
    doc = ds.validate(json.loads(SHIPPED.read_text()))
    assert doc["axes"]["L_y"]["reference"] == "demo_ly16-np1"
    ly4 = doc["settings"]["demo_ly4-np1"]["comparisons"]["L_y"]["scores"]["C_liq"]
    assert ly4["within_seed_spread"] is False and ly4["rel"] < -0.5
    ly8 = doc["settings"]["demo-np1"]["comparisons"]["L_y"]["scores"]["C_liq"]
    assert ly8["within_seed_spread"] is True
    dt = doc["settings"]["demo-np1"]["comparisons"]["dt"]["scores"]["C_liq"]
    assert dt["within_seed_spread"] is True
    assert predict_dem_setting(doc, 0.1, "C_liq")["setting"] is None
    out = predict_dem_setting(doc, 0.2, "C_liq")
    assert out["setting"] == "demo_ly16-np1" and out["resolved"] is False
    rej = {r["setting"]: r for r in out["rejected"]}
    assert rej["demo_ly4-np1"]["resolved"] is True and rej["demo-np1"]["resolved"] is False
    # demo_ly16 seed 2's (2.1) fit failed: its W_top is left out, not averaged in
    w = doc["settings"]["demo_ly16-np1"]["scores"]["W_top"]
    assert w["n"] == 1 and 2.5 < w["mean"] < 3.5


def test_spread_leaves_out_scores_a_run_could_not_give():
    s = ds.spread([1.0, float("nan"), 3.0])
    assert s["n"] == 2 and s["mean"] == 2.0 and s["std"] == pytest.approx(math.sqrt(2.0))
    assert math.isnan(s["values"][1]) and len(s["values"]) == 3
    s = ds.spread([None, float("nan")])           # None: a NaN as read back from JSON
    assert s["n"] == 0 and math.isnan(s["mean"])
    assert math.isnan(ds.mean_variance(s, 0.1))


def _fit_json(tmp_path, **over):
    fit = {"W_top": 0.0066, "H": 0.0234, "alpha": 0.35, "W_top_err": 4e-4, "H_err": 7e-3, "alpha_err": 0.03,
           "band_fit_ok": True, "z0": 0.0, "z": [0.002 * i for i in range(1, 9)],
           "W": [0.003 + 0.0004 * i for i in range(1, 9)]}
    fit.update(over)
    (tmp_path / "cg").mkdir(exist_ok=True)
    (tmp_path / "cg" / "fit.json").write_text(json.dumps(fit))
    return tmp_path


@pytest.mark.parametrize("over, note", [
    ({"band_fit_ok": False, "W_top": None, "H": None, "W_top_err": None}, "did not converge"),
    ({"W_top": 0.0443, "H": 22.7, "W_top_err": 12.0}, "H = 22.7 m outside"),   # demo_ly16 seed 2
])
def test_a_failed_or_insane_band_fit_gives_no_W_top_and_the_measured_W(tmp_path, over, note):
    from workflow.analysis.dem_scores import fit_scores

    d_p = 0.0022
    out = fit_scores(_fit_json(tmp_path, **over), d_p, H_bed=0.0175)
    assert out["band_fit_ok"] is False and note in out["band_fit_note"]
    assert all(math.isnan(out[k]) for k in ("W_top", "H", "alpha", "W_top_err"))
    assert out["W_z_dp"][0] == pytest.approx(0.0034 / d_p) and out["z_dp"][-1] == pytest.approx(0.016 / d_p)
    ok = fit_scores(_fit_json(tmp_path), d_p, H_bed=0.0175)
    assert ok["band_fit_ok"] and ok["W_top"] == pytest.approx(3.0) and "W_z_dp" not in ok
