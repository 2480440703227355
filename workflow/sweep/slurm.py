# SPDX-License-Identifier: GPL-2.0-or-later
"""A sweep's DEM jobs as a SLURM job array: ``sbatch DIR/sweep.sbatch`` runs job i of
DIR/jobs.txt as array task i, 1 task (1 MPI rank) each, with --resume (so a requeued or
resubmitted task continues its run).  The analysis is then `wetshear sweep ... --analyse-only`."""
from __future__ import annotations

import shlex
from pathlib import Path

from workflow.atomic import atomic_path
from workflow.errors import UserError
from workflow.sweep.jobs import Job, command, sweep_env


def write_slurm(out_dir: Path, sweep_dir: Path, jobs: list[Job]) -> Path:
    """Write jobs.txt (one command line per job) and sweep.sbatch in out_dir; return the script."""
    if not jobs:
        raise UserError("--emit-slurm: the sweep has no jobs")
    if out_dir.exists() and not out_dir.is_dir():
        raise UserError(f"--emit-slurm {out_dir}: exists and is not a folder")
    runs = sweep_env(sweep_dir)["WETSHEAR_RUNS"]
    # SLURM opens --output before the script runs: the logs folder must exist at submission
    (Path(sweep_dir) / "logs").mkdir(parents=True, exist_ok=True)
    lines = [shlex.join(command(j)) for j in jobs]
    jobs_txt = out_dir / "jobs.txt"
    with atomic_path(jobs_txt) as tmp:
        tmp.write_text("\n".join(lines) + "\n", encoding="utf-8")
    script = out_dir / "sweep.sbatch"
    text = f"""#!/bin/bash
# {len(jobs)} DEM runs of a wetshear sweep, one array task each (1 rank); written by `wetshear sweep --emit-slurm`.
#SBATCH --job-name=wetshear-sweep
#SBATCH --array=0-{len(jobs) - 1}
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output={shlex.quote(str(Path(sweep_dir).resolve() / 'logs'))}/slurm-%A_%a.log
set -euo pipefail
export WETSHEAR_RUNS={shlex.quote(runs)}
export OMPI_MCA_rmaps_base_oversubscribe=1
mkdir -p "$WETSHEAR_RUNS/logs"
line=$(sed -n "$((SLURM_ARRAY_TASK_ID + 1))p" {shlex.quote(str(jobs_txt.resolve()))})
cd {shlex.quote(str(Path(__file__).resolve().parents[2]))}
eval "$line"
"""
    with atomic_path(script) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return script
