# SPDX-License-Identifier: GPL-2.0-or-later
"""The closure (workflow/closure/): a known function over a design is learnt, checked by
leave-one-out and on held-out points, its Sobol' indices found; bad input refused with one line."""
from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from workflow.closure.fit import fit_closure
from workflow.closure.predict import coordinates, predict
from workflow.closure.record import read
from workflow.errors import UserError

RANGES = [{"parameter": "contact.friction", "lo": 0.3, "hi": 1.0, "log": True},
          {"parameter": "liquid.surface_tension_N_m", "lo": 0.01, "hi": 0.07, "log": True}]
SIGMA = 0.03          # seed scatter of ln C


def truth(u):
    """ln C rises with friction only; W rises with surface tension; drain is flat."""
    return {"C_liq_field": math.exp(-3.0 + 1.2 * u[0]), "W_z3.6": 2.4 + 0.5 * u[1] ** 2, "W_z5.4": 2.8 + 0.3 * u[1],
            "drain_late": 0.7}


def design_file(tmp_path, n=24, holdout=4):
    from scipy.stats import qmc

    rng = np.random.default_rng(1)
    pts = []
    for role, u_all in (("design", qmc.LatinHypercube(d=2, seed=3).random(n)),
                        ("holdout", qmc.LatinHypercube(d=2, seed=4).random(holdout))):
        for i, u in enumerate(u_all):
            t = truth(u)
            vals = {k: [v * math.exp(SIGMA * rng.standard_normal()) if k == "C_liq_field" else v + 0.03 * rng.standard_normal()
                        for _ in range(2)] for k, v in t.items()}
            value = {r["parameter"]: float(math.exp(math.log(r["lo"]) + x * (math.log(r["hi"]) - math.log(r["lo"]))))
                     for r, x in zip(RANGES, u)}
            pts.append({"name": f"{role}-{i}", "parameter": role, "value": value, "values": vals,
                        "scores": {k: float(np.mean(v)) for k, v in vals.items()}, "direction": "outward"})
    doc = {"schema": "wetshear-sweep/1", "base": "demo", "shear_s": 20.0, "seeds": [1, 2],
           "design": {"kind": "lhs", "n": n, "seed": 1, "holdout": holdout, "ranges": RANGES}, "points": pts}
    p = tmp_path / "design" / "sweep.json"
    p.parent.mkdir()
    p.write_text(json.dumps(doc))
    return p


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    from workflow.closure import gp

    tmp = tmp_path_factory.mktemp("closure")
    p = design_file(tmp, n=16)
    restarts, gp.RESTARTS = gp.RESTARTS, 0          # one optimisation per fit keeps the suite fast
    try:
        doc = fit_closure([p], [])
    finally:
        gp.RESTARTS = restarts
    out = tmp / "closure.json"
    out.write_text(json.dumps(doc))
    return doc, out


def test_leave_one_out_and_held_out_points_within_the_seed_scatter(fitted):
    doc, _ = fitted
    c = doc["targets"]["C_liq_field"]
    assert c["seed_sigma"] == pytest.approx(SIGMA, rel=0.5)          # the pooled seed scatter is measured
    assert c["loo"]["fraction_within_2_seed_sigma"] >= 0.8
    assert c["holdout"]["fraction_within_2_seed_sigma"] >= 0.75
    assert doc["targets"]["W_z3.6"]["loo"]["fraction_within_W_tol"] >= 0.8


def test_prediction_recovers_the_function_inside_the_box(fitted):
    doc, _ = fitted
    for u in ([0.2, 0.3], [0.8, 0.6]):
        pr = predict(doc, np.array(u))
        want = truth(u)
        lo, hi = pr["C_liq_field"]["interval_with_seed"]
        assert lo < want["C_liq_field"] < hi
        assert abs(pr["C_liq_field"]["value"] / want["C_liq_field"] - 1) < 0.1
        assert abs(pr["W_z3.6"]["value"] - want["W_z3.6"]) < 0.15
        assert pr["direction"] == "outward"


def test_sobol_indices_name_the_key_that_acts(fitted):
    doc, _ = fitted
    S = doc["targets"]["C_liq_field"]["sobol"]
    assert S["ST"][0] > 0.8 and S["ST"][1] < 0.1              # friction acts on C, surface tension does not


def test_tampered_closure_is_refused(fitted, tmp_path):
    _, path = fitted
    assert read(path)["schema"] == "wetshear-closure/1"
    doc = json.loads(path.read_text())
    doc["targets"]["C_liq_field"]["y"][0] += 0.5
    bad = tmp_path / "closure.json"
    bad.write_text(json.dumps(doc))
    with pytest.raises(UserError, match="does not match its sha256"):
        read(bad)


def test_scene_outside_the_box_or_off_the_base_is_refused(fitted, tmp_path):
    doc, _ = fitted
    base = (tmp_path / "m.toml")
    src = open("dem_inputs/scenes/demo.toml").read()
    u, values, warn = coordinates(doc, "demo", "demo")               # the base itself: inside
    assert not warn and values["contact.friction"] == 0.5
    base.write_text(src.replace("friction = 0.5", "friction = 0.1"))
    with pytest.raises(UserError, match="outside the design's box"):
        coordinates(doc, str(base), "demo")
    assert coordinates(doc, str(base), "demo", extrapolate=True)[2][0].startswith("extrapolation")
    stiff = tmp_path / "k.toml"
    stiff.write_text(src.replace("normal_stiffness_N_m = 120.0", "normal_stiffness_N_m = 480.0"))
    with pytest.raises(UserError, match="normal_stiffness_N_m.*not fitted on"):
        coordinates(doc, str(stiff), "demo")


def test_cli_refuses_a_tampered_file_with_exit_2(fitted, tmp_path):
    _, path = fitted
    bad = tmp_path / "c.json"
    bad.write_text(path.read_text().replace('"base": "demo"', '"base": "tiny"'))
    r = subprocess.run([sys.executable, "-m", "workflow.cli", "closure", "predict", "demo", "--closure", str(bad)],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "sha256" in r.stderr and len(r.stderr.strip().splitlines()) == 1
