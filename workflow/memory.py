# SPDX-License-Identifier: GPL-2.0-or-later
"""The memory a command may use, and the refusal of an allocation that cannot fit.

Grids are sized by the user (``cg --grid``, ``continuum --nx --nz``, ``calibrate --nx --nz``,
``analytic --nx``, the DEM cell): their memory is estimated from measured bytes per cell
before anything is allocated, and a command whose estimate exceeds the available memory stops
with one line (UserError) instead of a MemoryError traceback or the machine swapping.

Measured peak resident memory (ru_maxrss minus the imports; this machine, numpy/scipy of
requirements.txt):
- full continuum model (3.1), 2 output times: 1.1 kB/cell at 200 x 50, 1.2 kB at 400 x 100,
  1.3 kB at 800 x 200 (the sparse LU fill grows slowly with the grid)  -> FULL_BYTES_PER_CELL;
- simplified model (5.1): 1.0 kB/cell at nx = 1e5, 0.7 kB at 1e6       -> SIMPLIFIED_BYTES_PER_CELL;
- coarse graining of the tiny scene's dumps (5 snapshots): 270 B/cell between 800 x 200 and
  1600 x 400                                                             -> CG_BYTES_PER_CELL.
Each output time adds the stored fields (8 bytes per cell and field).
"""
from __future__ import annotations

import os
from pathlib import Path

from workflow.errors import UserError

FULL_BYTES_PER_CELL = 2.0e3
SIMPLIFIED_BYTES_PER_CELL = 1.5e3
CG_BYTES_PER_CELL = 400.0


def available_memory() -> float | None:
    """Bytes of memory available to a new allocation (MemAvailable of /proc/meminfo, else the
    free physical pages); None if unknown."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def gb(b: float) -> str:
    return f"{b / 1e9:.3g} GB"


def require(needed: float, what: str) -> None:
    """UserError if ``needed`` bytes exceed the available memory (``what`` names the option)."""
    avail = available_memory()
    if avail is not None and not needed <= avail:
        raise UserError(f"{what} needs ~{gb(needed)} of memory, more than the {gb(avail)} available; "
                        "use a coarser grid")
