# SPDX-License-Identifier: GPL-2.0-or-later
"""Fit the closure (docs/sensitivity.md, "The closure"): one Gaussian process per score
(workflow.closure.gp) over the design's box, trained on the design's and the one-at-a-time
sweep's points (the design's held-out points kept out), with its leave-one-out check, its
held-out check and the Sobol' indices of its mean."""
from __future__ import annotations

import math
import platform
import time
from pathlib import Path

import numpy as np

from workflow.closure import data as dt
from workflow.closure import gp
from workflow.closure.record import SCHEMA, seal
from workflow.closure.sobol import sobol_indices

#: W within this many d_p counts as a hit (the issue's goal)
W_TOL_DP = 0.15


def fit_closure(design_files, sweep_files) -> dict:
    from workflow.code_version import code_record

    t0 = time.perf_counter()
    t = dt.table([Path(p) for p in design_files], [Path(p) for p in sweep_files])
    roles = np.array(t.roles)
    targets = {}
    for target, kind in dt.TARGETS.items():
        X, y, idx = dt.observations(t, target)
        if X.size == 0:
            targets[target] = {"kind": kind, "error": "no run scores it"}
            continue
        train = roles[idx] != "holdout"
        Xt, yt, it = X[train], y[train], idx[train]
        if len(np.unique(it)) < 4:
            targets[target] = {"kind": kind, "error": f"{len(np.unique(it))} training points"}
            continue
        model = gp.fit(Xt, yt)
        sigma = gp.pooled_seed_sigma(yt, it)
        loo = gp.leave_one_out(Xt, yt, it, sigma)
        for r in loo["points"]:
            r["name"] = t.names[r["point"]]
            r["role"] = t.roles[r["point"]]
        hold = []
        for i in np.unique(idx[~train]):
            xi = X[idx == i][:1]
            mean = float(np.mean(y[idx == i]))
            pred = float(model.predict(xi)[0])
            hold.append({"name": t.names[i], "observed": mean, "predicted": pred,
                         "predicted_sd": float(gp.latent_sd(model, xi)[0]), "error": pred - mean,
                         "within_2_seed_sigma": gp.within_2_sigma(pred - mean, sigma)})
        entry = {"kind": kind, "theta": model.kernel_.theta.tolist(), "kernel": str(model.kernel_),
                 "X": Xt.tolist(), "y": yt.tolist(), "point": it.tolist(), "seed_sigma": sigma,
                 "loo": {**loo, "design_fraction_within_2_seed_sigma": _frac(loo["points"], "design")},
                 "holdout": {"points": hold, "fraction_within_2_seed_sigma": _frac(hold, None)}}
        if kind == "linear" and target.startswith("W_"):
            entry["loo"]["fraction_within_W_tol"] = _frac_tol(loo["points"], W_TOL_DP)
            entry["holdout"]["fraction_within_W_tol"] = _frac_tol(hold, W_TOL_DP) if hold else None
        entry["sobol"] = sobol_indices(lambda u: model.predict(u), len(t.box.parameters), n=2048)
        targets[target] = entry
    import json

    first = json.loads(Path(design_files[0]).read_text(encoding="utf-8"))
    doc = {"schema": SCHEMA, "base": first["base"], "shear_s": first.get("shear_s"), "box": t.box.to_json(),
           "targets": targets,
           "points": [{"name": n, "role": r, "u": u.tolist(), "direction": d}
                      for n, r, u, d in zip(t.names, t.roles, t.u, t.directions)],
           "left_out": [{"name": n, "why": w} for n, w in t.left_out], "inputs": t.inputs,
           "goals": {"C_loo_fraction": 0.8, "W_tol_dp": W_TOL_DP},
           "provenance": {"code": code_record(), "machine": {"node": platform.node(), "python": platform.python_version()},
                          "wall_s": time.perf_counter() - t0}}
    return seal(doc)


def _frac(rows, role):
    """The fraction of ``rows`` (of ``role``; None: all) within 2 seed sigma; None when none is
    known (no rows, or no seed sigma: a design of one seed a point)."""
    v = [r["within_2_seed_sigma"] for r in rows
         if (role is None or r.get("role") == role) and r["within_2_seed_sigma"] is not None]
    return float(np.mean(v)) if v else None


def _frac_tol(rows, tol):
    v = [abs(r["error"]) <= tol for r in rows if math.isfinite(r["error"])]
    return float(np.mean(v)) if v else None
