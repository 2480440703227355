# SPDX-License-Identifier: GPL-2.0-or-later
"""sweep.json from the scores of every run: each point's scores as means over its seeds with
their seed spread, and the elasticities d ln(score) / d ln(parameter) (docs/sensitivity.md).

Schema (``SCHEMA``)::

    {"schema", "base": SCENE, "shear_s": S, "seeds": [...],
     "points": [{"name", "parameter", "value", "token", "seeds", "runs",
                 "scores": {KEY: mean, "direction": ...}, "spread": {KEY: seed std}, "n": {KEY: seeds with a value},
                 "values": {KEY: [per seed]}, "direction": ..., "unresolved": {KEY: [why, ...]}}],
     "base_values": {parameter: the base scene's value},
     "elasticities": {parameter: {KEY: {"elasticity", "err", "resolved", "points"}}},
     "paper_regime": {...} (paper_regime), "provenance": {command, code, machine, ...}}

The base point (parameter null) belongs to every parameter's series at the base value.  An
elasticity is the weighted least-squares slope of ln(mean) against ln(value) over the points of
one parameter with a positive value and a positive mean known to a seed spread (weights
1 / (se / mean)^2, se = seed std / sqrt(n)); it is "resolved" when |slope| > SIGMAS its error.
"""
from __future__ import annotations

import math
from collections import Counter

import numpy as np

from workflow.analysis.dem_settings import spread
from workflow.records.heights import score_key
from workflow.sweep.scores import SCORES

SCHEMA = "wetshear-sweep/1"
SIGMAS = 2.0


def point_summary(runs: list[dict]) -> dict:
    """Mean, seed std, n and per-seed values of every score over the runs of one point.  Of no
    run (a point of a --partial sweep none of whose runs has finished or been scored) every score
    is None with n 0 and the directions are None."""
    out = {"seeds": [r["seed"] for r in runs], "runs": [r["run"] for r in runs],
           "scores": {}, "spread": {}, "n": {}, "values": {}, "unresolved": {}}
    if not runs:
        for key in SCORES:
            out["scores"][key] = out["spread"][key] = None
            out["n"][key], out["values"][key] = 0, []
        for key in ("direction", "saturation_direction"):
            out[key], out[key + "s"] = None, []
        out["scores"]["direction"] = None
        out["cost"] = []
        return out
    for key in SCORES:
        vals = [r.get(key) for r in runs]
        s = spread(vals)
        out["scores"][key] = None if not math.isfinite(s["mean"]) else s["mean"]
        out["spread"][key] = None if not math.isfinite(s["std"]) else s["std"]
        out["n"][key] = s["n"]
        out["values"][key] = [None if v is None or not math.isfinite(v) else v for v in s["values"]]
        why = [r["unresolved"][key] for r in runs if key in (r.get("unresolved") or {})]
        if why:
            out["unresolved"][key] = why
    for key in ("direction", "saturation_direction"):
        ways = Counter(r.get(key) for r in runs)
        out[key] = ways.most_common(1)[0][0] if len(ways) == 1 else "mixed: " + ", ".join(
            f"{w} x{n}" for w, n in sorted(ways.items(), key=lambda kv: str(kv[0])))
        out[key + "s"] = [r.get(key) for r in runs]
    out["scores"]["direction"] = out["direction"]     # the schema lists it among the scores
    out["cost"] = [r.get("cost") for r in runs]
    return out


def elasticity(values: list[float], means: list, ses: list) -> dict:
    """d ln(score) / d ln(parameter) by weighted least squares (see the module docstring)."""
    xs, ys, ws = [], [], []
    for v, m, se in zip(values, means, ses):
        if (isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0 and m is not None and m > 0
                and se is not None and math.isfinite(se) and se > 0):
            xs.append(math.log(v))
            ys.append(math.log(m))
            ws.append((m / se) ** 2)
    if len(xs) < 2 or max(xs) - min(xs) < 1e-12:
        return {"elasticity": None, "err": None, "resolved": False, "points": len(xs)}
    x, y, w = np.array(xs), np.array(ys), np.array(ws)
    A = np.column_stack([np.ones_like(x), x])
    cov = np.linalg.inv(A.T @ (w[:, None] * A))
    slope = float((cov @ (A.T @ (w * y)))[1])
    err = float(math.sqrt(cov[1, 1]))
    return {"elasticity": slope, "err": err, "resolved": bool(abs(slope) > SIGMAS * err), "points": len(xs)}


#: a point whose band centre's solid fraction rises by more than this is compacting (crystallising,
#: docs/sensitivity.md): not a sound material for the paper's regime
COMPACTION_LIMIT = 0.02


def paper_regime(points: list[dict], base_values: dict, elasticities: dict) -> dict:
    """Where the paper's DEM sits in the sweep (docs/model.md §2, eq. (2.1)): its W at 3.6 and
    5.4 d_p from W_top = 4, H = 8, alpha = 0.88; the sound point (band solid fraction rising by
    at most COMPACTION_LIMIT, C_liq resolved) nearest to it in those two widths; and, for every
    parameter the value that C* = 3.099 would need on the power law through its points' field C
    (the least-squares slope e of ln C against ln value of the seed means), value = base *
    (3.099 / C_base)^(1/e): an extrapolation far beyond the measured range, stated as such, with
    whether the weighted elasticity is resolved beyond 2 sigma."""
    from continuum import profiles as pr

    target = {"W_" + score_key(h): float(pr.band_width(h, pr.W_TOP, pr.H_FILL, pr.ALPHA, 0.0)) for h in (3.6, 5.4)}

    def distance(p):
        w = [p["scores"].get(k) for k in target]
        return None if any(v is None for v in w) else math.sqrt(sum((v - t) ** 2 for v, t in zip(w, target.values())))

    sound = [p for p in points if (p["scores"].get("band_solid_fraction_change") or 0.0) <= COMPACTION_LIMIT
             and p["scores"].get("C_liq_field") is not None and distance(p) is not None]
    ranked = sorted(sound, key=distance)
    base = next(p for p in points if p["parameter"] is None)
    c0 = base["scores"].get("C_liq_field")
    needed = {}
    for par in elasticities:
        b = base_values.get(par)
        series = [(b, base)] + [(p["value"], p) for p in points if p["parameter"] == par]
        xy = [(math.log(v), math.log(p["scores"]["C_liq_field"])) for v, p in series
              if isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0
              and (p["scores"].get("C_liq_field") or 0) > 0]
        if not (c0 and isinstance(b, (int, float)) and b > 0 and len(xy) >= 2):
            continue
        x, y = np.array(xy).T
        if np.ptp(x) < 1e-12:
            continue
        slope = float(np.polyfit(x, y, 1)[0])      # d ln C / d ln value of the seed means
        e = elasticities[par].get("C_liq_field") or {}
        needed[par] = {"slope_of_means": slope, "elasticity_resolved": bool(e.get("resolved")), "base_value": b,
                       "points": len(xy),
                       "value_for_paper_C": b * (pr.C_LIQ / c0) ** (1.0 / slope) if abs(slope) > 1e-3 else None}
    best = max((p for p in points if p["scores"].get("C_liq_field") is not None), key=lambda p: p["scores"]["C_liq_field"],
               default=None)
    return {"paper_W": target, "paper_C_liq": pr.C_LIQ, "compaction_limit": COMPACTION_LIMIT,
            "nearest": [{"name": p["name"], "distance": distance(p), **{k: p["scores"][k] for k in target},
                         "C_liq_field": p["scores"]["C_liq_field"]} for p in ranked[:3]],
            "base_distance": distance(base),
            "largest_C_liq_field": None if best is None else {"name": best["name"], "C_liq_field": best["scores"]["C_liq_field"]},
            "C_liq_needed": needed}


def series(points: list[dict], base_values: dict, parameter: str) -> list[tuple[object, dict]]:
    """(value, point) of one parameter's series: the base point at the base value, then the
    parameter's own points (a point equal to the base left out), sorted by value, words last."""
    base = next(p for p in points if p["parameter"] is None)
    pts = [(base_values.get(parameter), base)]
    pts += [(p["value"], p) for p in points if p["parameter"] == parameter and p["name"] != base["name"]]
    return sorted(pts, key=lambda vp: (not isinstance(vp[0], (int, float)),
                                       vp[0] if isinstance(vp[0], (int, float)) else str(vp[0])))


def build(base: str, shear_s: float | None, seeds: list[int], points: list[dict], base_values: dict,
          provenance: dict, design: dict | None = None) -> dict:
    """sweep.json: ``points`` as made by point_summary plus name/parameter/value/token.

    A design (workflow/sweep/design.py: every point has parameter "design", value {parameter:
    value}, token its unit coordinates) has no base point and no one-at-a-time elasticities: its
    sweep.json holds the design (kind, n, seed, ranges) instead, for the closure."""
    if design is not None:
        return {"schema": SCHEMA, "base": base, "shear_s": shear_s, "seeds": seeds, "score_keys": list(SCORES),
                "design": design, "points": points, "provenance": provenance}
    base_pt = next((p for p in points if p["parameter"] is None), None)
    if base_pt is None:
        raise ValueError("a sweep summary needs its base point")
    params = list(dict.fromkeys(p["parameter"] for p in points if p["parameter"] is not None))
    el = {}
    for par in params:
        pts = series(points, base_values, par)
        el[par] = {}
        for key in SCORES:
            means = [p["scores"].get(key) for _, p in pts]
            ses = [None if p["spread"].get(key) is None else p["spread"][key] / math.sqrt(max(p["n"][key], 1))
                   for _, p in pts]
            el[par][key] = elasticity([v for v, _ in pts], means, ses)
    return {"schema": SCHEMA, "base": base, "shear_s": shear_s, "seeds": seeds, "score_keys": list(SCORES),
            "points": points, "base_values": base_values, "elasticities": el,
            "paper_regime": paper_regime(points, base_values, el), "provenance": provenance}
