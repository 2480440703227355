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
- a forecast continued past the DEM (`forecast --until`): 1.4 x 8 bytes per continuum cell and
  output time (tiny, 120 x 48 cells: +315 MB for 5,000 more times)    -> FORECAST_BYTES_PER_CELL_TIME;
- the bootstrap of the C_liq fits (`--bootstrap N`): 1.27 kB per sample on tiny (7 windows, the
  161-point fine grid of estimators/fitting.py: one (N, points) objective, the (N, windows)
  weights and index arrays)                                                -> bootstrap_bytes.
"""
from __future__ import annotations

import os
from pathlib import Path

from workflow.errors import UserError

FULL_BYTES_PER_CELL = 2.0e3
SIMPLIFIED_BYTES_PER_CELL = 1.5e3
CG_BYTES_PER_CELL = 400.0
FORECAST_BYTES_PER_CELL_TIME = 2 * 8.0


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


def require(needed: float, what: str, fix: str = "use a coarser grid") -> None:
    """UserError if ``needed`` bytes exceed the available memory (``what`` names the option,
    ``fix`` says what to change)."""
    avail = available_memory()
    if avail is not None and not needed <= avail:
        raise UserError(f"{what} needs ~{gb(needed)} of memory, more than the {gb(avail)} available; {fix}")


def bootstrap_bytes(n_boot: float, n_windows: int) -> float:
    """Peak bytes of a bootstrap of ``n_boot`` samples over ``n_windows`` CG windows: per sample the
    objective on the larger of the fine grid and the scan (workflow/analysis/estimators/fitting.py,
    which an unsmoothed fit resamples), the weights, indices and their temporaries (4 per window),
    with a quarter for the profile fit's per-value arrays (measured: see the module docstring)."""
    from workflow.analysis.estimators.fitting import BOOTSTRAP_POINTS, SCAN_POINTS

    return float(n_boot) * 8.0 * (max(BOOTSTRAP_POINTS, SCAN_POINTS) + 4 * max(int(n_windows), 1) + 16) * 1.25


def require_bootstrap(n_boot: int, n_windows: int, option: str = "--bootstrap") -> None:
    """UserError before a bootstrap of ``n_boot`` samples that cannot fit in memory."""
    require(bootstrap_bytes(n_boot, n_windows), f"{option} {n_boot} ({n_windows} CG windows)",
            f"give fewer samples (the error of a bootstrap error falls as 1/sqrt(2 N): 200 give 5 %)")


def require_output_times(n_times: float, nx: int, nz: int, what: str, fix: str) -> None:
    """UserError before a continuum solution stored at ``n_times`` output times on nx x nz cells
    (FORECAST_BYTES_PER_CELL_TIME per cell and time, plus the solver: FULL_BYTES_PER_CELL) that
    cannot fit in memory; an infinite or NaN count is refused the same way."""
    cells = float(nx) * float(nz)
    need = cells * (FULL_BYTES_PER_CELL + FORECAST_BYTES_PER_CELL_TIME * float(n_times))
    require(need if need == need else float("inf"), what, fix)
