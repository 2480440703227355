# SPDX-License-Identifier: GPL-2.0-or-later
"""A scene's scores predicted by the closure, with their intervals (docs/sensitivity.md, "The closure").

The scene's material (its [particles], [contact], [liquid] and [shear] keys) is read as a sweep
reads a base scene (workflow.sweep.points); the keys of the design's box give its coordinates;
every other material key must equal the design base's (the closure was not fitted on it: refused,
naming the key).  Outside the box the prediction is refused, or given flagged as an extrapolation
when asked.  Intervals: the Gaussian process's 2 sd of the mean, and with one run's seed scatter."""
from __future__ import annotations

import math

import numpy as np

from workflow.closure import gp
from workflow.closure.data import Box
from workflow.errors import UserError

MATERIAL = ("particles", "contact", "liquid", "shear")


def material(scene: str) -> dict:
    """{section.key: value} of every material key of ``scene`` (a name or a .toml path)."""
    from workflow.dem.scene import DEFAULTS
    from workflow.sweep.points import Vary, base_raw, base_value_of

    try:
        raw, sc = base_raw(scene, None)
    except OSError as exc:               # a name too long for the file system, a loop of links
        from workflow import layout

        raise UserError(f"{layout.short(scene)}: not a usable scene name or .toml path ({exc.strerror or exc})") from None
    out = {}
    for sec in MATERIAL:
        for key in DEFAULTS[sec]:
            out[f"{sec}.{key}"] = base_value_of(Vary(sec, key, key, ()), sc, raw)
    return out


def _canon(p: str) -> str:
    from workflow.sweep.points import resolve_key

    try:
        sec, canon, _ = resolve_key(p)
    except UserError as exc:
        raise UserError(f"the closure's box key {p!r}: " + str(exc).split(": ", 1)[-1]) from None
    return f"{sec}.{canon}"


def coordinates(doc: dict, scene: str, base: str, extrapolate: bool = False) -> tuple[np.ndarray, dict, list]:
    """(unit coordinates, the scene's box values, warnings) of ``scene`` in the closure ``doc``."""
    box = Box.of({"ranges": doc["box"]})
    keys = {_canon(p): p for p in box.parameters}
    if len(keys) != len(box.parameters):
        raise UserError(f"the closure's box names one scene key twice ({', '.join(box.parameters)})")
    off = [p for c, p in keys.items() if c.split(".")[0] not in MATERIAL]
    if off:
        raise UserError(f"the closure's box key {off[0]} is not a material key ({', '.join(MATERIAL)}); "
                        "the closure predicts a material")
    try:
        ref = material(base)
    except UserError as exc:
        raise UserError(f"the closure's base scene {base!r}: {exc}") from None
    mine = material(scene)
    for k, v in mine.items():
        if k in keys:
            continue
        r = ref.get(k)
        same = (v == r) or (isinstance(v, float) and isinstance(r, float) and math.isclose(v, r, rel_tol=1e-9))
        if not same:
            raise UserError(f"{scene}: {k} = {v!r}, but the closure was fitted with {k} = {r!r} (the base {base!r}); "
                            "it cannot predict a material that differs in a key it was not fitted on")
    values = {}
    for canon, p in keys.items():
        v = mine[canon]
        if v is None:
            raise UserError(f"{scene}: no value of {p}")
        values[p] = float(v)
    u = box.to_unit(values)
    warn = []
    out = [(p, values[p], lo, hi) for p, lo, hi, x in zip(box.parameters, box.lo, box.hi, u) if x < -1e-9 or x > 1 + 1e-9]
    if out:
        what = "; ".join(f"{p} = {v:g} outside {lo:g} .. {hi:g}" for p, v, lo, hi in out)
        if not extrapolate:
            raise UserError(f"{scene}: outside the design's box ({what}); --extrapolate gives a flagged prediction")
        warn.append(f"extrapolation: {what}")
    return u, values, warn


def predict(doc: dict, u: np.ndarray) -> dict:
    """{target: {"value", "interval_2sd" (of the mean), "interval_with_seed" (one run), ...}}."""
    out = {}
    for name, t in doc["targets"].items():
        if "theta" not in t:
            out[name] = {"value": None, "why": t.get("error")}
            continue
        model = gp.fit(np.asarray(t["X"], float), np.asarray(t["y"], float), theta=t["theta"])
        x = np.asarray(u, float)[None, :]
        m = float(model.predict(x)[0])
        sd = float(gp.latent_sd(model, x)[0])
        sigma = t.get("seed_sigma")
        if isinstance(sigma, (int, float)) and math.isfinite(sigma):
            s = math.sqrt(sd ** 2 + sigma ** 2)
        else:        # null: no point had two seeds; one run's scatter is then the GP's white noise
            s = float(model.predict(x, return_std=True)[1][0])
        f = math.exp if t["kind"] == "log" else (lambda v: v)
        out[name] = {"value": f(m), "interval_2sd": [f(m - 2 * sd), f(m + 2 * sd)],
                     "interval_with_seed": [f(m - 2 * s), f(m + 2 * s)], "sd": sd, "seed_sigma": sigma,
                     "scale": "ln" if t["kind"] == "log" else "linear"}
    d = out.get("drain_late", {})
    if d.get("value") is not None:
        lo, hi = d["interval_2sd"]
        out["direction"] = "outward" if hi < 1.0 else "inward" if lo > 1.0 else "undetermined"
    return out
