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

    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise UserError(f"{path}: not a readable sweep.json ({exc.__class__.__name__})") from None


def table(design_files: list[Path], sweep_files: list[Path]) -> Table:
    """The training table of the design sweep.json files (the first defines the box) and of the
    one-at-a-time sweep.json files."""
    if not design_files:
        raise UserError("closure fit: give at least one design (a sweep.json of `wetshear sweep --design`)")
    docs = [(Path(p), _read(p)) for p in design_files]
    for p, d in docs:
        if "design" not in d:
            raise UserError(f"{p}: not a design's sweep.json (no 'design'; one-at-a-time sweeps go with --sweep)")
    box = Box.of(docs[0][1]["design"])
    for p, d in docs[1:]:
        if Box.of(d["design"]) != box:
            raise UserError(f"{p}: its design's box differs from {docs[0][0]}'s")
    base = docs[0][1]["base"]
    t = Table(box=box)
    for p, d in docs:
        n = 0
        for pt in d["points"]:
            values = dict(pt["value"])
            n += _add(t, f"{p.parent.name}:{pt['name']}", pt["parameter"], values, pt)
        t.inputs.append({"path": str(p), "sha256": sha256(p), "points": n, "kind": "design"})
    for p in sweep_files:
        d = _read(Path(p))
        if "base_values" not in d or "points" not in d:
            raise UserError(f"{p}: not a one-at-a-time sweep.json (no base_values)")
        if d.get("base") != base:
            raise UserError(f"{p}: a sweep around {d.get('base')!r}, the design's base is {base!r}")
        n = 0
        for pt in d["points"]:
            values = dict(d["base_values"])
            if pt["parameter"] is not None:
                values[pt["parameter"]] = pt["value"]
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
    missing = [k for k in t.box.parameters if not isinstance(values.get(k), (int, float)) or isinstance(values.get(k), bool)]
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
