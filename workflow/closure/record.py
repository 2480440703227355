# SPDX-License-Identifier: GPL-2.0-or-later
"""closure.json: the fitted closure, verified before every use.

The file holds everything a prediction needs to rebuild each Gaussian process exactly (the
training rows and the kernel's fitted log hyperparameters: no optimiser runs at prediction) and,
under "sha256", the SHA-256 of its own canonical JSON without that key: a file whose content does
not match it (edited by hand, truncated, damaged) is refused with one line."""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

from workflow.errors import UserError

SCHEMA = "wetshear-closure/1"


def _canonical(doc: dict) -> bytes:
    body = {k: v for k, v in doc.items() if k != "sha256"}
    return json.dumps(body, sort_keys=True, separators=(",", ":"), allow_nan=False).encode()


def seal(doc: dict) -> dict:
    return {**doc, "sha256": hashlib.sha256(_canonical(doc)).hexdigest()}


def read(path: Path) -> dict:
    """The verified closure.json at ``path`` (UserError naming the file otherwise)."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise UserError(f"{path}: no closure (fit one with `wetshear closure fit`)") from None
    except (OSError, ValueError) as exc:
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
    return doc
