# SPDX-License-Identifier: GPL-2.0-or-later
"""Grain-carried liquid (docs/model.md §7, "grain"): dQ/dt = C lap(gdot Q) + div(r C gdot grad Q).

Films and bridges travel with the grains: the grains' own shear-induced self-diffusion
(diffusivity ~ gdot d_p^2) mixes the liquid down its gradient without the drift out of the
band that the rupture hops of the paper's law carry.  With D = r C the flux is
-(1 + r) C gdot grad Q - C Q grad gdot, whose steady state Q ~ gdot^(-1/(1+r)) keeps liquid
in the band.  Face shear rates are the means of the neighbouring cell centres; r = 0 is the
paper's law; the law scales with C for a fixed r.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from continuum import grid as fv
from continuum.laws.base import TransportLaw, c_param, param
from continuum.operators import face_gradient


@dataclass(frozen=True)
class GrainParams:
    C_liq: float = c_param("liquid transport coefficient C*")
    r_grain: float = param(0.0, unit="1 (D / C)", lo=0.0, hi=100.0,
                           doc="grain-carried diffusivity D gdot over the hop mobility C gdot",
                           scan=(0.0, 0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0, 32.0, 64.0))


def gdot_diffusion_1d(g: np.ndarray, h: float) -> sp.csr_matrix:
    """d/dx( gdot d/dx ) on one line of cells (face gdot = mean of the two cells), no flux at the ends."""
    G = face_gradient(g.size, h)
    return (-(G.T @ sp.diags(0.5 * (g[1:] + g[:-1])) @ G)).tocsr()


class GrainLaw(TransportLaw):
    name = "grain"
    summary = "C lap(gdot Q) + r C div(gdot grad Q): liquid carried by the grains' self-diffusion"
    section = "docs/model.md §7, grain"
    Params = GrainParams

    def matrix_2d(self, p, gdot, dz, dx, data=None):
        nz, nx = gdot.shape
        A = fv.operator_2d(gdot, 1.0, dz, dx)
        Gx, Gz = face_gradient(nx, dx), face_gradient(nz, dz)
        gx = 0.5 * (gdot[:, 1:] + gdot[:, :-1])           # (nz, nx-1) x faces
        gz = 0.5 * (gdot[1:, :] + gdot[:-1, :])           # (nz-1, nx) z faces
        Dx = sp.kron(sp.identity(nz), Gx, format="csr")    # (nz (nx-1), nz nx)
        Dz = sp.kron(Gz, sp.identity(nx), format="csr")    # ((nz-1) nx, nz nx)
        B = -(Dx.T @ sp.diags(gx.ravel()) @ Dx) - (Dz.T @ sp.diags(gz.ravel()) @ Dz)
        return (p.C_liq * (A + p.r_grain * B)).tocsr()

    def matrix_1d(self, p, gdot, dx, data=None):
        g = np.asarray(gdot, float)
        return (p.C_liq * (fv.operator_1d(g, 1.0, dx) + p.r_grain * gdot_diffusion_1d(g, dx))).tocsr()
