# SPDX-License-Identifier: GPL-2.0-or-later
"""C_liq(depth) (docs/model.md §7, "C(z)"): dQ/dt = div( C n(z) grad(gdot Q) ).

The paper names pressure-dependent contact numbers as one cause of its DEM-continuum gap: a
liquid hop needs a wet contact, so the mobility follows n(z) = N_c(z) / <N_c>, the wet-contact
number the DEM measures per slab (workflow.analysis.contacts), normalised to mean 1.  n(z) is
data (``n_rows`` on the continuum rows), not a parameter; the law scales with C.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from continuum import grid as fv
from continuum.laws.base import TransportLaw, c_param
from continuum.operators import depth_operator


@dataclass(frozen=True)
class DepthParams:
    C_liq: float = c_param("liquid transport coefficient at the mean wet-contact number")


class DepthLaw(TransportLaw):
    name = "depth"
    summary = "C n(z) lap(gdot Q): the mobility follows the measured wet-contact number"
    section = "docs/model.md §7, C(z)"
    Params = DepthParams
    needs = ("n_rows",)

    def matrix_2d(self, p, gdot, dz, dx, data=None):
        n = np.asarray(self.data_check(data)["n_rows"], float)
        if n.shape != (gdot.shape[0],) or not np.all(np.isfinite(n)) or np.any(n < 0):
            raise ValueError(f"law depth: n_rows must be {gdot.shape[0]} finite values >= 0")
        M = depth_operator(gdot, n, dz, dx)
        return M if p.C_liq == 1.0 else (p.C_liq * M).tocsr()

    def matrix_1d(self, p, gdot, dx, data=None):
        if not data or "n" not in data:
            raise ValueError("law depth: the simplified model needs n, the wet-contact number at its height")
        n = float(data["n"])
        return fv.operator_1d(gdot, p.C_liq * n, dx)
