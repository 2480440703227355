# SPDX-License-Identifier: GPL-2.0-or-later
"""Additivity of the drift + diffusion split (docs/model.md §2 'Drift + diffusion').

From one state Q(x) of the simplified model, advance Delta t with (a) the simplified model
(fast FV scheme), (b) the analytical drift and (c) the analytical diffusion, and compare
v_c = Delta x_c / Delta t and Delta phi: v_c(a) ~ v_c(b) + v_c(c) (exact as Delta t -> 0).
eta = (phi_split(t + Dt) - phi(t)) / phi(t): > 0 for drift (it dries the band), can be < 0
for diffusion.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from continuum import analytic as an
from continuum import profiles as pr
from continuum.features import accumulated_liquid, eta, peak_location
from continuum.solvers import solve_simplified


@dataclass
class SplitComparison:
    dt: float
    v_c: dict       # {"simplified", "drift", "diffusion", "sum"}
    dphi: dict      # same keys
    eta: dict       # {"drift", "diffusion"}


def additivity(x, Q_state, *, W, dt, C_liq=pr.C_LIQ, V=pr.V_PAPER, Q0=pr.Q0_PAPER,
               convention="paper", rtol=1e-8) -> SplitComparison:
    """Advance Q_state (cell centres x, uniform, starting at dx/2) by dt three ways and compare."""
    x = np.asarray(x, dtype=float)
    q = np.asarray(Q_state, dtype=float)
    dx = float(x[1] - x[0])
    kw = dict(W=W, C_liq=C_liq, V=V, convention=convention)
    simp = solve_simplified(times=[dt], nx=x.size, Lx=x.size * dx, Q_init=q, Q0=Q0, rtol=rtol, **kw).Q[-1]
    drift = an.drift_solution(x, dt, Q0=Q0, Q_init=lambda x0: np.interp(x0, x, q), **kw)
    diff = an.diffusion_solution(x, dt, Q0=Q0, Q_init=q, **kw)
    xc0, ph0 = peak_location(x, q, Q0), accumulated_liquid(x, q, Q0)
    v, d = {}, {}
    for name, Q in (("simplified", simp), ("drift", drift), ("diffusion", diff)):
        v[name] = float((peak_location(x, Q, Q0) - xc0) / dt)
        d[name] = float(accumulated_liquid(x, Q, Q0) - ph0)
    v["sum"] = v["drift"] + v["diffusion"]
    d["sum"] = d["drift"] + d["diffusion"]
    e = {"drift": float(eta(accumulated_liquid(x, drift, Q0), ph0)),
         "diffusion": float(eta(accumulated_liquid(x, diff, Q0), ph0))}
    return SplitComparison(dt=dt, v_c=v, dphi=d, eta=e)
