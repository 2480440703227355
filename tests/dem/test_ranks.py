# SPDX-License-Identifier: GPL-2.0-or-later
"""Defaults that fit the machine (workflow/dem/ranks.py): --np auto and the DEM's rate warning."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from workflow.dem import ranks
from workflow.dem.ranks import RateWatch, auto_ranks

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("cores, load, want, why", [
    (2, 1.9, 1, "2 cores, load 1.9: 1 rank"),
    (2, 0.3, 2, "2 cores, load 0.3: 2 ranks"),
    (2, 14.2, 1, "2 cores, load 14.2: 1 rank"),     # the busy machine of issue 14: never 0
    (8, 2.6, 5, "8 cores, load 2.6: 5 ranks"),
    (1, 0.0, 1, "1 core, load 0.0: 1 rank"),
])
def test_auto_ranks_is_the_cores_minus_the_load(monkeypatch, cores, load, want, why):
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: set(range(cores)))
    monkeypatch.setattr(os, "getloadavg", lambda: (load, 0.0, 0.0))
    assert auto_ranks() == (want, why)


def test_dem_run_defaults_to_auto_and_prints_why(tmp_path):
    env = {**os.environ, "WETSHEAR_RUNS": str(tmp_path / "runs")}
    r = subprocess.run([sys.executable, "-m", "workflow.cli", "dem", "run", "tiny", "--check"], cwd=ROOT,
                       capture_output=True, text=True, timeout=120, env=env)
    assert r.returncode == 0, r.stderr
    line = r.stdout.splitlines()[0]
    n = len(os.sched_getaffinity(0))
    assert line.startswith(f"dem tiny: --np auto: {n} core") and " rank" in line, line
    chosen = int(line.split(": ")[-1].split()[0])
    assert f"on {chosen} rank(s)" in r.stdout                   # the estimate uses the choice
    r = subprocess.run([sys.executable, "-m", "workflow.cli", "dem", "run", "tiny", "--check", "--np", "many"],
                       cwd=ROOT, capture_output=True, text=True, timeout=120, env=env)
    assert r.returncode == 2 and "--np" in r.stderr and "'many'" in r.stderr and len(r.stderr.splitlines()) == 1


def test_makefile_default_is_auto():
    mk = (ROOT / "Makefile").read_text()
    assert "\nNP    ?= auto\n" in mk and "--np $(NP)" in (ROOT / "workflow" / "pipeline.mk").read_text()


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def _feed(watch, clock, stage, seconds, steps_per_s, atoms=1000, step0=0, dt=1.0):
    """One LIGGGHTS process of ``stage``: thermo rows every ``dt`` s at ``steps_per_s``."""
    watch.mark(stage)
    step, notes = step0, []
    for _ in range(int(seconds / dt)):
        clock.t += dt
        step += int(steps_per_s * dt)
        notes.append(watch.update(step, atoms))
    return step, notes


def test_rate_watch_shows_the_rate_and_warns_once_below_a_third():
    clock, warnings = Clock(), []
    w = RateWatch(warnings.append, window_s=10.0, clock=clock)
    step, notes = _feed(w, clock, "shear", 30, 300)                # 300 steps/s x 1000 atoms
    assert notes[-1] == "3e+05 particle-steps/s" and w.reference["shear"] == pytest.approx(3e5)
    step, notes = _feed(w, clock, "shear", 30, 120, step0=step)   # 0.4 of the start: no warning
    assert not warnings and notes[-1] == "1.2e+05 particle-steps/s"
    step, notes = _feed(w, clock, "shear", 30, 90, step0=step)    # 0.3: warned, once
    assert len(warnings) == 1 and "9e+04 particle-steps/s" in warnings[0] and "3e+05" in warnings[0]
    assert "start of the shear" in warnings[0] and "--np" in warnings[0]
    _feed(w, clock, "shear", 30, 30, step0=step)
    assert len(warnings) == 1


def test_rate_watch_compares_each_stage_with_its_own_start():
    """The fill (loose particles) runs faster than the shear (a dense wet bed): no warning."""
    clock, warnings = Clock(), []
    w = RateWatch(warnings.append, window_s=10.0, clock=clock)
    step, _ = _feed(w, clock, "fill", 20, 1000)
    step, _ = _feed(w, clock, "shear", 40, 250, step0=step)
    assert not warnings and w.reference == {"fill": pytest.approx(1e6), "shear": pytest.approx(2.5e5)}
    # a short process (one window) reports the rate but cannot warn before a full window
    _, notes = _feed(w, clock, "shear", 5, 10, step0=step)
    assert notes[-1] and not warnings


def test_rate_watch_ignores_the_start_up_of_a_process():
    """The first row of a chunk comes after LIGGGHTS read its restart: that pause is not a slow rate."""
    clock, warnings = Clock(), []
    w = RateWatch(warnings.append, window_s=10.0, clock=clock)
    step, _ = _feed(w, clock, "shear", 20, 300)
    clock.t += 60.0                                               # a long start-up of the next chunk
    _, notes = _feed(w, clock, "shear", 20, 300, step0=step)
    assert not warnings and notes[-1] == "3e+05 particle-steps/s"


def test_load_note():
    assert ranks.load_note().startswith("load ") and "cores" in ranks.load_note()
