# SPDX-License-Identifier: GPL-2.0-or-later
"""Benchmark of a sweep's batch throughput (issue 21): N DEM jobs on N cores against one alone.

Runs `wetshear sweep tiny ... --dem-only` in a temporary runs root twice: one job alone, then
N jobs at once (`--jobs N`, N = the cores, 1 rank each; the sweep's own pool), and prints the
batch rate (runs per second of wall time) of each, and the ratio rate_N / rate_1 with its
target >= 0.9 N.  Measured in one run, on whatever load the machine has: the load average
before each batch is printed, since busy cores make any batch slower.

    .venv/bin/python benchmarks/bench_sweep.py [--jobs N] [--shear-s S]
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
ENV = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
       "OMPI_MCA_rmaps_base_oversubscribe": "1"}
FRICTIONS = ("0.2", "0.3", "0.4", "0.6", "0.7", "0.8", "0.9", "1.0")


def batch(runs: Path, n: int, shear_s: float, first: int) -> tuple[float, tuple[float, ...]]:
    """Wall time and the load before it of one sweep whose new runs are the n friction points
    FRICTIONS[first:first + n] (seed 1; its base run, finished by the first call, is skipped)."""
    vals = ",".join(FRICTIONS[first:first + n])
    cmd = [sys.executable, "-m", "workflow.cli", "sweep", "tiny", "--vary", f"friction={vals}", "--seeds", "1",
           "--shear-s", str(shear_s), "--jobs", str(n), "--dem-only"]
    load = os.getloadavg()
    t0 = time.perf_counter()
    res = subprocess.run(cmd, cwd=ROOT, env={**ENV, "WETSHEAR_RUNS": str(runs)}, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if res.returncode != 0:
        sys.exit(f"bench_sweep: the sweep failed: {res.stderr.strip()[-500:]}")
    return wall, load


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--shear-s", type=float, default=4.0)
    ap.add_argument("--json", type=Path, help="also write the results here (benchmarks/record.py)")
    a = ap.parse_args()
    from record import BenchRecord
    rec = BenchRecord("sweep")
    n = max(1, min(a.jobs, len(FRICTIONS) - 1))
    with tempfile.TemporaryDirectory(prefix="wetshear-bench-sweep-") as tmp:
        runs = Path(tmp) / "runs"
        # the base run first (every sweep has it), so that both batches time friction points only
        batch(runs, 1, a.shear_s, 0)
        w1, l1 = batch(runs, 1, a.shear_s, 1)
        wn, ln = batch(runs, n, a.shear_s, 2)
    r1, rn = 1.0 / w1, n / wn
    print(f"one job alone : {w1:7.1f} s  rate {r1 * 3600:6.1f} runs/h   (load before {l1[0]:.2f})")
    print(f"{n} jobs at once: {wn:7.1f} s  rate {rn * 3600:6.1f} runs/h   (load before {ln[0]:.2f})")
    print(f"throughput ratio rate_{n}/rate_1 = {rn / r1:.2f}  (target >= {0.9 * n:.1f} = 0.9 x {n}; "
          f"efficiency {rn / r1 / n:.0%})")
    rec.results.update(jobs=n, shear_s=a.shear_s,
                       alone={"wall_s": w1, "runs_per_h": r1 * 3600, "load_before": list(l1)},
                       batch={"wall_s": wn, "runs_per_h": rn * 3600, "load_before": list(ln)},
                       throughput_ratio=rn / r1, efficiency=rn / r1 / n)
    rec.write(a.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
