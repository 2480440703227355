# SPDX-License-Identifier: GPL-2.0-or-later
"""Atomic file output: write to a temporary name in the same folder, then rename.

The temporary name is ``.NAME.XXXXXXXX.tmp`` (unique per writer, ``temp_glob``); the renamed file
gets the mode a plain ``open(path, "w")`` would give (0666 minus the umask), not the 0600 of the
temporary file.  JSON goes through ``dumps``: NaN and infinities are written as null (never the
non-standard NaN / Infinity tokens), numpy values as plain numbers."""
from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from workflow.errors import UserError


def temp_glob(name: str) -> str:
    """Glob of the temporary files ``atomic_path`` makes for an output called ``name``."""
    return f".{name}.*.tmp"


def _file_mode() -> int:
    """0666 minus the process umask (the mode of a file created by open(path, "w"))."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike):
    """Yield a temporary path next to ``path``; rename onto ``path`` only on success."""
    path = Path(path)
    if path.is_dir():
        raise UserError(f"{path}: is a directory; give a file name")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:      # a read-only or full file system, a file where a folder should be
        raise UserError(f"{path}: cannot write ({exc.strerror or exc}); is its folder writable?") from None
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, _file_mode())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def remove_stale(files=(), folders=()) -> list[Path]:
    """Remove the temporary files a killed writer left: those of each output in ``files``
    (temp_glob of its name, in its folder) and every ``.*.tmp`` in ``folders``.  Only call it
    while holding the stage's lock (workflow.locks): another writer's temporaries are not stale."""
    gone = []
    for f in map(Path, files):
        gone += list(f.parent.glob(temp_glob(f.name))) if f.parent.is_dir() else []
    for d in map(Path, folders):
        gone += list(d.glob(".*.tmp")) if d.is_dir() else []
    for g in gone:
        with contextlib.suppress(FileNotFoundError):
            g.unlink()
    return gone


def dumps(data, **kw) -> str:
    """JSON text of ``data`` (json_safe: NaN/inf -> null); never NaN/Infinity tokens."""
    return json.dumps(json_safe(data), allow_nan=False, **kw)


def write_json(path: str | os.PathLike, data) -> None:
    """Write JSON atomically (``dumps``: NaN/inf -> null)."""
    with atomic_path(path) as tmp:
        tmp.write_text(dumps(data, indent=2, sort_keys=False) + "\n")


def json_safe(obj):
    """JSON-safe copy: numpy -> python, NaN/inf -> None, dict keys -> str."""
    if isinstance(obj, dict):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_safe(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        return float(obj) if math.isfinite(float(obj)) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def sha256_file(path: str | os.PathLike) -> str:
    """SHA-256 hex digest of a file, read in 1 MiB blocks (checkpoints, exported files)."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()
