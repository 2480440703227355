# SPDX-License-Identifier: GPL-2.0-or-later
"""The multi-parameter design of `wetshear sweep BASE --design lhs:N|sobol:N --range KEY=lo:hi[:log]`
(workflow/sweep/design.py): its points fill the box, every key varied together, reproducibly;
bad designs are refused with one line and exit 2 before anything is written."""
from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from bad_input import env_runs, refused
from workflow.cli.main import main
from workflow.sweep import design as dz

RANGES = ["--range", "friction=0.3:1.0:log", "--range", "surface_tension_N_m=0.01:0.07:log",
          "--range", "restitution=0.5:0.88"]


def test_points_fill_the_box_one_per_stratum_and_are_reproducible():
    ranges = [dz.parse_range(r) for r in RANGES[1::2]]
    d = dz.parse_design("lhs:12", seed=3)
    pts = dz.make_design_points("tiny", d, ranges, 2.0)
    again = dz.make_design_points("tiny", d, ranges, 2.0)
    assert [p.scene.digest() for p in pts] == [p.scene.digest() for p in again]      # reproducible
    other = dz.make_design_points("tiny", dz.parse_design("lhs:12", seed=4), ranges, 2.0)
    assert [p.scene.digest() for p in pts] != [p.scene.digest() for p in other]
    u = np.array([[float(x) for x in p.token.split(",")] for p in pts])
    for j in range(u.shape[1]):              # a Latin hypercube: one point in each of the 12 strata of every key
        assert sorted(np.floor(u[:, j] * 12).astype(int)) == list(range(12))
    fr = np.array([p.value["contact.friction"] for p in pts])
    assert fr.min() >= 0.3 and fr.max() <= 1.0
    # :log spreads friction uniformly in its logarithm: the strata are equal in ln
    assert sorted(np.floor((np.log(fr) - math.log(0.3)) / (math.log(1.0) - math.log(0.3)) * 12).astype(int)) == \
        list(range(12))
    for p in pts:                            # every key of the range is in the point's scene, all at once
        assert p.scene.friction == pytest.approx(p.value["contact.friction"])
        assert p.scene.surface_tension_N_m == pytest.approx(p.value["liquid.surface_tension_N_m"])


def test_sobol_design_and_holdout_points(tmp_path, monkeypatch):
    runs = env_runs(monkeypatch, tmp_path / "runs")
    out = tmp_path / "slurm"
    # keys that keep tiny's time step (restitution changes t_c, and the stages' rounding with it)
    keep_dt = ["--range", "friction=0.3:1.0:log", "--range", "surface_tension_N_m=0.01:0.07:log",
               "--range", "max_bridge_volume_m3=4e-11:1.5e-10:log"]
    assert main(["sweep", "tiny", "--design", "sobol:16", *keep_dt, "--holdout", "3", "--seeds", "1,2",
                 "--emit-slurm", str(out)]) == 0
    jobs = (out / "jobs.txt").read_text().splitlines()
    assert len(jobs) == (16 + 3) * 2
    assert all("--seed 1 " in j for j in jobs[:19]) and all("--seed 2 " in j for j in jobs[19:])   # seed 1 first
    scenes = sorted((runs / "tiny-sobol16-d1" / "scenes").glob("*.toml"))
    assert len(scenes) == 19 and (runs / "tiny-sobol16-d1" / "logs").is_dir()
    h = tomllib.loads((runs / "tiny-sobol16-d1" / "scenes" / "sobol16-h0.toml").read_text())
    assert 0.3 <= h["contact"]["friction"] <= 1.0


BAD = [
    (["--design", "lhs:12", "--range", "friction=1.0:0.3"], ["--range friction=1.0:0.3", "reversed"]),
    (["--design", "lhs:12", "--range", "friction=0.5:0.5"], ["empty"]),
    (["--design", "lhs:12", "--range", "friction=0:1:log"], [":log range needs lo > 0"]),
    (["--design", "lhs:12", "--range", "friction=0.3"], ["expected KEY=lo:hi"]),
    (["--design", "lhs:12", "--range", "restitution=0.5:1.5"], ["the end 1.5 is not a valid scene", "restitution"]),
    (["--design", "lhs:12", "--range", "nosuchkey=1:2"], ["--range nosuchkey", "not a scene key"]),
    (["--design", "lhs:8", *RANGES], ["too few points for 3 ranges", "12"]),
    (["--design", "sobol:24", *RANGES], ["power of two", "sobol:32"]),
    (["--design", "grid:12", *RANGES], ["expected lhs:N or sobol:N"]),
    (["--design", "lhs:12", "--range", "friction=0.3:1", "--range", "contact.friction=0.4:0.9"], ["a key is given twice"]),
    (["--design", "lhs:12", *RANGES, "--vary", "friction=0.3"], ["--design and --vary exclude each other"]),
    (["--range", "friction=0.3:1.0", "--vary", "friction=0.3"], ["--range and --holdout go with --design"]),
    (["--design", "lhs:12", *RANGES, "--design-seed", "-1"], ["--design-seed -1"]),
    (["--design", "lhs:12", "--range", "seed=1:5"], ["seeds are given with --seeds"]),
]


@pytest.mark.parametrize("extra,words", BAD, ids=[" ".join(c[0])[:60] for c in BAD])
def test_bad_designs_are_refused_before_anything_is_written(tmp_path, monkeypatch, capsys, extra, words):
    runs = env_runs(monkeypatch, tmp_path / "runs")
    refused(capsys, ["sweep", "tiny", *extra, "--shear-s", "2", "--emit-slurm", str(tmp_path / "s")], words, runs)
    assert not any(runs.glob("tiny-*")) and not (tmp_path / "s").exists()
