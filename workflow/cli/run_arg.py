# SPDX-License-Identifier: GPL-2.0-or-later
"""Resolve the RUN argument of the workflow commands: a run directory or a scene name.

An argument that names an existing folder is that folder, whatever characters its name holds
(`wetshear report 'DIR/<a name with spaces>'`); one with a '/' that names none is a missing
folder; anything else is a scene name, looked up under the runs root (workflow.layout.run_dir,
which checks the name).  A name too long for the file system, a symbolic-link loop or a NUL is
one line (UserError), never a traceback (docs/workflow.md, "Bad input")."""
from __future__ import annotations

import errno
import re
from pathlib import Path

from workflow import layout
from workflow.errors import UserError

_NAME = re.compile(r"^[A-Za-z0-9_.-]+$")


def _probe(p: Path, test) -> bool:
    """``test(p)`` (Path.is_dir, Path.exists, ...) with the errors a hostile path raises as UserError."""
    try:
        return test(p)
    except (OSError, ValueError) as exc:
        why = ("longer than the file system allows" if getattr(exc, "errno", None) == errno.ENAMETOOLONG
               else getattr(exc, "strerror", None) or str(exc))
        raise UserError(f"{layout.short(p)}: not a usable path ({why})") from None


def _is_loop(p: Path) -> bool:
    try:
        p.resolve()
    except RuntimeError:           # Python 3.11: "Symlink loop from ..."
        return True
    except (OSError, ValueError):
        return False
    return False


def resolve_run(arg: str, *, need=layout.dem_complete, what: str = "a complete DEM run") -> Path:
    """RUN_DIR or SCENE -> run directory; checks that ``need(run)`` exists (one-line error otherwise)."""
    arg = str(arg)
    p = Path(arg)
    if _probe(p, Path.is_dir):
        run = p
    elif _is_loop(p):
        raise UserError(f"{layout.short(arg)}: a loop of symbolic links, not a run directory")
    elif "/" in arg:
        raise UserError(f"{layout.short(arg)}: not a run directory or a scene name (no such folder)")
    elif _NAME.match(arg):
        run = layout.run_dir(arg)
        if not _probe(run, Path.is_dir):
            scenes = sorted(s.stem for s in layout.scenes_dir().glob("*.toml"))
            known = f" (scenes: {', '.join(scenes)})" if scenes else ""
            raise UserError(f"{run}: no run of scene {arg!r}{known}; run `wetshear dem run {arg}` first")
    else:
        raise UserError(f"{layout.short(arg)}: not a run directory or a scene name (no such folder; a scene name "
                        "is letters, digits, '_', '.', '-')")
    if need is not None and not _probe(need(run), Path.exists):
        raise UserError(f"{layout.short(need(run), 200)}: missing ({what}); run the earlier pipeline stage first")
    return run
