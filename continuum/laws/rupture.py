# SPDX-License-Identifier: GPL-2.0-or-later
"""A mobility that follows the measured rupture rate (docs/model.md §7, "rupture"):
dQ/dt = C nu(t)/nu(0) lap(gdot Q).

Liquid moves only when bridges rupture (docs/model.md §3.3), so the mobility is taken
proportional to the band centre's measured rupture rate per unit strain nu(t) (`wetshear
grounds`, workflow/analysis/grounds.py: per quarter of the shear), normalised by its first
value: a band that compacts and stops rupturing stops moving its liquid.  No parameter besides
C; nu(t) is data (``nu_of_t``: times, non-dimensional, and nu/nu(0), held constant before the
first and after the last).  Its clock is C int_0^t nu/nu(0) dt'; one unit solution serves every C.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from continuum.laws.base import c_param
from continuum.laws.paper import PaperLaw


@dataclass(frozen=True)
class RuptureParams:
    C_liq: float = c_param("transport coefficient at the first rupture rate")


def clock_of(t, t_data, h_data) -> np.ndarray:
    """int_0^t h dt' for h linear between (t_data, h_data), constant outside (trapezoids)."""
    t = np.atleast_1d(np.asarray(t, float))
    td, hd = np.asarray(t_data, float), np.asarray(h_data, float)
    grid = np.unique(np.concatenate([[0.0], td[(td > 0) & (td < t.max())], t]))
    h = np.interp(grid, td, hd)
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (h[1:] + h[:-1]) * np.diff(grid))])
    return np.interp(t, grid, cum)


class RuptureLaw(PaperLaw):
    name = "rupture"
    summary = "C nu(t)/nu(0) lap(gdot Q): the mobility follows the measured rupture rate"
    section = "docs/model.md §7, rupture"
    Params = RuptureParams
    time_dependent = True
    needs = ("nu_of_t",)
    data_over_run = True          # nu(t) of the whole run: a diagnostic of the run, not a forecast

    def clock(self, p, t, data=None):
        d = self.data_check(data)["nu_of_t"]
        h = np.asarray(d["nu_rel"], float)
        if h.size < 1 or not np.all(np.isfinite(h)) or np.any(h <= 0):
            raise ValueError("law rupture: nu_of_t must hold positive finite rates")
        out = p.C_liq * clock_of(t, d["t"], h)
        return out if np.ndim(t) else float(out[0])
