# SPDX-License-Identifier: GPL-2.0-or-later
"""calibrate/calibration.json: the calibrated C_liq of a run (workflow.analysis.calibrate)."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from workflow.errors import UserError
from workflow.records.base import Record


@dataclass(frozen=True, kw_only=True)
class FitResult(Record):
    """Least-squares C_liq (non-dimensional) and its uncertainty (estimators.fitting.fit_scalar):
    the larger of the Gauss-Newton and the bootstrap errors, the residual sum of squares over
    ``n_points`` values of ``n_snapshots`` snapshots, and whether C sits at a bound of its range."""

    C: float
    C_err: float | None
    C_err_jacobian: float | None
    C_err_bootstrap: float | None
    rss: float | None
    n_points: int
    n_snapshots: int
    rms_residual: float | None
    at_bound: bool
    bootstrap_samples: int

    def as_dict(self) -> dict:
        """to_json with numpy scalars as Python floats (the fit's own values may be numpy's)."""
        return {k: (float(v) if isinstance(v, float) else v) for k, v in self.to_json().items()}


@dataclass(frozen=True, kw_only=True)
class SetupRecord(Record):
    """The settings of the continuum problem the calibration solved (non-dimensional:
    workflow.analysis.continuum_setup.ContinuumSetup); enough to rebuild it from the same run."""

    nx: int
    nz: int
    Lx: float
    H: float
    V: float
    Q0: float
    W_top: float
    H_fit: float
    alpha: float
    W_min: float
    convention: str         # (2.2) prefactor: "paper" or "erf"
    initial: str            # "dem" or "uniform"
    profile: str            # W(z): "fit21" or "measured"
    #: the transport law (continuum.laws) and its parameters besides C_liq; absent: the paper's law
    law: str | None = None
    law_params: dict | None = None

    WRITTEN_WHEN_SET = ("law", "law_params")

    @classmethod
    def validate(cls, vals: dict, path) -> None:
        """A law that is registered, with parameters its Params declares, inside their ranges."""
        from continuum import laws

        if vals.get("law") is None:
            return
        try:
            lw = laws.get(vals["law"])
            laws.parse_params(lw, [f"{k}={v}" for k, v in (vals.get("law_params") or {}).items()])
        except laws.LawError as exc:
            raise UserError(f"{path}: field 'setup': {exc}") from None


@dataclass(frozen=True, kw_only=True)
class CalibrationRecord(Record):
    """calibration.json: the calibrated C_liq (non-dimensional, *_m2 in m^2), the fit, the
    set-up, the band width used on the continuum rows, the scales and the costs."""

    WHAT = "calibration; run `wetshear calibrate RUN_DIR`"

    C_liq: float
    C_liq_err: float | None
    C_liq_err_jacobian: float | None
    C_liq_err_bootstrap: float | None
    C_liq_m2: float
    C_liq_err_m2: float | None
    units: str
    objective: str
    fit: FitResult
    bounds: list
    setup: SetupRecord
    margin: float
    t: list
    Q0: float
    V: float
    W_top: float
    H_fit: float
    alpha: float
    W_top_err: float | None
    H_err: float | None
    alpha_err: float | None
    band_fit_ok: bool
    band_fit_note: str
    profile: str
    W_rows: list
    z_rows: list
    scales: dict
    forward_solve_wall_s: float | None
    forward_solve_info: dict
    wall_s: float | None
    inputs: dict
    # C_liq estimators (workflow.analysis.estimators); absent from older files (read as defaults)
    convention: str | None = None      # of C_liq, C_liq_err, fit.C and setup (now always "paper");
    fit_convention: str | None = None  # older files: the setup's. The prefactor the continuum was solved with
    C_liq_erf: float | None = None     # the same diffusivity in the erf convention (= sqrt(2) C_liq)
    C_liq_err_erf: float | None = None
    smoothing: dict = field(default_factory=dict)      # the kernel-consistent comparison used
    estimators: dict = field(default_factory=dict)     # name -> EstimatorResult.to_json()
    estimators_unavailable: dict = field(default_factory=dict)   # name -> why it could not run
    t_range: list | None = None        # [T0, T1] s since shear start of a windowed fit (None: whole run)
    # --calibrate-until T: C_liq from the CG windows of the first T s of shear (the C that forecasts the
    # run, docs/workflow.md "How much DEM is enough"); the whole run's field fit beside it
    until_s: float | None = None
    C_liq_whole_run: float | None = None
    C_liq_whole_run_err: float | None = None
    # which way the DEM's liquid migrates (estimators.drain.direction of the band-centre Q/Q0), and
    # whether C_liq is resolved: a field fit at the lower bound with migration inward or none is not
    migration: dict = field(default_factory=dict)
    C_liq_resolved: bool | None = None
    C_liq_note: str = ""
    # a law's parameters besides C_liq fitted by their misfit profile (workflow.analysis.law_fit):
    # {name: {"value", "err", "correlation_with_C", "determined", "why", "profile": {...}}}
    law_fit: dict | None = None
    #: --law auto: the law trial's choice and its reason (laws/laws.json, `wetshear laws`)
    law_selection: dict | None = None

    WRITTEN_WHEN_SET = ("law_fit", "law_selection")

    @classmethod
    def validate(cls, vals: dict, path: Path) -> None:
        if not vals["C_liq"] > 0:      # the continuum stages solve with it
            raise UserError(f"{path}: field 'C_liq' must be > 0, got {vals['C_liq']!r}")
        for key in ("convention", "fit_convention"):     # older files: the set-up's
            vals.setdefault(key, vals["setup"].convention)
