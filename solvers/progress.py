"""A small text progress bar on stderr (no dependency), for runs and sweeps."""
from __future__ import annotations

import sys
import time


class Progress:
    """A small text progress bar on stderr (no dependency)."""

    def __init__(self, total, label="simulate", enabled=True, stream=None):
        self.total, self.label, self.enabled = float(total), label, enabled
        self.stream = stream or sys.stderr
        self.t0 = time.monotonic()
        self._last = -1.0

    def update(self, done):
        if not self.enabled:
            return
        frac = min(1.0, done / self.total) if self.total > 0 else 1.0
        now = time.monotonic()
        if frac < 1.0 and now - self._last < 0.2:
            return
        self._last = now
        el = now - self.t0
        eta = el * (1 - frac) / frac if frac > 0 else float("nan")
        bar = "#" * int(30 * frac)
        self.stream.write(f"\r{self.label} [{bar:<30}] {100 * frac:5.1f}%  {el:6.1f} s elapsed"
                          f"  ETA {eta:6.1f} s ")
        self.stream.flush()

    def close(self):
        if self.enabled:
            self.update(self.total)
            self.stream.write("\n")
            self.stream.flush()
