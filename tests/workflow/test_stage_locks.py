# SPDX-License-Identifier: GPL-2.0-or-later
"""One process per stage of a run folder, with real processes (workflow/locks.py).

A run folder whose inputs are present but damaged: every stage command gets past the run
resolution, takes its lock and then stops on the damaged input (exit 2).  While another process
holds a stage's lock, that stage's command stops at once with one line naming the holder's PID.
After the holders are killed with SIGKILL (their lock files stay behind), each command takes its
lock and removes the stale temporary files of its own outputs, and only those.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from workflow import layout
from workflow.atomic import temp_glob

ROOT = Path(__file__).resolve().parents[2]
WETSHEAR = [sys.executable, "-m", "workflow.cli"]
STAGES = ["cg", "fit", "calibrate", "continuum", "study", "variants", "report"]
HOLD = ("import sys, time; from pathlib import Path; from workflow.locks import acquire; "
        "acquire(Path(sys.argv[1]), sys.argv[2]); print('locked', flush=True); time.sleep(600)")


@pytest.fixture
def run(tmp_path):
    runs = tmp_path / "runs"
    run = runs / "dum"
    for f, text in ((layout.run_json(run), "{}"), (layout.dem_complete(run), "{}"), (layout.cg_file(run), "garbage"),
                    (layout.fit_file(run), '{"W": '), (layout.calibration_file(run), '{"C_liq": '),
                    (layout.calibrated_file(run), "garbage")):
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(text)
    return run


def _env(run: Path) -> dict:
    return {**os.environ, "WETSHEAR_RUNS": str(run.parent)}


def _all(run: Path) -> dict[str, subprocess.CompletedProcess]:
    """Every stage command on the run, at once; their results."""
    procs = {s: subprocess.Popen(WETSHEAR + [s, run.name], cwd=ROOT, env=_env(run), stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, text=True) for s in STAGES}
    out = {}
    for s, p in procs.items():
        o, e = p.communicate(timeout=600)
        out[s] = subprocess.CompletedProcess(p.args, p.returncode, o, e)
    return out


def test_stage_locks(run):
    holders = {}
    try:
        for s in STAGES:
            holders[s] = subprocess.Popen([sys.executable, "-c", HOLD, str(run), s], cwd=ROOT, env=_env(run),
                                          stdout=subprocess.PIPE, text=True, start_new_session=True)
        for s, h in holders.items():
            assert h.stdout.readline().strip() == "locked", s
        for s, res in _all(run).items():
            lines = res.stderr.strip().splitlines()
            assert res.returncode == 2 and len(lines) == 1 and "Traceback" not in res.stderr, (s, res.stderr)
            assert lines[0].startswith(f"wetshear {s}: error: ") and f"PID {holders[s].pid}" in lines[0] \
                and f"stage {s}" in lines[0], (s, lines[0])
    finally:
        for h in holders.values():
            os.killpg(h.pid, signal.SIGKILL)
            h.wait()
    for s in STAGES:
        assert layout.lock_file(run, s).read_text().split()[0] == str(holders[s].pid), "left by the killed holder"

    # stale temporaries of every stage's outputs, and one of a file no stage writes
    stale = {}
    for s in STAGES:
        files, folders = layout.stage_temp_targets(run, s)
        target = files[0] if files else folders[0] / "index.html"
        target.parent.mkdir(parents=True, exist_ok=True)
        stale[s] = target.parent / temp_glob(target.name).replace("*", "killed")
        stale[s].write_text("half written")
    foreign = layout.continuum_dir(run) / temp_glob("other.json").replace("*", "x")
    foreign.write_text("not ours")
    for s, res in _all(run).items():  # each takes its lock, then stops on the damaged input
        lines = res.stderr.strip().splitlines()
        assert res.returncode == 2 and len(lines) == 1 and "Traceback" not in res.stderr, (s, res.stderr)
        assert "in use" not in lines[0], (s, lines[0])
        assert not stale[s].exists(), f"{s} left the stale {stale[s].name}"
        assert not layout.lock_file(run, s).exists(), f"{s} left its lock file"
    assert foreign.exists()
