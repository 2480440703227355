# SPDX-License-Identifier: GPL-2.0-or-later
"""Report files: written atomically (workflow.atomic) and readable by everyone."""
from __future__ import annotations

import contextlib
import os

from workflow.atomic import atomic_path


@contextlib.contextmanager
def report_file(path: str | os.PathLike):
    """Yield a temporary path next to ``path``; on success make it 0644 and rename it onto ``path``.

    mkstemp makes 0600 files; a report is meant to be read (served, copied, opened by others).
    """
    with atomic_path(path) as tmp:
        yield tmp
        tmp.chmod(0o644)
