# SPDX-License-Identifier: GPL-2.0-or-later
"""cg/fit.json: the shear band of a run (`wetshear fit`; coarse_grain.fits.ShearBandFit.to_json).

Lengths in the dump's unit (m for wetshear runs), z from ``z0`` (the plate top)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workflow.records.base import Record


@dataclass(frozen=True, kw_only=True)
class FitRecord(Record):
    """Per fitted height z: the erf width W (and its error), the velocity amplitude U and the
    centre xc of v_y(x); then the (2.1) fit W_top, H, alpha of W(z) (null when it failed) with
    their errors, whether that fit is sound (``band_fit_ok``, ``band_fit_note``), its reduced
    chi^2, the CG kernel width, whether W was deconvolved, the heights the (2.1) fit used and the
    fields file it read.  ``fit`` writes every field; each reader checks the ones it needs
    (the analysis: finite (2.1) parameters, workflow.analysis.inputs.load)."""

    WHAT = "W(z) fit; run `wetshear fit RUN_DIR`"

    W: list | None = None               # absent: no height was fitted
    z: list | None = None
    W_err: list | None = None
    U: list | None = None
    xc: list | None = None
    W_top: float | None = None          # null: the (2.1) fit failed
    H: float | None = None
    alpha: float | None = None
    W_top_err: float | None = None
    H_err: float | None = None
    alpha_err: float | None = None
    band_fit_ok: bool | None = None      # absent: read as true
    band_fit_note: str | None = None     # older files: absent
    chi2_red: float | None = None
    z0: float | None = None              # absent: 0, the plate top
    kernel_width: float | None = None
    deconvolved: bool | None = None
    length_unit: str | None = None
    band_fit_z_min: float | None = None
    band_fit_heights: int | None = None
    source: str | None = None           # the fields file (absent when printed, not written)

    @classmethod
    def of(cls, fit, source: str) -> "FitRecord":
        """The record of a coarse_grain.fits.ShearBandFit read from the fields file ``source``."""
        return cls.from_dict({**fit.to_json(), "source": str(source)}, "fit")

    @property
    def ok(self) -> bool:
        """The (2.1) fit converged (a file without ``band_fit_ok``: yes)."""
        return True if self.band_fit_ok is None else bool(self.band_fit_ok)

    @property
    def origin(self) -> float:
        """z0: the height the fit's z is measured from (0 when absent)."""
        return float(self.z0 or 0.0)

    def error(self, key: str) -> float:
        """The error of W_top, H or alpha (NaN when absent or null)."""
        v = getattr(self, f"{key}_err")
        return float("nan") if v is None else float(v)

    def heights(self) -> tuple[np.ndarray, np.ndarray]:
        """(W, z) of the erf fits as float arrays (null: NaN; absent: empty)."""
        return np.asarray(self.W or [], float), np.asarray(self.z or [], float)
