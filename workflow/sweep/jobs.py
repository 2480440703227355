# SPDX-License-Identifier: GPL-2.0-or-later
"""Run the DEM jobs of a sweep: one `wetshear dem run POINT --seed N --np 1` per (point, seed).

The jobs run as separate processes, ``jobs`` at a time (concurrent.futures: one job per core,
1 MPI rank each, which is how a batch of small DEM runs uses a machine best); every job is
started with --resume, so an interrupted sweep continues where each run stopped and a finished
run is not run again.  The runs live in the sweep's own runs root (``runs/BASE-sweep``), its
scenes in ``scenes/`` and each job's output in ``logs/POINT-sN.log`` there.
"""
from __future__ import annotations

import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

from workflow import layout


@dataclass(frozen=True)
class Job:
    point: str
    seed: int
    scene_file: Path

    @property
    def run_name(self) -> str:
        return layout.seed_run_name(self.point, self.seed)


@dataclass(frozen=True)
class JobResult:
    job: Job
    returncode: int
    wall_s: float
    skipped: bool     # finished before this sweep started


def sweep_env(sweep_dir: Path) -> dict[str, str]:
    """The environment of a job: the sweep folder is its runs root."""
    return {**os.environ, "WETSHEAR_RUNS": str(Path(sweep_dir).resolve())}


def is_finished(sweep_dir: Path, run_name: str) -> bool:
    return layout.dem_complete(Path(sweep_dir) / run_name).exists()


def check_same_scene(sweep_dir: Path, run_name: str, digest: str) -> None:
    """UserError when the sweep folder holds a run of this name made from another scene."""
    import json

    from workflow.errors import UserError

    state = layout.state_file(Path(sweep_dir) / run_name)
    if not state.exists():
        return
    try:
        recorded = json.loads(state.read_text()).get("scene_digest")
    except (OSError, ValueError):
        raise UserError(f"{state}: unreadable runner state of the sweep run {run_name}") from None
    if recorded != digest:
        raise UserError(f"{Path(sweep_dir) / run_name}: this run was made from another scene than the sweep's point now "
                        f"(another --shear-s or base?); remove that run folder or sweep into another runs root")


def command(job: Job) -> list[str]:
    return [sys.executable, "-m", "workflow.cli", "dem", "run", str(job.scene_file), "--seed", str(job.seed),
            "--np", "1", "--resume"]


def run_job(sweep_dir: Path, job: Job) -> JobResult:
    """One DEM job, its output to logs/RUN.log; a finished run is skipped."""
    if is_finished(sweep_dir, job.run_name):
        return JobResult(job, 0, 0.0, True)
    log = Path(sweep_dir) / "logs" / f"{job.run_name}.log"
    log.parent.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with open(log, "a", encoding="utf-8") as out:
        rc = subprocess.run(command(job), stdout=out, stderr=subprocess.STDOUT, env=sweep_env(sweep_dir),
                            cwd=layout.ROOT).returncode
    return JobResult(job, rc, time.perf_counter() - t0, False)


def check_not_held(sweep_dir: Path, jobs: list[Job]) -> None:
    """UserError naming the first run whose DEM lock another process holds (workflow/locks.py): a
    job of an earlier sweep that was killed (kill -9 leaves its `dem run` running) would make this
    job fail at once with only its exit code reported."""
    from workflow.errors import UserError
    from workflow.locks import held_by

    busy = [m for j in jobs if (m := held_by(layout.lock_file(Path(sweep_dir) / j.run_name, "dem"),
                                             f"the sweep's DEM run {j.run_name}")) is not None]
    if busy:
        more = f" ({len(busy) - 1} more runs of the sweep are held too)" if len(busy) > 1 else ""
        raise UserError(f"{busy[0]}{more}; a job of an earlier sweep still running? nothing was started")


def run_jobs(sweep_dir: Path, jobs: list[Job], n_parallel: int, on_done=None) -> list[JobResult]:
    """Run every job, ``n_parallel`` at once; ``on_done(result)`` after each.  A run held by
    another process (check_not_held) stops the sweep before any job starts."""
    check_not_held(sweep_dir, jobs)
    results = []
    with ThreadPoolExecutor(max_workers=n_parallel) as pool:
        futures = [pool.submit(run_job, sweep_dir, j) for j in jobs]
        for fut in as_completed(futures):
            res = fut.result()
            results.append(res)
            if on_done:
                on_done(res)
    return results
