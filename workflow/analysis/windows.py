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


@dataclass(frozen=True)
class WindowGroups:
    """Which of run.json's shear dumps each CG window of ``dem`` averaged."""

    groups: list          # dump indices of every CG window of fields.h5 (coarse_grain.smoothing.window_groups)
    keep: list            # the fields.h5 window of each of dem's windows (dem.t_si)
    window: int           # snapshots per CG window (fields.h5 attribute "window")


def window_groups(dem, n_dumps: int, steps=None) -> WindowGroups:
    """The dump groups of ``dem``'s CG windows: run.json's ``n_dumps`` shear dumps partitioned as
    coarse_grain.pipeline averaged them (coarse_grain.smoothing.window_groups, windows of the
    fields' "window" snapshots, the last one possibly shorter), checked against fields.h5: one
    group per CG window, each of the size scalars/n_snapshots records, and (given run.json's dump
    ``steps``) centred on the window's "step".  The one builder of the groups (run_windows and the
    estimators' window subtimes, estimators.model.window_subtimes); a mismatch is a UserError
    naming the file (coarse-grain the run again), never a silent fallback."""
    import h5py

    from coarse_grain.smoothing import window_groups as partition

    path = dem.paths["cg"]
    with h5py.File(path, "r") as f:
        n = int(f.attrs.get("window", 1))
        centre = f["step"][()] if "step" in f else None
        nsnap = f["scalars/n_snapshots"][()] if "scalars/n_snapshots" in f else None
    t_all = np.asarray(dem.raw["t_all_s"], float)
    groups = partition(int(n_dumps), n)
    again = "coarse-grain the run again (`wetshear cg RUN`)"
    if len(groups) != t_all.size:
        raise UserError(f"{path}: {t_all.size} CG windows, but run.json's {n_dumps} dumps in windows of {n} make "
                        f"{len(groups)}; {again}")
    if nsnap is not None and [g.size for g in groups] != [int(k) for k in nsnap]:
        raise UserError(f"{path}: scalars/n_snapshots {[int(k) for k in nsnap][:6]}... are not run.json's {n_dumps} "
                        f"dumps in windows of {n} ({[g.size for g in groups][:6]}...); {again}")
    if centre is not None and steps is not None:
        steps = np.asarray(steps, float)
        want = np.array([0.5 * (steps[g[0]] + steps[g[-1]]) for g in groups])
        if want.shape != np.shape(centre) or not np.allclose(want, centre, atol=0.5):
            bad = int(np.argmax(np.abs(want - centre) > 0.5)) if want.shape == np.shape(centre) else 0
            raise UserError(f"{path}: CG window {bad} is centred on step {float(np.ravel(centre)[bad]):.0f}, but "
                            f"run.json's dumps {groups[bad][0]}..{groups[bad][-1]} are centred on {want[bad]:.0f}; "
                            f"{again}")
    keep = [nearest(t_all, t) for t in dem.t_si]
    return WindowGroups(groups=groups, keep=keep, window=n)


def run_windows(run: Path, dem) -> Windows:
    """The CG windows of ``dem`` (workflow.analysis.inputs.DemData of ``run``) in shear time: each
    window's snapshots are the groups of run.json's dumps that coarse_grain.pipeline averaged
    (window_groups; the last window may be shorter)."""
    rj = RunRecord.from_json(layout.run_json(run))
    times = rj.dump_times_since_shear_start
    if not (times is not None and len(times) >= 2):
        raise UserError(f"{layout.run_json(run)}: field 'dump_times_since_shear_start' missing or shorter than 2")
    times = np.asarray(times, float)
    steps = rj.dump_steps
    if steps is not None and len(steps) != times.size:
        raise UserError(f"{layout.run_json(run)}: {len(steps)} dump_steps but {times.size} "
                        "dump_times_since_shear_start; not a run record the DEM runner writes")
    wg = window_groups(dem, times.size, steps)
    centre = np.asarray(dem.t_si, float) - float(dem.raw["t_shear_s"])
    end = np.array([times[wg.groups[k][-1]] for k in wg.keep])
    return Windows(centre_s=centre, end_s=end, dump_interval_s=float(times[1] - times[0]), snapshots=wg.window)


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
