# SPDX-License-Identifier: GPL-2.0-or-later
"""The points of a multi-parameter design: ``--design lhs:N|sobol:N --range KEY=lo:hi[:log]``.

Where ``--vary`` changes one key at a time around the base (workflow/sweep/points.py), a design
changes every ``--range`` key at once, at N points spread over the box of the ranges by
scipy.stats.qmc (a scrambled Sobol' sequence, or a Latin hypercube optimised for its centred
discrepancy), so that a closure can be fitted over it (docs/sensitivity.md, "The design").
``:log`` spreads a key uniformly in its logarithm (for keys that act as powers: friction,
V_max, surface tension, the wall speed).  The design is reproducible from its command: the
qmc seed is ``--design-seed`` (default 1) and every point's scene is checked against the
run it would reuse (jobs.check_same_scene).

Checks, each a UserError before anything is written: an empty, reversed or non-finite range,
a key given twice, a range end that is not a valid scene (the scene's own rule is quoted), a
design of fewer than MIN_POINTS_PER_DIM points per dimension, and a Sobol' N that is not a
power of two (its balance needs one).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from workflow.dem.scene import _ALIASES, scene_from_dict
from workflow.errors import UserError
from workflow.sweep.points import BASE_POINT, IMPLIED, Point, base_raw, base_value_of, resolve_key, Vary

#: the samplers a design may name (scipy.stats.qmc)
KINDS = ("lhs", "sobol")
#: the fewest points per dimension: a GP or a regression with a slope per key needs a few
#: points along each key (24 points for the six keys docs/sensitivity.md names)
MIN_POINTS_PER_DIM = 4
#: the most points a design may have (a DEM run each, times the seeds)
MAX_POINTS = 4096


@dataclass(frozen=True)
class Range:
    """One ``--range KEY=lo:hi[:log]``: the scene key and its interval."""

    section: str
    key: str
    spelling: str
    lo: float
    hi: float
    log: bool

    @property
    def parameter(self) -> str:
        return f"{self.section}.{self.spelling}"

    def value(self, u: float) -> float:
        """The key's value at the unit coordinate u in [0, 1)."""
        if self.log:
            return float(math.exp(math.log(self.lo) + u * (math.log(self.hi) - math.log(self.lo))))
        return float(self.lo + u * (self.hi - self.lo))


@dataclass(frozen=True)
class Design:
    kind: str
    n: int
    seed: int

    @property
    def tag(self) -> str:
        """lhs24, sobol32: the prefix of the points' names."""
        return f"{self.kind}{self.n}"


def parse_design(text: str, seed: int = 1) -> Design:
    """``lhs:N`` or ``sobol:N`` -> Design."""
    m = re.fullmatch(r"([a-z]+):([0-9]+)", text.strip())          # ASCII digits only (not '२', '８')
    if not m or m.group(1) not in KINDS:
        raise UserError(f"--design {text!r}: expected {' or '.join(k + ':N' for k in KINDS)} (e.g. lhs:24)")
    n = int(m.group(2))
    if not 0 < n <= MAX_POINTS:
        raise UserError(f"--design {text!r}: N must be 1 .. {MAX_POINTS}")
    if m.group(1) == "sobol" and n & (n - 1):
        raise UserError(f"--design {text!r}: a Sobol' design needs N a power of two (its balance properties); "
                        f"take sobol:{1 << n.bit_length()} or lhs:{n}")
    if not 0 <= seed < 2**32:
        raise UserError(f"--design-seed {seed}: must be 0 .. 2^32-1")
    return Design(m.group(1), n, seed)


def _number(text: str, what: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise UserError(f"{what}: {text!r} is not a number") from None
    if not math.isfinite(x):
        raise UserError(f"{what}: {text!r} is not a finite number")
    return x


def parse_range(text: str) -> Range:
    """``KEY=lo:hi`` or ``KEY=lo:hi:log`` -> Range (lo < hi; lo > 0 for :log)."""
    key, sep, spec = text.partition("=")
    parts = spec.split(":")
    if not sep or not key.strip() or len(parts) not in (2, 3) or (len(parts) == 3 and parts[2] != "log"):
        raise UserError(f"--range {text!r}: expected KEY=lo:hi or KEY=lo:hi:log (e.g. friction=0.3:1.0:log)")
    what = f"--range {text}"
    lo, hi = _number(parts[0], what), _number(parts[1], what)
    if not lo < hi:
        raise UserError(f"--range {text}: the range is {'empty' if lo == hi else 'reversed'} (lo {lo:g} must be "
                        f"below hi {hi:g})")
    log = len(parts) == 3
    if log and lo <= 0:
        raise UserError(f"--range {text}: a :log range needs lo > 0")
    try:
        sec, canon, spelling = resolve_key(key.strip())
    except UserError as exc:
        raise UserError(str(exc).replace("--vary", "--range", 1)) from None
    return Range(sec, canon, spelling, lo, hi, log)


def unit_points(design: Design, dim: int) -> np.ndarray:
    """(n, dim) points of the unit cube from the design's sampler and seed."""
    from scipy.stats import qmc

    if design.kind == "sobol":
        sampler = qmc.Sobol(d=dim, scramble=True, seed=design.seed)
        return sampler.random_base2(int(math.log2(design.n)))
    sampler = qmc.LatinHypercube(d=dim, scramble=True, optimization="random-cd", seed=design.seed)
    return sampler.random(design.n)


def _scene_raw(raw0: dict, ranges: list[Range], values: list[float], name: str) -> dict:
    raw = {sec: dict(v) if isinstance(v, dict) else v for sec, v in raw0.items()}
    for r, x in zip(ranges, values):
        table = raw.setdefault(r.section, {})
        for spelling in [r.key, *[a for a, c in _ALIASES.get(r.section, {}).items() if c == r.key]]:
            table.pop(spelling, None)
        table[r.spelling] = x
        if (r.section, r.key) in IMPLIED:
            k, word = IMPLIED[(r.section, r.key)]
            table[k] = word
    raw["name"] = name
    return raw


#: the held-out points' sampler seed is the design's plus this (an independent Latin hypercube)
HOLDOUT_SEED_OFFSET = 1000


def make_design_points(base: str, design: Design, ranges: list[Range], shear_s: float | None,
                       holdout: int = 0) -> list[Point]:
    """The design's points (no base point: a design is not centred on the base scene), each a
    complete checked scene.  Point.value is {parameter: value}; Point.token the unit coordinates.

    ``holdout`` more points (named TAG-hJ, parameter "holdout") come from an independent Latin
    hypercube over the same box (seed + HOLDOUT_SEED_OFFSET): materials the closure is never
    fitted on, to test it out of sample (docs/sensitivity.md, "The design")."""
    if not 0 <= holdout <= MAX_POINTS:
        raise UserError(f"--holdout {holdout}: must be 0 .. {MAX_POINTS}")
    if not ranges:
        raise UserError("--design needs at least one --range KEY=lo:hi")
    keys = [(r.section, r.key) for r in ranges]
    if len(set(keys)) != len(keys):
        raise UserError(f"--range: a key is given twice ({', '.join(r.parameter for r in ranges)})")
    if design.n < MIN_POINTS_PER_DIM * len(ranges):
        raise UserError(f"--design {design.kind}:{design.n}: too few points for {len(ranges)} ranges; a design needs "
                        f"at least {MIN_POINTS_PER_DIM} points per range ({MIN_POINTS_PER_DIM * len(ranges)})")
    raw0, scene0 = base_raw(base, shear_s)
    # each range end must be a valid scene on its own (the other keys at the base's values)
    for r in ranges:
        for end in (r.lo, r.hi):
            try:
                scene_from_dict(_scene_raw(raw0, [r], [end], "range-end"), name="range-end",
                                source=f"--range {r.parameter}={r.lo:g}:{r.hi:g}")
            except UserError as exc:
                raise UserError(f"--range {r.parameter}={r.lo:g}:{r.hi:g}: the end {end:g} is not a valid scene: "
                                f"{exc}") from None
    u = unit_points(design, len(ranges))
    rows = [(f"{design.tag}-{i:02d}", "design", row) for i, row in enumerate(u)]
    if holdout:
        h = unit_points(Design("lhs", holdout, design.seed + HOLDOUT_SEED_OFFSET), len(ranges))
        rows += [(f"{design.tag}-h{j}", "holdout", row) for j, row in enumerate(h)]
    points = []
    for name, role, row in rows:
        values = [r.value(float(x)) for r, x in zip(ranges, row)]
        raw = _scene_raw(raw0, ranges, values, name)
        scene = scene_from_dict(raw, name=name, source=f"--design {design.kind}:{design.n} point {name}")
        points.append(Point(name, role, {r.parameter: v for r, v in zip(ranges, values)},
                            ",".join(f"{float(x):.6f}" for x in row), None, raw, scene))
    return points


def base_values(base: str, ranges: list[Range], shear_s: float | None) -> dict:
    """The base scene's value of every range key (for the closure's reference point)."""
    raw0, scene0 = base_raw(base, shear_s)
    out = {}
    for r in ranges:
        v = base_value_of(Vary(r.section, r.key, r.spelling, ()), scene0, raw0)
        out[r.parameter] = v
    return out


__all__ = ["BASE_POINT", "Design", "Range", "KINDS", "parse_design", "parse_range", "make_design_points",
           "unit_points", "base_values"]
