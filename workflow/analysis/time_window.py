# SPDX-License-Identifier: GPL-2.0-or-later
"""Restrict a DEM run to a window of shear time, to test whether C_liq is constant in time
(docs/workflow.md, "Is C_liq constant?").

``restrict(dem, t0, t1)``: the snapshots with t0 <= t <= t1 (seconds since the start of
shearing), re-based so that the window's first snapshot (the last one at or before t0) is the
initial state at t = 0.  The continuum then starts from the DEM's own (partly drained) field at
t0, so the fitted C_liq is the liquid mobility of that window alone.  Q0 (the normalisation) is
the run's, not the window's.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from workflow.errors import UserError


def parse_range(text: str) -> tuple[float, float]:
    """'40,100' -> (40.0, 100.0) (seconds since shear start); bad text: UserError."""
    try:
        t0, t1 = (float(v) for v in text.split(","))
    except ValueError:
        raise UserError(f"--t-range {text!r}: give T0,T1 in seconds since shear start, e.g. 40,100") from None
    if not (np.isfinite(t0) and np.isfinite(t1) and 0 <= t0 < t1):
        raise UserError(f"--t-range {text!r}: need 0 <= T0 < T1 (seconds since shear start)")
    return t0, t1


def restrict(dem, t0: float, t1: float):
    """DemData of ``dem`` limited to shear times [t0, t1] s, re-based at the window's start
    (the last snapshot at or before t0); UserError when fewer than 2 snapshots remain after it."""
    ts = dem.scales.time_to_si(dem.t)               # s since shear start; ts[0] = 0
    eps = 1e-6 * max(float(ts[-1]), 1.0)
    i0 = int(np.nonzero(ts <= t0 + eps)[0][-1])
    keep = np.nonzero((np.arange(ts.size) >= i0) & (ts <= t1 + eps))[0]
    if keep.size < 3:
        raise UserError(f"--t-range {t0:g},{t1:g}: only {keep.size - 1} snapshot(s) after the window start "
                        f"(snapshots at {np.round(ts, 2).tolist()} s since shear start); need >= 2")
    raw = dict(dem.raw)
    raw["t_shear_s"] = float(raw.get("t_shear_s", 0.0)) + float(ts[i0])   # window subtimes re-based too
    raw["t_range_s"] = [float(t0), float(t1)]
    raw["t_window_start_s"] = float(ts[i0])
    return replace(dem, t=dem.t[keep] - dem.t[i0], Q=dem.Q[keep], t_si=dem.t_si[keep], raw=raw,
                   phi=None if dem.phi is None else dem.phi[keep])
