# SPDX-License-Identifier: GPL-2.0-or-later
"""Analyse a sweep's runs: the pipeline stages cg, fit and calibrate (every estimator) of each
finished run, as the commands a user would run (in the sweep's runs root, one process per run,
``jobs`` at a time; a stage whose output exists is not redone), then the scores
(workflow.sweep.scores), sweep.json (workflow.sweep.summary) and its figure."""
from __future__ import annotations

import os
import platform
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from workflow import layout
from workflow.atomic import write_json
from workflow.code_version import code_record
from workflow.errors import UserError
from workflow.sweep.jobs import is_finished, sweep_env
from workflow.sweep.points import BASE_POINT

#: (command, the file it writes) of the stages before the scores, in order
STAGES = (("cg", layout.cg_file), ("fit", layout.fit_file), ("calibrate", layout.calibration_file))


def sweep_file(sweep_dir: Path) -> Path:
    return Path(sweep_dir) / "sweep.json"


def figure_file(sweep_dir: Path) -> Path:
    return Path(sweep_dir) / "sweep.png"


def run_stages(sweep_dir: Path, run_name: str) -> str | None:
    """cg, fit, calibrate of one run (each skipped if its output exists); None or the error."""
    run = Path(sweep_dir) / run_name
    log = Path(sweep_dir) / "logs" / f"{run_name}.analysis.log"
    log.parent.mkdir(parents=True, exist_ok=True)
    for stage, output in STAGES:
        if output(run).exists():
            continue
        cmd = [sys.executable, "-m", "workflow.cli", stage, str(run)] + (["--no-progress"] if stage == "cg" else [])
        with open(log, "a", encoding="utf-8") as out:
            res = subprocess.run(cmd, stdout=out, stderr=subprocess.PIPE, text=True, env=sweep_env(sweep_dir),
                                 cwd=layout.ROOT)
            out.write(res.stderr)
        if res.returncode != 0:
            last = (res.stderr.strip().splitlines() or ["(no message)"])[-1]
            return f"{stage} failed (exit {res.returncode}): {last}"
    return None


def analyse_sweep(sweep_dir: Path, base_name: str, points, seeds: list[int], shear_s: float | None,
                  n_jobs: int = 1, command: str = "", partial: bool = False, design: dict | None = None) -> Path:
    """Stages, scores, sweep.json and sweep.png of a sweep whose DEM runs have finished
    (``partial``: of the finished runs only; a point's missing seeds are listed in it, a point none
    of whose runs has finished or could be scored with no scores, summary.point_summary of no run;
    a design lists its scored points only)."""
    from workflow.report.sweep_figure import fig_sweep
    from workflow.sweep.scores import run_scores
    from workflow.sweep.summary import build, point_summary

    t0 = time.perf_counter()
    names = list(dict.fromkeys(p.name for p in points))
    runs = [layout.seed_run_name(n, s) for n in names for s in seeds]
    missing = [r for r in runs if not is_finished(sweep_dir, r)]
    if missing and not partial:
        raise UserError(f"{sweep_dir}: {len(missing)} of {len(runs)} DEM runs are not finished ({', '.join(missing[:6])}"
                        f"{', ...' if len(missing) > 6 else ''}); run the sweep without --analyse-only first, "
                        "or add --partial to summarise the finished runs only")
    runs = [r for r in runs if r not in missing]
    if not runs:
        raise UserError(f"{sweep_dir}: none of the sweep's DEM runs has finished")
    with ThreadPoolExecutor(max_workers=n_jobs) as pool:
        errors = dict(zip(runs, pool.map(lambda r: run_stages(sweep_dir, r), runs)))
    scores, failed = {}, {}
    env = sweep_env(sweep_dir)["WETSHEAR_RUNS"]
    old = os.environ.get("WETSHEAR_RUNS")
    os.environ["WETSHEAR_RUNS"] = env          # the scores read the runs where the stages wrote them
    try:
        for r in runs:
            if errors[r]:
                failed[r] = errors[r]
                continue
            try:
                scores[r] = run_scores(Path(sweep_dir) / r)
            except UserError as exc:
                failed[r] = f"scores: {exc}"
    finally:
        if old is None:
            os.environ.pop("WETSHEAR_RUNS", None)
        else:
            os.environ["WETSHEAR_RUNS"] = old
    entries = []
    for p in points:
        if p.parameter is not None and p.name == BASE_POINT:
            continue                       # a value equal to the base's: the base point itself
        mine = [scores[layout.seed_run_name(p.name, s)] for s in seeds if layout.seed_run_name(p.name, s) in scores]
        if not mine:
            if not partial:
                raise UserError(f"point {p.name}: no run could be scored "
                                f"({'; '.join(failed.get(layout.seed_run_name(p.name, s), '') for s in seeds)})")
            if design is not None:
                continue        # a design's sweep.json holds its scored points (the closure's data)
            # --partial: the point is listed without scores, its seeds as not finished or failed
        entry = {"name": p.name, "parameter": p.parameter, "value": p.value, "token": p.token, **point_summary(mine)}
        unfinished = [s for s in seeds if layout.seed_run_name(p.name, s) in missing]
        if unfinished:
            entry["seeds_not_finished"] = unfinished
        bad = {layout.seed_run_name(p.name, s): failed[layout.seed_run_name(p.name, s)] for s in seeds
               if layout.seed_run_name(p.name, s) in failed}
        if bad:
            entry["failed_runs"] = bad
        entries.append(entry)
    base_values = {p.parameter: p.base_value for p in points if p.parameter not in (None, "design", "holdout")}
    provenance = {"command": command, "code": code_record(), "machine": {"node": platform.node(),
                  "cpus": os.cpu_count(), "python": platform.python_version()},
                  "analysis_wall_s": time.perf_counter() - t0, "jobs": n_jobs,
                  "dem": {"ranks_per_run": 1, "runs": len(runs)}}
    doc = build(base_name, shear_s, seeds, entries, base_values, provenance, design=design)
    write_json(sweep_file(sweep_dir), doc)
    if design is not None:
        from workflow.report.sweep_figure import fig_design

        fig_design(doc, figure_file(sweep_dir))
    else:
        fig_sweep(doc, figure_file(sweep_dir))
    return sweep_file(sweep_dir)
