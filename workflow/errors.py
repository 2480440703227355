# SPDX-License-Identifier: GPL-2.0-or-later
"""The one exception type the CLI turns into a one-line message and exit code 2."""
from __future__ import annotations

import contextlib


class UserError(Exception):
    """Bad input from the user: a scene file, a dump, an HDF5 file or a CLI argument.

    The message must name the file, field or value at fault.
    """


@contextlib.contextmanager
def user_errors(*types: type[BaseException]):
    """Re-raise ``types`` raised inside the block as UserError with the same message.

    For the CLI's calls into continuum/ and coarse_grain/, which cannot know UserError: wrap
    only the calls whose listed errors are deliberate bad-input messages (a dump's format, a
    missing file), so that any other exception, a bug, still reaches the user with its traceback.
    """
    try:
        yield
    except types as exc:
        raise UserError(str(exc)) from None
