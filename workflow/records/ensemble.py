# SPDX-License-Identifier: GPL-2.0-or-later
"""SCENE-ensemble/ensemble.json: C_liq over a scene's seed runs (`wetshear ensemble`;
workflow.analysis.ensemble.aggregate).  C_liq* non-dimensional, paper convention of (2.2)."""
from __future__ import annotations

from dataclasses import dataclass

from workflow.records.base import Record


@dataclass(frozen=True, kw_only=True)
class EstimatorSpread(Record):
    """One estimator over the runs: each run's C_liq* and fit error, their number n, mean, the
    standard error of the mean (std / sqrt(n)), the sample std (ddof 1), min, max, std / mean
    and the mean fit error (NaN, written null, where n = 1)."""

    runs: list
    C_liq: list
    C_liq_err: list
    n: int
    mean: float
    sem: float | None
    std: float | None
    min: float
    max: float
    rel_std: float | None
    mean_fit_err: float | None


@dataclass(frozen=True, kw_only=True)
class EnsembleRecord(Record):
    """The runs aggregated and, per estimator name (the registry's), its spread (only the spreads
    are needed to read one)."""

    WHAT = "seed ensemble; run `wetshear ensemble SCENE`"

    convention: str | None = None        # written by every `wetshear ensemble`: "paper"
    units: str | None = None
    runs: list | None = None
    estimators: dict[str, EstimatorSpread]
