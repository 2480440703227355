# SPDX-License-Identifier: GPL-2.0-or-later
"""Benchmark of the liquid/migration plugin (issue 3): particle-steps per second.

A bed of N 2 mm particles (default 10,000) is poured under gravity onto a primitive wall in
a box periodic in x and y and left to settle (once, written with write_data); then each
configuration runs STEPS steps (default 10,000) from that bed:
  (a) dry: hertz + tangential history, no cohesion
  (b) liquid/migration, every particle wetted with a 2e-11 m^3 film (V_max = 8e-11 m^3)
  (c) LIGGGHTS' built-in washino/capillary/viscous (0.5 % surface liquid content)
serially and on 2 ranks with `processors * * 1`.  The time is LIGGGHTS' own "Loop time".
Prints a table and the ratios (b)/(a), (b)/(c) and 2-rank speed-ups measured in this run.

    .venv/bin/python benchmarks/bench_plugin.py [--particles N] [--steps S] [--json FILE]
"""
from __future__ import annotations

import argparse
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PLUGIN = Path(os.environ.get("WETSHEAR_PLUGIN", ROOT / "liggghts_plugin" / "build" / "libliquidmigration.so"))
ENV = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
       "OMPI_MCA_rmaps_base_oversubscribe": "1"}

MATERIALS = """\
fix m1 all property/global youngsModulus peratomtype 5e6
fix m2 all property/global poissonsRatio peratomtype 0.45
fix m3 all property/global coefficientRestitution peratomtypepair 1 0.5
fix m4 all property/global coefficientFriction peratomtypepair 1 0.5
"""

COHESION = {
    "dry": ("", ""),
    "liquid/migration": (" cohesion liquid/migration", """\
fix l1 all property/global surfaceTension scalar 0.072
fix l2 all property/global contactAngle peratomtype 20
fix l3 all property/global maxBridgeVolume scalar 8e-11
"""),
    "washino": (" cohesion washino/capillary/viscous", """\
fix l1 all property/global surfaceTension scalar 0.072
fix l2 all property/global contactAngle peratomtype 20
fix l3 all property/global surfaceLiquidContentInitial scalar 0.5
fix l4 all property/global fluidViscosity scalar 0.001
fix l5 all property/global minSeparationDistanceRatio scalar 1.01
fix l6 all property/global maxSeparationDistanceRatio scalar 1.1
"""),
}


HEADER = """\
atom_style granular
atom_modify map array
boundary p p f
newton off
communicate single vel yes
units si
processors * * 1
"""


def bed_script(n: int) -> str:
    """Pour n particles onto the floor of a periodic-x,y box and let them settle."""
    side = 0.0021 * round((n / 25) ** 0.5)  # ~25 layers
    nx = round(side / 0.0021)
    layers = -(-n // (nx * nx))
    height = 0.0021 * layers + 0.003
    return f"""\
{HEADER}region domain block 0 {side} 0 {side} 0 {height * 1.05} units box
create_box 1 domain
neighbor 0.0002 bin
neigh_modify delay 0
{MATERIALS}
pair_style gran model hertz tangential history
pair_coeff * *
fix floor all wall/gran model hertz tangential history primitive type 1 zplane 0.0
timestep 5e-6
lattice sc 0.0021
region fill block 0 {side} 0 {side} 0.0011 {height} units box
create_atoms 1 region fill
group extra id > {n}
delete_atoms group extra
set atom * diameter 0.002 density 2500
variable vx atom 0.05*sin(2*PI*(y+0.37*z)/{side})
variable vy atom 0.05*sin(2*PI*(z+0.53*x)/{side})
velocity all set v_vx v_vy 0.0
fix integr all nve/sphere
fix grav all gravity 9.81 vector 0 0 -1
thermo 5000
run 20000
write_data bed.data
"""


def run_script(cohesion: str, steps: int, film: float) -> str:
    keyword, props = COHESION[cohesion]
    wet = ""
    if cohesion == "liquid/migration":
        wet = f"run 0\nset group all property/atom liquidFilmVolume {film}\n"
    return f"""\
{HEADER}read_data bed.data
neighbor 0.0002 bin
neigh_modify delay 0
{MATERIALS}{props}
pair_style gran model hertz tangential history{keyword}
pair_coeff * *
fix floor all wall/gran model hertz tangential history primitive type 1 zplane 0.0
timestep 5e-6
fix integr all nve/sphere
fix grav all gravity 9.81 vector 0 0 -1
{wet}thermo {steps}
run {steps}
"""


LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")


def liggghts(script: str, wd: Path, np_: int, timeout: float, log: str):
    """Run LIGGGHTS with the plugin preloaded; returns ([(loop time, procs, steps, atoms)], CPU s).

    One rank runs as an MPI singleton (no mpirun), so the CPU time of the child is the
    CPU time of LIGGGHTS itself: a measure that other jobs on a shared machine disturb less
    than the wall-clock loop time.
    """
    (wd / "in.lmp").write_text(script)
    exe = shutil.which("liggghts") or "/usr/bin/liggghts"
    base = [exe, "-in", "in.lmp", "-echo", "none", "-log", log]
    if np_ == 1:
        env = {**ENV, "LD_PRELOAD": str(PLUGIN)}
        cmd = ["timeout", "-s", "KILL", str(timeout)] + base
    else:
        env = ENV
        cmd = ["timeout", "-s", "KILL", str(timeout), "mpirun", "-np", str(np_), "--oversubscribe",
               "-x", f"LD_PRELOAD={PLUGIN}"] + base
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.run(cmd, cwd=wd, capture_output=True, text=True, errors="replace", env=env)
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        sys.exit(f"bench_plugin: liggghts failed ({log}):\n{proc.stdout[-2000:]}{proc.stderr[-2000:]}")
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    loops = [(float(t), int(p), int(s), int(a)) for t, p, s, a in LOOP.findall((wd / log).read_text())]
    return loops, cpu


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=int, default=10_000)
    ap.add_argument("--steps", type=int, default=10_000)
    ap.add_argument("--film", type=float, default=2e-11, help="film volume per particle, m^3")
    ap.add_argument("--json", type=Path, help="also write the results here")
    ap.add_argument("--keep", type=Path, help="work directory to keep (default: a temporary one)")
    args = ap.parse_args(argv)
    from record import BenchRecord
    rec = BenchRecord("plugin")
    if not PLUGIN.exists():
        sys.exit(f"bench_plugin: {PLUGIN} missing: run `make plugin`")
    if args.particles < 100 or args.steps < 100:
        sys.exit("bench_plugin: --particles and --steps must be >= 100")

    wd = args.keep or Path(tempfile.mkdtemp(prefix="bench_plugin_"))
    wd.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    stamp = wd / "bed.particles"
    if (wd / "bed.data").exists() and stamp.exists() and stamp.read_text() == str(args.particles):
        print(f"reusing the settled bed in {wd}", flush=True)
    else:
        liggghts(bed_script(args.particles), wd, 1, 7200, "log.bed")
        stamp.write_text(str(args.particles))
        print(f"settled bed of {args.particles} particles in {time.time() - t0:.0f} s (1 rank)", flush=True)

    rows = []
    for cohesion in COHESION:
        for np_ in (1, 2):
            loops, cpu = liggghts(run_script(cohesion, args.steps, args.film), wd, np_, 3600,
                                  f"log.{cohesion.replace('/', '_')}.{np_}")
            t, p, s, a = loops[-1]
            rows.append(dict(model=cohesion, ranks=p, steps=s, atoms=a, seconds=t, rate=a * s / t,
                             cpu_seconds=cpu, cpu_rate=a * s / cpu))
            print(f"  {cohesion:18s} {p} rank(s): {a * s / t / 1e6:6.2f} M particle-steps/s (loop time), "
                  f"{a * s / cpu / 1e6:6.2f} M per CPU-second", flush=True)

    rate = {(r["model"], r["ranks"]): r["rate"] for r in rows}
    cpu1 = {r["model"]: r["cpu_rate"] for r in rows if r["ranks"] == 1}
    print(f"\n{args.particles} particles, {args.steps} steps, settled bed (machine shared: noisy)")
    print(f"{'model':18s} {'1 rank':>10s} {'2 ranks':>10s} {'speed-up':>9s} {'1 rank/CPU-s':>13s}   [M particle-steps/s]")
    for m in COHESION:
        print(f"{m:18s} {rate[(m, 1)] / 1e6:10.2f} {rate[(m, 2)] / 1e6:10.2f} "
              f"{rate[(m, 2)] / rate[(m, 1)]:9.2f} {cpu1[m] / 1e6:13.2f}")
    for np_ in (1, 2):
        print(f"{np_} rank(s), loop time: cost liquid/migration / dry = "
              f"{rate[('dry', np_)] / rate[('liquid/migration', np_)]:.2f} (target <= 1.3); "
              f"liquid/migration speed / washino = {rate[('liquid/migration', np_)] / rate[('washino', np_)]:.2f} (target > 1)")
    print(f"1 rank, CPU time: cost liquid/migration / dry = {cpu1['dry'] / cpu1['liquid/migration']:.2f}; "
          f"liquid/migration speed / washino = {cpu1['liquid/migration'] / cpu1['washino']:.2f}")
    ratios = {f"{np_}_ranks": {"liquid_over_dry_cost": rate[("dry", np_)] / rate[("liquid/migration", np_)],
                               "liquid_over_washino_speed": rate[("liquid/migration", np_)] / rate[("washino", np_)]}
              for np_ in (1, 2)}
    ratios["speed_up_2_over_1"] = {m: rate[(m, 2)] / rate[(m, 1)] for m in COHESION}
    ratios["1_rank_cpu"] = {"liquid_over_dry_cost": cpu1["dry"] / cpu1["liquid/migration"],
                            "liquid_over_washino_speed": cpu1["liquid/migration"] / cpu1["washino"]}
    rec.results.update(particles=args.particles, steps=args.steps, runs=rows, ratios=ratios)
    rec.write(args.json)
    if not args.keep:
        shutil.rmtree(wd, ignore_errors=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
