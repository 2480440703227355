# SPDX-License-Identifier: GPL-2.0-or-later
"""metrics.json of one run: the report's numbers (keys: docs/workflow.md, "metrics.json").

Everything non-dimensional (docs/model.md §2) unless the key ends in _m2 or _s; NaN and inf are
written as null (``json_safe``).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from workflow import layout
from workflow.atomic import json_safe
from workflow.records.heights import row_key
from workflow.records import CompletionRecord
from workflow.report.timings import StageTimes


def liquid_drift(run: Path) -> float | None:
    """The DEM's largest relative drift of the total liquid (complete.json liquid_drift_max_rel)."""
    c = layout.dem_complete(run)
    if not c.exists():
        return None
    v = CompletionRecord.from_json(c).liquid_drift_max_rel
    return None if v is None else float(v)


def peclet_at_peaks(cont: dict) -> dict:
    """height key -> {x_c, Pe}: the local Peclet number Pe = D' xi (docs/model.md §2) at the simplified
    model's peak x_c at the last time, per comparison height of the calibrated runs."""
    from continuum.analytic import peclet
    from continuum.features import peak_location

    out = {}
    x = cont["x"]
    for hh in cont["heights"]:
        xl = float(np.asarray(peak_location(x, hh["Q_simplified"][-1], hh["Q0"]), float))
        if math.isfinite(xl):
            pe = np.asarray(peclet(x, hh["W"]), float)
            out[row_key(hh["z"])] = {"x_c": xl, "Pe": float(np.interp(xl, x, pe))}
    return out


def study_rows(study: dict | None) -> list[dict]:
    """One row per tier of the speed-accuracy study: errors against the DEM, and *_ref against
    the finest continuum tier."""
    if study is None:
        return []
    return [{"tier": t["tier"], "family": t["family"], "wall_s": t["wall_s"],
             "x_c_rel_error": t["error_dem"]["x_c"], "phi_rel_error": t["error_dem"]["phi"],
             "profile_l2_error": t["error_dem"]["profile"],
             "x_c_rel_error_ref": t["error_ref"]["x_c"], "phi_rel_error_ref": t["error_ref"]["phi"],
             "profile_l2_error_ref": t["error_ref"]["profile"]} for t in study["tiers"]]


def build_metrics(run: Path, dem, cal: dict, cmp: dict, cont: dict, times: StageTimes,
                  study: dict | None, variants: dict | None) -> dict:
    """The metrics.json content (JSON-safe) from the loaded stage outputs of ``run``.

    ``dem``: analysis.inputs.DemData; ``cal``: calibration.json; ``cmp``: compare_fields of the
    calibrated continuum run against the DEM; ``cont``: read_calibrated; ``times``: stage_walls.
    """
    metrics = {
        "scene": Path(run).name,
        "C_liq": cal["C_liq"], "C_liq_err": cal["C_liq_err"],
        "C_liq_m2": cal["C_liq_m2"], "C_liq_err_m2": cal["C_liq_err_m2"],
        # C_liq is in the paper's (2.2) convention; C_liq_erf the same diffusivity with 1/sqrt(pi)
        "C_liq_convention": cal.get("convention") or cal["setup"]["convention"],
        "C_liq_erf": cal.get("C_liq_erf"), "C_liq_err_erf": cal.get("C_liq_err_erf"),
        # calibrate --calibrate-until T: C_liq is the fit of the first T s, the whole run's beside it
        "C_liq_until_s": cal.get("until_s"), "C_liq_whole_run": cal.get("C_liq_whole_run"),
        "C_liq_whole_run_err": cal.get("C_liq_whole_run_err"),
        # which way the liquid migrates (outward: the band drains), and whether C_liq is resolved
        "migration": cal.get("migration") or {}, "C_liq_resolved": cal.get("C_liq_resolved"),
        "C_liq_note": cal.get("C_liq_note") or "",
        "C_liq_estimators": {n: {k: e.get(k) for k in ("C_liq", "C_liq_err", "C_liq_erf", "conditioning")}
                             for n, e in (cal.get("estimators") or {}).items()},
        "calibration_rms_residual": cal["fit"]["rms_residual"],
        "fit": {"W_top": dem.W_top, "H": dem.H_fit, "alpha": dem.alpha, **dem.fit_err,
                "band_fit_ok": dem.band_fit_ok, "band_fit_note": dem.band_fit_note,
                "profile_used": cal.get("profile", "fit21")},
        "Q0": dem.Q0, "V": dem.V,
        "heights": cmp["heights"],
        "x_c_rel_error": cmp["x_c_rel_error"], "phi_rel_error": cmp["phi_rel_error"],
        "profile_l2_error": cmp["profile_l2_error"],
        "peak_locus_rel_error": cmp["peak_locus"]["rel_error"], "field_l2_error": cmp["field_l2_error"],
        "continuum_mass_drift": float(np.max(np.abs(cont["mass"] / cont["mass"][0] - 1))),
        "liquid_drift": liquid_drift(run),
        "peclet": peclet_at_peaks(cont),
        "stage_wall_s": times.walls,
    }
    if times.unreadable:          # only when there is one: a normal run's metrics keep their keys
        metrics["stage_wall_unreadable"] = times.unreadable
    metrics.update({
        "study": study_rows(study),
        "variants": variants["variants"] if variants else None,
        "scales": dem.scales.as_attrs(),
        "units": "non-dimensional (docs/model.md §2) unless the key ends in _m2/_s",
    })
    return json_safe(metrics)
