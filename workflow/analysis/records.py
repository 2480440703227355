# SPDX-License-Identifier: GPL-2.0-or-later
"""Typed records of the files one stage writes and later stages read.

- RunRecord: the fields of dem/run.json the analysis needs (SI; written by
  workflow.dem.runner.run_record);
- CompletionRecord: dem/complete.json (workflow.dem.runner.completion_record);
- FitResult, SetupRecord, CalibrationRecord: calibrate/calibration.json
  (workflow.analysis.calibrate.calibrate).

Each ``from_json`` reads exactly the keys the writer writes and fails with one line naming the
file and the field; ``to_json`` gives the file's content.
"""
from __future__ import annotations

import json
import math
from dataclasses import MISSING, asdict, dataclass, field, fields
from pathlib import Path

from workflow.errors import UserError


def read_json(path: Path, what: str) -> dict:
    """A JSON object from ``path``; UserError naming the file when it is missing or invalid
    (``what`` says what the file is and which stage writes it)."""
    path = Path(path)
    if not path.exists():
        raise UserError(f"{path}: missing ({what}); run the earlier pipeline stage first")
    if path.is_dir():
        raise UserError(f"{path}: is a directory, not a JSON file ({what})")
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise UserError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(data, dict):
        raise UserError(f"{path}: expected a JSON object ({what}), got a {type(data).__name__}")
    return data


def _field(d: dict, key: str, path: Path):
    if key not in d:
        raise UserError(f"{path}: missing field {key!r}")
    return d[key]


def _number(d: dict, key: str, path: Path) -> float:
    v = _field(d, key, path)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise UserError(f"{path}: field {key!r} must be a number, got {v!r}")
    if not math.isfinite(v):
        raise UserError(f"{path}: field {key!r} is not finite")
    return float(v)


# ---- dem/run.json ------------------------------------------------------------------------
@dataclass(frozen=True)
class RunRecord:
    """What the analysis takes from dem/run.json (SI): particle diameter d_p (m), shear
    velocity V (m/s), cell width L (m), bed height H_bed (m, from the settled bed), time step
    dt (s), start of the shear shear_start_time (s), the bridge dump's column names (None: no
    liquid model, no bridge dump)."""

    d_p: float
    V: float
    L: float
    H_bed: float
    dt: float
    shear_start_time: float
    bridges_columns: list[str] | None

    @classmethod
    def from_json(cls, path: Path) -> "RunRecord":
        d = read_json(path, "DEM run description; run `wetshear dem run SCENE`")
        cols = _field(d, "bridges_columns", path)
        if cols is not None and not (isinstance(cols, list) and all(isinstance(c, str) for c in cols)):
            raise UserError(f"{path}: field 'bridges_columns' must be a list of column names or null, got {cols!r}")
        return cls(**{f.name: _number(d, f.name, path) for f in fields(cls) if f.name != "bridges_columns"},
                   bridges_columns=cols)


# ---- dem/complete.json -------------------------------------------------------------------
@dataclass(frozen=True)
class CompletionRecord:
    """What later stages take from dem/complete.json: the DEM wall time (s, all chunks), the
    number of atoms (free + glued) and the largest relative drift of the total liquid."""

    wall_time_s: float
    atoms: int
    liquid_drift_max_rel: float | None

    @classmethod
    def from_json(cls, path: Path) -> "CompletionRecord":
        d = read_json(path, "DEM completion record; run `wetshear dem run SCENE`")
        drift = _field(d, "liquid_drift_max_rel", path)
        return cls(wall_time_s=_number(d, "wall_time_s", path), atoms=int(_number(d, "atoms", path)),
                   liquid_drift_max_rel=None if drift is None else _number(d, "liquid_drift_max_rel", path))


# ---- calibrate/calibration.json ----------------------------------------------------------
@dataclass(frozen=True)
class FitResult:
    """Least-squares C_liq (non-dimensional) and its uncertainty (workflow.analysis.calibrate)."""

    C: float
    C_err: float
    C_err_jacobian: float
    C_err_bootstrap: float
    rss: float
    n_points: int
    n_snapshots: int
    rms_residual: float
    at_bound: bool
    bootstrap_samples: int

    def as_dict(self) -> dict:
        return {k: (float(v) if isinstance(v, float) else v) for k, v in asdict(self).items()}


@dataclass(frozen=True)
class SetupRecord:
    """The settings of the continuum problem the calibration solved (non-dimensional:
    calibrate.ContinuumSetup); enough to rebuild it from the same DEM run."""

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


@dataclass(frozen=True)
class CalibrationRecord:
    """calibration.json: the calibrated C_liq (non-dimensional, *_m2 in m^2), the fit, the
    set-up, the band width used on the continuum rows, the scales and the costs."""

    C_liq: float
    C_liq_err: float
    C_liq_err_jacobian: float
    C_liq_err_bootstrap: float
    C_liq_m2: float
    C_liq_err_m2: float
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
    W_top_err: float
    H_err: float
    alpha_err: float
    band_fit_ok: bool
    band_fit_note: str
    profile: str
    W_rows: list
    z_rows: list
    scales: dict
    forward_solve_wall_s: float
    forward_solve_info: dict
    wall_s: float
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

    def to_json(self) -> dict:
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out["fit"] = self.fit.as_dict()
        out["setup"] = asdict(self.setup)
        return out

    @classmethod
    def from_json(cls, path: Path) -> "CalibrationRecord":
        return cls.from_dict(read_json(path, "calibration; run `wetshear calibrate RUN_DIR`"), path)

    @classmethod
    def from_dict(cls, d: dict, path: Path) -> "CalibrationRecord":
        """The record of the content ``d`` of the calibration.json ``path`` (named in errors)."""
        vals = {f.name: _field(d, f.name, path) for f in fields(cls)
                if f.name in d or (f.default is MISSING and f.default_factory is MISSING)}
        if not _number(d, "C_liq", path) > 0:     # the continuum stages solve with it
            raise UserError(f"{path}: field 'C_liq' must be > 0, got {d['C_liq']!r}")
        try:
            vals["fit"] = FitResult(**vals["fit"])
            vals["setup"] = SetupRecord(**vals["setup"])
            for key in ("convention", "fit_convention"):
                vals.setdefault(key, vals["setup"].convention)
        except TypeError as exc:
            raise UserError(f"{path}: field 'fit' or 'setup' does not match what `wetshear calibrate` "
                            f"writes ({exc})") from None
        return cls(**vals)
