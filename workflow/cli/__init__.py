# SPDX-License-Identifier: GPL-2.0-or-later
"""The `wetshear` command line: dispatch (main.py) and one module per command."""
from workflow.cli.main import main

__all__ = ["main"]
