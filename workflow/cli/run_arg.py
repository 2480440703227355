# SPDX-License-Identifier: GPL-2.0-or-later
"""Resolve the RUN argument of the workflow commands: a run directory or a scene name."""
from __future__ import annotations

import re
from pathlib import Path

from workflow import layout
from workflow.errors import UserError

_NAME = re.compile(r"^[A-Za-z0-9_.-]+$")


def resolve_run(arg: str, *, need=layout.dem_complete, what: str = "a complete DEM run") -> Path:
    """RUN_DIR or SCENE -> run directory; checks that ``need(run)`` exists (one-line error otherwise)."""
    p = Path(arg)
    if p.is_dir():
        run = p
    elif "/" not in arg and _NAME.match(arg):
        run = layout.run_dir(arg)
        if not run.is_dir():
            scenes = sorted(s.stem for s in layout.scenes_dir().glob("*.toml"))
            known = f" (scenes: {', '.join(scenes)})" if scenes else ""
            raise UserError(f"{run}: no run of scene {arg!r}{known}; run `wetshear dem run {arg}` first")
    else:
        raise UserError(f"{arg}: not a run directory or a scene name")
    if need is not None and not need(run).exists():
        raise UserError(f"{need(run)}: missing ({what}); run the earlier pipeline stage first")
    return run
