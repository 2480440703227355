# SPDX-License-Identifier: GPL-2.0-or-later
"""closure.json: the fitted closure, verified before every use.

The file holds everything a prediction needs to rebuild each Gaussian process exactly (the
training rows and the kernel's fitted log hyperparameters: no optimiser runs at prediction) and,
under "sha256", the SHA-256 of its own canonical JSON without that key: a file whose content does
not match it (edited by hand, truncated, damaged) is refused with one line.  A file that matches
its digest is still checked field by field before use (``check``: the box, each target's training
rows and hyperparameters), so that one written by another program, or forged and sealed again,
is one line too, not a traceback of the Gaussian process (docs/workflow.md, "Bad input")."""
from __future__ import annotations

import hashlib
import json
import math
import os
import stat
from pathlib import Path

from workflow.errors import UserError

SCHEMA = "wetshear-closure/1"
#: the largest closure.json read (the shipped one is below 1 MB)
MAX_BYTES = 256 << 20
#: how each target is regressed (workflow.closure.data.TARGETS)
KINDS = ("log", "linear")


def _canonical(doc: dict) -> bytes:
    body = {k: v for k, v in doc.items() if k != "sha256"}
    return json.dumps(body, sort_keys=True, separators=(",", ":"), allow_nan=False).encode()


def seal(doc: dict) -> dict:
    """``doc`` with its digest; NaN and infinities become null first (workflow.atomic.json_safe, as
    the file is written), so that the digest is the written file's (a design of one seed a point
    has no seed sigma: NaN, written null)."""
    from workflow.atomic import json_safe

    doc = json_safe({k: v for k, v in doc.items() if k != "sha256"})
    return {**doc, "sha256": hashlib.sha256(_canonical(doc)).hexdigest()}


def read_regular(path: Path, what: str, limit: int = MAX_BYTES) -> str:
    """The text of ``path`` if it is a regular file of at most ``limit`` bytes (a pipe or a
    device is refused before any of it is read: O_NONBLOCK, so that opening a pipe does not
    wait); UserError naming it otherwise, FileNotFoundError when it is missing."""
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise
    except IsADirectoryError:
        raise UserError(f"{path}: is a directory, not {what}") from None
    except (OSError, ValueError) as exc:
        raise UserError(f"{path}: cannot be read ({getattr(exc, 'strerror', None) or exc})") from None
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            raise UserError(f"{path}: is a directory, not {what}")
        if not stat.S_ISREG(st.st_mode):
            raise UserError(f"{path}: not a regular file (a pipe, a socket or a device), not {what}")
        if st.st_size > limit:
            raise UserError(f"{path}: {st.st_size} bytes, larger than any {what} ({limit} bytes at most)")
        with os.fdopen(os.dup(fd), "rb") as f:
            data = f.read(limit + 1)
    except OSError as exc:
        raise UserError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    finally:
        os.close(fd)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise UserError(f"{path}: not UTF-8 text, not {what}") from None


def read(path: Path) -> dict:
    """The verified closure.json at ``path`` (UserError naming the file otherwise)."""
    path = Path(path)
    try:
        doc = json.loads(read_regular(path, "a closure.json"))
    except FileNotFoundError:
        raise UserError(f"{path}: no closure (fit one with `wetshear closure fit`)") from None
    except ValueError as exc:
        raise UserError(f"{path}: not a readable closure.json ({exc.__class__.__name__})") from None
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA:
        raise UserError(f"{path}: not a {SCHEMA} file")
    try:
        ok = hashlib.sha256(_canonical(doc)).hexdigest() == doc.get("sha256")
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise UserError(f"{path}: its content does not match its sha256 (edited or damaged); refit it with "
                        "`wetshear closure fit`")
    check(doc, path)
    return doc


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def check(doc: dict, path) -> None:
    """UserError naming the first field of ``doc`` that a prediction cannot use: the base scene, the
    box (finite lo < hi per key, lo > 0 on a log key, no key twice) and every fitted target (its
    kind, training rows X of the box's dimension in [0, 1], finite y, one y per row, the kernel's
    dim + 2 log hyperparameters, a seed sigma that is a number or null)."""
    def bad(what):
        raise UserError(f"{path}: {what}; not a closure `wetshear closure fit` writes (refit it)")

    import re

    base = doc.get("base")
    if not isinstance(base, str) or not re.fullmatch(r"[A-Za-z0-9_-][A-Za-z0-9_.-]*", base):
        bad(f"'base' = {base!r} is not a scene name (the design's base scene)")
    box = doc.get("box")
    if not isinstance(box, list) or not box:
        bad("'box' is not a non-empty list of ranges")
    keys = []
    for i, r in enumerate(box):
        if not isinstance(r, dict) or not isinstance(r.get("parameter"), str) or not r["parameter"]:
            bad(f"box[{i}] names no parameter")
        p, lo, hi, lg = r["parameter"], r.get("lo"), r.get("hi"), r.get("log")
        if not (_number(lo) and _number(hi) and lo < hi):
            bad(f"the box range of {p} ({lo!r} .. {hi!r}) is not finite with lo < hi")
        if not isinstance(lg, bool) or (lg and lo <= 0):
            bad(f"the box range of {p}: 'log' = {lg!r}" + (" with lo <= 0" if lg is True else " is not true or false"))
        keys.append(p)
    if len(set(keys)) != len(keys):
        bad(f"a key of the box is given twice ({', '.join(keys)})")
    from workflow.closure.predict import MATERIAL
    from workflow.dem.scene import scene_path
    from workflow.sweep.points import resolve_key

    canon = set()
    for k in keys:
        try:
            sec, key, _ = resolve_key(k)
        except UserError:
            bad(f"the box key {k!r} is not a scene key")
        if sec not in MATERIAL or f"{sec}.{key}" in canon:
            bad(f"the box key {k!r} is " + ("not a material key" if sec not in MATERIAL else "another spelling of a key"))
        canon.add(f"{sec}.{key}")
    try:
        scene_path(base)
    except UserError:
        bad(f"its base scene {base!r} is not a shipped scene (dem_inputs/scenes/{base}.toml)")
    dim = len(box)
    targets = doc.get("targets")
    if not isinstance(targets, dict) or not targets:
        bad("'targets' is not a non-empty object")
    for name, t in targets.items():
        if not isinstance(t, dict):
            bad(f"target {name} is not an object")
        if "theta" not in t:                    # a target the fit could not learn (its "error" says why)
            continue
        if t.get("kind") not in KINDS:
            bad(f"target {name}: kind {t.get('kind')!r} is not one of {', '.join(KINDS)}")
        X, y, theta = t.get("X"), t.get("y"), t.get("theta")
        if not (isinstance(X, list) and X and all(isinstance(row, list) and len(row) == dim
                                                  and all(_number(v) and -1e-9 <= v <= 1 + 1e-9 for v in row) for row in X)):
            bad(f"target {name}: 'X' is not a non-empty list of {dim} unit coordinates a row")
        if not (isinstance(y, list) and len(y) == len(X) and all(_number(v) for v in y)):
            bad(f"target {name}: 'y' is not {len(X)} finite numbers (one per row of X)")
        if not (isinstance(theta, list) and len(theta) == dim + 2 and all(_number(v) for v in theta)):
            bad(f"target {name}: 'theta' is not the kernel's {dim + 2} finite log hyperparameters")
        sigma = t.get("seed_sigma")
        if sigma is not None and not (_number(sigma) and sigma >= 0):
            bad(f"target {name}: 'seed_sigma' = {sigma!r} is not a number >= 0 or null")
