# SPDX-License-Identifier: GPL-2.0-or-later
"""A tiny progress reporter (no dependency), shared by the coarse graining and the DEM runner.

On a terminal the line is redrawn in place; on a pipe or file one line is written every
``every`` seconds, or, without ``every``, at each tenth of the work.  The rate (units per
second) is measured from the last ``mark`` (the start, or e.g. the start of a new process
whose speed differs), and the expected time left follows from it.
"""
from __future__ import annotations

import sys
import time


class Progress:
    """Progress(total, label); .update(done, note=''); .close().

    enabled: None -> only on a terminal; unit: what ``done`` counts (shown in the rate)."""

    def __init__(self, total: int, label: str = "", enabled: bool | None = None, stream=None,
                 every: float | None = None, unit: str = "items"):
        self.stream = stream or sys.stderr
        self.total = max(int(total), 1)
        self.label = label
        self.unit = unit
        self.every = every
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.enabled = self.tty if enabled is None else enabled
        self.t0 = time.perf_counter()
        self._mark = (self.t0, 0)
        self._last_decile = -1
        self._last_line = None
        self.rate = None
        self.done = 0

    def mark(self, done: int) -> None:
        """Measure the rate from here on (``done`` units finished so far)."""
        self._mark = (time.perf_counter(), done)

    def update(self, done: int, note: str = "", force: bool = False) -> None:
        """``done`` of ``total`` units finished; ``force``: write now whatever the schedule."""
        self.done = done
        now = time.perf_counter()
        t_mark, d_mark = self._mark
        if now > t_mark and done > d_mark:
            self.rate = (done - d_mark) / (now - t_mark)
        if not self.enabled:
            return
        frac = min(done / self.total, 1.0)
        if not (self.tty or force or self._due(now, frac)):
            return
        rate = f"{self.rate:8.0f}" if self.rate else "       ?"
        eta = f"{(self.total - done) / self.rate:6.0f}" if self.rate else "     ?"
        bar = "#" * int(30 * frac) + "." * (30 - int(30 * frac))
        text = (f"{self.label} [{bar}] {done}/{self.total} {now - self.t0:6.1f} s, {rate} {self.unit}/s, "
                f"ETA {eta} s {note}")
        if self.tty:
            self.stream.write("\r" + text[:160])
        else:
            self.stream.write(text + "\n")
        self.stream.flush()

    def _due(self, now: float, frac: float) -> bool:
        """Whether a line is due on a non-terminal stream (and note that it is written)."""
        if self.every is not None:
            if self._last_line is not None and now - self._last_line < self.every:
                return False
            self._last_line = now
            return True
        if int(10 * frac) > self._last_decile:
            self._last_decile = int(10 * frac)
            return True
        return False

    def close(self) -> None:
        if self.enabled and self.tty:
            self.stream.write("\n")
            self.stream.flush()
