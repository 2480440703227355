# SPDX-License-Identifier: GPL-2.0-or-later
"""A scene as one plain LIGGGHTS deck: `wetshear dem export SCENE --out DIR`.

DIR gets everything a LIGGGHTS user (or a cluster node without the Python tooling) needs:

    in.split_bottom   fill, settle, shear (and the burst) in one input, relative paths only
    glued.liggghts    the glued wall particles (create_atoms lines), included by the deck
    deck.json         the scene's values, the SHA-256 of the deck, what `wetshear dem adopt` reads
    README.md         the mpirun command and what the run writes

The deck is the runner's chunks (workflow/dem/deck.py), each ending with its `write_restart`
checkpoint, joined by `clear` and started again from that checkpoint with `read_restart`: one
LIGGGHTS process then executes the same sequence of states as the runner's processes, and its
dumps are byte-identical to `wetshear dem run SCENE --np N` on the same rank count (tested:
tests/dem/test_export_deck.py).  A `clear` keeps input variables, which none of the chunks
redefines.  `-var start K` resumes from chunk K (its predecessor's checkpoint must exist); the
last two checkpoints are kept, as by the runner.  The films are computed inside LIGGGHTS in both
(films.liggghts; deck.films_values says why).
"""
from __future__ import annotations

import hashlib
from dataclasses import replace
from pathlib import Path

from workflow import layout
from workflow.atomic import atomic_path, dumps
from workflow.dem.deck import chunk_paths, glued_file_text, liquid_block, plan_chunks, render_chunk
from workflow.dem.scene import Scene
from workflow.errors import UserError

DECK_NAME = "in.split_bottom"
RECORD_NAME = "deck.json"
README_NAME = "README.md"
SCHEMA = "wetshear-deck/1"
#: the dem/ folder of a run, as the deck names its files (relative to the deck's folder)
_RUN = Path("RUN")


def _rel(path: Path) -> Path:
    return Path(path).relative_to(layout.dem_dir(_RUN))


def deck_paths() -> dict[str, Path]:
    """The files the deck names, relative to its folder: the layout of a run's dem/ folder."""
    return {k: _rel(v) for k, v in chunk_paths(_RUN).items()}


def restart_path(index: int) -> Path:
    return _rel(layout.chunk_restart(_RUN, index))


def deck_text(scene: Scene) -> str:
    """in.split_bottom of ``scene``: every chunk of the run, relative paths, `clear` between."""
    chunks = plan_chunks(scene)
    paths = deck_paths()
    dirs = [paths["dumps_dir"], restart_path(0).parent]
    if any(c.stage == "burst" for c in chunks):
        dirs.insert(1, paths["burst_dir"])
    head = [f"# wetshear scene {scene.name}: the whole run (fill, settle, shear"
            + (", burst" if len(dirs) > 2 else "") + f") in one LIGGGHTS input, {len(chunks)} chunks.",
            "# Written by `wetshear dem export` (workflow/dem/export.py); README.md says how to run it.",
            "# Each chunk ends with a checkpoint (write_restart); the next one starts from it after a",
            "# `clear`, exactly like the separate processes of `wetshear dem run`.",
            "# Resume from chunk K (needs the checkpoint of chunk K-1): liggghts -in in.split_bottom -var start K",
            "shell           mkdir " + " ".join(map(str, dirs)),
            "variable        start index 0",
            "jump            SELF chunk_${start}"]
    parts = ["\n".join(head)]
    for c in chunks:
        body = render_chunk(scene, c, restart_in=restart_path(c.index - 1) if c.index else None,
                            restart_out=restart_path(c.index), liquid_block=liquid_block(scene),
                            paths=paths)
        lines = [f"label           chunk_{c.index}"]
        if c.index:
            lines.append("clear")
        lines.append(body.rstrip("\n"))
        if c.index >= 2:                       # keep the last two checkpoints, as the runner does
            lines.append(f"shell           rm {restart_path(c.index - 2)}")
        parts.append("\n".join(lines))
    return "\n\n".join(parts) + "\n"


def _portable_source(scene: Scene) -> str:
    """The scene file relative to the project (shipped decks name no machine path), else its name."""
    src = Path(scene.source)
    try:
        return str(src.resolve().relative_to(layout.ROOT))
    except ValueError:
        return src.name


def mpirun_line(scene: Scene, ranks: int) -> str:
    """The command the README gives (run from the deck's folder)."""
    pre = "" if scene.liquid_mode == "off" else " -x LD_PRELOAD=$WETSHEAR_PLUGIN"
    return f"mpirun -np {ranks} --bind-to none{pre} liggghts -in {DECK_NAME}"


def readme_text(scene: Scene, record: dict, ranks: int) -> str:
    chunks = plan_chunks(scene)
    steps = chunks[-1].step1
    burst = any(c.stage == "burst" for c in chunks)
    plugin = "" if scene.liquid_mode == "off" else (
        "`$WETSHEAR_PLUGIN` is the liquid-migration contact model built by `make plugin` in the wetshear "
        "tree (`liggghts_plugin/build/libliquidmigration.so`; docs/plugin.md); LIGGGHTS 3.8.0 "
        "(Debian's `liggghts`) loads it through `LD_PRELOAD`.\n\n")
    return f"""# LIGGGHTS deck of the wetshear scene `{scene.name}`

Scene file: `{record['scene_file']}` (its values are in `{RECORD_NAME}`, digest `{record['scene_digest']}`).
Written by `wetshear dem export {scene.name} --out DIR`; `make decks` regenerates the shipped copies.

Run it from this folder:

    {mpirun_line(scene, ranks)}

{plugin}Any rank count works; the dumps are byte-identical to those of `wetshear dem run {scene.name} --np N`
on the same N.  The input writes, relative to this folder (the layout of a run's `dem/` folder):

- `dumps/atoms.*.txt`, `dumps/bridges.*.txt`: every {scene.dump_interval_s:g} s of the shear
  (docs/scenes.md, "Outputs"){'; `dumps/burst/`: the dense dumps of the burst after it' if burst else ''};
- `settled.txt`: the free particles after settling;
- `restarts/chunk.NNN.restart`: a checkpoint after each of the {len(chunks)} chunks (the last two are kept);
- `log.liggghts`: the thermo rows (step, atoms, kinetic energy, films, bridge shares, total liquid, ...).

{steps} time steps of {scene.timestep_s:.4g} s.  After an interruption, resume from chunk K (the first
chunk whose checkpoint `restarts/chunk.K.restart` is missing) by appending
`-var start K -log log.K.liggghts` to the command (a new log: the first one keeps the earlier thermo).

To analyse the run with wetshear, adopt the finished folder as a run, then use the pipeline:

    wetshear dem adopt DIR NAME      # runs/NAME/dem/ with run.json and complete.json
                                     # (a resumed deck: --log log.liggghts --log log.K.liggghts)
    make validate SCENE=NAME         # or: wetshear cg NAME, wetshear fit NAME, ...

`wetshear cg --atoms 'dumps/atoms.*.txt' --bridges 'dumps/bridges.*.txt' --out fields.h5` also reads
the dumps directly.
"""


def _sha256(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def deck_files(scene: Scene, ranks: int = 1) -> dict[str, str]:
    """File name -> text of the exported folder."""
    deck = deck_text(scene)
    record = {"schema": SCHEMA, "scene": scene.name, "scene_file": _portable_source(scene),
              "scene_digest": scene.digest(), "deck": DECK_NAME, "deck_sha256": _sha256(deck),
              "glued_file": str(deck_paths()["glued_file"]), "readme_ranks": ranks,
              "scene_values": replace(scene, source=_portable_source(scene)).to_dict()}
    glued = glued_file_text(scene)
    record["glued_sha256"] = _sha256(glued)
    return {DECK_NAME: deck, record["glued_file"]: glued,
            RECORD_NAME: dumps(record, indent=2, sort_keys=True) + "\n",
            README_NAME: readme_text(scene, record, ranks)}


def check_seed(seed, what: str = "run.seed") -> None:
    """UserError unless ``seed`` is an insertion seed a run can have, 1 .. workflow.dem.scene.MAX_SEED
    (`dem run --seed` checks the same: a larger seed would share a smaller one's insertion random
    streams, workflow/dem/deck.py)."""
    from workflow.dem.scene import MAX_SEED

    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 < seed <= MAX_SEED:
        raise UserError(f"{what} {seed!r}: must be an integer in 1 .. {MAX_SEED} (larger seeds would share "
                        "a smaller one's insertion random streams)")


def export_deck(scene: Scene, out: Path, *, ranks: int = 1, force: bool = False) -> list[Path]:
    """Write the folder ``out``; refuses to overwrite an earlier export unless ``force``, and a
    scene whose seed no run can have (check_seed: a seed set past the scene's own checks)."""
    if ranks < 1:
        raise UserError(f"--np {ranks}: the number of MPI ranks must be >= 1")
    check_seed(scene.seed)
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: exists and is not a folder")
    files = deck_files(scene, ranks)
    there = [n for n in files if (out / n).exists()]
    if there and not force:
        raise UserError(f"--out {out}: holds {', '.join(there)} already (an earlier export?); "
                        "use --force to overwrite them")
    written = []
    for name, text in files.items():
        with atomic_path(out / name) as tmp:
            tmp.write_text(text)
        written.append(out / name)
    return written
