# SPDX-License-Identifier: GPL-2.0-or-later
"""How much DEM is enough: the forecast error against the length of the calibration run
(docs/workflow.md, "How much DEM is enough"; workflow.analysis.forecast does one forecast).

For the seed runs of one scene (the targets) and every calibration length T and estimator:
- own: calibrate on the first T s of a seed and forecast that seed's whole run;
- cross_seed: the same calibration forecasts every other seed's run (the out-of-sample test: a
  user's own run is one seed, its noise is not the target's);
- against the mean: the forecast of a seed scored against the x_c(t) averaged over the seeds;
- cheap_cell: calibrations on whole runs of a cheaper cell (another width or periodic length of
  the same particles and shear) forecasting every seed.
Beside each error the seed spread: the mean relative difference of x_c(t) between two seeds over
the same windows (the largest over pairs), below which no forecast of one seed can be judged.
The cost of each calibration is the DEM it needs (workflow.analysis.forecast.dem_cost).

The record (forecast.json) holds every forecast (``forecasts``), the worst errors per estimator
and T (``x_c_error``: own seeds; ``cross_seed``; ``vs_mean``), the ``cost`` per T, the spread, the
curves of the figure, and the ``choice``: the calibration that forecasts best at the least DEM.
"""
from __future__ import annotations

import itertools
import math
import time
from pathlib import Path

import numpy as np

from workflow.analysis.compare import mean_relative_error
from workflow.analysis.forecast import calibrate_until, forecast, score_mask
from workflow.errors import UserError

SCHEMA = "wetshear-forecast-trade/1"
#: the goal of docs/workflow.md "How much DEM is enough": a forecast from at most this fraction
#: of the run's DEM within GOAL_ERROR in x_c (or within the seed spread where that is larger)
GOAL_DEM_FRACTION = 0.10    # of the run's shear time (the fill and settle before it are ~1 % of paper72)
GOAL_ERROR = 0.03
#: the band-centre liquid D(t) weighs as much as x_c (docs/workflow.md "Transport laws"): its goal,
#: a mean absolute error in Q0 (or the D(t) seed spread where that is larger)
GOAL_D_ERROR = 0.05


def _worst(d: dict) -> float:
    vals = [v for v in d.values() if v is not None and math.isfinite(v)]
    return max(vals) if vals else float("nan")


def _entry(fc: dict, kind: str, cal, target_seed, xc_mean: dict | None, mask_windows) -> dict:
    """One row of ``forecasts`` from a forecast record."""
    vs_mean = None
    if xc_mean is not None:
        m = mask_windows
        vs_mean = {k: mean_relative_error(np.asarray(fc["curves"]["x_c_forecast"][k])[m], np.asarray(xc_mean[k])[m])
                   for k in fc["x_c_error"]}
    return {"kind": kind, "calibrated_on": cal.name, "law": fc.get("law", "paper"),
            "target": fc["target"], "target_seed": target_seed, "T_s": cal.T_s, "shear_s_used": cal.shear_s_used,
            "estimator": cal.estimator, "band": cal.band, "C_liq": fc["C_liq"], "C_liq_err": fc["C_liq_err"],
            "resolved": cal.resolved, "x_c_error": fc["x_c_error"], "x_c_error_vs_mean": vs_mean,
            "x_c_error_worst": _worst(fc["x_c_error"]), "phi_error": fc["phi_error"],
            "profile_rms_last": fc["profile_rms_last"], "drain_mean_abs_error": fc["drain"]["mean_abs_error"],
            "D_dem_last": fc["drain"]["D_dem_last"], "D_forecast_last": fc["drain"]["D_forecast_last"],
            "W_at_heights_dp": fc["calibration"]["band"]["W_at_heights_dp"], "dem_cost": cal.cost}


def seed_spread(curves: list[dict], mask) -> dict:
    """{height: largest mean relative difference of x_c(t) between two seeds} over ``mask``."""
    keys = list(curves[0])
    out = {}
    for k in keys:
        diffs = [mean_relative_error(np.asarray(a[k])[mask], np.asarray(b[k])[mask])
                 for a, b in itertools.combinations(curves, 2)]
        out[k] = max(diffs) if diffs else None
    return out


def D_seed_spread(curves: list, mask) -> float | None:
    """Largest mean absolute difference of the band-centre liquid D(t)/Q0 between two seeds over ``mask``."""
    diffs = [float(np.mean(np.abs(np.asarray(a)[mask] - np.asarray(b)[mask]))) for a, b in itertools.combinations(curves, 2)]
    return max(diffs) if diffs else None


def trade(targets: list[tuple[Path, str, int]], T_list: list[float], estimators: list[str], *,
          cheap: list[tuple[Path, str, int]] = (), n_boot: int = 100, band_check: bool = True,
          progress=print, laws: tuple = ("paper",)) -> dict:
    """The forecast trade over ``targets`` [(run dir, name, seed)], calibration lengths ``T_list``
    (s of shear; those that do not fit a run are listed in ``skipped``), ``estimators`` and the
    whole runs of ``cheap`` cells.  ``band_check``: also the field forecasts with the calibration
    run's whole-run W(z) (what the later windows add to the band).  ``laws``: the transport laws
    (continuum.laws) each calibration is made with, the paper's first; a law's parameters besides
    C_liq are fitted on the same windows (a calibration that cannot determine them is skipped)."""
    if not targets:
        raise UserError("forecast-trade: give at least one target run")
    t_start = time.perf_counter()
    from continuum import laws as law_registry

    if not laws or laws[0] != "paper":
        raise UserError("forecast-trade: the laws start with paper (the reference every other law is set against)")
    rows, skipped, cals, extra = [], [], {}, {}
    for (run, name, seed), T, est in itertools.product(targets, T_list, estimators):
        for band in (("window", "run") if band_check and est == "field" else ("window",)):
            try:
                cal = calibrate_until(run, T, estimator=est, n_boot=n_boot, name=name, band=band)
            except UserError as exc:
                if band == "window":
                    skipped.append({"run": name, "T_s": T, "estimator": est, "why": str(exc)})
                break
            cals[(name, T, est, band)] = cal
            progress(f"forecast-trade: calibrated {name} T = {T:g} s {est} ({band} band): C* = {cal.C_liq:.4g}"
                     + ("" if cal.resolved else f" ({cal.note})"))
        for law in laws[1:]:                 # the law axis: the same windows, another law
            lw = law_registry.get(law)
            try:
                cal = calibrate_until(run, T, estimator=est, n_boot=n_boot, name=name, law=law,
                                      fit_params=lw.shape_names())
            except UserError as exc:
                skipped.append({"run": name, "T_s": T, "estimator": est, "law": law, "why": str(exc)})
                continue
            extra[(name, T, est, law)] = cal
            progress(f"forecast-trade: calibrated {name} T = {T:g} s {est} law {law}: C* = {cal.C_liq:.4g}")
    # the whole runs as calibrations too (today's headline C_liq), field estimator
    from workflow.analysis.windows import run_windows
    from workflow.analysis.inputs import load

    whole = {}
    for run, name, seed in targets:
        end = float(run_windows(run, load(run)).end_s[-1])
        whole[name] = end
        if (name, end, "field", "window") not in cals:
            cals[(name, end, "field", "window")] = calibrate_until(run, end, estimator="field", n_boot=n_boot, name=name)
    for run, name, seed in cheap:
        end = float(run_windows(run, load(run)).end_s[-1])
        for est in estimators:
            try:
                cals[(name, end, est, "cheap")] = calibrate_until(run, end, estimator=est, n_boot=n_boot, name=name)
            except UserError as exc:
                skipped.append({"run": name, "T_s": end, "estimator": est, "why": str(exc)})

    # x_c(t) of every target's DEM (the same for every forecast of it) and their mean
    seeds_of = {name: seed for _, name, seed in targets}
    base = {}      # the own forecast of each whole-run calibration (reused in the loop below)
    for (run, name, seed) in targets:
        cal = cals[(name, whole[name], "field", "window")]
        base[name] = forecast(run, cal, target_name=name).record
    t_ref = np.asarray(base[targets[0][1]]["curves"]["t_star"])
    same_t = all(np.allclose(np.asarray(b["curves"]["t_star"]), t_ref, rtol=1e-6) for b in base.values())
    keys = list(base[targets[0][1]]["x_c_error"])
    mask = score_mask(t_ref)[0]
    xc_mean = ({k: np.mean([b["curves"]["x_c_dem"][k] for b in base.values()], axis=0) for k in keys}
               if same_t and len(targets) > 1 else None)
    spread = seed_spread([b["curves"]["x_c_dem"] for b in base.values()], mask) if same_t and len(targets) > 1 else {}

    for (cname, T, est, band), cal in cals.items():
        for run, tname, tseed in targets:
            if band == "cheap":
                kind = "cheap_cell"
            elif tname == cname:
                kind = "own"
            elif band == "window":
                kind = "cross_seed"
            else:
                continue                      # the whole-run band check is an own-seed measure
            try:
                fc = (base[tname] if (cname, T, est, band) == (tname, whole[tname], "field", "window")
                      else forecast(run, cal, target_name=tname).record)
            except UserError as exc:
                skipped.append({"run": cname, "target": tname, "T_s": T, "estimator": est, "why": str(exc)})
                continue
            e = _entry(fc, kind, cal, tseed, xc_mean, mask)
            e["whole_run"] = band != "cheap" and math.isclose(T, whole[cname])
            e["seed_spread"] = spread
            e["calibration_seed"] = seeds_of.get(cname)
            rows.append(e)
            if kind == "own" and band == "window" and est == "field" and tname == targets[0][1]:
                base.setdefault("_figure", {})[T] = fc["curves"]
        progress(f"forecast-trade: forecasts from {cname} T = {T:g} s {est} ({band})")
    for (cname, T, est, law), cal in extra.items():
        for run, tname, tseed in targets:
            try:
                fc = forecast(run, cal, target_name=tname).record
            except UserError as exc:
                skipped.append({"run": cname, "target": tname, "T_s": T, "estimator": est, "law": law, "why": str(exc)})
                continue
            e = _entry(fc, "own" if tname == cname else "cross_seed", cal, tseed, xc_mean, mask)
            e["whole_run"] = False
            e["seed_spread"] = spread
            e["calibration_seed"] = seeds_of.get(cname)
            e["law_params"], e["law_fit"] = fc.get("law_params"), fc.get("law_fit")
            rows.append(e)
    d_spread = (D_seed_spread([b["curves"]["D_dem"] for b in base.values()], mask)
                if same_t and len(targets) > 1 else None)
    return summarise(rows, skipped, targets, T_list, estimators, spread, base, keys, whole,
                     time.perf_counter() - t_start, laws=laws, d_spread=d_spread)


def summarise(rows, skipped, targets, T_list, estimators, spread, base, keys, whole, wall, laws=("paper",),
              d_spread=None) -> dict:
    """The forecast.json record of the rows (see the module docstring)."""
    def worst(kind, est, T, band="window", key="x_c_error", law="paper"):
        vals = [(_worst(r[key]) if isinstance(r[key], dict) else r[key]) for r in rows
                if r["kind"] == kind and r["estimator"] == est and r["band"] == band and r.get("law", "paper") == law
                and math.isclose(r["T_s"], T) and not r["whole_run"] and r[key] is not None and r[key] != {}]
        vals = [v for v in vals if v is not None and math.isfinite(v)]
        return max(vals) if vals else None

    table = {est: {f"{T:g}": worst("own", est, T) for T in T_list} for est in estimators}
    cross = {est: {f"{T:g}": worst("cross_seed", est, T) for T in T_list} for est in estimators}
    vs_mean = {est: {f"{T:g}": worst("own", est, T, key="x_c_error_vs_mean") for T in T_list} for est in estimators}
    band_run = {f"{T:g}": worst("own", "field", T, band="run") for T in T_list}
    by_law = {law: {key: {est: {f"{T:g}": worst(kind, est, T, key=col, law=law) for T in T_list} for est in estimators}
                    for key, kind, col in (("x_c_error", "own", "x_c_error"), ("cross_seed", "cross_seed", "x_c_error"),
                                           ("D_error", "own", "drain_mean_abs_error"),
                                           ("D_cross_seed", "cross_seed", "drain_mean_abs_error"))}
              for law in laws}
    cost = {}
    for r in rows:
        if r["kind"] == "own" and r["band"] == "window":
            c = r["dem_cost"]
            cost.setdefault(f"{r['T_s']:g}", {}).setdefault(r["calibrated_on"], c)
    whole_rows = [r for r in rows if r["whole_run"] and r["kind"] in ("own", "cross_seed")]
    cheap_rows = [r for r in rows if r["kind"] == "cheap_cell"]
    fig = base.pop("_figure", {})
    first = targets[0][1]
    b0 = base[first]
    figure = {"target": first, "t_star": b0["curves"]["t_star"], "x_c_dem": b0["curves"]["x_c_dem"],
              "D_dem": b0["curves"]["D_dem"],
              "forecasts": {f"{T:g}": {"x_c": c["x_c_forecast"], "D": c["D_forecast"]} for T, c in sorted(fig.items())},
              "whole_run_T_s": whole[first]}
    out = {"schema": SCHEMA, "seeds": [s for _, _, s in targets], "runs": [n for _, n, _ in targets],
           "T_s": [float(T) for T in T_list], "estimators": list(estimators), "heights": keys,
           "x_c_error": table, "cross_seed": cross, "vs_mean": vs_mean, "band_from_whole_run": band_run,
           "seed_spread": spread, "D_seed_spread": d_spread, "laws": list(laws), "by_law": by_law, "cost": cost,
           "whole_run": [{k: r[k] for k in ("kind", "calibrated_on", "target", "T_s", "C_liq", "C_liq_err", "x_c_error",
                                            "phi_error", "drain_mean_abs_error", "D_dem_last", "D_forecast_last",
                                            "dem_cost")}
                         for r in whole_rows],
           "cheap_cell": cheap_rows, "forecasts": rows, "skipped": skipped, "figure": figure,
           "definitions": {
               "x_c_error": "worst over heights and own seeds of the mean relative x_c(t) error, t* in "
                            "[10, t_end] (workflow.analysis.forecast)",
               "cross_seed": "the same, calibrated on one seed and scored against another",
               "vs_mean": "own-seed forecasts scored against the x_c(t) averaged over the seeds",
               "seed_spread": "largest mean relative x_c(t) difference between two seeds, same windows",
               "band_from_whole_run": "field forecasts with the calibration run's whole-run W(z) instead of "
                                      "the calibration windows' own",
               "cost": "the DEM each calibration needs (fill, settle and shear to T; wall prorated)",
               "D_error": "the band-centre liquid D(t)/Q0: worst over own seeds of its mean absolute error, same "
                          "windows (by_law: per transport law; D_cross_seed: calibrated on another seed)",
               "D_seed_spread": "largest mean absolute D(t)/Q0 difference between two seeds, same windows"},
           "wall_s": wall}
    out["choice"] = choose(out, GOAL_ERROR, GOAL_D_ERROR)
    out["goal"] = goal(out)
    return out


def candidates(doc: dict) -> list[dict]:
    """Every calibration route of a forecast.json with its cost and worst error (own seeds and
    cross-seed included): one per (estimator, T), and one per cheap-cell estimator."""
    out = []
    by_law = doc.get("by_law") or {"paper": {"x_c_error": doc["x_c_error"], "cross_seed": doc["cross_seed"]}}
    rows = doc.get("forecasts") or []
    for law, tables in by_law.items():
        for est, by_T in tables["x_c_error"].items():
            for T, err in by_T.items():
                cross = tables["cross_seed"].get(est, {}).get(T)
                errs = [e for e in (err, cross) if e is not None]
                costs = doc["cost"].get(T, {})
                if not errs or not costs:
                    continue
                # D(t) of the same forecasts (older trades hold it per row only)
                ds = [r.get("drain_mean_abs_error") for r in rows if r.get("law", "paper") == law
                      and r["estimator"] == est and r["band"] == "window" and not r["whole_run"]
                      and r["kind"] in ("own", "cross_seed") and f"{r['T_s']:g}" == T]
                ds = [d for d in ds if d is not None and math.isfinite(d)]
                c = max(costs.values(), key=lambda c: c["particle_steps"])
                out.append({"route": f"first {T} s, {est}" + ("" if law == "paper" else f", law {law}"), "T_s": float(T),
                            "estimator": est, "law": law, "error": max(errs), "own": err, "cross_seed": cross,
                            "D_error": max(ds) if ds else None,
                            "particle_steps": c["particle_steps"], "wall_s": c["wall_s"], "shear_s": c["shear_s"]})
    by_est = {}
    for r in doc.get("cheap_cell", []):
        if r["resolved"]:
            by_est.setdefault((r["calibrated_on"], r["estimator"]), []).append(r)
    cells = {}
    for (name, est), rs in by_est.items():
        cells.setdefault(est, []).append((name, rs))
    for est, lst in cells.items():
        errs = [r["x_c_error_worst"] for _, rs in lst for r in rs]
        ds = [r.get("drain_mean_abs_error") for _, rs in lst for r in rs]
        ds = [d for d in ds if d is not None and math.isfinite(d)]
        costs = [rs[0]["dem_cost"] for _, rs in lst]
        c = max(costs, key=lambda c: c["particle_steps"])
        out.append({"route": f"cheap cell {', '.join(n for n, _ in lst)} (whole runs), {est}", "T_s": None,
                    "estimator": est, "law": "paper", "error": max(errs), "own": None, "cross_seed": None,
                    "D_error": max(ds) if ds else None,
                    "particle_steps": c["particle_steps"], "wall_s": c["wall_s"], "shear_s": c["shear_s"]})
    return sorted(out, key=lambda r: (r["particle_steps"], r["error"]))


def choose(doc: dict, tolerance: float, d_tolerance: float | None = None) -> dict:
    """The cheapest route (least particle-steps) whose worst x_c error is <= ``tolerance`` and whose
    worst band-centre liquid error D(t)/Q0 is <= ``d_tolerance`` (default: ``tolerance``: D(t)
    weighs as much as x_c); a route with no D(t) score does not pass."""
    if not (isinstance(tolerance, (int, float)) and math.isfinite(tolerance) and tolerance >= 0):
        raise UserError(f"--tolerance must be a finite number >= 0, got {tolerance!r}")
    d_tol = tolerance if d_tolerance is None else d_tolerance
    if not (isinstance(d_tol, (int, float)) and math.isfinite(d_tol) and d_tol >= 0):
        raise UserError(f"D(t) tolerance must be a finite number >= 0, got {d_tol!r}")
    cands = candidates(doc)
    ok = [c for c in cands if c["error"] <= tolerance and c.get("D_error") is not None and c["D_error"] <= d_tol]
    spread = _worst(doc.get("seed_spread") or {})
    best = min(cands, key=lambda c: max(c["error"] / max(tolerance, 1e-12),
                                        (c["D_error"] if c.get("D_error") is not None else math.inf) / max(d_tol, 1e-12)),
               default=None)
    both = f"x_c within {tolerance:g} and D(t) within {d_tol:g} Q0"
    if not ok:
        return {"route": None, "tolerance": tolerance, "D_tolerance": d_tol, "seed_spread": spread, "candidates": cands,
                "reason": f"no calibration route forecasts {both} (worst height, worst seed, cross-seed included)"
                          + (f"; the best is {best['route']} (x_c {best['error']:.3g}, D "
                             + (f"{best['D_error']:.3g}" if best.get("D_error") is not None else "not scored") + ")"
                             if best else "")
                          + (f"; the seeds differ by {spread:.3g} in x_c" if math.isfinite(spread) else "")}
    c = ok[0]
    return {**c, "tolerance": tolerance, "D_tolerance": d_tol, "seed_spread": spread, "candidates": cands,
            "reason": f"{c['route']} is the cheapest route ({c['particle_steps']:.3g} particle-steps) that forecasts "
                      f"{both}: x_c {c['error']:.3g}, D {c['D_error']:.3g} (worst height, worst seed, cross-seed "
                      "included)" + (f"; the seeds differ by {spread:.3g} in x_c" if math.isfinite(spread) else "")}


def goal(doc: dict) -> dict:
    """Whether a calibration on at most GOAL_DEM_FRACTION of the run forecasts within GOAL_ERROR
    (or the seed spread where larger), own seeds and cross-seed, for some estimator."""
    whole = {r["calibrated_on"]: r["dem_cost"]["shear_s"] for r in doc["whole_run"]}
    full = max(whole.values()) if whole else float("nan")
    tol = max(GOAL_ERROR, _worst(doc.get("seed_spread") or {}) if doc.get("seed_spread") else 0.0)
    d_tol = max(GOAL_D_ERROR, doc.get("D_seed_spread") or 0.0)
    met = []
    for c in candidates(doc):
        if c["T_s"] is None or not math.isfinite(full):
            continue
        frac = c["shear_s"] / full
        if frac <= GOAL_DEM_FRACTION + 1e-9 and c["own"] is not None and c["cross_seed"] is not None:
            met.append({**c, "dem_fraction": frac,
                        "met": c["error"] <= tol and c.get("D_error") is not None and c["D_error"] <= d_tol})
    return {"dem_fraction_max": GOAL_DEM_FRACTION, "error_max": GOAL_ERROR, "D_error_max": GOAL_D_ERROR,
            "tolerance_used": tol, "D_tolerance_used": d_tol, "routes": met, "met": any(r["met"] for r in met)}
