# SPDX-License-Identifier: GPL-2.0-or-later
"""What `wetshear dem run SCENE --check` checks, and every real run before its folder is
written (docs/scenes.md, "Checks before a run"): that LIGGGHTS will accept the run, that the
run is the one the scene asks for, and that it fits the machine.

- **Time step**: finite and > 0 (scene.py bounds the fraction of t_c to [1e-3, 0.2]); the
  glued walls move at most half the neighbour skin (0.25 d_p, deck.py) per step, else contacts
  are missed between neighbour-list checks.
- **LIGGGHTS' limits**: every step count of one `run` command (chunk), `thermo` and `dump`
  interval is a 32-bit int; atom IDs are 32-bit (at most 2^31 - 1 particles); at most
  MAX_CHUNKS chunks (each one LIGGGHTS process).
- **Rounding**: intervals and durations become whole steps (thermo), whole thermo intervals
  (dumps), whole dump intervals (checkpoints, the shear stage) and whole burst-dump intervals
  (the burst).  Each of thermo, dump, checkpoint and burst-dump interval and shear and burst
  duration must stay within ROUNDING_RTOL (5 %) of the value asked for.  Fill and settle are
  rounded *up* to whole dump intervals so that the shear starts on a dump step; what that adds
  must stay within ROUNDING_RTOL of the whole run (the shipped scenes add 0.7 % to 2.8 %).
  Hence a dump interval longer than the shear (tiny with dump_interval_s = 100: the shear would
  run 100 s, 1.4 M steps) is refused.
- **Runs root** (check_runs_root): it resolves (no loop of links), lies outside any git work tree
  but the checkout's runs/ (workflow.layout.check_not_in_sources), its resolved path holds only
  the characters a LIGGGHTS input may name a file with (ASCII letters, digits, _ . / + -; no
  white space), and the run's longest path stays within PATH_MAX (4096 bytes) and every folder
  name within NAME_MAX (255 bytes).
- **Size**: particles (free + glued), steps, memory, disk and wall time are estimated from
  measured rates (constants below); above the available memory (MemAvailable of
  /proc/meminfo) or the free disk of the runs root the run is refused, above COST_WARN_S of
  estimated wall time it is warned about.  Counts are formed in floating point first, so an
  absurd cell (1e9 d_p wide) is refused before anything is allocated or written.
"""
from __future__ import annotations

import math
import os
import shutil
from dataclasses import dataclass
from pathlib import Path

from workflow.dem import deck
from workflow.dem.scene import Scene
from workflow.errors import UserError
from workflow.memory import available_memory, gb

ROUNDING_RTOL = 0.05
LIGGGHTS_MAX_INT = 2**31 - 1
#: particle-steps per second and rank: measured 1.0e6 - 1.8e6 (tiny, 1 rank, load 5 - 7 on
#: 2 cores) and 2.7e6 per rank (demo, 2 ranks, load 3): complete.json particle_steps_per_s
RATE_PER_RANK = 2.0e6
COST_WARN_S = 24 * 3600.0
#: chunks (one LIGGGHTS process each, ~1 s to start on this machine; the paper scene has 22)
MAX_CHUNKS = 1.0e5
#: resident memory: a LIGGGHTS rank of the tiny scene (888 atoms) holds 37 MB, of the demo scene
#: (2632 atoms, 1 rank) 43 MB, i.e. ~3 kB per atom (measured with ps, wet runs); mpirun 21 MB
BYTES_PER_PARTICLE = 4.0e3
BYTES_PER_RANK = 40.0e6
BYTES_MPIRUN_AND_RUNNER = 150.0e6     # mpirun + this Python process (numpy, h5py imported)
#: disk per atom and snapshot (demo run: 82 dumps of 2632 atoms): atoms 170 B, bridges 355 B;
#: a checkpoint holds 790 B per atom and the runner keeps two
DUMP_BYTES_PER_ATOM_DRY, DUMP_BYTES_PER_ATOM_WET = 170.0, 525.0
RESTART_BYTES_PER_ATOM = 790.0


@dataclass(frozen=True)
class Estimate:
    """The size of a run: particle counts, steps, memory and disk (bytes), wall time (s)."""

    n_free: float
    n_glued: float
    steps: int
    chunks: int
    ranks: int
    memory_bytes: float
    memory_available: float | None
    disk_bytes: float
    disk_free: float | None

    @property
    def particles(self) -> float:
        return self.n_free + self.n_glued

    @property
    def wall_s(self) -> float:
        return self.particles * self.steps / (RATE_PER_RANK * self.ranks)

    def line(self) -> str:
        avail = f" of {gb(self.memory_available)} available" if self.memory_available else ""
        free = f" of {gb(self.disk_free)} free" if self.disk_free is not None else ""
        return (f"estimate: {self.particles:.0f} particles ({self.n_free:.0f} free, {self.n_glued:.0f} glued), "
                f"{self.steps} steps in {self.chunks} chunks, memory {gb(self.memory_bytes)}{avail}, "
                f"disk {gb(self.disk_bytes)}{free}, wall time ~{_duration(self.wall_s)} on {self.ranks} "
                f"rank(s) at {RATE_PER_RANK:.1g} particle-steps/s per rank")


def _duration(s: float) -> str:
    if s < 120:
        return f"{s:.0f} s"
    if s < 7200:
        return f"{s / 60:.0f} min"
    return f"{s / 3600:.3g} h" if s < 4 * 86400 else f"{s / 86400:.3g} days"


def free_disk(path: Path) -> float | None:
    """Free bytes on the file system of ``path`` (its nearest existing ancestor)."""
    p = Path(path).absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    try:
        return float(shutil.disk_usage(p).free)
    except OSError:
        return None


def check(scene: Scene, ranks: int = 1, *, runs_root: Path | None = None) -> tuple[Estimate, list[str]]:
    """Refuse (UserError) a scene LIGGGHTS would stop on, one that would not run as asked, or
    one beyond the machine; return the size estimate and the warnings (cost)."""
    src = scene.source
    d = scene.diameter_m
    # ---- particle counts, in floating point (no allocation, no overflow) ----
    n_free = scene.packing_fraction * scene.width_m * scene.periodic_length_m * scene.fill_height_m \
        / scene.particle_volume_m3
    n_glued = deck.glued_count(scene)
    n = n_free + n_glued
    mem = n * BYTES_PER_PARTICLE + ranks * BYTES_PER_RANK + BYTES_MPIRUN_AND_RUNNER
    avail = available_memory()
    rank_mem = ranks * BYTES_PER_RANK
    if math.isfinite(n) and avail is not None and mem > avail and rank_mem > n * BYTES_PER_PARTICLE:
        raise UserError(f"--np {ranks}: {ranks} MPI ranks need ~{gb(rank_mem)} of memory ({gb(BYTES_PER_RANK)} each) "
                        f"for ~{n:.3g} particles, more than the {gb(avail)} available; give fewer ranks "
                        f"(this machine has {os.cpu_count()} cores)")
    if not math.isfinite(n) or (avail is not None and mem > avail):
        raise UserError(f"{src}: the cell holds ~{n:.3g} particles ({n_free:.3g} free, {n_glued:.3g} glued), "
                        f"needing ~{gb(mem)} of memory, more than the {gb(avail or 0)} available; "
                        "make the cell smaller")
    if n > LIGGGHTS_MAX_INT:
        raise UserError(f"{src}: ~{n:.3g} particles exceed LIGGGHTS' 32-bit atom IDs ({LIGGGHTS_MAX_INT})")
    # ---- the time step and the step counts, in floating point ----
    dt = scene.timestep_s
    if not (math.isfinite(dt) and dt > 0):
        raise UserError(f"{src}: the time step {dt!r} s (t_c = {scene.collision_time_s!r} s) is not a "
                        "positive number: check the particle and contact values")
    intervals = {"time.thermo_interval_s": scene.thermo_interval_s, "time.dump_interval_s": scene.dump_interval_s,
                 "time.checkpoint_interval_s": scene.checkpoint_interval_s,  # = the steps of one `run`
                 "time.burst_dump_interval_s": scene.burst_dump_interval_s}
    for key, secs in intervals.items():
        if secs / dt > LIGGGHTS_MAX_INT:
            raise UserError(f"{src}: {key} = {secs!r} s is {secs / dt:.3g} time steps of {dt:.3g} s, beyond "
                            f"LIGGGHTS' 32-bit step counts ({LIGGGHTS_MAX_INT}); shorten it or use a longer time step")
    run_s = scene.fill_duration_s + scene.settle_duration_s + scene.shear_duration_s + scene.burst_duration_s
    n_chunks = run_s / max(scene.checkpoint_interval_s, dt)
    if n_chunks > MAX_CHUNKS:  # before plan_chunks makes them
        raise UserError(f"{src}: the run of {run_s:.6g} s in chunks of time.checkpoint_interval_s = "
                        f"{scene.checkpoint_interval_s!r} s is ~{n_chunks:.3g} LIGGGHTS processes (at most "
                        f"{MAX_CHUNKS:g}); lengthen the checkpoint interval")
    skin = 0.25 * d
    if 0.5 * scene.shear_velocity_m_s * dt > 0.5 * skin:
        raise UserError(f"{src}: shear.velocity_m_s = {scene.shear_velocity_m_s!r}: the walls move "
                        f"{0.5 * scene.shear_velocity_m_s * dt / d:.3g} d_p per time step, more than half the "
                        f"neighbour skin ({0.5 * skin / d:g} d_p); lower the velocity or the time step")
    _check_rounding(scene)
    chunks = deck.plan_chunks(scene)
    if runs_root is not None:
        check_runs_root(scene, runs_root, chunks)
    steps = chunks[-1].step1
    disk = _disk_bytes(scene, chunks, n)
    free = free_disk(runs_root) if runs_root is not None else None
    est = Estimate(n_free, n_glued, steps, len(chunks), ranks, mem, avail, disk, free)
    if free is not None and disk > free:
        raise UserError(f"{src}: the run writes ~{gb(disk)} (dumps and checkpoints), more than the "
                        f"{gb(free)} free under {runs_root}; lengthen time.dump_interval_s or make the cell smaller")
    warnings = []
    if est.wall_s > COST_WARN_S:
        warnings.append(f"{scene.name}: the run would take ~{_duration(est.wall_s)} on {ranks} rank(s) "
                        f"({n * steps:.3g} particle-steps at {RATE_PER_RANK:.1g} per rank and second)")
    return est, warnings


#: the longest path the kernel takes (PATH_MAX with its NUL) and the longest name of one folder
#: or file (NAME_MAX), in bytes (Linux)
PATH_MAX, NAME_MAX = 4096, 255
#: what a temporary name adds to a file name (workflow/atomic.py: .NAME.XXXXXXXX.tmp)
TEMP_EXTRA = len("..XXXXXXXX.tmp")
#: the longest path below a run folder the stages after the DEM write (cg/.fields.xdmf.XXXXXXXX.tmp,
#: continuum/.variants.json.XXXXXXXX.tmp, report/...; a forecast's name grows with its options)
STAGE_PATH_RESERVE = 64


def check_runs_root(scene: Scene, runs_root: Path, chunks=None) -> None:
    """Refuse a runs root the run cannot use, before its folder is written (UserError): one that
    does not resolve (a loop of links) or lies among sources (workflow.layout.check_not_in_sources);
    one whose path holds characters LIGGGHTS' input cannot take (every chunk's input names the
    run's files by their resolved path, workflow/dem/deck.py: ASCII letters, digits and _ . / + -
    only; white space splits LIGGGHTS' arguments); and one so long that the run's files would
    exceed the kernel's PATH_MAX (4096 bytes) or a folder name NAME_MAX (255 bytes)."""
    from workflow import layout
    from workflow.dem.runner import planned_files

    layout.check_not_in_sources(runs_root)
    real = layout.resolved(runs_root, "the runs root")
    text = str(real)
    bad = sorted({c for c in text if c.isspace() or not deck._SAFE_TEXT.fullmatch(c)})
    if bad:
        shown = ", ".join(repr(c) for c in bad[:5])
        what = "white space" if all(c.isspace() for c in bad) else f"characters {shown}"
        raise UserError(f"{layout.short(runs_root)}: the runs root (resolved: {layout.short(real)}) holds {what}, which "
                        "LIGGGHTS' input cannot take (a run's input names its files by their path: ASCII letters, "
                        "digits and _ . / + - only); set WETSHEAR_RUNS to such a path")
    long_part = next((q for q in real.parts if len(q.encode()) > NAME_MAX), None)
    if long_part is not None:
        raise UserError(f"{layout.short(runs_root)}: the runs root has a folder name of {len(long_part.encode())} bytes, "
                        f"more than the {NAME_MAX} a file system allows")
    chunks = deck.plan_chunks(scene) if chunks is None else chunks
    run = Path(text) / scene.name
    dem = max((layout.dem_dir(run) / f for f in planned_files(scene, chunks)), key=lambda q: len(str(q).encode()))
    need = {f"{layout.short(dem, 80)}'s temporary": len(str(dem).encode()) + TEMP_EXTRA,
            f"the later stages' files in {layout.short(run, 80)}": len(str(run).encode()) + 1 + STAGE_PATH_RESERVE}
    what, longest = max(need.items(), key=lambda kv: kv[1])
    if longest >= PATH_MAX:
        raise UserError(f"{layout.short(runs_root)}: the runs root is {len(text.encode())} bytes long (resolved); the run's "
                        f"paths would be up to {longest} bytes long ({what}), beyond the {PATH_MAX - 1} the kernel "
                        f"takes; use a runs root of at most {len(text.encode()) - (longest - PATH_MAX) - 1} bytes")


def _check_rounding(scene: Scene) -> None:
    """Every interval and the shear and burst durations within ROUNDING_RTOL of the request;
    what rounding fill and settle up adds within ROUNDING_RTOL of the run."""
    src, dt = scene.source, scene.timestep_s
    dump = f"the dump interval ({scene.dump_steps} steps = {scene.dump_steps * dt:.6g} s)"
    # (key, seconds asked, steps it became, what it is rounded to, that unit in steps)
    asked = [("time.thermo_interval_s", scene.thermo_interval_s, scene.thermo_steps, "whole time steps", 1),
             ("time.dump_interval_s", scene.dump_interval_s, scene.dump_steps,
              f"whole thermo intervals ({scene.thermo_steps} steps)", scene.thermo_steps),
             ("time.shear_duration_s", scene.shear_duration_s, scene.stage_steps(scene.shear_duration_s),
              f"whole multiples of {dump}", scene.dump_steps)]
    if scene.burst_duration_s > 0:
        asked += [("time.burst_dump_interval_s", scene.burst_dump_interval_s, scene.burst_dump_steps,
                   "whole time steps", 1),
                  ("time.burst_duration_s", scene.burst_duration_s, scene.burst_steps,
                   f"whole burst-dump intervals ({scene.burst_dump_steps} steps)", scene.burst_dump_steps)]
    asked.append(("time.checkpoint_interval_s", scene.checkpoint_interval_s, scene.checkpoint_steps,
                  f"whole multiples of {dump}", scene.dump_steps))
    for key, secs, steps, unit, unit_steps in asked:
        got = steps * dt
        if abs(got - secs) > ROUNDING_RTOL * secs:
            why = (f": that interval is longer than the {secs:.6g} s asked for" if unit_steps * dt > secs
                   else ": choose a value close to a whole multiple of it")
            raise UserError(f"{src}: {key} = {secs!r} s becomes {got:.6g} s ({steps} steps of {dt:.4g} s), "
                            f"rounded to {unit}, more than {100 * ROUNDING_RTOL:g} % off{why}")
    pre_asked = scene.fill_duration_s + scene.settle_duration_s
    pre_got = (scene.stage_steps(scene.fill_duration_s) + scene.stage_steps(scene.settle_duration_s)) * dt
    total = pre_got + scene.stage_steps(scene.shear_duration_s) * dt + scene.burst_steps * dt
    if pre_got - pre_asked > ROUNDING_RTOL * total:
        raise UserError(f"{src}: time.fill_duration_s + time.settle_duration_s = {pre_asked:.6g} s become "
                        f"{pre_got:.6g} s (each rounded up to whole multiples of {dump}), more than "
                        f"{100 * ROUNDING_RTOL:g} % of the whole run ({total:.6g} s); give them as whole multiples "
                        "of the dump interval or shorten time.dump_interval_s")


def _disk_bytes(scene: Scene, chunks, n_atoms: float) -> float:
    """Dumps of the shear and burst stages plus two checkpoints (bytes)."""
    bounds = deck.stage_bounds(chunks)
    per_dump = DUMP_BYTES_PER_ATOM_DRY if scene.liquid_mode == "off" else DUMP_BYTES_PER_ATOM_WET
    s0, s1 = bounds["shear"]
    n_dumps = (s1 - s0) // scene.dump_steps + 1
    if "burst" in bounds:
        b0, b1 = bounds["burst"]
        n_dumps += (b1 - b0) // scene.burst_dump_steps + 1
    return n_atoms * (n_dumps * per_dump + 2 * RESTART_BYTES_PER_ATOM)
