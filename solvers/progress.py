"""Progress bars on stderr (tqdm) for runs, sweeps and whole jobs.

A bar is quiet when stderr is not a terminal (:func:`wanted` with ``None``) or when asked
(``enabled=False``). A job that does several things (simulate, then write files and figures)
makes one bar and hands a share of it to each part: :meth:`Progress.child` gives
:func:`solvers.simulate` a share it fills in simulated seconds, and :meth:`Progress.step` moves
the bar over each file written, naming it.

Examples
--------
>>> import io
>>> from solvers.progress import Progress
>>> out = io.StringIO()
>>> with Progress(3, "job", enabled=True, stream=out) as bar:
...     part = bar.child(2)            # two units of the bar for a part counted in its own units
...     part.start(0.5, "cvode")       # e.g. 0.5 simulated s
...     part.update(0.25)
...     round(bar.n, 6)
...     part.close()
...     bar.step("figure.png")
1.0
>>> round(bar.n, 6), "100%" in out.getvalue()
(3.0, True)
"""
from __future__ import annotations

import os
import sys


def wanted(progress):
    """Whether to show a bar: ``progress`` if given, else when stderr is a terminal."""
    if progress is None:
        return sys.stderr.isatty()
    return bool(progress)


class Progress:
    """A progress bar on stderr over ``total`` units of work (tqdm), quiet unless ``enabled``.

    ``update(done)`` sets the position (absolute, in the bar's units), ``stage(label)`` names
    what runs now, ``step(label)`` names it and counts one unit done, ``close()`` fills the bar
    and ends its line. ``start(total, label)`` (re)sets the total: :func:`solvers.simulate` calls
    it on the bar it is given, in simulated seconds.
    """

    def __init__(self, total=None, label="", enabled=True, stream=None, unit="it"):
        from tqdm import tqdm
        self.enabled = bool(enabled)
        stream = stream or sys.stderr
        # follow the terminal's size; one that reports none (a fresh pty: 0 x 0, where tqdm
        # would hide the bar) counts as 80 x 24
        try:
            size = os.get_terminal_size(stream.fileno())
            dynamic = size.columns > 0 and size.lines > 0
        except (AttributeError, OSError, ValueError):
            dynamic = False
        self._bar = tqdm(total=total, desc=label, disable=not self.enabled, file=stream,
                         unit=unit, dynamic_ncols=dynamic, ncols=None if dynamic else 80,
                         nrows=None if dynamic else 24, leave=True,
                         mininterval=0.2, bar_format="{desc}: {percentage:5.1f}%|{bar}| "
                                                     "[{elapsed}<{remaining}]")
        self.label = label

    @property
    def n(self):
        return self._bar.n

    @property
    def total(self):
        return self._bar.total

    def start(self, total, label=None):
        self._bar.reset(total=total)
        if label is not None:
            self.stage(label)

    def update(self, done):
        done = min(float(done), float(self._bar.total)) if self._bar.total else float(done)
        if done > self._bar.n:
            self._bar.update(done - self._bar.n)

    def stage(self, label):
        self.label = label
        self._bar.set_description_str(label, refresh=False)

    def step(self, label=None, n=1):
        """Name the next unit of work (``label``) and count ``n`` units done (call it after
        the work, or before with ``n=0`` and again after)."""
        if label is not None:
            self.stage(label)
        self.update(self._bar.n + n)

    def child(self, weight):
        """A share of ``weight`` units of this bar, from where it stands now, for a part that
        counts in its own units (set by the part's ``start``)."""
        return _Share(self, weight)

    def close(self):
        if self._bar.total is not None:
            self.update(self._bar.total)
        self._bar.close()

    def stop(self, label=None):
        """End the bar where it stands (a failed or interrupted job)."""
        if label is not None:
            self.stage(label)
        self._bar.close()

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.close()
        else:                        # a failed job: end the line where it stood
            self.stop()
        return False


class _Share:
    """``weight`` units of a parent :class:`Progress`, filled by a part in its own units."""

    def __init__(self, parent, weight):
        self.parent, self.weight = parent, float(weight)
        self.base = float(parent.n)
        self.total = 1.0
        self.enabled = parent.enabled

    def start(self, total, label=None):
        self.total = float(total) if total else 1.0
        if label is not None:
            self.parent.stage(label)

    def update(self, done):
        frac = min(max(float(done) / self.total, 0.0), 1.0)
        self.parent.update(self.base + self.weight * frac)

    def close(self):
        """This share is done; the parent bar goes on."""
        self.update(self.total)
