# SPDX-License-Identifier: GPL-2.0-or-later
"""An ageing band (docs/model.md §7, "aging"): dQ/dt = C(t) lap(gdot Q), C(t) = C / (1 + t / t_age).

The liquid moves when bridges rupture, and the DEM's rupture rate per unit strain falls as the
shear band ages (its contacts settle into longer-lived configurations, the band may compact):
the mobility then falls with the accumulated strain of the band, here the run's own time t
(non-dimensional: strain at the reference shear rate gdot_c^s, docs/model.md §2).  Its clock is
C t_age ln(1 + t / t_age), so Q(t) = Q_1(C t_age ln(1 + t/t_age)) with Q_1 the paper's law at
C = 1: one unit solution serves every (C, t_age).  t_age -> infinity is the paper's law.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from continuum.laws.base import c_param, param
from continuum.laws.paper import PaperLaw


@dataclass(frozen=True)
class AgingParams:
    C_liq: float = c_param("transport coefficient of the fresh band (t = 0)")
    t_age: float = param(1e6, unit="1/gdot_c^s (strain at the reference shear rate)", lo=1e-3, hi=1e6,
                         doc="strain over which the mobility halves",
                         scan=(0.01, 0.02, 0.05, 0.1, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0, 128.0, 512.0, 4096.0))


class AgingLaw(PaperLaw):
    name = "aging"
    summary = "C / (1 + t/t_age) lap(gdot Q): the mobility falls as the band ages"
    section = "docs/model.md §7, aging"
    Params = AgingParams
    time_dependent = True

    def clock(self, p, t, data=None):
        t = np.asarray(t, float)
        return p.C_liq * p.t_age * np.log1p(t / p.t_age)

    def cfl(self, p, gdot_max, dt, h):
        return super().cfl(p, gdot_max, dt, h)     # of the C = 1 operator on the clock (the solvers' step)
