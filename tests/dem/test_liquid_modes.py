# SPDX-License-Identifier: GPL-2.0-or-later
"""Liquid modes "off" (dry) and "passive" (bridges + migration, no capillary force) on real runs."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dem_dumps import COL, TCOL, atoms, run_info, thermo
from workflow.layout import dem_complete, dumps_dir

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.dem


def _one_second_of_shear(text: str) -> str:
    """tiny with 1 s of shear and no burst (its fill and settle are whole dump intervals, so the
    preflight's rounding check, at most 5 % of the run, holds for the shorter run)."""
    for old, new in (("shear_duration_s = 6.0", "shear_duration_s = 1.0"),
                     ("burst_duration_s = 0.5", "burst_duration_s = 0.0")):
        assert old in text, old
        text = text.replace(old, new)
    return text


def _short_tiny(tmp_path: Path, mode: str) -> Path:
    text = (ROOT / "dem_inputs" / "scenes" / "tiny.toml").read_text()
    text = _one_second_of_shear(text)
    text = text.replace('mode = "full"', f'mode = "{mode}"')
    scene = tmp_path / f"tiny_{mode}.toml"
    scene.write_text(text)
    runs = tmp_path / "runs"
    res = subprocess.run([sys.executable, "-m", "workflow.cli", "dem", "run", str(scene)],
                         cwd=ROOT, capture_output=True, text=True, timeout=300,
                         env={**os.environ, "WETSHEAR_RUNS": str(runs)})
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    return runs / f"tiny_{mode}"


def test_dry_scene_has_no_liquid_and_no_plugin(tmp_path):
    run = _short_tiny(tmp_path, "off")
    info = run_info(run)
    assert info["liquid"]["mode"] == "off" and info["Q0"] is None
    assert info["bridges_columns"] is None
    assert not list(dumps_dir(run).glob("bridges.*.txt"))
    text = (run / "dem" / "in.liggghts").read_text()
    assert "liquid/migration" not in text
    last = atoms(run, info["dump_steps"][-1])
    assert np.all(last[:, COL["f_liquidFilmVolume"]] == 0) and np.all(last[:, COL["f_liquidBridgeShare"]] == 0)
    # the bed still shears: the top moves with the walls near them
    top = last[(last[:, COL["type"]] == 1) & (last[:, COL["z"]] > 0.6 * info["H_bed"])]
    x = top[:, COL["x"]] / info["d_p"]
    assert top[x < -7, COL["vy"]].mean() < -0.3 * info["V"]
    assert top[x > 7, COL["vy"]].mean() > 0.3 * info["V"]


def test_passive_scene_migrates_liquid_without_force(tmp_path):
    run = _short_tiny(tmp_path, "passive")
    info = run_info(run)
    text = (run / "dem" / "in.liggghts").read_text()
    assert "surfaceTension scalar 0.0" in text and "cohesion liquid/migration" in text
    th = thermo(run)
    wet = th[:, TCOL["step"]] >= info["shear_start_step"]
    ref = info["n_free"] * info["film_volume_per_particle"]
    assert np.max(np.abs(th[wet, TCOL["liquid_total"]] - ref)) / ref <= 1e-9
    assert th[wet, TCOL["bridge_share_total"]][-1] > 0.1 * ref  # bridges hold liquid
    last = atoms(run, info["dump_steps"][-1])
    assert np.std(last[last[:, COL["type"]] == 1, COL["f_liquidFilmVolume"]]) > 0
    assert json.loads(dem_complete(run).read_text())["liquid_drift_max_rel"] <= 1e-9


def test_hertz_contact_scene_runs_wet(tmp_path):
    """contact.model = "hertz" (Hertz-Mindlin + liquid/migration): runs, shears, conserves liquid."""
    text = (ROOT / "dem_inputs" / "scenes" / "tiny.toml").read_text()
    text = _one_second_of_shear(text)
    text = text.replace('model = "hooke"', 'model = "hertz"')
    scene = tmp_path / "tiny_hertz.toml"
    scene.write_text(text)
    runs = tmp_path / "runs"
    res = subprocess.run([sys.executable, "-m", "workflow.cli", "dem", "run", str(scene)],
                         cwd=ROOT, capture_output=True, text=True, timeout=600,
                         env={**os.environ, "WETSHEAR_RUNS": str(runs)})
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    run = runs / "tiny_hertz"
    assert "pair_style      gran model hertz tangential history cohesion liquid/migration" in \
        (run / "dem" / "in.liggghts").read_text()
    info = run_info(run)
    th = thermo(run)
    wet = th[:, TCOL["step"]] >= info["shear_start_step"]
    ref = info["n_free"] * info["film_volume_per_particle"]
    assert np.max(np.abs(th[wet, TCOL["liquid_total"]] - ref)) / ref <= 1e-9
    last = atoms(run, info["dump_steps"][-1])
    top = last[(last[:, COL["type"]] == 1) & (last[:, COL["z"]] > 0.6 * info["H_bed"])]
    x = top[:, COL["x"]] / info["d_p"]
    assert top[x < -7, COL["vy"]].mean() < -0.3 * info["V"] < 0.3 * info["V"] < top[x > 7, COL["vy"]].mean()
