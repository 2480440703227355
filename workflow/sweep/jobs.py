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


#: the values of run.json that the scene alone sets (workflow/dem/runner.py run_record), compared
#: with the point's scene when the run's state.json is gone (check_same_scene)
RECORDED = ("d_p", "density", "V", "L", "L_y", "H", "gravity", "dt", "timestep_fraction_tc", "particles",
            "contact", "liquid", "steps", "shear_start_step", "dump_steps", "checkpoint_steps", "seed")


def _differs(a, b) -> bool:
    """Whether two JSON values differ (numbers to 1e-9 relative; dicts on the keys both hold)."""
    import math

    if isinstance(a, dict) and isinstance(b, dict):
        return any(_differs(a[k], b[k]) for k in a.keys() & b.keys())
    if isinstance(a, list) and isinstance(b, list):
        return len(a) != len(b) or any(_differs(x, y) for x, y in zip(a, b))
    num = (int, float)
    if isinstance(a, num) and isinstance(b, num) and not isinstance(a, bool) and not isinstance(b, bool):
        return not math.isclose(a, b, rel_tol=1e-9, abs_tol=0.0)
    return a != b


def recorded_differences(scene, recorded: dict) -> list[str]:
    """The run.json fields (RECORDED, the burst's dumps, the liquid given as Q0 or a film) in which
    ``recorded`` (a run.json) is not what a run of ``scene`` records."""
    from workflow.dem.deck import plan_chunks, stage_bounds
    from workflow.dem.runner import run_record

    chunks = plan_chunks(scene)
    want = run_record(scene, Path("RUN"), {}, chunks, stage_bounds(chunks)).to_json()
    bad = [k for k in RECORDED if k in recorded and k in want and _differs(recorded[k], want[k])]
    rb, wb = ((b or {}).get("dump_steps") for b in (recorded.get("burst"), want.get("burst")))
    if "burst" in recorded and ((rb is None) != (wb is None) or (rb is not None and _differs(rb, wb))):
        bad.append("burst")
    given = (("Q0", scene.liquid_content_m3_m3) if scene.film_volume_per_particle_m3 is None
             else ("film_volume_per_particle", scene.film_volume_per_particle_m3))
    if scene.liquid_mode != "off" and given[1] is not None and isinstance(recorded.get(given[0]), (int, float)):
        import math
        if not math.isclose(recorded[given[0]], given[1], rel_tol=1e-6):
            bad.append(given[0])
    return bad


def check_same_scene(sweep_dir: Path, run_name: str, scene) -> None:
    """UserError when the sweep folder holds a run of this name made from another scene than
    ``scene`` (the point's scene with the run's seed and name): the runner state's scene digest
    (dem/state.json), a digest run.json records, and without a state the run.json values a scene
    sets (RECORDED: the geometry, particles, contact and liquid model, the time step, the stages'
    steps and dumps, the seed, the liquid content).  A finished run with neither record cannot be
    checked and is refused too (docs/workflow.md, "Sensitivity sweeps")."""
    import json

    from workflow.errors import UserError

    run = Path(sweep_dir) / run_name
    digest = scene.digest()
    other = (f"{run}: this run was made from another scene than the sweep's point now (another --shear-s or "
             "base?); remove that run folder or sweep into another runs root")
    state = layout.state_file(run)
    if state.exists():
        try:
            recorded = json.loads(state.read_text()).get("scene_digest")
        except (OSError, ValueError, AttributeError):
            raise UserError(f"{state}: unreadable runner state of the sweep run {run_name}") from None
        if recorded != digest:
            raise UserError(other)
    rj = layout.run_json(run)
    if not rj.exists():
        if not state.exists() and is_finished(sweep_dir, run_name):
            raise UserError(f"{run}: a finished DEM run without its state.json and run.json: which scene it was "
                            "made from cannot be checked; remove that run folder or sweep into another runs root")
        return
    try:
        doc = json.loads(rj.read_text())
    except (OSError, ValueError):
        raise UserError(f"{rj}: unreadable run record of the sweep run {run_name}") from None
    if not isinstance(doc, dict):
        raise UserError(f"{rj}: not a run record (a JSON object expected) of the sweep run {run_name}")
    if "scene_digest" in doc and doc["scene_digest"] != digest:
        raise UserError(other)
    if not state.exists():
        bad = recorded_differences(scene, doc)
        if bad:
            raise UserError(f"{run}: this run was made from another scene than the sweep's point now (run.json "
                            f"differs in {', '.join(bad)}; its state.json is gone); remove that run folder or "
                            "sweep into another runs root")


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
