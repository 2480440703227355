"""A tiny progress bar on stderr (no dependency): redrawn in place on a terminal, silent
otherwise unless forced (then one line per ~10 %)."""
from __future__ import annotations

import sys
import time


class Progress:
    """Progress(total, label); .update(done, note=''); .close().  ``enabled`` None -> on a tty."""

    def __init__(self, total: int, label: str = "", enabled: bool | None = None, stream=None):
        self.stream = stream or sys.stderr
        self.total = max(int(total), 1)
        self.label = label
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.enabled = self.tty if enabled is None else enabled
        self.t0 = time.perf_counter()
        self._last_decile = -1
        self.done = 0

    def update(self, done: int, note: str = "") -> None:
        self.done = done
        if not self.enabled:
            return
        frac = min(done / self.total, 1.0)
        elapsed = time.perf_counter() - self.t0
        eta = f"{elapsed / frac - elapsed:6.1f}s" if frac > 0 else "     ?"
        bar = "#" * int(30 * frac) + "." * (30 - int(30 * frac))
        text = f"{self.label} [{bar}] {done}/{self.total} {elapsed:6.1f}s eta {eta} {note}"
        if self.tty:
            self.stream.write("\r" + text[:120])
            self.stream.flush()
        elif int(10 * frac) > self._last_decile:
            self._last_decile = int(10 * frac)
            self.stream.write(text + "\n")
            self.stream.flush()

    def close(self) -> None:
        if self.enabled and self.tty:
            self.stream.write("\n")
            self.stream.flush()
