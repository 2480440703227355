# SPDX-License-Identifier: GPL-2.0-or-later
"""Checkpoints: SIGKILL mid-run + --resume equals the uninterrupted run; 2 ranks conserve liquid."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from dem_dumps import TCOL, atoms, bridges, run_info, thermo
from workflow.layout import dem_complete
from workflow.layout import chunk_log, state_file

ROOT = Path(__file__).resolve().parents[2]
WETSHEAR = [sys.executable, "-m", "workflow.cli"]
pytestmark = pytest.mark.dem


def _run(args, runs, timeout=900):
    return subprocess.run(WETSHEAR + args, cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout, env={**os.environ, "WETSHEAR_RUNS": str(runs)})


def test_resume_after_sigkill_equals_uninterrupted(tiny_run, tmp_path):
    runs = tmp_path / "runs"
    env = {**os.environ, "WETSHEAR_RUNS": str(runs)}
    proc = subprocess.Popen(WETSHEAR + ["dem", "run", "tiny", "--np", "1"], cwd=ROOT, env=env,
                            start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    state = state_file(runs / "tiny")
    t_end = time.monotonic() + 240
    try:
        while time.monotonic() < t_end:  # wait until the run is inside the shear stage
            if state.exists() and json.loads(state.read_text())["next_chunk"] >= 3:
                break
            assert proc.poll() is None, "the run ended before it could be killed"
            time.sleep(0.1)
        # kill mid-way through the running chunk: once its log shows a few thermo rows
        k = json.loads(state.read_text())["next_chunk"]
        log = chunk_log(runs / "tiny", k)
        while time.monotonic() < t_end:
            rows = [l for l in (log.read_text().splitlines() if log.exists() else [])
                    if l.split() and l.split()[0].isdigit() and len(l.split()) == 9]
            if len(rows) >= 4:
                break
            assert proc.poll() is None, "the run ended before it could be killed"
            time.sleep(0.05)
        assert proc.poll() is None
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the runner, mpirun and liggghts
        proc.wait()
    assert not dem_complete(runs / "tiny").exists()
    done_before = json.loads(state.read_text())["next_chunk"]

    again = _run(["dem", "run", "tiny", "--np", "1"], runs)
    assert again.returncode == 2 and "--resume" in again.stderr

    resumed = _run(["dem", "run", "tiny", "--np", "1", "--resume"], runs)
    assert resumed.returncode == 0, resumed.stdout[-2000:] + resumed.stderr[-2000:]
    assert f"resuming after chunk {done_before - 1}" in resumed.stdout
    assert "steps/s" in resumed.stdout and "ETA" in resumed.stdout

    info = run_info(tiny_run)
    for step in (info["dump_steps"][len(info["dump_steps"]) // 2], info["dump_steps"][-1]):
        assert np.array_equal(atoms(runs / "tiny", step), atoms(tiny_run, step)), step
        assert np.array_equal(bridges(runs / "tiny", step), bridges(tiny_run, step)), step
    assert np.array_equal(thermo(runs / "tiny"), thermo(tiny_run))


def test_liquid_total_constant_2_ranks(tmp_path):
    """A shortened tiny scene (1 s of shear) on 2 MPI ranks: total liquid constant to 1e-9."""
    text = (ROOT / "dem_inputs" / "scenes" / "tiny.toml").read_text()
    text = text.replace("shear_duration_s = 6.0", "shear_duration_s = 1.0")
    # tiny's fill and settle are whole dump intervals, so this short run needs no rounding (preflight.py)
    assert "fill_duration_s = 0.2" in text and "settle_duration_s = 0.4" in text
    scene = tmp_path / "tiny2.toml"
    scene.write_text(text)
    runs = tmp_path / "runs"
    res = _run(["dem", "run", str(scene), "--np", "2"], runs)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    run = runs / "tiny2"
    done = json.loads(dem_complete(run).read_text())
    assert done["ranks"] == 2
    info = run_info(run)
    th = thermo(run)
    wet = th[:, TCOL["step"]] >= info["shear_start_step"]
    ref = info["n_free"] * info["film_volume_per_particle"]
    total = th[wet, TCOL["liquid_total"]]
    assert len(total) >= 10
    assert np.max(np.abs(total - ref)) / ref <= 1e-9
    assert np.all(th[:, TCOL["lost_total"]] == 0.0)
    # liquid moved: the films are no longer all equal at the end (bridges formed and ruptured)
    last = atoms(run, info["dump_steps"][-1])
    assert np.std(last[last[:, 1] == 1, 10]) > 0
