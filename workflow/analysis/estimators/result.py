# SPDX-License-Identifier: GPL-2.0-or-later
"""The common result of every C_liq estimator (workflow.analysis.estimators)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from workflow.atomic import json_safe

#: default search range of C_liq* (paper convention): this project's runs fit 1e-3 to 0.3
#: (docs/workflow.md, "C_liq estimators"), the paper claims 3.1; wider ranges are allowed up to
#: workflow.cli.args.C_RANGE_LIMITS
C_RANGE_DEFAULT = (1e-4, 1e2)

#: prefactor k of gdot = k (V/W) exp(-(x/W)^2) (docs/model.md eq. (2.2)): only C_liq gdot enters the model,
#: so C in one convention is C' k'/k in another, and C_erf = sqrt(2) C_paper.
PAPER_OVER_ERF = math.sqrt(2.0)


class Unavailable(Exception):
    """The run's data cannot give this estimate (no burst dumps, no CG point in the band centre,
    no liquid peak): estimators.run lists the estimator with the reason, or, when it was asked
    for by name, raises it as a UserError."""


@dataclass
class EstimatorResult:
    """One estimate of C_liq* (non-dimensional, C_liq/d_p^2).

    C_liq, C_liq_err: the paper's convention (2.2) (prefactor sqrt(2/pi) V/W, the one its 3.099
    is in); C_liq_erf: the same diffusivity with the erf-consistent prefactor 1/sqrt(pi)
    (= sqrt(2) C_liq).  conditioning: name of a perturbation ("W*1.1", "W*0.9", "xc+0.3dp", ...)
    -> relative change of the estimate (C'/C - 1).  extras: estimator-specific numbers.
    """

    name: str
    C_liq: float
    C_liq_err: float
    conditioning: dict = field(default_factory=dict)
    extras: dict = field(default_factory=dict)
    method: str = ""

    @property
    def C_liq_erf(self) -> float:
        return self.C_liq * PAPER_OVER_ERF

    def to_json(self) -> dict:
        return {"C_liq": _num(self.C_liq), "C_liq_err": _num(self.C_liq_err), "C_liq_erf": _num(self.C_liq_erf),
                "C_liq_err_erf": _num(self.C_liq_err * PAPER_OVER_ERF),
                "conditioning": {k: _num(v) for k, v in self.conditioning.items()},
                "method": self.method, **json_safe(self.extras)}


def _num(v):
    """JSON-safe float (NaN/inf -> None)."""
    v = float(v)
    return v if math.isfinite(v) else None


def relative_change(new: float, base: float) -> float:
    """new/base - 1 (NaN when either is not a positive finite number)."""
    if not (math.isfinite(new) and math.isfinite(base) and base > 0):
        return float("nan")
    return new / base - 1.0
