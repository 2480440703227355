# SPDX-License-Identifier: GPL-2.0-or-later
"""report/metrics.json: the numbers of a run's report (workflow.report.metrics.build_metrics and
workflow.report.build; the keys: docs/workflow.md, "metrics.json").  Non-dimensional
(docs/model.md §2) unless a key ends in _m2 or _s; NaN and inf are null."""
from __future__ import annotations

from dataclasses import dataclass

from workflow.records.base import Record


@dataclass(frozen=True, kw_only=True)
class MetricsRecord(Record):
    """C_liq (paper convention of (2.2)) and its estimators, the band fit, the errors of the
    calibrated continuum against the DEM per comparison height, the drifts, the stage wall times,
    the study's tiers, the variants, the scales and the report's headline; the paper comparison
    and the forecast where the report has them."""

    WHAT = "report metrics; run `wetshear report RUN_DIR`"

    scene: str
    C_liq: float
    C_liq_err: float | None
    C_liq_m2: float
    C_liq_err_m2: float | None
    C_liq_convention: str
    C_liq_erf: float | None
    C_liq_err_erf: float | None
    C_liq_until_s: float | None
    C_liq_whole_run: float | None
    C_liq_whole_run_err: float | None
    migration: dict | None = None           # older files: absent
    C_liq_resolved: bool | None = None
    C_liq_note: str | None = None
    C_liq_estimators: dict
    calibration_rms_residual: float | None
    fit: dict
    Q0: float
    V: float
    heights: list
    x_c_rel_error: dict
    phi_rel_error: dict
    profile_l2_error: dict
    peak_locus_rel_error: float | None
    field_l2_error: float | None
    continuum_mass_drift: float | None
    liquid_drift: float | None
    peclet: dict
    stage_wall_s: dict
    stage_wall_unreadable: list | None = None   # only when a timing file could not be read
    study: list
    variants: dict | None
    scales: dict
    units: str
    headline: dict | str | None = None
    paper_comparison: dict | None = None
    forecast: dict | None = None
    C_liq_prediction: dict | None = None
    #: the band-centre liquid D(t) of the calibrated model against the DEM's, scored beside x_c
    #: (workflow.report.band_centre; docs/workflow.md "Transport laws")
    band_centre: dict | None = None
    #: the transport law of the calibration and, when the run has one, the law trial's selection
    law: dict | None = None

    WRITTEN_WHEN_SET = ("law",)
