# SPDX-License-Identifier: GPL-2.0-or-later
"""Run a scene on LIGGGHTS with mpirun, chunk by chunk, with checkpoints and --resume.

Each chunk (workflow.dem.deck.plan_chunks) is one `mpirun -np N liggghts` process that starts
from the previous chunk's restart file and ends with `write_restart` (the command runs the
contact-history pre_exchange, so the checkpoint holds consistent contact history; a mid-run
`restart N` would not).  The runner records each finished chunk in state.json; `--resume`
re-runs from the first unfinished chunk, so a resumed run executes exactly the processes of an
uninterrupted one.  While a chunk runs, its thermo rows are parsed: progress (simulated time,
steps/s, time left) is printed and the total liquid (films + bridge shares) is checked against
its value when the films were set; a relative drift above LIQUID_TOLERANCE or a negative film
stops the run with `DemRunError`.
"""
from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from coarse_grain.progress import Progress
from workflow import layout as rp
from workflow import locks
from workflow.atomic import atomic_path, sha256_file, write_json
from workflow.code_version import code_record
from workflow.dem.deck import (ATOM_COLUMNS, BRIDGE_COLUMNS, FREE_TYPE, LEFT_TYPE, RIGHT_TYPE,
                                THERMO_COLUMNS, Chunk, FilmsReader, films_record, glued_file_text,
                                liquid_block, plan_chunks, render_chunk, stage_bounds)
from workflow.errors import UserError
from workflow.layout import dem_complete, dem_dir, dumps_dir, plugin_library, run_dir, run_json
from workflow.dem import preflight
from workflow.dem.ranks import RateWatch
from workflow.dem.scene import Scene
from workflow.records import CompletionRecord, RunRecord

LIQUID_TOLERANCE = 1e-9


class DemRunError(RuntimeError):
    """LIGGGHTS failed or the run broke an invariant (liquid drift, lost liquid)."""


# ---- preparation -------------------------------------------------------------------------
def check_tools(scene: Scene) -> tuple[str, str, Path | None]:
    """mpirun, liggghts and (when the liquid model is on) the plugin; UserError if missing."""
    mpirun = shutil.which("mpirun")
    liggghts = shutil.which("liggghts")
    if not mpirun:
        raise UserError("mpirun not found on PATH: run `make setup`")
    if not liggghts:
        raise UserError("liggghts not found on PATH: run `make setup`")
    lib = None
    if scene.liquid_mode != "off":
        lib = plugin_library().resolve()
        if not lib.is_file():
            raise UserError(f"scene {scene.name}: liquid.mode = {scene.liquid_mode!r} needs the "
                            f"plugin {lib} (missing: run `make plugin`)")
    return mpirun, liggghts, lib


def _run_files(dem: Path) -> list[Path]:
    """The entries of dem/ other than its lock file (the lock is not part of the run)."""
    lock = rp.lock_file(dem.parent, "dem").name
    return [p for p in dem.iterdir() if p.name != lock] if dem.is_dir() else []


# ---- the files of a run: listed in state.json before they are written; --force deletes only them
def planned_files(scene: Scene, chunks: list[Chunk] | None = None) -> list[str]:
    """Every file a run of ``scene`` writes into dem/ (the runner and the LIGGGHTS of its chunks),
    as paths relative to dem/: the records, each chunk's input, log, thermo rows and restart, and
    the dumps of the shear and burst chunks (LIGGGHTS writes a dump at every step of the chunk's
    steps [step0, step1] that is a multiple of the interval).  The runner lists them in
    state.json before it writes any (docs/workflow.md, "One process per run folder")."""
    chunks = plan_chunks(scene) if chunks is None else chunks
    run = Path("RUN")
    dem = dem_dir(run)
    paths = [rp.state_file(run), run_json(run), dem_complete(run), rp.thermo_file(run), rp.input_copy(run),
             rp.glued_file(run), rp.settled_file(run)]
    kinds = ["atoms"] + (["bridges"] if scene.liquid_mode != "off" else [])
    for c in chunks:
        paths += [rp.chunk_input(run, c.index), rp.chunk_log(run, c.index), rp.chunk_thermo(run, c.index),
                  rp.chunk_restart(run, c.index)]
        if c.stage in ("shear", "burst"):
            n, folder = ((scene.dump_steps, dumps_dir(run)) if c.stage == "shear"
                         else (scene.burst_dump_steps, rp.burst_dumps_dir(run)))
            for step in range(-(-c.step0 // n) * n, c.step1 + 1, n):
                paths += [folder / f"{kind}.{step}.txt" for kind in kinds]
    return sorted({p.relative_to(dem).as_posix() for p in paths})


#: the file LIGGGHTS writes into its working folder (dem/) when a signal stops it (its
#: signal handler: restart_forced_liggghts_<step>.data); the runner resumes from its own
#: checkpoints, so it removes these, and --force counts them among the run's files
FORCED_RESTART = re.compile(r"restart_forced_liggghts_\d+\.data")


def _remove_forced_restarts(run: Path) -> None:
    for q in dem_dir(run).iterdir():
        if FORCED_RESTART.fullmatch(q.name) and (q.is_file() or q.is_symlink()):
            q.unlink(missing_ok=True)


def run_folders(run: Path) -> list[Path]:
    """The folders of dem/ the runner makes (deepest last)."""
    return [dumps_dir(run), rp.burst_dumps_dir(run), rp.chunks_dir(run), rp.logs_dir(run),
            rp.restarts_dir(run), rp.thermo_dir(run)]


def _read_state(path: Path) -> dict:
    """state.json as a dict; UserError naming it when it is unreadable or not a runner state."""
    try:
        state = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise UserError(f"{path}: unreadable ({exc.strerror if isinstance(exc, OSError) else exc})") from None
    if not isinstance(state, dict) or not isinstance(state.get("next_chunk"), int):
        raise UserError(f"{path}: not a runner state (no next_chunk)")
    return state


def listed_files(run: Path, scene: Scene | None = None) -> set[str]:
    """The files (relative to dem/) the run's own record, state.json, lists as its own: its
    "files" (written before any of them), or for a state of a wetshear that did not list them,
    the files of ``scene`` when the state records that scene's digest.  UserError when there is
    no such record: then nothing in dem/ is proven to be the run's."""
    dem, path = dem_dir(run), rp.state_file(run)
    if path.is_symlink() or not path.is_file():
        raise UserError(f"{dem}: holds no runner state ({path.name}): wetshear did not make these files, or their "
                        f"record is lost; --force deletes only the files a run's {path.name} lists: move or remove "
                        "them yourself")
    state = _read_state(path)
    files = state.get("files")
    if isinstance(files, list) and all(isinstance(f, str) for f in files):
        return set(files) | {path.name}
    if scene is not None and state.get("scene_digest") == scene.digest():
        return set(planned_files(scene)) | {path.name}
    raise UserError(f"{path}: made by an earlier wetshear that did not list its files, for another scene than "
                    f"{scene.source if scene is not None else 'this one'}; --force deletes only listed files: "
                    f"remove {dem} yourself")


def _clear_dem(run: Path, scene: Scene | None = None) -> None:
    """--force: delete the DEM outputs of ``run``: the files its state.json lists (and their stale
    temporaries, workflow/atomic.py) and then the runner's folders if that left them empty.
    Checked before anything is deleted: dem/ resolves inside the runs root, and it holds nothing
    else (a file of the user's, a link where a folder was, a folder of another tool): otherwise
    UserError and nothing is deleted.  The held lock file stays."""
    dem = rp.check_inside(dem_dir(run))
    if not _run_files(dem):
        return
    listed = listed_files(run, scene)
    lock = rp.lock_file(run, "dem")
    folders = {dem / f for f in (q.relative_to(dem) for q in run_folders(run))}
    folders |= {(dem / f).parent for f in listed}
    names = {}                        # folder -> names of the listed files in it
    for f in listed:
        names.setdefault((dem / f).parent, set()).add((dem / f).name)
    doomed, foreign = [], []
    for top, dirs, files in os.walk(dem):
        top = Path(top)
        for name in files + [d for d in dirs if (top / d).is_symlink()]:
            q = top / name
            own = names.get(top, set())
            tmp = name.startswith(".") and name.endswith(".tmp") and any(
                name.startswith(f".{n}.") for n in own)
            if q == lock:
                continue
            forced = top == dem and FORCED_RESTART.fullmatch(name) is not None
            (doomed if name in own or tmp or forced else foreign).append(q)
        for d in dirs:
            if not (top / d).is_symlink() and top / d not in folders:
                foreign.append(top / d)
        dirs[:] = [d for d in dirs if not (top / d).is_symlink() and top / d in folders]
    if foreign:
        raise UserError(f"{foreign[0]}: not a file of the run ({rp.state_file(run).name} does not list it"
                        + (f"; {len(foreign) - 1} more such" if len(foreign) > 1 else "")
                        + "); --force deletes only the run's own files: move it out of the run folder first")
    for q in doomed:
        q.unlink()
    for d in sorted(folders, key=lambda p: len(p.parts), reverse=True):
        if d != dem and d.is_dir() and not d.is_symlink() and not any(d.iterdir()):
            d.rmdir()


def prepare_run_dir(scene: Scene, *, resume: bool, force: bool) -> tuple[Path, dict]:
    """Decide fresh start / resume; never touch a finished run unless `force`.  Call it holding
    the run's lock (run_scene)."""
    run = run_dir(scene.name)
    dem = dem_dir(run)
    state_path = rp.state_file(run)
    if dem_complete(run).exists() and not force:
        if resume:  # nothing left to do (the pipeline always passes --resume)
            return run, None
        raise UserError(f"{dem} holds a finished run (complete.json); use --force to run again")
    if force:
        _clear_dem(run, scene)
    if resume and state_path.exists():
        try:
            state = _read_state(state_path)
        except UserError as exc:
            raise UserError(f"{exc}; use --force to start over") from None
        if state.get("scene_digest") != scene.digest():
            raise UserError(f"{dem}: the scene {scene.source} changed since this run started; "
                            "use --force to start over")
        if not isinstance(state.get("files"), list):   # a state of a wetshear that did not list them
            state["files"] = planned_files(scene)
            write_json(state_path, state)
        return run, state
    if _run_files(dem):
        if not state_path.is_file():   # not a run wetshear made (or its state was lost)
            raise UserError(f"{dem} holds files but no {state_path.name}: "
                            + ("they cannot be resumed" if resume else "no run of wetshear, or one whose record is lost")
                            + f"; --force deletes only the files a {state_path.name} lists: move or remove them "
                            "yourself to start over")
        raise UserError(f"{dem} holds an unfinished run; use --resume to continue it "
                        "or --force to start over")
    state = {"scene": scene.name, "scene_digest": scene.digest(), "next_chunk": 0,
             "liquid_reference": None, "film_volume_m3": None, "Q0": None, "H_bed_m": None,
             "wall_time_s": 0.0, "chunk_wall_s": {}, "ranks": None, "max_liquid_drift": 0.0,
             "checkpoints": {}, "files": planned_files(scene)}
    write_json(state_path, state)     # first: the list of the run's files, before any of them
    for d in (dem, *run_folders(run)):
        d.mkdir(parents=True, exist_ok=True)
    _write_glued(scene, run)
    return run, state


def _write_glued(scene: Scene, run: Path) -> None:
    with atomic_path(rp.glued_file(run)) as tmp:
        tmp.write_text(glued_file_text(scene))


# ---- checkpoints: the last two are kept; a damaged last one falls back to the one before -----
def _record_checkpoint(run: Path, state: dict, index: int) -> None:
    """Size and SHA-256 of the restart chunk ``index`` wrote, in state["checkpoints"]."""
    path = rp.chunk_restart(run, index)
    state.setdefault("checkpoints", {})[str(index)] = {"bytes": path.stat().st_size, "sha256": sha256_file(path)}


def checkpoint_problem(run: Path, state: dict, index: int) -> str | None:
    """Why the restart of chunk ``index`` cannot be resumed from (None: usable).  It must exist and
    have the size and SHA-256 recorded when its chunk finished (a state without a record: a
    non-empty file)."""
    path = rp.chunk_restart(run, index)
    if not path.is_file():
        return f"{path} is missing"
    size = path.stat().st_size
    rec = state.get("checkpoints", {}).get(str(index))
    if rec is None:
        return None if size > 0 else f"{path} is empty"
    if size != rec["bytes"]:
        return f"{path} holds {size} bytes, {rec['bytes']} were written"
    if sha256_file(path) != rec["sha256"]:
        return f"{path} differs from the file written (SHA-256)"
    return None


def _usable_start(run: Path, state: dict, err) -> int:
    """The first chunk to run on --resume: state's next_chunk if its input checkpoint is usable,
    else one chunk earlier (from the checkpoint before, with a warning); UserError if neither."""
    k = state["next_chunk"]
    if k == 0:
        return 0
    bad = checkpoint_problem(run, state, k - 1)
    if bad is None:
        return k
    older = checkpoint_problem(run, state, k - 2) if k >= 2 else None
    if older is not None:
        raise UserError(f"cannot resume {dem_dir(run)}: the last checkpoint is unusable ({bad}) and so "
                        f"is the one before ({older}); use --force to start over")
    print(f"wetshear dem: warning: the last checkpoint is unusable ({bad}); resuming from "
          + (f"the previous one, {rp.chunk_restart(run, k - 2).name} (chunk {k - 1} runs again)" if k >= 2
             else "the start (chunk 0 runs again)"), file=err, flush=True)
    rp.chunk_restart(run, k - 1).unlink(missing_ok=True)
    state.get("checkpoints", {}).pop(str(k - 1), None)
    state["next_chunk"] = k - 1
    write_json(rp.state_file(run), state)
    return k - 1


# ---- one chunk ---------------------------------------------------------------------------
def _parse_thermo(line: str) -> list[float] | None:
    parts = line.split()
    if len(parts) != len(THERMO_COLUMNS):
        return None
    try:
        return [float(p) for p in parts]
    except ValueError:
        return None


def _sim_time(scene: Scene, chunk: Chunk, step: int) -> str:
    """The progress note: stage and simulated time at ``step``."""
    return f"{chunk.stage:6s} t = {step * scene.timestep_s:8.4f} s"


def _stop(proc: subprocess.Popen):
    """Stop mpirun and its ranks (SIGTERM is forwarded; LIGGGHTS may ignore it: then KILL)."""
    if proc.poll() is not None:
        return
    proc.send_signal(signal.SIGTERM)
    try:
        proc.wait(timeout=5)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


#: prctl(2) option: the signal the kernel sends a process when its parent dies
_PR_SET_PDEATHSIG = 1


def _dies_with_runner():
    """A preexec_fn for mpirun: the kernel sends mpirun SIGTERM when the runner dies, even by
    SIGKILL (PR_SET_PDEATHSIG), and mpirun stops its ranks on SIGTERM; an orphaned mpirun would
    keep the run's lock (workflow/locks.py) and write into the run while nobody watches it.
    None where prctl is not available (not Linux): then only the runner's own exit stops it."""
    try:
        import ctypes
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None
    runner = os.getpid()

    def preexec():
        prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
        if os.getppid() != runner:    # the runner died before prctl: stop at once
            os.kill(os.getpid(), signal.SIGTERM)
    return preexec


def mpirun_command(mpirun: str, liggghts: str, lib: Path | None, ranks: int,
                   input_file: Path) -> list[str]:
    # --bind-to none: on a shared machine a rank pinned to a busy core cannot move away, which
    # made 2 ranks 4x slower than 1 here; extra options from $WETSHEAR_MPIRUN_ARGS.
    cmd = [mpirun, "-np", str(ranks), "--bind-to", "none"]
    cmd += os.environ.get("WETSHEAR_MPIRUN_ARGS", "").split()
    if ranks > (os.cpu_count() or 1):
        cmd.append("--oversubscribe")
    if lib is not None:
        cmd += ["-x", f"LD_PRELOAD={lib}"]
    return cmd + [liggghts, "-in", str(input_file), "-log", "none", "-echo", "none"]


def run_chunk(scene: Scene, run: Path, chunk: Chunk, state: dict, cmd: list[str],
              progress: Progress, pass_fds: tuple[int, ...] = (),
              watch: RateWatch | None = None) -> list[list[float]]:
    """Run one chunk; return its thermo rows.  Raises DemRunError on failure or liquid drift.
    ``pass_fds``: descriptors mpirun inherits (the run's lock, held while LIGGGHTS runs)."""
    env = dict(os.environ)
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        env.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
        env.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    rows: list[list[float]] = []
    errors: list[str] = []
    progress.mark(chunk.step0)
    if watch is not None:
        watch.mark(chunk.stage)
    ref = state.get("liquid_reference")
    films_reader = FilmsReader()
    t0 = time.monotonic()
    with open(rp.chunk_log(run, chunk.index), "w", buffering=1) as log:
        proc = subprocess.Popen(cmd, cwd=dem_dir(run), env=env, stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True, bufsize=1, pass_fds=pass_fds,
                                preexec_fn=_dies_with_runner())
        try:
            for line in proc.stdout:
                log.write(line)
                if "ERROR" in line:
                    errors.append(line.strip())
                films = films_reader.feed(line)
                if films is not None:
                    _take_films(scene, state, films)
                row = _parse_thermo(line)
                if row is None:
                    continue
                rows.append(row)
                step = int(row[0])
                liquid = row[THERMO_COLUMNS.index("liquid_total")]
                if chunk.stage == "shear" and chunk.first_of_stage and ref is None \
                        and scene.liquid_mode != "off" and step == chunk.step0:
                    ref = liquid
                    _check_reference(scene, state, ref)
                    state["liquid_reference"] = ref
                if ref:
                    drift = abs(liquid - ref) / ref
                    state["max_liquid_drift"] = max(state["max_liquid_drift"], drift)
                    fmin = row[THERMO_COLUMNS.index("film_min")]
                    smin = row[THERMO_COLUMNS.index("bridge_share_min")]
                    lost = row[THERMO_COLUMNS.index("lost_total")]
                    if (drift > LIQUID_TOLERANCE or min(fmin, smin) < -LIQUID_TOLERANCE * ref
                            or lost > 0.0):
                        _stop(proc)
                        raise DemRunError(
                            f"liquid not conserved at step {step} (chunk {chunk.index}): total "
                            f"{liquid:.17g} m^3 vs {ref:.17g} m^3 at the start, relative drift "
                            f"{drift:.3g} (limit {LIQUID_TOLERANCE:g}); lost {lost:.3g} m^3, min film "
                            f"{fmin:.3g}, min bridge share {smin:.3g}; log {rp.chunk_log(run, chunk.index)}")
                rate = watch.update(step, row[THERMO_COLUMNS.index("atoms")]) if watch is not None else ""
                progress.update(step, _sim_time(scene, chunk, step) + (f", {rate}" if rate else ""))
            rc = proc.wait()
        except BaseException:
            _stop(proc)
            _remove_forced_restarts(run)
            raise
    wall = time.monotonic() - t0
    restart = rp.chunk_restart(run, chunk.index)
    if rc != 0 or not restart.is_file():
        why = errors[-1] if errors else f"exit code {rc}"
        raise DemRunError(f"LIGGGHTS failed in chunk {chunk.index} ({chunk.stage}): {why}; "
                          f"log {rp.chunk_log(run, chunk.index)}")
    if not rows or int(rows[-1][0]) != chunk.step1:
        raise DemRunError(f"chunk {chunk.index}: thermo ended at step "
                          f"{int(rows[-1][0]) if rows else '?'}, expected {chunk.step1}")
    state["chunk_wall_s"][str(chunk.index)] = wall
    state["wall_time_s"] = float(sum(state["chunk_wall_s"].values()))
    return rows


def _take_films(scene: Scene, state: dict, films: dict) -> None:
    """The films LIGGGHTS set at the start of the shear (deck.films_values) into the state."""
    if films["n_free"] != state.get("n_free"):
        raise DemRunError(f"LIGGGHTS set films on {films['n_free']} free particles, settled.txt "
                          f"holds {state.get('n_free')}")
    film, q0, h_bed = films_record(scene, films)
    state.update(film_volume_m3=film, Q0=q0, H_bed_m=h_bed)


def _check_reference(scene: Scene, state: dict, ref: float):
    """The liquid right after the films were set must be n_free * film (nothing lost on setup)."""
    if state.get("film_volume_m3") is None:
        raise DemRunError("the first shear chunk printed no films (the thermo row of films.liggghts) "
                          "before its first thermo row")
    expected = state["film_volume_m3"] * state["n_free"]
    if abs(ref - expected) > LIQUID_TOLERANCE * expected:
        raise DemRunError(f"total liquid after setting films is {ref:.17g} m^3, expected "
                          f"{expected:.17g} m^3 (= {state['n_free']} x {state['film_volume_m3']:.6g})")


# ---- whole run ---------------------------------------------------------------------------
def run_scene(scene: Scene, *, ranks: int = 1, resume: bool = False, force: bool = False,
              out=sys.stdout, err=sys.stderr) -> Path:
    """Run (or resume) the scene; return the run dir (runs/SCENE).

    Before anything is written: the checks of `--check` (workflow/dem/preflight.py) and the
    tools.  The whole run, mpirun included, holds the run's lock (workflow/locks.py): a second
    run, --resume or --force on the same folder stops with exit 2 naming this process."""
    if ranks < 1:
        raise UserError(f"--np {ranks}: the number of MPI ranks must be >= 1")
    run = run_dir(scene.name)
    estimate, warnings = preflight.check(scene, ranks, runs_root=rp.runs_root())
    for w in warnings:
        print(f"wetshear dem: warning: {w}", file=err, flush=True)
    mpirun, liggghts, lib = check_tools(scene)
    with locks.hold(run, "dem") as lock:
        run, state = prepare_run_dir(scene, resume=resume, force=force)
        if state is None:
            print(f"dem {scene.name}: {dem_complete(run)} exists: the run is already complete",
                  file=out, flush=True)
            return run
        print(f"dem {scene.name}: {estimate.line()}", file=out, flush=True)
        _run_chunks(scene, run, state, ranks, (mpirun, liggghts, lib), lock, out, err)
    return run


def _run_chunks(scene: Scene, run: Path, state: dict, ranks: int, tools, lock, out, err) -> None:
    mpirun, liggghts, lib = tools
    chunks = plan_chunks(scene)
    bounds = stage_bounds(chunks)
    total = chunks[-1].step1
    if state.get("ranks") not in (None, ranks):
        print(f"dem {scene.name}: note: resuming on {ranks} ranks a run started on "
              f"{state['ranks']} (the result will not be bit-identical)", file=out)
    state["ranks"] = ranks
    state["n_chunks"] = len(chunks)
    state.setdefault("code", code_record())     # the code of the first start (a resume keeps it)
    progress = Progress(total, f"dem {scene.name}", enabled=True, stream=out, every=2.0, unit="steps")
    # current particle-steps/s on the progress line; one warning when it falls below a third of
    # the stage's start (a busy machine: workflow/dem/ranks.py)
    watch = RateWatch(lambda msg: print(f"wetshear dem: warning: {msg}", file=err, flush=True))
    _remove_forced_restarts(run)      # of a chunk stopped by a signal
    first = _usable_start(run, state, err)
    if first == 0 and not rp.glued_file(run).is_file():
        _write_glued(scene, run)
    if first > 0:
        print(f"dem {scene.name}: resuming after chunk {first - 1} "
              f"(step {chunks[first - 1].step1} of {total})", file=out, flush=True)
    for chunk in chunks[first:]:
        if chunk.stage == "shear" and chunk.first_of_stage:
            _set_films(scene, run, state)
            write_json(run_json(run), run_record(scene, run, state, chunks, bounds).to_json())
        restart_in = rp.chunk_restart(run, chunk.index - 1) if chunk.index else None
        text = render_chunk(scene, chunk, run=run.resolve(),
                            restart_in=restart_in.resolve() if restart_in else None,
                            restart_out=rp.chunk_restart(run, chunk.index).resolve(),
                            liquid_block=liquid_block(scene))
        inp = rp.chunk_input(run, chunk.index)
        with atomic_path(inp) as tmp:
            tmp.write_text(text)
        shutil.copyfile(inp, rp.input_copy(run))
        cmd = mpirun_command(mpirun, liggghts, lib, ranks, inp.resolve())
        rows = run_chunk(scene, run, chunk, state, cmd, progress, pass_fds=(lock.fd,), watch=watch)
        if chunk.stage == "shear" and chunk.first_of_stage:   # now with the films LIGGGHTS set
            write_json(run_json(run), run_record(scene, run, state, chunks, bounds).to_json())
        with atomic_path(rp.chunk_thermo(run, chunk.index)) as tmp:
            np.savetxt(tmp, np.array(rows), fmt="%.17g", header=" ".join(THERMO_COLUMNS))
        _record_checkpoint(run, state, chunk.index)
        state["checkpoints"].pop(str(chunk.index - 2), None)
        state["next_chunk"] = chunk.index + 1
        write_json(rp.state_file(run), state)
        progress.update(chunk.step1, _sim_time(scene, chunk, chunk.step1), force=True)
        if chunk.index >= 2:  # keep the last two checkpoints (a fallback for a damaged last one)
            rp.chunk_restart(run, chunk.index - 2).unlink(missing_ok=True)
    progress.close()
    thermo = merge_thermo(run, len(chunks))
    write_json(run_json(run), run_record(scene, run, state, chunks, bounds).to_json())
    write_json(dem_complete(run), completion_record(scene, state, chunks, thermo).to_json())
    print(f"dem {scene.name}: complete in {state['wall_time_s']:.1f} s on {ranks} rank(s); "
          f"outputs in {dem_dir(run)}", file=out, flush=True)


def _set_films(scene: Scene, run: Path, state: dict):
    """Before the first shear chunk: the free particles of the settled bed (and, in a dry run,
    H_bed = 2 <z> of settled.txt).  A wet run's films, Q0 and H_bed are computed by LIGGGHTS in
    that chunk (deck.films_values) and taken from its output (_take_films)."""
    settled = np.loadtxt(rp.settled_file(run), skiprows=9, ndmin=2)
    z = settled[settled[:, 1] == FREE_TYPE, 4]
    state["n_free"] = int(len(z))
    if scene.liquid_mode == "off":
        state["H_bed_m"] = 2.0 * float(np.mean(z))


def merge_thermo(run: Path, n_chunks: int) -> np.ndarray:
    """thermo.txt: the rows of all chunks; at a chunk boundary the later (restarted) row wins."""
    by_step: dict[int, np.ndarray] = {}
    for k in range(n_chunks):
        rows = np.loadtxt(rp.chunk_thermo(run, k), ndmin=2)
        for r in rows:
            by_step[int(r[0])] = r
    table = np.array([by_step[s] for s in sorted(by_step)])
    with atomic_path(rp.thermo_file(run)) as tmp:
        np.savetxt(tmp, table, fmt="%.17g", header=" ".join(THERMO_COLUMNS))
    return table


def run_record(scene: Scene, run: Path, state: dict, chunks: list[Chunk], bounds) -> RunRecord:
    """run.json: the SI values downstream needs (see docs/scenes.md)."""
    dt = scene.timestep_s
    s0, s1 = bounds["shear"]
    dump_steps = list(range(s0, s1 + 1, scene.dump_steps))
    return RunRecord(**{
        "scene": scene.name, "scene_file": scene.source, "units": "SI",
        "d_p": scene.diameter_m, "density": scene.density_kg_m3,
        "particle_mass": scene.mass_kg, "V": scene.shear_velocity_m_s,
        "L": scene.width_m, "L_y": scene.periodic_length_m, "H": scene.fill_height_m,
        "H_bed": state.get("H_bed_m"),
        "Q0": state.get("Q0"),
        "Q0_definition": "total liquid / (L * L_y * H_bed), H_bed = 2 * mean centre height of "
                         "the free particles after settling (plate top at z = 0)",
        "film_volume_per_particle": state.get("film_volume_m3"),
        "n_free": state.get("n_free"), "gravity": [0.0, 0.0, -scene.gravity_m_s2],
        "dt": dt, "collision_time": scene.collision_time_s,
        "timestep_fraction_tc": scene.timestep_fraction_tc,
        "geometry": {"x": "across the slit, slit at x = 0, free cell |x| < L/2",
                     "y": "periodic, [0, L_y)", "z": "up, plate top at z = 0",
                     "types": {str(FREE_TYPE): "free", str(LEFT_TYPE): "glued, x < 0, v_y = -V/2",
                               str(RIGHT_TYPE): "glued, x > 0, v_y = +V/2"}},
        "particles": {"size_distribution": scene.size_distribution, "radius_ratio": scene.radius_ratio,
                      "sigma_ln": scene.sigma_ln,
                      "size_classes": [{"radius": r, "number_fraction": w} for r, w in scene.size_classes()]},
        "contact": {"model": scene.contact_model, "kn": scene.normal_stiffness_N_m,
                    "kt": scene.normal_stiffness_N_m * scene.tangential_stiffness_ratio,
                    "gamman": scene.gamman_per_s, "restitution": scene.restitution,
                    "friction": scene.friction, "youngs_modulus": scene.youngs_modulus_Pa,
                    "poisson_ratio": scene.poisson_ratio},
        "liquid": {"mode": scene.liquid_mode, "surface_tension": scene.surface_tension_N_m,
                   "contact_angle_deg": scene.contact_angle_deg,
                   "max_bridge_volume": scene.max_bridge_volume_m3,
                   "min_bridge_volume": scene.min_bridge_volume_m3,
                   "distribution_coefficient": scene.distribution_coefficient,
                   "initial_film": scene.initial_film if scene.polydisperse else "uniform"},
        "steps": {k: list(v) for k, v in bounds.items()},
        "shear_start_step": s0, "shear_start_time": s0 * dt,
        "dump_steps": dump_steps, "dump_times": [s * dt for s in dump_steps],
        "dump_times_since_shear_start": [(s - s0) * dt for s in dump_steps],
        "atoms_columns": ATOM_COLUMNS,
        "bridges_columns": BRIDGE_COLUMNS if scene.liquid_mode != "off" else None,
        "thermo_columns": THERMO_COLUMNS,
        "checkpoint_steps": scene.checkpoint_steps, "seed": scene.seed,
        "burst": _burst_record(scene, run, bounds),
    })


def _burst_record(scene: Scene, run: Path, bounds) -> dict | None:
    """The dense-dump burst after the shear (layout.burst_dumps_dir), or None."""
    if "burst" not in bounds:
        return None
    b0, b1 = bounds["burst"]
    s0 = bounds["shear"][0]
    n = scene.burst_dump_steps
    steps = list(range(-(-b0 // n) * n, b1 + 1, n))  # LIGGGHTS dumps at multiples of n
    return {"dump_steps": steps, "dump_interval_steps": scene.burst_dump_steps,
            "dump_times_since_shear_start": [(s - s0) * scene.timestep_s for s in steps],
            "dir": str(rp.burst_dumps_dir(run).relative_to(run))}


def completion_record(scene: Scene, state: dict, chunks: list[Chunk], thermo: np.ndarray) -> CompletionRecord:
    atoms = int(thermo[-1, THERMO_COLUMNS.index("atoms")])
    steps = chunks[-1].step1
    wall = state["wall_time_s"]
    return CompletionRecord(**{
        "scene": scene.name, "wall_time_s": wall, "ranks": state["ranks"],
        "atoms": atoms, "n_free": state.get("n_free"), "steps": steps,
        "particle_steps_per_s": atoms * steps / wall if wall > 0 else None,
        "chunks": len(chunks), "liquid_reference_m3": state.get("liquid_reference"),
        "liquid_drift_max_rel": state.get("max_liquid_drift"),
        "finished_utc": utc_stamp(),
        "seed": scene.seed, "machine": machine_record(), "code": state.get("code"),
    })


def utc_stamp(seconds: float | None = None) -> str:
    """'2026-12-22T11:07:13Z': the UTC time of the records (now, or ``seconds`` since the epoch)."""
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(seconds))


def machine_record() -> dict:
    """Where the run finished: host, usable cores and the load they carried (timings depend on it)."""
    import os
    import platform
    return {"host": platform.node(), "cpus": len(os.sched_getaffinity(0)),
            "load_avg_1_5_15": [round(v, 2) for v in os.getloadavg()]}
