# SPDX-License-Identifier: GPL-2.0-or-later
"""Forecast the long run from a short DEM (docs/workflow.md, "How much DEM is enough").

A calibration takes the coarse-grained windows of the first T seconds of shear of one run (the
calibration run): the band W(z) is fitted to their v_y alone (coarse_grain.fits, the settings of
the run's own fit.json), and C_liq (docs/model.md eq. (3.1)) is fitted with one estimator
(field, drain or xc: workflow.analysis.estimators) to the same windows.  Nothing measured after
T enters.  "The first T seconds" is the DEM a user must have run: a window counts when its *last*
snapshot lies at or before T s of shear.

The forecast then takes only the initial state (the first CG window) and the cell of the target
run, solves the full model (3.1) with the calibrated C_liq and W(z) (fast scheme) to the target's
last window, or to a later t* (``until_star``; everything past the DEM is extrapolation), and
scores it against the target's DEM at the comparison heights (0.45 and 0.675 of the fill height,
the paper's z = 3.6 and 5.4 d_p, docs/model.md §5):

- x_c(t) and phi(t) (docs/model.md eqs. 4.1, 4.2; threshold Q0_z (1 + eps_z) of the target's
  first window, workflow.analysis.compare): mean relative error over the windows with
  t* in [SCORE_FROM, t_end], or over the last three quarters of a run that ends before
  t* = SHORT_RUN;
- the profile RMS of (Q_forecast - Q_DEM) / Q0_z at the last window (bulk x <= L/2 - 3 d_p);
- the band-centre liquid D(t) = <Q/Q0> over |x| < W(z)/sqrt(2), 1 d_p from plate and surface
  (the drain estimator's region): mean absolute difference over the same windows, and the last
  value of each.

t* is on the paper's scale (gdot_c^s with W_top = 8.9 mm, docs/model.md §6: t* = 72 at
200 s of shear for every run), as in workflow.analysis.paper_comparison.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from workflow import layout
from workflow.analysis.compare import (SURFACE_MARGIN, WALL_MARGIN, default_heights, features, mean_relative_error,
                                       row_baseline)
from workflow.records.heights import paper_key     # 'z=3.6', as the paper comparison
from workflow.records import CalibrationRecord, CompletionRecord, FitRecord, RunRecord
from workflow.analysis.windows import until
from workflow.analysis.estimators import WINDOW_NAMES
from workflow.errors import UserError

#: the C_liq estimators a forecast can calibrate with (those of the registry that need no burst
#: dumps after the shear: micro is not a short-run measure)
ESTIMATORS = WINDOW_NAMES
#: paper t* from which x_c(t) and phi(t) are scored (the peak has left its initial place,
#: docs/model.md §5, by then)
SCORE_FROM = 10.0
#: runs ending before this paper t* are scored over their last three quarters instead
SHORT_RUN = 40.0
SHORT_RUN_SKIP = 0.25


def dem_cost(run: Path, shear_s: float) -> dict:
    """The DEM a calibration on the first ``shear_s`` s of shear needs: steps and particle-steps
    (fill, settle and the shear up to then) and the wall time prorated from complete.json."""
    rj = RunRecord.from_json(layout.run_json(run))
    comp = CompletionRecord.from_json(layout.dem_complete(run))
    dt = float(rj.require("dt"))
    steps = int(rj.require("shear_start_step")) + int(round(shear_s / dt))
    atoms, total = int(comp.atoms), int(comp.require("steps"))
    wall = float(comp.wall_time_s)
    return {"shear_s": float(shear_s), "steps": steps, "atoms": atoms, "particle_steps": float(atoms) * steps,
            "wall_s": wall * steps / total, "ranks": comp.ranks,
            "note": "wall time prorated by steps from the run's complete.json (its machine and load)"}


def window_fit(run: Path, t_max_abs: float) -> FitRecord:
    """The W(z) fit of ``run`` to the CG windows with t <= t_max_abs (s, the
    file's clock), with the settings of the run's own fit.json (z0, deconvolution, z_min)."""
    from coarse_grain.fits import fit_shear_band
    from coarse_grain.hdf5 import read_fields
    from workflow.analysis.inputs import fit_settings
    from workflow.errors import user_errors

    ref = FitRecord.from_json(layout.fit_file(run))
    with user_errors(ValueError):
        cg = read_fields(layout.cg_file(run))
        fit = fit_shear_band(cg, t_max=t_max_abs, **fit_settings(ref))
    return FitRecord.of(fit, f"{layout.cg_file(run)} (windows t <= {t_max_abs:.6g} s)")


# ---- the calibration on the first T seconds -------------------------------------------------
@dataclass
class WindowCalibration:
    """C_liq and W(z) of the first T s of one run, with what they cost."""

    run: Path
    name: str
    T_s: float
    estimator: str
    C_liq: float               # paper convention (docs/model.md eq. (2.2))
    C_liq_err: float
    resolved: bool             # C_liq > 0, finite and not at the search bound
    note: str
    fit: dict                  # the W(z) fit of the calibration windows (a FitRecord's content)
    band: str                  # BANDS: where fit comes from
    record: CalibrationRecord
    windows: int               # CG windows fitted (after the initial one)
    shear_s_used: float        # shear time of the last snapshot used
    cost: dict
    wall_s: float = 0.0


#: where the band W(z) of a calibration comes from: the calibration windows alone (default, what a
#: user forecasting an unrun target has) or the calibration run's whole-run fit.json (to measure
#: what the later windows would add)
BANDS = ("window", "run")


def calibrate_until(run: Path, T_s: float, *, estimator: str = "field", n_boot: int = 200,
                    name: str | None = None, band: str = "window", law: str = "paper", law_params=None,
                    fit_params=()) -> WindowCalibration:
    """W(z) and C_liq of ``run`` from the CG windows of its first ``T_s`` s of shear alone
    (``band="run"``: W(z) of the whole run's fit.json instead), with the transport law ``law``
    (its ``fit_params`` fitted on the same windows, the others ``law_params``)."""
    from workflow.analysis.calibrate import calibrate
    from workflow.analysis.inputs import load

    if estimator not in ESTIMATORS:
        raise UserError(f"--estimator {estimator!r}: unknown (known: {', '.join(ESTIMATORS)})")
    t0 = time.perf_counter()
    run = Path(run)
    name = name or run.name
    dem_all = load(run)
    win, k, t1 = until(run, dem_all, T_s, name)
    if band not in BANDS:
        raise UserError(f"band {band!r}: must be one of {', '.join(BANDS)}")
    if band == "window":
        fit = window_fit(run, float(dem_all.t_si[k]) + 1e-6 * max(1.0, float(dem_all.t_si[k])))
    else:
        fit = replace(FitRecord.from_json(layout.fit_file(run)), source=f"{layout.fit_file(run)} (whole run)")
    dem = load(run, fit=fit, fit_source=fit.source)
    cal = calibrate(dem, estimators=(estimator,), required=(estimator,), t_range=(0.0, t1), n_boot=n_boot,
                    run_dir=run, law=law, law_params=law_params, fit_params=fit_params)
    est = cal.estimators[estimator]
    C, err = est.get("C_liq"), est.get("C_liq_err")
    fitd = est.get("fit") or {}
    ok = C is not None and math.isfinite(C) and C > 0 and not fitd.get("at_bound", False)
    note = "" if ok else (f"{estimator} estimate unresolved (C_liq* = {C}, at the search bound)"
                          if fitd.get("at_bound") else f"{estimator} estimate unresolved (C_liq* = {C})")
    if estimator == "drain" and est.get("rate_resolved") is False:
        note = (note + "; " if note else "") + "drain rate not resolved (plateau fit)"
    used = float(win.end_s[k])
    return WindowCalibration(run=run, name=name, T_s=float(T_s), estimator=estimator, C_liq=float(C or float("nan")),
                             C_liq_err=float(err) if err is not None else float("nan"), resolved=bool(ok), note=note,
                             fit=fit.to_json(), band=band, record=cal, windows=k, shear_s_used=used, cost=dem_cost(run, used),
                             wall_s=time.perf_counter() - t0)


# ---- the forecast of a target run -----------------------------------------------------------
@dataclass
class Forecast:
    """``record``: the JSON of forecast/forecast_T*.json (its ``curves`` feed the figures)."""

    record: dict


def score_mask(tp: np.ndarray) -> tuple[np.ndarray, list[float]]:
    """Windows (after the initial one) in the scoring range of paper times ``tp``."""
    t_end = float(tp[-1])
    lo = SCORE_FROM if t_end >= SHORT_RUN else SHORT_RUN_SKIP * t_end
    m = tp >= lo - 1e-9
    m[0] = False
    if m.sum() < 1:
        m = np.arange(tp.size) > 0
    return m, [lo, t_end]


def smoothed_forecast(dem, run: Path, setup, C: float) -> np.ndarray:
    """(nt, nz, nx) the continuum at C on the DEM grid, coarse-grained with the run's CG kernel
    and averaged over each window's dumps (the field estimator's comparison)."""
    from workflow.analysis.estimators.model import build_context

    ctx = build_context(dem, run, setup, c_lo=C / 1.5, c_hi=C * 1.5, n_s=160, n_boot=0)
    return ctx.model(1.0).predict(C)


def paper_times(dem) -> np.ndarray:
    """Paper t* of every CG window of ``dem`` (workflow.analysis.paper_comparison's scale)."""
    from workflow.analysis.paper_comparison import paper_scales

    t_s = np.asarray(dem.t_si, float) - float(dem.raw["t_shear_s"])
    return t_s * paper_scales(dem.scales.d_p, dem.scales.V).shear_rate_1_s


def check_until(until_star: float, t_end: float, name: str) -> None:
    """UserError unless ``until_star`` (paper t*) is at or after the run's end ``t_end``."""
    if not (math.isfinite(until_star) and until_star >= t_end * (1 - 1e-9)):
        raise UserError(f"--until {until_star:g}: before the end of {name}'s DEM (t* = {t_end:.4g}); "
                        "give a later t* (the forecast reaches the run's end anyway)")


def forecast(target: Path, cal: WindowCalibration, *, until_star: float | None = None,
             target_name: str | None = None, fill_height_dp: float | None = None) -> Forecast:
    """The calibrated continuum forecast of ``target`` from its initial state (see the module
    docstring); ``until_star``: continue to this paper t* (past the DEM: extrapolation)."""
    from continuum.grid import regrid
    from workflow.analysis.continuum_setup import solve_setup
    from workflow.analysis.continuum_runs import calibrated_setup
    from workflow.analysis.inputs import load

    if not cal.resolved:
        raise UserError(f"{cal.name}: {cal.note}: no C_liq to forecast with (migration into the band or "
                        "none; try --estimator field or a longer --calibrate-until)")
    t0 = time.perf_counter()
    target = Path(target)
    tname = target_name or target.name
    fit = FitRecord.from_dict(cal.fit, cal.fit["source"])
    dem = load(target, fit=fit, fit_source=fit.source)    # the target with the calibration's band
    rj = RunRecord.from_json(layout.run_json(target))
    if fill_height_dp is None:
        H = rj.H if "H" not in rj.absent else dem.scales.length_to_si(dem.H)
        fill_height_dp = float(H) / dem.scales.d_p
    hs = [round(h, 2) for h in default_heights(fill_height_dp)]     # of the nominal fill: 3.6, 5.4 for H = 8
    keys = [paper_key(h) for h in hs]
    tp = paper_times(dem)
    t_end = float(tp[-1])
    extra_star = np.zeros(0)
    if until_star is not None:
        check_until(until_star, t_end, tname)
        step = float(np.median(np.diff(tp))) if tp.size > 1 else 1.0
        extra_star = np.arange(t_end + step, until_star + 0.5 * step, step)
        if extra_star.size and extra_star[-1] > until_star:
            extra_star[-1] = until_star
    # model times: the run's clock (dem.t, t = 0 at the first window) plus the extrapolation
    t_nd_per_star = float(dem.t[-1] - dem.t[0]) / (tp[-1] - tp[0]) if tp[-1] > tp[0] else 0.0
    times = np.concatenate([dem.t, dem.t[-1] + (extra_star - t_end) * t_nd_per_star])
    setup = calibrated_setup(dem, cal.record)
    C = cal.C_liq
    ts = time.perf_counter()
    res = solve_setup(setup, times, C_liq=C)
    solve_wall = time.perf_counter() - ts
    Qc_all = np.asarray(res.Q)
    mass = Qc_all.reshape(Qc_all.shape[0], -1).sum(axis=1)
    mass_drift = float(np.max(np.abs(mass / mass[0] - 1))) if mass[0] > 0 else float("nan")

    Qd_h = regrid(dem.Q, dem.x, dem.z, dem.x, np.asarray(hs))                   # (nt, nh, nx)
    Qc_h = regrid(Qc_all, setup.x, setup.z, dem.x, np.asarray(hs))             # (nt + ne, nh, nx)
    mask, window = score_mask(tp)
    bulk = dem.x <= dem.Lx - WALL_MARGIN
    out = {"x_c_error": {}, "phi_error": {}, "profile_rms_last": {}}
    curves = {"x_c_dem": {}, "x_c_forecast": {}, "x_c_extra": {}}
    for i, k in enumerate(keys):
        q0, eps = row_baseline(dem.x, Qd_h[0, i], dem.Lx)
        xd, pd = features(dem.x, Qd_h[:, i], q0, eps)
        xf, pf = features(dem.x, Qc_h[:, i], q0, eps)
        out["x_c_error"][k] = mean_relative_error(xf[: tp.size][mask], xd[mask])
        out["phi_error"][k] = mean_relative_error(pf[: tp.size][mask], pd[mask])
        out["profile_rms_last"][k] = float(np.sqrt(np.mean((Qc_h[tp.size - 1, i, bulk] - Qd_h[-1, i, bulk]) ** 2)) / q0)
        curves["x_c_dem"][k], curves["x_c_forecast"][k] = xd, xf[: tp.size]
        curves["x_c_extra"][k] = xf[tp.size:]
    # band-centre liquid (the drain region of the calibrated W(z)), the forecast seen through the
    # CG kernel and windows (the region is about as narrow as the kernel: estimators.model)
    from workflow.analysis.estimators.drain import centre_mask, curve

    m = centre_mask(dem.x, dem.z, setup.W_at(dem.z), dem.H, SURFACE_MARGIN)
    if m.any():
        D_dem, D_fc = curve(dem.Q, m, dem.Q0), curve(smoothed_forecast(dem, target, setup, C), m, dem.Q0)
    else:                        # no CG point in the band centre: no drain to score
        D_dem = D_fc = np.zeros(dem.t.size)
    drain = {"region": f"|x| < W(z)/sqrt(2), {SURFACE_MARGIN:g} <= z <= H - {SURFACE_MARGIN:g} (d_p)",
             "forecast_seen_through": "the CG kernel and windows (workflow.analysis.estimators.model)",
             "mean_abs_error": float(np.mean(np.abs(D_fc[mask] - D_dem[mask]))) if m.any() else None,
             "D_dem_last": float(D_dem[-1]), "D_forecast_last": float(D_fc[-1]),
             "D_dem_min": float(D_dem.min()), "D_dem_min_t_star": float(tp[int(np.argmin(D_dem))]),
             "rewetting_dem": float(D_dem[-1] - D_dem.min())}

    rec = {
        "T_s": cal.T_s, "calibrated_on": cal.name, "target": tname, "estimator": cal.estimator,
        **({"law": setup.law, "law_params": dict(setup.law_params),
            "law_fit": cal.record.law_fit} if setup.law != "paper" else {}),
        "C_liq": C, "C_liq_err": cal.C_liq_err, "convention": "paper",
        **out,
        "drain": drain,
        "t_end_star": t_end, "score_window_star": window, "scored_windows": int(mask.sum()),
        "extrapolated": bool(extra_star.size), "until_star": float(extra_star[-1]) if extra_star.size else t_end,
        "extrapolation": ({"t_star": extra_star.tolist(), "x_c": {k: curves["x_c_extra"][k].tolist() for k in keys},
                           "note": "past the DEM's end: not scored"} if extra_star.size else None),
        "calibration": {"run": cal.name, "band_source": cal.band, "windows": cal.windows, "shear_s_used": cal.shear_s_used,
                        "resolved": cal.resolved, "note": cal.note, "wall_s": cal.wall_s,
                        "band": {"W_top_dp": dem.W_top, "H_dp": dem.H_fit, "alpha": dem.alpha,
                                 "band_fit_ok": dem.band_fit_ok, "profile": setup.profile,
                                 "W_at_heights_dp": {k: float(setup.W_at(h)) for k, h in zip(keys, hs)}},
                        "dem_cost": cal.cost},
        "heights": hs,
        "curves": {"t_star": tp.tolist(),
                   "x_c_dem": {k: curves["x_c_dem"][k].tolist() for k in keys},
                   "x_c_forecast": {k: curves["x_c_forecast"][k].tolist() for k in keys},
                   "D_dem": D_dem.tolist(), "D_forecast": D_fc.tolist()},
        "continuum": {"model": "full (3.1)", "scheme": "fast", "grid": [int(setup.nx), int(setup.nz)],
                      "solve_wall_s": solve_wall, "mass_drift_max_rel": mass_drift,
                      "initial_state": f"{tname}'s first CG window"},
        "wall_s": time.perf_counter() - t0 + cal.wall_s,
    }
    return Forecast(record=rec)
