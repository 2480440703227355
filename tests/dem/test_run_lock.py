# SPDX-License-Identifier: GPL-2.0-or-later
"""One process per run folder, and the checkpoint fallback, with real processes (no mocks).

A real run of a small scene (the tiny scene's particles and contacts in a 10 x 3 x 4 d_p cell,
7 chunks of 0.1 s) is started in the background and, once two checkpoints are written, stopped
(SIGSTOP: it keeps its lock, and the test does not depend on the machine's speed).  A second
`dem run`, `--resume` and `--force` on the same folder each stop with exit code 2 and one line
naming the runner's PID, and nothing of the run is deleted.  Then the runner is killed with
SIGKILL (with mpirun and LIGGGHTS): its lock file stays behind with its PID, but the kernel has
released the lock.  Its last checkpoint is truncated; `--resume` takes the lock, says that the last checkpoint
is unusable, resumes from the one before it, re-runs the chunk in between, bit-identically, and
completes; the killed run's stale temporary files are removed.
"""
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

from dem_dumps import TCOL, thermo
from workflow.layout import (chunk_log, chunk_restart, chunk_thermo, dem_complete, dumps_dir,
                             lock_file, state_file)

ROOT = Path(__file__).resolve().parents[2]
WETSHEAR = [sys.executable, "-m", "workflow.cli"]
pytestmark = pytest.mark.dem

SMALL = {"width_dp = 20": "width_dp = 10", "periodic_length_dp = 5": "periodic_length_dp = 3",
         "fill_height_dp = 6": "fill_height_dp = 4", "timestep_fraction_tc = 0.1": "timestep_fraction_tc = 0.2",
         "fill_duration_s = 0.2": "fill_duration_s = 0.09", "settle_duration_s = 0.4": "settle_duration_s = 0.09",
         "shear_duration_s = 6.0": "shear_duration_s = 0.49", "dump_interval_s = 0.2": "dump_interval_s = 0.1",
         "checkpoint_interval_s = 1.0": "checkpoint_interval_s = 0.1", "burst_duration_s = 0.5": "burst_duration_s = 0.0"}


def small_scene(path: Path) -> Path:
    text = (ROOT / "dem_inputs" / "scenes" / "tiny.toml").read_text()
    for old, new in SMALL.items():
        assert old in text, old
        text = text.replace(old, new)
    path.write_text(text)
    return path


def _env(runs: Path) -> dict:
    return {**os.environ, "WETSHEAR_RUNS": str(runs)}


def _rows(text: bytes) -> np.ndarray:
    """The rows of a bridges dump as a set: each bridge with id_i < id_j (its two ends swapped
    otherwise), sorted (the order of pairs and ends follows the neighbour lists); without the
    periodic flag, which depends on which end is i."""
    rows = np.array([[float(v) for v in line.split()] for line in text.decode().splitlines()[9:]])
    swap = rows[:, 6] > rows[:, 7]
    rows[swap] = rows[swap][:, [3, 4, 5, 0, 1, 2, 7, 6, 8, 9]]
    rows[:, 8] = 0.0  # the periodic flag: whether end j is a periodic image as seen from end i
    return rows[np.lexsort(rows.T[::-1])]


def _next_chunk(run: Path) -> int:
    try:
        return json.loads(state_file(run).read_text())["next_chunk"]
    except (OSError, ValueError, KeyError):
        return -1


def test_second_process_refused_then_kill_and_fallback_resume(tmp_path, liggghts, plugin_lib):
    scene = small_scene(tmp_path / "small.toml")
    runs = tmp_path / "runs"
    run = runs / "small"
    log = open(tmp_path / "first.err", "w")
    first = subprocess.Popen(WETSHEAR + ["dem", "run", str(scene)], cwd=ROOT, env=_env(runs),
                             start_new_session=True, stdout=subprocess.DEVNULL, stderr=log)
    lock = lock_file(run, "dem")
    try:
        t_end = time.monotonic() + 600
        # two checkpoints written (chunks 1, 2) and chunk 3 started (its log open: the runner is
        # past deleting the checkpoint before those two)
        while _next_chunk(run) < 3 or not chunk_log(run, _next_chunk(run)).exists():
            assert first.poll() is None, f"the run ended early: {(tmp_path / 'first.err').read_text()[-2000:]}"
            assert time.monotonic() < t_end, "the run made no progress"
            time.sleep(0.1)
        os.killpg(first.pid, signal.SIGSTOP)  # the runner, mpirun and LIGGGHTS: still holding the lock
        assert lock.read_text().split()[0] == str(first.pid)

        # three more processes on the locked folder, at once (each waits only for Python to start)
        others = {flag: subprocess.Popen(WETSHEAR + ["dem", "run", str(scene)] + ([flag] if flag else []),
                                         cwd=ROOT, env=_env(runs), stdout=subprocess.PIPE,
                                         stderr=subprocess.PIPE, text=True)
                  for flag in ("", "--resume", "--force")}
        for flag, p in others.items():
            out, err = p.communicate(timeout=300)
            lines = err.strip().splitlines()
            assert p.returncode == 2, (flag, out[-1000:], err[-1000:])
            assert len(lines) == 1 and "Traceback" not in err, (flag, err)
            assert f"PID {first.pid}" in lines[0] and "in use" in lines[0], (flag, lines[0])
        assert first.poll() is None
        assert state_file(run).exists(), "--force on a locked run deleted it"
    finally:
        os.killpg(first.pid, signal.SIGKILL)  # the runner, mpirun and LIGGGHTS
        first.wait()
        log.close()
    assert not dem_complete(run).exists()
    assert lock.read_text().split()[0] == str(first.pid), "the killed runner's lock file stays behind"

    k = _next_chunk(run)
    assert k >= 3
    last, before = chunk_restart(run, k - 1), chunk_restart(run, k - 2)
    assert last.is_file() and before.is_file(), "the runner keeps the last two checkpoints"
    assert not chunk_restart(run, k - 3).exists()
    with open(last, "r+b") as f:  # a damaged last checkpoint: cut to half its size
        f.truncate(last.stat().st_size // 2)
    thermo_before = np.loadtxt(chunk_thermo(run, k - 1), ndmin=2)
    dumps_before = {p.name: p.read_bytes() for p in dumps_dir(run).glob("*.txt")
                    if thermo_before[0, 0] <= int(p.name.split(".")[1]) < thermo_before[-1, 0]}
    assert dumps_before, "the chunk run again wrote dumps"

    stale = [state_file(run).parent / ".state.json.killed.tmp", chunk_thermo(run, k).parent / ".chunk.009.txt.x.tmp",
             run / "dem" / "chunks" / ".chunk.009.liggghts.y.tmp"]
    for f in stale:  # what a killed runner leaves between writing a temporary file and renaming it
        f.write_text("half written")

    resumed = subprocess.run(WETSHEAR + ["dem", "run", str(scene), "--resume"], cwd=ROOT, env=_env(runs),
                             capture_output=True, text=True, timeout=900)
    assert resumed.returncode == 0, resumed.stdout[-2000:] + resumed.stderr[-2000:]
    warn = [l for l in resumed.stderr.splitlines() if "warning" in l]
    assert len(warn) == 1 and "last checkpoint is unusable" in warn[0] and last.name in warn[0], resumed.stderr
    assert "bytes" in warn[0] and before.name in warn[0], warn[0]
    assert f"resuming after chunk {k - 2}" in resumed.stdout, resumed.stdout[-2000:]
    assert dem_complete(run).exists() and not lock.exists()
    assert not any(f.exists() for f in stale), "the stale temporary files of the killed run were removed"

    # the chunk run again from the checkpoint before is the chunk the killed run had finished: its
    # thermo rows and its dumps (the one at its last step is rewritten by the next chunk's start)
    assert np.array_equal(np.loadtxt(chunk_thermo(run, k - 1), ndmin=2), thermo_before)
    for name, data in dumps_before.items():  # atoms sorted by id; the bridges in the order of the
        after = (dumps_dir(run) / name).read_bytes()  # neighbour lists, rebuilt by a restart: as sets
        if name.startswith("atoms"):
            assert after == data, name
        else:
            assert np.array_equal(_rows(after), _rows(data)), name
    th = thermo(run)
    steps = th[:, TCOL["step"]].astype(int)
    assert np.all(np.diff(steps) > 0) and steps[0] == 0
    assert np.all(np.diff(steps) == steps[1] - steps[0]), "every thermo row once"
    done = json.loads(dem_complete(run).read_text())
    assert done["steps"] == steps[-1] and done["liquid_drift_max_rel"] <= 1e-9


def _refused(args, runs: Path, *words):
    proc = subprocess.run(WETSHEAR + args, cwd=ROOT, env=_env(runs), capture_output=True, text=True, timeout=300)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


def test_resume_without_state_json_is_refused(tmp_path, liggghts, plugin_lib):
    """A dem/ folder with files but no state.json: --resume must not silently start from scratch."""
    scene = small_scene(tmp_path / "small.toml")
    runs = tmp_path / "runs"
    dem = runs / "small" / "dem"
    (dem / "dumps").mkdir(parents=True)
    (dem / "dumps" / "atoms.720.txt").write_text("a dump of the lost run\n")
    _refused(["dem", "run", str(scene), "--resume"], runs, "no state.json", "--force")
    assert (dem / "dumps" / "atoms.720.txt").exists() and not state_file(runs / "small").exists()


def test_no_usable_checkpoint_is_refused(tmp_path, liggghts, plugin_lib):
    """The state says three chunks are done, but both checkpoints it would resume from are gone."""
    from workflow.dem.scene import load_scene

    scene = small_scene(tmp_path / "small.toml")
    runs = tmp_path / "runs"
    run = runs / "small"
    state_file(run).parent.mkdir(parents=True)
    state_file(run).write_text(json.dumps({"scene": "small", "scene_digest": load_scene(str(scene)).digest(),
                                           "next_chunk": 3, "chunk_wall_s": {}, "ranks": 1, "max_liquid_drift": 0.0,
                                           "checkpoints": {"1": {"bytes": 10, "sha256": "0"},
                                                           "2": {"bytes": 10, "sha256": "0"}}}))
    chunk_restart(run, 2).parent.mkdir(parents=True)
    chunk_restart(run, 2).write_text("cut")
    _refused(["dem", "run", str(scene), "--resume"], runs, "cannot resume", "chunk.002.restart holds 3 bytes",
             "chunk.001.restart is missing", "--force")
    assert json.loads(state_file(run).read_text())["next_chunk"] == 3, "the state is left as it was"
