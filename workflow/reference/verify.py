# SPDX-License-Identifier: GPL-2.0-or-later
"""Check a shipped reference directory against its manifest before anything reads it.

export.json (workflow.reference.export) lists every file of the directory with its size and
SHA-256.  ``verify`` recomputes both for every listed file and refuses, in one line naming the
file, a missing manifest, a missing or changed file, and a data file that is not listed (a file
slipped in beside the shipped ones).  ``add_files`` records files written into the directory
after the export (the forecast trade, workflow.analysis.forecast_trade) in the same manifest.
"""
from __future__ import annotations

import json
from pathlib import Path

from workflow.atomic import atomic_path, dumps, sha256_file
from workflow.errors import UserError

MANIFEST = "export.json"
#: files of a reference directory that the manifest does not list (it cannot hash itself)
UNLISTED = (MANIFEST, "README.md")


def looks_like_reference(path: Path) -> bool:
    """A directory laid out as shipped reference data (its manifest, or fields.h5 at the top and
    no dem/ folder), as opposed to a run directory; such a directory is verified before use."""
    p = Path(path)
    return p.is_dir() and ((p / MANIFEST).exists() or ((p / "fields.h5").exists() and not (p / "dem").is_dir()))


def read_manifest(ref: Path) -> dict:
    """export.json of ``ref`` (UserError naming it when missing or not what export writes)."""
    path = Path(ref) / MANIFEST
    if not path.is_file():
        raise UserError(f"{path}: missing; not a shipped reference directory, or its manifest was deleted "
                        "(`wetshear export RUN DEST` writes one)")
    try:
        man = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise UserError(f"{path}: not valid JSON ({exc})") from None
    files = man.get("files") if isinstance(man, dict) else None
    if not (isinstance(files, list) and files and all(isinstance(f, dict) and {"name", "bytes", "sha256"} <= set(f)
                                                      for f in files)):
        raise UserError(f"{path}: field 'files' missing or not a list of {{name, bytes, sha256}}")
    return man


def verify(ref: Path) -> dict:
    """The manifest of ``ref`` once every file it lists has its recorded size and SHA-256 and no
    other data file is present; UserError naming the first file that differs."""
    ref = Path(ref)
    man = read_manifest(ref)
    listed = set()
    for entry in man["files"]:
        name = str(entry["name"])
        p = ref / name
        if Path(name).is_absolute() or ".." in Path(name).parts:
            raise UserError(f"{ref / MANIFEST}: file name {name!r} points outside the directory")
        listed.add(name)
        if p.is_symlink() or not p.is_file():
            raise UserError(f"{p}: missing or not a regular file (listed in {MANIFEST}); the shipped data are incomplete")
        if p.stat().st_size != int(entry["bytes"]) or sha256_file(p) != entry["sha256"]:
            raise UserError(f"{p}: SHA-256 differs from {MANIFEST}; the shipped data were changed or damaged")
    for p in sorted(ref.rglob("*")):
        rel = str(p.relative_to(ref))
        if p.is_file() and rel not in listed and rel not in UNLISTED and not p.name.startswith("."):
            raise UserError(f"{p}: not listed in {MANIFEST}; a file that was not shipped")
    return man


def add_files(ref: Path, names: list[str], *, scene: str | None = None) -> dict:
    """Record (or re-record) ``names`` (paths relative to ``ref``) in its manifest, atomically; a
    directory without one gets a new manifest of scene ``scene`` (a shipped trade, not a run)."""
    ref = Path(ref)
    if scene is not None and not (ref / MANIFEST).exists():
        p = ref / names[0]
        man = {"scene": scene, "files": [{"name": names[0], "bytes": p.stat().st_size, "sha256": sha256_file(p)}]}
        with atomic_path(ref / MANIFEST) as tmp:
            tmp.write_text(dumps(man, indent=2) + "\n")
    man = read_manifest(ref)
    entries = {f["name"]: f for f in man["files"]}
    for name in names:
        p = ref / name
        if not p.is_file():
            raise UserError(f"{p}: missing; cannot record it in {MANIFEST}")
        entries[name] = {"name": name, "bytes": p.stat().st_size, "sha256": sha256_file(p)}
    man["files"] = [entries[k] for k in sorted(entries)]
    man["total_bytes"] = sum(f["bytes"] for f in man["files"])
    with atomic_path(ref / MANIFEST) as tmp:
        tmp.write_text(dumps(man, indent=2) + "\n")
    return man
