# SPDX-License-Identifier: GPL-2.0-or-later
"""Which transport law a run requires: every law fitted and scored on held-out data, and the
simplest one that is good enough selected (docs/workflow.md, "Transport laws").

For each run R of the trial (runs of one material: seeds, or a shipped reference) and each law L
(continuum.laws, in the registry's order, the paper's law first: the simplest):

- whole run: L calibrated on all of R's windows and scored on R (workflow.analysis.forecast);
- own seed: L calibrated on R's first T s and its forecast scored on R's windows after t* = 10
  (held out: the calibration windows end before them);
- cross seed: the same calibration scored against every other run of the trial.

Every score has two parts of equal weight: x_c (eq. (4.1), the worse of the two heights' mean
relative errors) and the band-centre liquid D(t) (mean absolute error, in Q0).  A law's held-out
score is the worst of its own-seed and cross-seed forecasts.  A parameter that R's first T s do
not determine (calibrate refuses it by name) is taken from a named prior: its whole-run value on
the *other* runs of the trial (the mean over them), recorded with its provenance; with no other
run the law has no forecast from T s, and the record says so.

Selection: the first law (fewest parameters first) whose held-out x_c error is within
max(XC_TOL, the x_c seed spread) and whose held-out D(t) error is within max(D_TOL, the D(t) seed
spread), the spreads measured between the trial's runs (same windows).  When no law passes, none
is selected: the record names the best (the smallest worst ratio to its tolerances) and by how much
each law falls short.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from continuum import laws
from workflow.errors import UserError

#: the goals (docs/workflow.md, "Transport laws"): x_c within 3 % and D(t) within 0.05 Q0, or the
#: seed spread where the seeds differ by more
XC_TOL = 0.03
D_TOL = 0.05


@dataclass(frozen=True)
class TrialRun:
    path: object      # the run directory (staged for a reference)
    name: str


def _scores(rec: dict) -> dict:
    """x_c (worst height) and D(t) errors of one forecast record, and its curves."""
    xc = [v for v in rec["x_c_error"].values() if v is not None and math.isfinite(v)]
    d = rec["drain"]["mean_abs_error"]
    return {"x_c_error": max(xc) if xc else None, "x_c_error_by_height": rec["x_c_error"],
            "D_error": d, "D_dem_last": rec["drain"]["D_dem_last"], "D_forecast_last": rec["drain"]["D_forecast_last"],
            "C_liq": rec["C_liq"], "C_liq_err": rec["C_liq_err"]}


def seed_spread(records: dict) -> dict:
    """The DEM's own spread between the trial's runs: the largest mean relative x_c(t) difference
    (same windows, per height, t* >= 10) and the largest mean absolute D(t) difference, in Q0."""
    from workflow.analysis.forecast import SCORE_FROM

    curves = {name: rec["curves"] for name, rec in records.items()}
    names = list(curves)
    xc, d = [], []
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            ta, tb = np.asarray(curves[a]["t_star"]), np.asarray(curves[b]["t_star"])
            n = min(ta.size, tb.size)
            m = ta[:n] >= SCORE_FROM
            if not m.any():
                continue
            for k in curves[a]["x_c_dem"]:
                xa, xb = np.asarray(curves[a]["x_c_dem"][k][:n], float), np.asarray(curves[b]["x_c_dem"][k][:n], float)
                ok = m & np.isfinite(xa) & np.isfinite(xb) & (xb > 0)
                if ok.any():
                    xc.append(float(np.mean(np.abs(xa[ok] / xb[ok] - 1))))
            da, db = np.asarray(curves[a]["D_dem"][:n], float), np.asarray(curves[b]["D_dem"][:n], float)
            d.append(float(np.mean(np.abs(da[m] - db[m]))))
    return {"x_c": max(xc) if xc else None, "D": max(d) if d else None, "pairs": len(names) * (len(names) - 1) // 2}


def _forecast(target: TrialRun, cal, name_of_cal: str):
    from workflow.analysis.forecast import forecast

    return forecast(target.path, cal, target_name=target.name).record


def check_T(runs: list[TrialRun], T_s: float) -> None:
    """--calibrate-until T on every run of the trial, before any fit: at least MIN_WINDOWS CG
    windows end by T (workflow.analysis.windows.windows_until) and at least one ends after it (the
    held-out windows the forecasts from T s are scored on); UserError naming the run otherwise."""
    from workflow.analysis.inputs import load
    from workflow.analysis.windows import run_windows, windows_until

    for r in runs:
        win = run_windows(r.path, load(r.path))
        k = windows_until(win, T_s, r.name)
        if k >= len(win.end_s) - 1:
            raise UserError(f"--calibrate-until {T_s:g}: every CG window of {r.name} ends by then (the last at "
                            f"{float(win.end_s[-1]):.4g} s of shear); a law trial scores forecasts from the first T s "
                            f"on the windows after it: give T < {float(win.end_s[-1]):.4g}")


def trial(runs: list[TrialRun], T_s: float, law_names: list[str], *, n_boot: int = 100, log=print) -> dict:
    """The trial's record (laws.json; see the module docstring)."""
    from workflow.analysis.forecast import calibrate_until
    from workflow.analysis.inputs import load
    from workflow.analysis.windows import run_windows

    t0 = time.perf_counter()
    if not runs:
        raise UserError("laws: give at least one run")
    for n in law_names:
        laws.get(n)
    check_T(runs, T_s)
    entries, whole_records = {}, {}
    # whole runs first: their fitted parameters are the priors of the other runs' short fits
    whole = {}
    for law in law_names:
        lw = laws.get(law)
        for r in runs:
            T_all = float(run_windows(r.path, load(r.path)).end_s[-1])       # every window of the run
            try:
                cal = calibrate_until(r.path, T_all, n_boot=n_boot, name=r.name, law=law,
                                      fit_params=lw.shape_names())
            except UserError as exc:
                whole[(law, r.name)] = {"error": str(exc)}
                log(f"laws: {law} on the whole of {r.name}: {exc}")
                continue
            rec = _forecast(r, cal, r.name)
            if law == law_names[0]:
                whole_records[r.name] = rec
            whole[(law, r.name)] = {"params": dict(rec.get("law_params") or {}), "law_fit": rec.get("law_fit"),
                                    **_scores(rec)}
            log(f"laws: {law} on the whole of {r.name}: x_c {whole[(law, r.name)]['x_c_error']:.3g}, "
                f"D {whole[(law, r.name)]['D_error']:.3g}")
    spread = seed_spread(whole_records) if len(runs) > 1 else {"x_c": None, "D": None, "pairs": 0}
    for law in law_names:
        lw = laws.get(law)
        e = {"parameters": [s.name for s in lw.specs()], "summary": lw.summary, "section": lw.section,
             "whole_run": {r.name: whole[(law, r.name)] for r in runs}, "own_seed": {}, "cross_seed": {}}
        for r in runs:
            fixed, prior = {}, None
            if lw.data_over_run:           # its data come from the whole run: no honest forecast from T s
                e["own_seed"][r.name] = {"error": f"law {law} follows data measured over the whole run; "
                                                  "it explains a run, it cannot forecast one", "prior": None}
                continue
            try:
                cal = calibrate_until(r.path, T_s, n_boot=n_boot, name=r.name, law=law, fit_params=lw.shape_names())
            except UserError as exc:
                others = [o for o in runs if o.name != r.name and "params" in whole[(law, o.name)]]
                if not lw.shape_names() or not others:
                    e["own_seed"][r.name] = {"error": str(exc), "prior": None}
                    log(f"laws: {law} from {T_s:g} s of {r.name}: {exc} (no prior)")
                    continue
                fixed = {n: float(np.mean([whole[(law, o.name)]["params"][n] for o in others]))
                         for n in lw.shape_names()}
                prior = {"params": fixed, "from": [f"{o.name} (whole run)" for o in others], "why": str(exc)}
                cal = calibrate_until(r.path, T_s, n_boot=n_boot, name=r.name, law=law, law_params=fixed)
            rec = _forecast(r, cal, r.name)
            e["own_seed"][r.name] = {"params": dict(rec.get("law_params") or {}), "law_fit": rec.get("law_fit"),
                                     "prior": prior, **_scores(rec)}
            for o in runs:
                if o.name != r.name:
                    e["cross_seed"][f"{r.name}->{o.name}"] = _scores(_forecast(o, cal, r.name))
            s = e["own_seed"][r.name]
            log(f"laws: {law} from {T_s:g} s of {r.name}: x_c {s['x_c_error']:.3g}, D {s['D_error']:.3g}"
                + (" (prior)" if prior else ""))
        held = [v for v in list(e["own_seed"].values()) + list(e["cross_seed"].values()) if "x_c_error" in v]
        e["held_out"] = {"diagnostic_only": bool(lw.data_over_run),
                         "x_c_error": max((v["x_c_error"] for v in held if v["x_c_error"] is not None), default=None),
                         "D_error": max((v["D_error"] for v in held if v["D_error"] is not None), default=None),
                         "forecasts": len(held), "complete": len(held) == len(runs) ** 2}
        entries[law] = e
    xtol = max(XC_TOL, spread["x_c"] or 0.0)
    dtol = max(D_TOL, spread["D"] or 0.0)
    ratios = {}
    for law, e in entries.items():
        h = e["held_out"]
        if h["x_c_error"] is None or h["D_error"] is None or not h["complete"]:
            ratios[law] = None
            continue
        ratios[law] = max(h["x_c_error"] / xtol, h["D_error"] / dtol)
        e["held_out"]["ratio_to_tolerance"] = ratios[law]
        e["held_out"]["passes"] = ratios[law] <= 1.0
    chosen = next((law for law in law_names if ratios.get(law) is not None and ratios[law] <= 1.0), None)
    scored = {k: v for k, v in ratios.items() if v is not None}
    best = min(scored, key=scored.get) if scored else None
    if chosen:
        reason = (f"{chosen} is the simplest law whose held-out forecasts from the first {T_s:g} s are within "
                  f"x_c {xtol:.3g} and D(t) {dtol:.3g} Q0 (x_c {entries[chosen]['held_out']['x_c_error']:.3g}, "
                  f"D {entries[chosen]['held_out']['D_error']:.3g})")
    else:
        reason = ("no law's held-out forecasts from the first {:g} s are within x_c {:.3g} and D(t) {:.3g} Q0; "
                  .format(T_s, xtol, dtol) + (f"the best is {best} ({scored[best]:.2f}x its tolerances); " if best else "")
                  + "; ".join(f"{k} {v:.2f}x" for k, v in scored.items()))
    return {"schema": "wetshear-laws/1", "runs": [r.name for r in runs], "T_s": T_s, "laws": law_names,
            "tolerance": {"x_c": xtol, "D": dtol, "x_c_goal": XC_TOL, "D_goal": D_TOL},
            "seed_spread": spread, "entries": entries,
            "selection": {"law": chosen, "best": best, "reason": reason, "ratios": ratios},
            "definitions": {"x_c_error": "worst height's mean relative x_c(t) error, t* >= 10 (workflow.analysis.forecast)",
                            "D_error": "mean absolute error of the band-centre liquid D(t)/Q0, same windows",
                            "held_out": "worst of the own-seed and cross-seed forecasts from the first T s",
                            "seed_spread": "largest difference between two runs' DEM curves, same windows"},
            "wall_s": time.perf_counter() - t0}
