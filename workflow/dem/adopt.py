# SPDX-License-Identifier: GPL-2.0-or-later
"""Adopt a finished exported deck as a run: `wetshear dem adopt DIR NAME`.

DIR is a folder `wetshear dem export` wrote (workflow/dem/export.py) in which the deck ran to the
end (plain `mpirun ... liggghts -in in.split_bottom`, on any machine).  Adopting it makes
runs/NAME/dem/ what `wetshear dem run` would have made: the dumps, settled.txt, the glued file,
thermo.txt (the thermo rows of the deck's log, at a chunk boundary the restarted row), run.json
and complete.json; the log goes to dem/logs/deck.log.  Files are hard-linked where the file
system allows it, else copied; DIR is left as it is.

Checks before anything is written: deck.json is the export's (its scene values give its digest),
in.split_bottom and the glued file are unedited (SHA-256), the log's thermo reaches the last step
of the last chunk, and every dump run.json lists exists.
"""
from __future__ import annotations

import json
import os
import re
import shutil
from dataclasses import fields, replace
from pathlib import Path

import numpy as np

from workflow import layout as rp
from workflow import locks
from workflow.atomic import atomic_path, write_json
from workflow.dem import runner
from workflow.dem.deck import THERMO_COLUMNS, FilmsReader, plan_chunks, stage_bounds
from workflow.dem.export import DECK_NAME, RECORD_NAME, SCHEMA, _sha256, deck_paths
from workflow.dem.scene import _LATE_DEFAULTS, Scene
from workflow.errors import UserError
from workflow.records import RunRecord

LOG_NAME = "log.liggghts"
_LOOP = re.compile(r"^Loop time of (\S+) on (\d+) procs for (\d+) steps")


def read_record(folder: Path) -> tuple[dict, Scene]:
    """deck.json of ``folder`` and the Scene it describes; UserError when it is not the export's."""
    path = folder / RECORD_NAME
    try:
        rec = json.loads(path.read_text())
    except FileNotFoundError:
        raise UserError(f"{path}: missing; DIR must be a folder written by `wetshear dem export`") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise UserError(f"{path}: unreadable ({exc})") from None
    if not isinstance(rec, dict) or rec.get("schema") != SCHEMA:
        raise UserError(f"{path}: not a deck record (schema {rec.get('schema') if isinstance(rec, dict) else None!r}, "
                        f"expected {SCHEMA!r})")
    vals = rec.get("scene_values")
    names = {f.name for f in fields(Scene)}
    if isinstance(vals, dict):       # a deck exported before the polydispersity keys: their defaults
        vals = {**{k: v for k, v in _LATE_DEFAULTS.items() if k not in vals}, **vals}
    if not isinstance(vals, dict) or set(vals) != names:
        raise UserError(f"{path}: scene_values does not hold the fields of a scene")
    scene = Scene(**vals)
    if scene.digest() != rec.get("scene_digest"):
        raise UserError(f"{path}: scene_values were edited (digest {scene.digest()}, recorded "
                        f"{rec.get('scene_digest')}); export the scene again instead")
    return rec, scene


def _inside(folder: Path, path: Path) -> Path:
    """``path`` if it is a regular file (not a link) inside ``folder``, else UserError: adopt reads
    and copies only the deck folder's own files, whatever deck.json names."""
    path = Path(path)
    try:
        path.resolve().relative_to(Path(folder).resolve())
    except ValueError:
        raise UserError(f"{path}: outside the deck folder {folder}; adopt takes only the folder's own files") from None
    if path.is_symlink() or (path.exists() and not path.is_file()):
        raise UserError(f"{path}: not a regular file (a link or a folder); adopt copies regular files only")
    return path


#: the deck commands that carry the scene's physics (contact and liquid coefficients, time step,
#: particles, insertion, wall motion): an adopted deck must hold the ones its scene renders
_PHYSICS = re.compile(r"^(fix\s+\S+\s+\S+\s+(property/global|particletemplate/sphere|particledistribution\S*|"
                      r"insert/pack|move\S*)\b|timestep\b|pair_style\b|set\b)")


def physics_lines(text: str) -> list[str]:
    """The physics commands of a LIGGGHTS input (whitespace normalised, in order)."""
    return [" ".join(ln.split()) for ln in text.splitlines() if _PHYSICS.match(ln.strip())]


def _check_unedited(folder: Path, rec: dict, scene: Scene) -> None:
    """The deck and the glued file are the export's (SHA-256), and the deck's physics commands are
    the ones its scene renders: a deck edited with its hash recomputed cannot pass as its scene."""
    from workflow.dem.deck import glued_file_text
    from workflow.dem.export import deck_text

    for name, key in ((rec.get("deck", DECK_NAME), "deck_sha256"), (rec.get("glued_file"), "glued_sha256")):
        path = _inside(folder, folder / str(name))
        if not path.is_file():
            raise UserError(f"{path}: missing")
        if _sha256(path.read_text()) != rec.get(key):
            raise UserError(f"{path}: differs from the exported file (SHA-256): an edited deck is not the "
                            "scene of deck.json; export the edited scene instead")
    deck = _inside(folder, folder / str(rec.get("deck", DECK_NAME)))
    have, want = physics_lines(deck.read_text()), physics_lines(deck_text(scene))
    if have != want:
        k = next((i for i, (a, b) in enumerate(zip(have, want)) if a != b), min(len(have), len(want)))
        got = have[k] if k < len(have) else "(nothing)"
        exp = want[k] if k < len(want) else "(nothing)"
        raise UserError(f"{deck}: its physics differ from the scene of deck.json ({scene.name}): the deck has "
                        f"'{got}' where the scene gives '{exp}'; export the scene you ran instead")
    glued = _inside(folder, folder / str(rec.get("glued_file")))
    if glued.read_text() != glued_file_text(scene):
        raise UserError(f"{glued}: the glued wall particles differ from the scene of deck.json ({scene.name})")


def read_logs(logs: list[Path]) -> dict:
    """Thermo rows of the logs in order (a later row wins at a repeated step: the restarted one),
    the films, the rank count and the summed loop seconds."""
    lines = []
    for log in logs:
        try:
            lines += log.read_text(errors="replace").splitlines()
        except FileNotFoundError:
            raise UserError(f"{log}: missing: run the deck in its folder first (README.md), or give its "
                            "log(s) with --log") from None
    by_step: dict[int, list[float]] = {}
    films, reader = None, FilmsReader()
    ranks, loop_s = set(), 0.0
    where = ", ".join(map(str, logs))
    for line in lines:
        got = reader.feed(line)
        if got is not None:
            films = got
        m = _LOOP.match(line)
        if m:
            loop_s += float(m.group(1))
            ranks.add(int(m.group(2)))
            continue
        row = runner._parse_thermo(line)
        if row is not None:
            by_step[int(row[0])] = row
    if not by_step:
        raise UserError(f"{where}: holds no thermo rows of the deck")
    if len(ranks) > 1:
        raise UserError(f"{where}: the runs of the deck used different rank counts {sorted(ranks)}")
    table = np.array([by_step[s] for s in sorted(by_step)])
    return {"thermo": table, "films": films, "ranks": ranks.pop() if ranks else None, "loop_s": loop_s}


def _check_dumps(folder: Path, record: RunRecord) -> None:
    """settled.txt and every atom dump run.json lists (shear and burst) must be in ``folder``."""
    paths = deck_paths()
    if not (folder / paths["settled_file"]).is_file():
        raise UserError(f"{folder / paths['settled_file']}: missing: the deck has not run its settle stage")
    want = [folder / paths["dumps_dir"] / f"atoms.{s}.txt" for s in record.dump_steps]
    if record.burst:
        want += [folder / paths["burst_dir"] / f"atoms.{s}.txt" for s in record.burst["dump_steps"]]
    missing = [p for p in want if not p.is_file()]
    if missing:
        raise UserError(f"{missing[0]}: missing ({len(missing)} of the {len(want)} atom dumps of the run are)")


def _link_or_copy(src: Path, dst: Path, folder: Path) -> None:
    """A hard link to (or a copy of) ``src``, a regular file inside the deck ``folder``."""
    _inside(folder, src)
    dst.parent.mkdir(parents=True, exist_ok=True)
    try:
        os.link(src, dst)
    except OSError:
        shutil.copy2(src, dst)


def adopt(folder: Path, name: str, *, logs: list[Path] | None = None, force: bool = False) -> Path:
    """Make runs/NAME a DEM run from the finished deck in ``folder``; returns the run folder.
    ``logs``: the deck's LIGGGHTS logs in the order they were written (default
    folder/log.liggghts; a resumed deck wrote a second one, README.md)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise UserError(f"{folder}: not a folder")
    rec, scene = read_record(folder)
    _check_unedited(folder, rec, scene)
    scene = replace(scene, name=rp.check_name(name, "run name"))
    chunks = plan_chunks(scene)
    bounds = stage_bounds(chunks)
    logs = [Path(p) for p in logs] if logs else [folder / LOG_NAME]
    got = read_logs(logs)
    thermo = got["thermo"]
    steps = set(thermo[:, 0].astype(int))
    gap = next((c for c in chunks if c.step0 not in steps or c.step1 not in steps), None)
    if gap is not None:
        last = int(thermo[-1, 0])
        why = (f"the thermo ends at step {last} of {chunks[-1].step1}: the deck has not finished (resume "
               "it with -var start K, README.md)" if last < chunks[-1].step1 else
               f"no thermo of chunk {gap.index} (steps {gap.step0} -> {gap.step1}): give every log of a "
               "resumed deck, in order, with --log")
        raise UserError(f"{', '.join(map(str, logs))}: {why}")
    log_path = logs[-1]
    run = rp.run_dir(scene.name)
    _check_dumps(folder, runner.run_record(scene, run, {}, chunks, bounds))
    # every file adopt will take, checked before anything is written: the folder's own regular
    # files (no link, nothing outside it, whatever deck.json names), the logs regular files
    paths = deck_paths()
    for q in [folder / paths["settled_file"], folder / str(rec["glued_file"]), folder / str(rec.get("deck", DECK_NAME)),
              *sorted((folder / paths["dumps_dir"]).rglob("*.txt"))]:
        _inside(folder, q)
    for log in logs:
        if Path(log).is_symlink() or not Path(log).is_file():
            raise UserError(f"{log}: not a regular file (a link or a folder); give the LIGGGHTS log itself")
    with locks.hold(run, "dem"):
        dem = rp.dem_dir(run)
        if dem.exists() and any(p.name != rp.lock_file(run, "dem").name for p in dem.iterdir()):
            if not force:
                raise UserError(f"{dem} exists already; use --force to replace it")
            runner._clear_dem(run, scene)
        src_dumps = folder / deck_paths()["dumps_dir"]
        settled = folder / deck_paths()["settled_file"]  # checked by _check_dumps
        log_names = [f"deck.{k}.log" if len(logs) > 1 else "deck.log" for k in range(len(logs))]
        # first, the list of the files adopt writes (state.json, as the runner's): what --force may delete
        mine = [rp.settled_file(run), rp.glued_file(run), rp.dem_dir(run) / DECK_NAME, rp.thermo_file(run),
                rp.run_json(run), rp.dem_complete(run), rp.state_file(run),
                *[rp.dumps_dir(run) / q.relative_to(src_dumps) for q in sorted(src_dumps.rglob("*.txt"))],
                *[rp.logs_dir(run) / n for n in log_names]]
        write_json(rp.state_file(run), {"scene": scene.name, "scene_digest": scene.digest(), "adopted": True,
                                        "next_chunk": len(chunks), "checkpoints": {},
                                        "files": sorted({q.relative_to(dem).as_posix() for q in mine})})
        for d in (rp.dumps_dir(run), rp.logs_dir(run)):
            d.mkdir(parents=True, exist_ok=True)
        _link_or_copy(settled, rp.settled_file(run), folder)
        state = {"n_free": None}
        runner._set_films(scene, run, state)
        if scene.liquid_mode != "off":
            if got["films"] is None:
                raise UserError(f"{', '.join(map(str, logs))}: hold no films row (films.liggghts)")
            runner._take_films(scene, state, got["films"])
        record = replace(runner.run_record(scene, run, state, chunks, bounds), scene_file=rec.get("scene_file"))
        for p in sorted(src_dumps.rglob("*.txt")):
            _link_or_copy(p, rp.dumps_dir(run) / p.relative_to(src_dumps), folder)
        _link_or_copy(folder / rec["glued_file"], rp.glued_file(run), folder)
        _link_or_copy(folder / rec.get("deck", DECK_NAME), rp.dem_dir(run) / DECK_NAME, folder)
        for k, log in enumerate(logs):
            # the logs the user names may lie anywhere: copied, never linked (checked above)
            rp.logs_dir(run).mkdir(parents=True, exist_ok=True)
            shutil.copyfile(log, rp.logs_dir(run) / log_names[k])
        with atomic_path(rp.thermo_file(run)) as tmp:
            np.savetxt(tmp, thermo, fmt="%.17g", header=" ".join(THERMO_COLUMNS))
        s0 = bounds["shear"][0]
        liquid = thermo[:, THERMO_COLUMNS.index("liquid_total")]
        shear = thermo[:, 0] >= s0
        ref = float(liquid[shear][0]) if scene.liquid_mode != "off" else None
        state.update(wall_time_s=got["loop_s"], ranks=got["ranks"], liquid_reference=ref,
                     max_liquid_drift=float(np.max(np.abs(liquid[shear] - ref)) / ref) if ref else 0.0)
        write_json(rp.run_json(run), record.to_json())
        done = replace(runner.completion_record(scene, state, chunks, thermo),
                       machine=None, finished_utc=runner.utc_stamp(log_path.stat().st_mtime),
                       adopted={"from": str(folder.resolve()), "deck_sha256": rec["deck_sha256"],
                                "wall_time_note": "sum of the deck's LIGGGHTS loop times",
                                "finished_note": "the time the deck's log was last written"})
        write_json(rp.dem_complete(run), done.to_json())
    return run
