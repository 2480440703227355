# SPDX-License-Identifier: GPL-2.0-or-later
"""An immobile fraction (docs/model.md §7, "immobile"): Q = f Q_init + Q_m, dQ_m/dt = C lap(gdot Q_m).

A fraction f of the initial liquid never takes part in the shear's transport: liquid held
in bridges of contacts that persist through the run (the rupture rate per unit strain falls
as the band ages) or in films too thin to form a bridge.  Only the mobile rest obeys the
paper's law, so the band centre dries towards f Q_init instead of towards zero.  f = 0 is
the paper's law; the law scales with C for a fixed f.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from continuum.laws.base import c_param, param
from continuum.laws.paper import PaperLaw


@dataclass(frozen=True)
class ImmobileParams:
    C_liq: float = c_param("transport coefficient of the mobile liquid")
    f_immobile: float = param(0.0, unit="1 (fraction of the initial liquid)", lo=0.0, hi=0.95,
                              doc="fraction of the initial liquid that never moves",
                              scan=(0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9))


class ImmobileLaw(PaperLaw):
    name = "immobile"
    summary = "f Q_init stays, the rest follows C lap(gdot Q): a floor under the band's drying"
    section = "docs/model.md §7, immobile"
    Params = ImmobileParams
    positivity = PaperLaw.positivity + "; Q >= f Q_init everywhere"

    def fixed_part(self, p, Q_init):
        return None if p.f_immobile == 0.0 else p.f_immobile * np.asarray(Q_init, float)
