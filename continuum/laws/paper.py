# SPDX-License-Identifier: GPL-2.0-or-later
"""The paper's law (docs/model.md eq. (3.1), (5.1)): dQ/dt = C_liq lap(gdot Q), no flux anywhere.

The flux -C grad(gdot Q) = -C gdot grad Q - C Q grad gdot is a diffusion with the shear rate
as diffusivity plus a drift down the shear-rate gradient, out of the band (docs/model.md §2,
drift + diffusion split).  The project's default law; its operators are those of
continuum.grid (operator_2d, operator_1d) and the paper scheme's x / z sweeps, unchanged.
"""
from __future__ import annotations

from dataclasses import dataclass

import scipy.sparse as sp

from continuum import grid as fv
from continuum.laws.base import TransportLaw, c_param
from continuum.schemes import tridiagonals


@dataclass(frozen=True)
class PaperParams:
    C_liq: float = c_param("liquid transport coefficient C*")


class PaperLaw(TransportLaw):
    name = "paper"
    summary = "C lap(gdot Q): the paper's drift and diffusion of the liquid by the shear"
    section = "docs/model.md §2, eq. (3.1)"
    Params = PaperParams

    def matrix_2d(self, p, gdot, dz, dx, data=None):
        return fv.operator_2d(gdot, p.C_liq, dz, dx)

    def matrix_1d(self, p, gdot, dx, data=None):
        return fv.operator_1d(gdot, p.C_liq, dx)

    def split_2d(self, p, gdot, dz, dx, data=None):
        nz, nx = gdot.shape
        Mx = p.C_liq * sp.kron(sp.identity(nz), fv.neumann_laplacian_1d(nx, dx)) @ sp.diags(gdot.ravel())
        Mz = p.C_liq * sp.kron(sp.identity(nx), fv.neumann_laplacian_1d(nz, dz)) @ sp.diags(gdot.T.ravel())
        return [(*tridiagonals(Mx), None), (*tridiagonals(Mz), (nz, nx))]
