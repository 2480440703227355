# SPDX-License-Identifier: GPL-2.0-or-later
"""The closure's training table: every scored DEM run of the design and of the one-at-a-time
sweep, placed in the design's box (docs/sensitivity.md, "The closure").

A sweep.json point (workflow/sweep/summary.py) holds its material (a design point: ``value`` =
{parameter: value}; a one-at-a-time point: ``parameter`` = ``value``, the rest at the sweep's
``base_values``) and its per-seed scores (``values``).  A point enters when every key of the box
is known and inside the box, and every other varied key is at the design base's value (a point of
the stiffness series is left out: the design does not span stiffness).  Coordinates: u in [0, 1]
per key, linear or in the logarithm as the design's range says.
"""
from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from workflow.errors import UserError

#: the scores the closure predicts, and how each is regressed: "log" (C > 0) or "linear"
TARGETS = {"C_liq_field": "log", "W_z3.6": "linear", "W_z5.4": "linear", "drain_late": "linear"}


@dataclass(frozen=True)
class Box:
    parameters: tuple
    lo: tuple
    hi: tuple
    log: tuple

    @classmethod
    def of(cls, design: dict) -> "Box":
        r = design["ranges"]
        return cls(tuple(x["parameter"] for x in r), tuple(float(x["lo"]) for x in r),
                   tuple(float(x["hi"]) for x in r), tuple(bool(x["log"]) for x in r))

    def to_unit(self, values: dict) -> np.ndarray:
        u = []
        for p, lo, hi, lg in zip(self.parameters, self.lo, self.hi, self.log):
            v = float(values[p])
            u.append((math.log(v) - math.log(lo)) / (math.log(hi) - math.log(lo)) if lg else (v - lo) / (hi - lo))
        return np.array(u)

    def from_unit(self, u: np.ndarray) -> np.ndarray:
        u = np.atleast_2d(u)
        cols = [np.exp(np.log(lo) + u[:, i] * (np.log(hi) - np.log(lo))) if lg else lo + u[:, i] * (hi - lo)
                for i, (lo, hi, lg) in enumerate(zip(self.lo, self.hi, self.log))]
        return np.column_stack(cols)

    def to_json(self) -> list:
        return [{"parameter": p, "lo": lo, "hi": hi, "log": lg}
                for p, lo, hi, lg in zip(self.parameters, self.lo, self.hi, self.log)]


@dataclass
class Table:
    box: Box
    names: list = field(default_factory=list)          # point names (source:name)
    roles: list = field(default_factory=list)          # "design", "holdout", "sweep"
    u: list = field(default_factory=list)              # (d,) unit coordinates
    values: list = field(default_factory=list)         # {target: [per seed]}
    directions: list = field(default_factory=list)
    left_out: list = field(default_factory=list)       # (name, why)
    inputs: list = field(default_factory=list)         # {"path", "sha256", "points"}


def sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _read(path: Path) -> dict:
    import json

    from workflow.closure.record import read_regular

    try:
        doc = json.loads(read_regular(Path(path), "a sweep.json"))
    except FileNotFoundError:
        raise UserError(f"{path}: missing (a sweep.json: run the sweep with --analyse-only first)") from None
    except ValueError as exc:
        raise UserError(f"{path}: not a readable sweep.json ({exc.__class__.__name__})") from None
    if not isinstance(doc, dict):
        raise UserError(f"{path}: a JSON {type(doc).__name__}, not the object a sweep.json holds")
    return doc


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _bad(path, what: str):
    raise UserError(f"{path}: {what}; not a sweep.json `wetshear sweep` writes")


def _check_design(path: Path, d: dict) -> None:
    """The fields of a design's sweep.json the closure reads (UserError naming the first wrong one)."""
    des = d["design"]
    if not isinstance(des, dict):
        _bad(path, f"'design' is a {type(des).__name__}, not an object")
    ranges = des.get("ranges")
    if not isinstance(ranges, list) or not ranges:
        _bad(path, "'design.ranges' is not a non-empty list")
    keys = []
    for i, r in enumerate(ranges):
        if not isinstance(r, dict) or not isinstance(r.get("parameter"), str) or not r["parameter"]:
            _bad(path, f"design.ranges[{i}] names no parameter")
        k, lo, hi, lg = r["parameter"], r.get("lo"), r.get("hi"), r.get("log")
        if not (_number(lo) and _number(hi) and lo < hi):
            _bad(path, f"the range of {k} ({lo!r} .. {hi!r}) is not finite with lo < hi")
        if not isinstance(lg, bool) or (lg and lo <= 0):
            _bad(path, f"the range of {k}: 'log' = {lg!r}" + (" with lo <= 0" if lg is True else ", not true or false"))
        keys.append(k)
    if len(set(keys)) != len(keys):
        _bad(path, f"a key of design.ranges is given twice ({', '.join(keys)})")
    from workflow.closure.predict import MATERIAL
    from workflow.sweep.points import resolve_key

    canon = {}
    for k in keys:
        try:
            sec, key, _ = resolve_key(k)
        except UserError as exc:
            raise UserError(f"{path}: design key {k}: {str(exc).split(': ', 1)[-1]}") from None
        if f"{sec}.{key}" in canon:
            _bad(path, f"design keys {canon[f'{sec}.{key}']} and {k} are one scene key")
        canon[f"{sec}.{key}"] = k
        if sec not in MATERIAL:
            raise UserError(f"{path}: design key {k} is not a material key ({', '.join(MATERIAL)}); the closure "
                            "predicts a material over a design of its keys")
    _check_common(path, d)
    for i, pt in enumerate(d["points"]):
        if not isinstance(pt.get("value"), dict):
            _bad(path, f"points[{i}] ({pt.get('name')!r}): 'value' is not an object of the box's keys")


def _check_common(path: Path, d: dict) -> None:
    """base, and every point's name and per-seed scores (lists of numbers or null)."""
    if not isinstance(d.get("base"), str) or not d["base"].strip():
        _bad(path, f"'base' = {d.get('base')!r} is not a scene name")
    pts = d.get("points")
    if not isinstance(pts, list):
        _bad(path, "'points' is not a list")
    for i, pt in enumerate(pts):
        if not isinstance(pt, dict) or not isinstance(pt.get("name"), str):
            _bad(path, f"points[{i}] is not a point with a name")
        vals = pt.get("values")
        if not isinstance(vals, dict):
            _bad(path, f"points[{i}] ({pt['name']}): 'values' is not an object of per-seed scores")
        for k in TARGETS:
            v = vals.get(k)
            if v is not None and not (isinstance(v, list) and all(x is None or _number(x) for x in v)):
                _bad(path, f"points[{i}] ({pt['name']}): values.{k} is not a list of numbers (one per seed)")


def _check_sweep(path: Path, d: dict) -> None:
    """The fields of a one-at-a-time sweep.json the closure reads."""
    if not isinstance(d.get("base_values"), dict) or "points" not in d:
        raise UserError(f"{path}: not a one-at-a-time sweep.json (no base_values)")
    _check_common(path, d)
    for i, pt in enumerate(d["points"]):
        if "parameter" not in pt or not (pt["parameter"] is None or isinstance(pt["parameter"], str)):
            _bad(path, f"points[{i}] ({pt['name']}): 'parameter' is not a key name or null")
        if pt["parameter"] is not None and pt["parameter"] not in d["base_values"]:
            _bad(path, f"points[{i}] ({pt['name']}): its parameter {pt['parameter']} is not among base_values")


def table(design_files: list[Path], sweep_files: list[Path]) -> Table:
    """The training table of the design sweep.json files (the first defines the box) and of the
    one-at-a-time sweep.json files."""
    if not design_files:
        raise UserError("closure fit: give at least one design (a sweep.json of `wetshear sweep --design`)")
    docs = [(Path(p), _read(p)) for p in design_files]
    for p, d in docs:
        if "design" not in d:
            raise UserError(f"{p}: not a design's sweep.json (no 'design'; one-at-a-time sweeps go with --sweep)")
        _check_design(p, d)
    box = Box.of(docs[0][1]["design"])
    for p, d in docs[1:]:
        if Box.of(d["design"]) != box:
            raise UserError(f"{p}: its design's box differs from {docs[0][0]}'s")
    base = docs[0][1]["base"]
    for p, d in docs[1:]:
        if d["base"] != base:
            raise UserError(f"{p}: a design around {d['base']!r}, the first design's base is {base!r}")
    t = Table(box=box)
    for p, d in docs:
        n = 0
        for pt in d["points"]:
            values = dict(pt["value"])
            role = "holdout" if pt.get("parameter") == "holdout" else "design"
            n += _add(t, f"{p.parent.name}:{pt['name']}", role, values, pt)
        t.inputs.append({"path": str(p), "sha256": sha256(p), "points": n, "kind": "design"})
    for p in sweep_files:
        d = _read(Path(p))
        _check_sweep(Path(p), d)
        if d.get("base") != base:
            raise UserError(f"{p}: a sweep around {d.get('base')!r}, the design's base is {base!r}")
        n = 0
        for pt in d["points"]:
            values = dict(d["base_values"])
            if pt["parameter"] is not None:
                values[pt["parameter"]] = pt.get("value")
            others = [k for k in d["base_values"] if k not in box.parameters and values[k] != d["base_values"][k]]
            if others:
                t.left_out.append((f"{Path(p).parent.name}:{pt['name']}", f"varies {others[0]}, which the design does not span"))
                continue
            n += _add(t, f"{Path(p).parent.name}:{pt['name']}", "sweep", values, pt)
        t.inputs.append({"path": str(p), "sha256": sha256(Path(p)), "points": n, "kind": "sweep"})
    if len(t.u) < 2 * len(box.parameters):
        raise UserError(f"closure fit: {len(t.u)} usable points for {len(box.parameters)} parameters; the design's "
                        "runs must be analysed first (`wetshear sweep ... --analyse-only`)")
    return t


def _add(t: Table, name: str, role: str, values: dict, pt: dict) -> int:
    missing = [k for k in t.box.parameters if not _number(values.get(k))]
    if missing:
        t.left_out.append((name, f"no numeric value of {missing[0]}"))
        return 0
    u = t.box.to_unit(values)
    if np.any(u < -1e-9) or np.any(u > 1 + 1e-9):
        k = int(np.argmax(np.maximum(-u, u - 1)))
        t.left_out.append((name, f"{t.box.parameters[k]} = {values[t.box.parameters[k]]:g} outside the design's box"))
        return 0
    t.names.append(name)
    t.roles.append(role)
    t.u.append(np.clip(u, 0, 1))
    t.values.append({k: list(pt["values"].get(k) or []) for k in TARGETS})
    t.directions.append(pt.get("direction"))
    return 1


def observations(t: Table, target: str):
    """(X rows (one per seed), y, point index of each row) of one target; log targets in ln."""
    kind = TARGETS[target]
    X, y, idx = [], [], []
    for i, (u, vals) in enumerate(zip(t.u, t.values)):
        for v in vals[target]:
            if v is None or not math.isfinite(v) or (kind == "log" and v <= 0):
                continue
            X.append(u)
            y.append(math.log(v) if kind == "log" else float(v))
            idx.append(i)
    return np.array(X), np.array(y), np.array(idx, int)
