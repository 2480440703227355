# SPDX-License-Identifier: GPL-2.0-or-later
"""How many MPI ranks, and how fast the DEM is going (the machine may be shared).

``auto_ranks``: the default of `wetshear dem run --np auto` (and of `make ... NP=auto`): the
cores this process may use (os.sched_getaffinity) minus the load already on them (the 1-minute
load average, rounded), at least 1.  Measured on this 2-core machine: 2 ranks on busy cores ran
at 70-280 steps/s, 3-7x slower than 1 rank would (issue 14).

``RateWatch``: the DEM's current particle-steps/s for the progress line, and one warning when it
falls below a third of the rate measured at the start of the stage (the fill, the settling, the
shear and the burst differ in cost: contacts, bridges, dumps, so each stage is compared with its
own start).
"""
from __future__ import annotations

import collections
import os
import time


def auto_ranks() -> tuple[int, str]:
    """(ranks, why): e.g. (1, "2 cores, load 1.9: 1 rank")."""
    cores = len(os.sched_getaffinity(0))
    load = os.getloadavg()[0]
    n = max(1, min(cores, cores - round(load)))
    return n, f"{cores} core{'s' if cores != 1 else ''}, load {load:.1f}: {n} rank{'s' if n != 1 else ''}"


def parse_ranks(text: str) -> int | str:
    """The --np value: "auto" or an integer (checked to be >= 1 where it is used)."""
    if text == "auto":
        return "auto"
    try:
        return int(text)
    except ValueError:
        import argparse
        raise argparse.ArgumentTypeError(f"{text!r} is neither 'auto' nor a whole number") from None


class RateWatch:
    """Particle-steps/s over the last ``window_s`` seconds of wall time; the reference is the rate
    over the first ``window_s`` of each stage (from its first thermo row: the start-up of a
    LIGGGHTS process is not counted).  ``warn(message)`` is called once per run."""

    def __init__(self, warn, window_s: float = 10.0, clock=time.monotonic):
        self.warn, self.window_s, self.clock = warn, window_s, clock
        self.samples: collections.deque = collections.deque()
        self.reference: dict[str, float] = {}
        self._stage = None
        self._stage_start = None
        self.warned = False
        self.rate = None

    def mark(self, stage: str) -> None:
        """A new LIGGGHTS process (chunk) of ``stage`` starts: measure afresh from its first row."""
        self.samples.clear()
        self._stage = stage
        self._stage_start = None           # a reference not yet measured is measured in this process
        self.rate = None

    def update(self, step: int, atoms: float) -> str:
        """Record a thermo row; returns the progress note ("2.71e+05 particle-steps/s" or "")."""
        now = self.clock()
        self.samples.append((now, step))
        if self._stage not in self.reference and self._stage_start is None:
            self._stage_start = (now, step)
        while len(self.samples) > 2 and now - self.samples[1][0] >= self.window_s:
            self.samples.popleft()
        (t0, s0), (t1, s1) = self.samples[0], self.samples[-1]
        if t1 <= t0 or s1 <= s0:
            return f"{self.rate:.3g} particle-steps/s" if self.rate else ""
        self.rate = (s1 - s0) * atoms / (t1 - t0)
        if self._stage not in self.reference:
            ts, ss = self._stage_start
            if now - ts >= self.window_s and step > ss:
                self.reference[self._stage] = (step - ss) * atoms / (now - ts)
                self._stage_start = None
        elif (not self.warned and t1 - t0 >= self.window_s
              and self.rate < self.reference[self._stage] / 3.0):
            self.warned = True
            self.warn(f"the DEM runs at {self.rate:.3g} particle-steps/s, below a third of the "
                      f"{self.reference[self._stage]:.3g} measured at the start of the {self._stage}: the "
                      f"machine is busy ({load_note()}); fewer ranks (--np) may run faster")
        return f"{self.rate:.3g} particle-steps/s"


def load_note() -> str:
    return f"load {os.getloadavg()[0]:.1f} on {len(os.sched_getaffinity(0))} cores"
