# SPDX-License-Identifier: GPL-2.0-or-later
"""The cluster route on a real scheduler: a one-node SLURM cluster of this machine
(workflow/sweep/slurm_local.sh, the script of `make slurm`) runs the job array that
`wetshear sweep --emit-slurm` writes, and `wetshear sweep --analyse-only` summarises its runs.

The cluster is the test's own (its own folder and ports, so a cluster of `make slurm` is left
alone) and is stopped at the end.  A machine that cannot install or start SLURM fails this
test with the script's message; it is never skipped."""
from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "workflow" / "sweep" / "slurm_local.sh"
WETSHEAR = [sys.executable, "-m", "workflow.cli"]
SWEEP = ["sweep", "tiny", "--vary", "friction=0.3", "--seeds", "1", "--shear-s", "3"]   # 2 runs; 3 s is
RUNS = ["base-s1", "friction-0.3-s1"]                       # the shortest shear tiny's dumps accept
TIMEOUT_S = 15 * 60                                         # the machine may be busy with other runs


def free_port_pair() -> int:
    """A port p with p and p + 1 free (the controller's and slurmd's)."""
    for _ in range(50):
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            p = s.getsockname()[1]
        if p >= 65000:
            continue
        try:
            with socket.socket() as s:
                s.bind(("127.0.0.1", p + 1))
            return p
        except OSError:
            continue
    raise AssertionError("no two free neighbouring ports on 127.0.0.1")


def daemon_pids(slurm_dir: Path) -> dict[str, int]:
    out = {}
    for name in ("munged", "slurmctld", "slurmd"):
        f = slurm_dir / f"{name}.pid"
        if f.exists() and f.read_text().strip().isdigit():
            out[name] = int(f.read_text().strip())
    return out


def alive(pid: int) -> bool:
    return Path(f"/proc/{pid}").exists()


@pytest.fixture
def cluster():
    """(env, slurm_dir) of a one-node SLURM cluster started by the project's script; stopped after."""
    slurm_dir = Path(tempfile.mkdtemp(prefix="ws-slurm-", dir="/tmp" if Path("/tmp").is_dir() else None))
    env = {k: v for k, v in os.environ.items()
           # the route must not lean on the Makefile's exports (a cluster's login shell has none)
           if k not in ("OMPI_ALLOW_RUN_AS_ROOT", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM") and not k.startswith("SLURM_")}
    env.update(WETSHEAR_SLURM_DIR=str(slurm_dir), WETSHEAR_SLURM_PORT=str(free_port_pair()),
               SLURM_CONF=str(slurm_dir / "slurm.conf"))
    started = {}
    try:
        proc = subprocess.run(["bash", str(SCRIPT), "start"], env=env, capture_output=True, text=True, timeout=900)
        started = daemon_pids(slurm_dir)
        if proc.returncode != 0:
            pytest.fail("this machine cannot run the SLURM route (workflow/sweep/slurm_local.sh start, "
                        f"exit {proc.returncode}): {(proc.stderr.strip() or proc.stdout.strip())[-2000:]}",
                        pytrace=False)
        assert f"export SLURM_CONF={slurm_dir / 'slurm.conf'}" in proc.stdout
        assert set(started) == {"munged", "slurmctld", "slurmd"} and all(map(alive, started.values()))
        # started again: the running cluster is only checked
        again = subprocess.run(["bash", str(SCRIPT), "start"], env=env, capture_output=True, text=True, timeout=120)
        assert again.returncode == 0 and "already running" in again.stdout, again.stdout + again.stderr
        assert daemon_pids(slurm_dir) == started
        yield env, slurm_dir
    finally:
        stop = subprocess.run(["bash", str(SCRIPT), "stop"], env=env, capture_output=True, text=True, timeout=300)
        deadline = time.monotonic() + 30
        while any(map(alive, started.values())) and time.monotonic() < deadline:
            time.sleep(0.5)
        left = {n: p for n, p in started.items() if alive(p)}
        shutil.rmtree(slurm_dir, ignore_errors=True)
        assert stop.returncode == 0 and not left, f"daemons left running: {left}; {stop.stdout}{stop.stderr}"


def run(cmd, env, cwd, timeout=600) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True, timeout=timeout)


def array_records(slurm_dir: Path, job_id: str) -> list[dict[str, str]]:
    """The finished tasks of array job_id, from the cluster's job-completion log (jobcomp/filetxt)."""
    comp = slurm_dir / "log" / "jobcomp.txt"
    if not comp.exists():
        return []
    recs = [dict(f.split("=", 1) for f in line.split() if "=" in f) for line in comp.read_text().splitlines()]
    return [r for r in recs if r.get("ArrayJobId") == job_id]


@pytest.mark.dem
@pytest.mark.slow
def test_a_sweep_array_runs_on_a_one_node_slurm_cluster(tmp_path, cluster, liggghts, plugin_lib):
    env, slurm_dir = cluster
    runs_root = tmp_path / "runs"
    env = {**env, "WETSHEAR_RUNS": str(runs_root)}
    emit = run(WETSHEAR + SWEEP + ["--emit-slurm", str(tmp_path / "slurm")], env, ROOT)
    assert emit.returncode == 0, emit.stderr[-3000:]
    script = tmp_path / "slurm" / "sweep.sbatch"
    sweep = runs_root / "tiny-sweep"
    assert (sweep / "logs").is_dir()          # --output's folder exists at submission

    sub = run(["sbatch", "--parsable", str(script)], env, tmp_path, timeout=60)   # submitted from elsewhere
    assert sub.returncode == 0, sub.stdout + sub.stderr
    job_id = sub.stdout.strip().split(";")[0]
    assert job_id.isdigit(), sub.stdout

    deadline = time.monotonic() + TIMEOUT_S
    recs = []
    while time.monotonic() < deadline:
        recs = array_records(slurm_dir, job_id)
        if len(recs) == len(RUNS):
            break
        time.sleep(5)
    logs = {p.name: p for p in (sweep / "logs").glob(f"slurm-{job_id}_*.log")}

    def tails():
        q = run(["squeue", "-a"], env, tmp_path, timeout=30)
        return q.stdout + "".join(f"\n--- {n}:\n{p.read_text()[-1500:]}" for n, p in sorted(logs.items()))
    assert len(recs) == len(RUNS), f"the array did not finish in {TIMEOUT_S} s: {recs}\n{tails()}"
    assert sorted(r["ArrayTaskId"] for r in recs) == ["0", "1"]
    assert all(r["JobState"] == "COMPLETED" and r["ExitCode"] == "0:0" for r in recs), f"{recs}\n{tails()}"
    assert sorted(logs) == [f"slurm-{job_id}_{i}.log" for i in range(len(RUNS))], sorted(logs)
    for name in RUNS:
        assert (sweep / name / "dem" / "complete.json").exists(), f"{name} did not finish\n{tails()}"
        assert any(f"dem {name}: complete" in p.read_text() for p in logs.values()), tails()

    ana = run(WETSHEAR + SWEEP + ["--analyse-only"], env, ROOT, timeout=900)
    assert ana.returncode == 0, ana.stderr[-3000:]
    doc = json.loads((sweep / "sweep.json").read_text())
    assert [p["name"] for p in doc["points"]] == ["base", "friction-0.3"] and doc["shear_s"] == 3.0
