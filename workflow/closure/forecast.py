# SPDX-License-Identifier: GPL-2.0-or-later
"""A forecast with no DEM of the material: C_liq* and W(z) from the closure, the continuum solved
on a run's cell from its initial state, scored against that run's DEM (docs/sensitivity.md,
"The closure").

The run gives only its cell, its initial CG window (the settled bed before any shear) and, for the
score, its DEM; nothing it measured under shear enters.  W(z): the (2.1) profile (docs/model.md
eq. (2.1)) through the predicted W(3.6) and W(5.4) with H the run's fill height:
alpha = ln(W2/W1) / ln(g2/g1), W_top = W1 / g1^alpha, g(z) = 1 - (1 - z/H)^2.  The law is the
paper's (the closure predicts its C)."""
from __future__ import annotations

import math
import re
import time
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from workflow import layout
from workflow.errors import UserError


def band_through(W1: float, W2: float, z1: float, z2: float, H: float) -> tuple[float, float]:
    """(W_top, alpha) of (2.1) through (z1, W1) and (z2, W2), H the fill height (all in d_p)."""
    g1, g2 = 1 - (1 - z1 / H) ** 2, 1 - (1 - z2 / H) ** 2
    if not (0 < g1 < g2 <= 1 and W1 > 0 and W2 > 0):
        raise UserError(f"closure forecast: W(z) through z = {z1:g}, {z2:g} in a bed of height {H:g} d_p is undefined")
    alpha = math.log(W2 / W1) / math.log(g2 / g1)
    return W1 / g1 ** alpha, alpha


def check_until_memory(target: Path, until_star: float, name: str) -> None:
    """--until TSTAR checked before the work (as `wetshear forecast --calibrate-until` checks it,
    workflow/memory.py): the forecast keeps the continuum at every output time to TSTAR, one per CG
    window interval past the run's end, on the calibration's grid."""
    import inspect

    from workflow.analysis.calibrate import calibrate
    from workflow.analysis.forecast import check_until, paper_times
    from workflow.analysis.inputs import load
    from workflow.memory import require_output_times

    tp = paper_times(load(target))
    check_until(until_star, float(tp[-1]), name)
    step = float(np.median(np.diff(tp))) if tp.size > 1 else 1.0
    extra = (until_star - float(tp[-1])) / step if step > 0 else float("inf")
    grid = {k: inspect.signature(calibrate).parameters[k].default for k in ("nx", "nz")}
    require_output_times(tp.size + extra, grid["nx"], grid["nz"],
                         f"--until {until_star:g} ({extra:.3g} output times past t* = {float(tp[-1]):.4g}, one per "
                         f"{step:.3g} of t*, on {grid['nx']} x {grid['nz']} cells)", "give an earlier --until")


def closure_forecast(target: Path, target_name: str, doc: dict, path: Path, *, extrapolate: bool = False,
                     until_star: float | None = None) -> dict:
    from workflow.analysis.forecast import WindowCalibration, forecast
    from workflow.closure.predict import coordinates, predict
    from workflow.records import FitRecord, RunRecord, SetupRecord

    t0 = time.perf_counter()
    rj = RunRecord.from_json(layout.run_json(target))
    scene = rj.scene
    if not scene:
        raise UserError(f"{layout.run_json(target)}: names no scene; the closure predicts a scene's material")
    if not isinstance(scene, str) or not re.fullmatch(r"[A-Za-z0-9_-][A-Za-z0-9_.-]*", scene):
        raise UserError(f"{layout.run_json(target)}: scene {scene!r} is not a scene name (dem_inputs/scenes/NAME.toml); "
                        "the closure reads only a shipped scene's material")
    if until_star is not None:
        check_until_memory(target, until_star, target_name)
    u, values, warn = coordinates(doc, scene, doc["base"], extrapolate)
    pr = predict(doc, u)
    C, W1, W2 = ((pr.get(k) or {}).get("value") for k in ("C_liq_field", "W_z3.6", "W_z5.4"))
    if None in (C, W1, W2):
        raise UserError(f"{path}: the closure has no prediction of C_liq*, W(3.6) or W(5.4)")
    d_p = float(rj.require("d_p"))
    H_dp = float(rj.H) / d_p if rj.H is not None else 8.0
    W_top, alpha = band_through(W1, W2, 3.6, 5.4, H_dp)
    own = FitRecord.from_json(layout.fit_file(target))
    z0 = own.origin
    zs = np.asarray(own.z if own.z is not None else [], float)
    hs = np.clip((zs - z0) / d_p, 0.0, H_dp)
    W_rows = (W_top * (1 - (1 - hs / H_dp) ** 2) ** alpha * d_p).tolist()
    fit = replace(own, W=W_rows, W_err=None, W_top=W_top * d_p, H=H_dp * d_p, alpha=alpha, W_top_err=None,
                  H_err=None, alpha_err=None, band_fit_ok=True,
                  band_fit_note=f"W(z) from the closure {path} (W(3.6) {W1:.3g}, W(5.4) {W2:.3g} d_p), not the DEM's",
                  source=f"closure {path}")
    setup = SetupRecord(nx=120, nz=48, Lx=0.0, H=0.0, V=0.0, Q0=0.0, W_top=0.0, H_fit=0.0, alpha=0.0, W_min=1.5,
                        convention="paper", initial="dem", profile="fit21")
    cal = WindowCalibration(run=Path(target), name=f"closure:{scene}", T_s=0.0, estimator="closure", C_liq=float(C),
                            C_liq_err=float(0.5 * (pr["C_liq_field"]["interval_2sd"][1] - pr["C_liq_field"]["interval_2sd"][0]) / 2),
                            resolved=True, note="; ".join(warn), fit=fit.to_json(), band="closure",
                            record=SimpleNamespace(setup=setup, law_fit=None), windows=0, shear_s_used=0.0,
                            cost={"shear_s": 0.0, "note": "no DEM of the material: the closure's prediction"},
                            wall_s=time.perf_counter() - t0)
    rec = forecast(target, cal, until_star=until_star, target_name=target_name).record
    rec["closure"] = {"file": str(path), "sha256": doc["sha256"], "scene": scene, "values": values, "warnings": warn,
                      "prediction": pr, "band": {"W_top_dp": W_top, "alpha": alpha, "H_dp": H_dp},
                      "uses_of_the_target": "its cell, its initial CG window and (for the score) its DEM"}
    return rec
