# SPDX-License-Identifier: GPL-2.0-or-later
"""The version of this checkout's code: the git commit and whether the tracked files had local
changes (recorded by the DEM runner in complete.json, read by the reference export)."""
from __future__ import annotations

import subprocess

from workflow import layout


def git(*args) -> str | None:
    """Output of ``git -C ROOT ARGS`` (stripped), or None when git is missing or fails."""
    try:
        out = subprocess.run(["git", "-C", str(layout.ROOT), *args], capture_output=True, text=True, timeout=20)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def code_record() -> dict:
    """{"commit": HEAD or None, "tree_clean": True/False/None (None: not a git checkout)}."""
    head = git("rev-parse", "HEAD")
    dirty = git("status", "--porcelain", "--untracked-files=no") if head else None
    return {"commit": head, "tree_clean": (dirty == "") if dirty is not None else None}
