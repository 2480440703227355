# SPDX-License-Identifier: GPL-2.0-or-later
"""Gravity flux (docs/model.md §7, "gravity"): dQ/dt = C lap(gdot Q) + d(u_g Q)/dz, u_g = kappa C.

The paper's outlook names a gravity term: the liquid drifts down at a speed u_g, taken
proportional to the shear's own mobility C (liquid moves only where bridges rupture) so that
the law scales with C.  First-order upwind in z, no flux through the plate and the surface.
In the simplified model (one height) there is no z flux and the law is the paper's.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from continuum import grid as fv
from continuum.laws.base import TransportLaw, c_param, param
from continuum.operators import depth_operator, gravity_operator


@dataclass(frozen=True)
class GravityParams:
    C_liq: float = c_param("liquid transport coefficient C*")
    kappa: float = param(0.0, unit="1/d_p (u_g / C)", lo=0.0, hi=10.0,
                         doc="downward drift speed per unit C",
                         scan=(0.0, 0.001, 0.005, 0.025, 0.125, 0.625, 3.125))


class GravityLaw(TransportLaw):
    name = "gravity"
    summary = "C lap(gdot Q) + kappa C dQ/dz: a downward drift of the liquid"
    section = "docs/model.md §7, gravity"
    Params = GravityParams

    def matrix_2d(self, p, gdot, dz, dx, data=None):
        nz, nx = gdot.shape
        M = depth_operator(gdot, np.ones(nz), dz, dx) + gravity_operator(nz, nx, dz, p.kappa)
        return M if p.C_liq == 1.0 else (p.C_liq * M).tocsr()

    def matrix_1d(self, p, gdot, dx, data=None):
        return fv.operator_1d(gdot, p.C_liq, dx)
