# SPDX-License-Identifier: GPL-2.0-or-later
"""The CG windows of a run in shear time, and the ones of its first T seconds.

Each CG window averages a group of run.json's dumps (coarse_grain.smoothing.window_groups; the
last one may be shorter).  A calibration "on the first T s" takes the windows whose *last*
snapshot lies at or before T s of shear: T is then the DEM a user must have run
(workflow.analysis.forecast, `wetshear calibrate --calibrate-until T`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from continuum.grid import nearest
from workflow import layout
from workflow.records import RunRecord
from workflow.errors import UserError

#: CG windows after the initial one that a calibration needs
MIN_WINDOWS = 2


@dataclass(frozen=True)
class Windows:
    """Shear time (s) of every CG window of a run: its centre and its last snapshot."""

    centre_s: np.ndarray
    end_s: np.ndarray
    dump_interval_s: float
    snapshots: int


def run_windows(run: Path, dem) -> Windows:
    """The CG windows of ``dem`` (workflow.analysis.inputs.DemData of ``run``) in shear time: each
    window's snapshots are the groups of run.json's dumps that coarse_grain.pipeline averaged
    (coarse_grain.smoothing.window_groups; the last window may be shorter)."""
    import h5py

    from coarse_grain.smoothing import window_groups

    times = RunRecord.from_json(layout.run_json(run)).dump_times_since_shear_start
    if not (times is not None and len(times) >= 2):
        raise UserError(f"{layout.run_json(run)}: field 'dump_times_since_shear_start' missing or shorter than 2")
    times = np.asarray(times, float)
    with h5py.File(layout.cg_file(run), "r") as f:
        n = int(f.attrs.get("window", 1))
    t_all = np.asarray(dem.raw["t_all_s"], float)
    t_shear = float(dem.raw["t_shear_s"])
    groups = window_groups(times.size, n)
    if len(groups) != t_all.size:
        raise UserError(f"{layout.cg_file(run)}: {t_all.size} CG windows, but run.json's {times.size} dumps in "
                        f"windows of {n} make {len(groups)}; coarse-grain the run again (`wetshear cg RUN`)")
    keep = [nearest(t_all, t) for t in dem.t_si]
    centre = np.asarray(dem.t_si, float) - t_shear
    end = np.array([times[groups[k][-1]] for k in keep])
    return Windows(centre_s=centre, end_s=end, dump_interval_s=float(times[1] - times[0]), snapshots=n)


def windows_until(win: Windows, T_s: float, what: str) -> int:
    """Index of the last CG window whose last snapshot is at or before T s of shear; UserError
    when fewer than MIN_WINDOWS windows follow the initial one."""
    if not (math.isfinite(T_s) and T_s > 0):
        raise UserError(f"--calibrate-until {T_s:g}: must be > 0 (seconds of shear)")
    last_end = float(win.end_s[-1])
    tol = 0.05 * win.dump_interval_s          # dump times sit a round-off of dt below their nominal value
    if T_s > last_end + tol:
        raise UserError(f"--calibrate-until {T_s:g}: beyond the run {what} (its last CG window ends at "
                        f"{last_end:.4g} s of shear)")
    inside = np.nonzero(win.end_s <= T_s + tol)[0]
    k = int(inside[-1]) if inside.size else -1
    if k < MIN_WINDOWS:
        ends = ", ".join(f"{e:.3g}" for e in win.end_s[1:MIN_WINDOWS + 2])
        raise UserError(f"--calibrate-until {T_s:g}: {max(k, 0)} CG window(s) of {what} end by then (after the "
                        f"initial one); a calibration needs >= {MIN_WINDOWS} (windows end at {ends}, ... s of shear)")
    return k


def until(run: Path, dem, T_s: float, what: str) -> tuple[Windows, int, float]:
    """(windows, index of the last window of the first T s, its time in s since the first window:
    the T1 of workflow.analysis.time_window.restrict) for ``dem`` of ``run``."""
    win = run_windows(run, dem)
    k = windows_until(win, T_s, what)
    return win, k, float(dem.scales.time_to_si(dem.t[k]))      # dem.t: s since the initial state
