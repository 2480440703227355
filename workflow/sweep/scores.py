# SPDX-License-Identifier: GPL-2.0-or-later
"""The scores of one sweep run (docs/sensitivity.md): the DEM trade's scores of the run
(workflow.analysis.dem_scores.score_run: the (2.1) fit, every C_liq estimator, the band-centre
row mean ``drain_late`` - not the drain estimator's D(t), dem_scores says why -, bridge volume and
wet contacts) and what a sensitivity needs besides:

- W(z) at the paper's heights 3.6 and 5.4 d_p (measured erf widths, fit.json);
- the field C_liq of the first quarter of the shear (workflow.analysis.forecast.calibrate_until);
- the migration direction and the band-centre solid-fraction change (calibration.json
  "migration", workflow.analysis.estimators.drain.direction / compaction).

A C_liq that is not resolved (<= 0, at the search bound, or the liquid not leaving the band) is
None, with the reason in ``unresolved``: an unresolved number is not averaged as if it were one.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from workflow import layout
from workflow.records.heights import score_key
from workflow.analysis.estimators import NAMES
from workflow.records import CalibrationRecord, FitRecord, RunRecord

#: the heights (d_p above the plate) of the paper's W(z) comparison (docs/model.md §5)
W_HEIGHTS_DP = (3.6, 5.4)
#: the early window: the first quarter of the shear
EARLY_FRACTION = 0.25
ESTIMATORS = NAMES            # the registry's estimators (workflow.analysis.estimators)
#: the estimators' column order of the sweeps made so far (validation/sensitivity/sweep.json); an
#: estimator the registry holds beyond them follows in the registry's order (docs/architecture.md,
#: "A new C_liq estimator": every list of names derives from the registry)
_COLUMN_ORDER = ("field", "drain", "micro", "xc")
_C_NAMES = sorted(ESTIMATORS, key=lambda n: (_COLUMN_ORDER.index(n) if n in _COLUMN_ORDER else len(_COLUMN_ORDER),
                                             ESTIMATORS.index(n)))
#: the numeric scores of a run, in the order of sweep.json and of the figure: one C_liq_NAME per
#: estimator of the registry (the field fit's early window beside the field fit)
SCORES = ("W_top", "alpha", "W_z3.6", "W_z5.4",
          *[k for n in _C_NAMES for k in ((f"C_liq_{n}", "C_liq_field_early") if n == "field" else (f"C_liq_{n}",))],
          "drain_late", "band_solid_fraction_change", "saturation_change",
          "bridge_volume_dp3", "wet_contacts_per_particle")
#: the scores that are a number only when the run resolves them (C_liq estimators)
C_SCORES = tuple(k for k in SCORES if k.startswith("C_liq"))


def w_at_heights(fit: FitRecord, d_p: float) -> dict[str, float]:
    """W(z)/d_p of the erf fits at W_HEIGHTS_DP (linear between the fitted rows; NaN outside)."""
    W, z = fit.heights()
    z0 = fit.origin
    ok = np.isfinite(z) & np.isfinite(W)
    out = {}
    for h in W_HEIGHTS_DP:
        zz = z0 + h * d_p
        inside = ok.sum() >= 2 and z[ok].min() <= zz <= z[ok].max()
        out["W_" + score_key(h)] = float(np.interp(zz, z[ok], W[ok]) / d_p) if inside else math.nan
    return out


def early_until(run: Path, rj: RunRecord) -> float:
    """The early window's length, s of shear: the first quarter, or the first MIN_WINDOWS CG
    windows where a quarter holds fewer (a short run or long windows; the length used is recorded)."""
    from workflow.analysis.inputs import load
    from workflow.analysis.windows import MIN_WINDOWS, run_windows

    quarter = EARLY_FRACTION * float(rj.require("dump_times_since_shear_start")[-1])
    win = run_windows(run, load(run))
    if win.end_s.size <= MIN_WINDOWS:
        return quarter
    return max(quarter, float(win.end_s[MIN_WINDOWS]))


def _resolved(value, at_bound: bool = False) -> bool:
    return value is not None and math.isfinite(value) and value > 0 and not at_bound


def run_scores(run: Path) -> dict:
    """Every score of one finished, analysed run (cg, fit, calibrate done); see the docstring."""
    from workflow.analysis.dem_scores import score_run
    from workflow.analysis.forecast import calibrate_until

    run = Path(run)
    base = score_run(run)
    rj = RunRecord.from_json(layout.run_json(run))
    cal = CalibrationRecord.from_json(layout.calibration_file(run))
    fit = FitRecord.from_json(layout.fit_file(run))
    d_p = float(rj.require("d_p"))
    mig = cal.migration
    out = {"run": run.name, "seed": base["seed"], "W_top": base.get("W_top"), "alpha": base.get("alpha"),
           **w_at_heights(fit, d_p), "drain_late": base.get("drain_late"),
           "band_solid_fraction_change": mig.get("solid_fraction_change"),
           "saturation_change": mig.get("saturation_change_rel"),
           "bridge_volume_dp3": base.get("bridge_volume_dp3"),
           "wet_contacts_per_particle": base.get("wet_contacts_per_particle"),
           "direction": mig.get("direction"), "saturation_direction": mig.get("saturation_direction"),
           "C_liq_resolved": cal.C_liq_resolved,
           "band_fit_ok": base.get("band_fit_ok"), "unresolved": {}}
    ests = cal.estimators
    for name in ESTIMATORS:
        est = ests.get(name) or {}
        c = est.get("C_liq")
        at_bound = bool((est.get("fit") or {}).get("at_bound"))
        key = f"C_liq_{name}"
        if _resolved(c, at_bound) and (name != "field" or cal.C_liq_resolved is not False):
            out[key] = float(c)
        else:
            out[key] = None
            out["unresolved"][key] = (f"C_liq* = {c}" + (" at the search bound" if at_bound else "")
                                      + (f"; {cal.C_liq_note}" if cal.C_liq_note else ""))
    early = calibrate_until(run, early_until(run, rj), estimator="field", n_boot=0)
    out["C_liq_field_early"] = early.C_liq if early.resolved else None
    out["early_until_s"] = early.T_s
    if not early.resolved:
        out["unresolved"]["C_liq_field_early"] = early.note
    out["cost"] = {"wall_s": base["wall_s"], "particle_steps": base["particle_steps"],
                   "load_avg_1_5_15": base.get("load_avg_1_5_15"), "ranks": base["setting"]["ranks"]}
    return out
