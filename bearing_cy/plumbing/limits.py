"""Limits: what an accepted input may cost, checked before the work starts.

Every input the project accepts either finishes in bounded time and memory or is refused up
front with :class:`TooLargeError` (a ``ValueError``: the CLI's exit status 2) naming the
quantity, its estimate, the limit and the way round (``allow_large=True`` in Python,
``--allow-large`` on the command line, or streaming). The estimates are arithmetic on the
inputs, never a trial run:

================  =====================================================  ======================
name              what is counted                                        default limit
================  =====================================================  ======================
``memory``        bytes a run keeps in memory (``keep="all"``)           min(2 GiB, RAM / 4)
``samples``       output samples of one run (kept or streamed)           1e9
``steps``         integrator steps (RK4 exactly; CVODE estimated)        2e8
``cases``         cases of one sweep, counted before they are expanded   1e4
``signal_bytes``  size of a measured signal file read whole              2 GiB
================  =====================================================  ======================

``allow_large`` lifts these, except the hard ceilings of :data:`HARD_LIMITS` that protect the
machine itself (a grid whose case list alone would not fit in memory).

Harmonic counts are capped at :data:`bearing_cy.signals.spectra.MAX_HARMONICS` (the band builder's
cap; a sweep's ``--harmonics`` is checked against it): however slow the shaft, fault lines are
labelled up to that harmonic (at 1 rpm, 500 Hz would hold ~10^4 BPFO harmonics).
"""
from __future__ import annotations

import math
import os

__all__ = ["TooLargeError", "LIMITS", "HARD_LIMITS", "check_limit", "grid_size", "format_bytes"]


def _ram_bytes():
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):      # pragma: no cover - not POSIX
        return 8 * 2 ** 30


LIMITS = {
    "memory": min(2 * 2 ** 30, _ram_bytes() // 4),
    "samples": 1e9,
    "steps": 2e8,
    "cases": 1e4,
    "signal_bytes": 2 * 2 ** 30,
}
HARD_LIMITS = {"cases": 1e6}

_UNITS = {"memory": "bytes", "samples": "samples", "steps": "steps", "cases": "cases",
          "signal_bytes": "bytes"}


class TooLargeError(ValueError):
    """An input whose estimated cost is above a limit. ``name`` (a key of :data:`LIMITS`),
    ``value`` (the estimate), ``limit``, ``what`` (the input, in the caller's words)."""

    def __init__(self, message, name=None, value=None, limit=None, what=None):
        super().__init__(message)
        self.name, self.value, self.limit, self.what = name, value, limit, what


def format_bytes(n) -> str:
    """``1.5 GiB``-style size."""
    n = float(n)
    for unit in ("bytes", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(n) < 1024 or unit == "PiB":
            return f"{n:.0f} {unit}" if unit == "bytes" else f"{n:.3g} {unit}"
        n /= 1024
    return f"{n:.3g} PiB"        # pragma: no cover


def _fmt(name, v):
    return format_bytes(v) if _UNITS.get(name) == "bytes" else f"{v:.3g} {_UNITS.get(name, '')}"


def check_limit(name, value, what, *, allow_large=False, hint="", limit=None):
    """Refuse ``value`` (the estimated cost of ``what``) above the limit ``name``.

    Parameters
    ----------
    name : str
        A key of :data:`LIMITS`.
    value : float
        The estimate, in the limit's unit (bytes, samples, steps, cases).
    what : str
        The input it comes from, as the user gave it (``"duration * output_rate"``).
    allow_large : bool
        Accept it anyway (up to :data:`HARD_LIMITS`).
    hint : str
        How else to do it (``"--stream-to DIR keeps nothing in memory"``).
    limit : float, optional
        Override the default of :data:`LIMITS`.

    Returns
    -------
    float
        ``value``.

    Raises
    ------
    TooLargeError

    Examples
    --------
    >>> from bearing_cy.plumbing.limits import check_limit, TooLargeError
    >>> check_limit("cases", 12, "the grid")
    12
    >>> try:
    ...     check_limit("cases", 7.8e8, "the grid [grid] of s.toml")
    ... except TooLargeError as e:
    ...     print(e)           # doctest: +ELLIPSIS
    the grid [grid] of s.toml is 7.8e+08 cases; the limit is 1e+04 cases (at most 1e+06 ...
    """
    lim = LIMITS[name] if limit is None else limit
    hard = HARD_LIMITS.get(name)
    if not math.isfinite(float(value)) or value > lim:
        over_hard = hard is not None and not value <= hard
        if allow_large and not over_hard and math.isfinite(float(value)):
            return value
        if allow_large:
            msg = (f"{what} is {_fmt(name, value)}; even with --allow-large the ceiling is "
                   f"{_fmt(name, hard if hard is not None else lim)}")
        else:
            way = (f"at most {_fmt(name, hard)} with --allow-large" if over_hard else
                   "--allow-large, or allow_large=True, to go beyond")
            msg = (f"{what} is {_fmt(name, value)}; the limit is {_fmt(name, lim)} ({way}"
                   + (f"; or {hint}" if hint else "") + ")")
        raise TooLargeError(msg, name, value, lim, what)
    return value


def grid_size(axes) -> int:
    """Number of cases of a grid (``{name: values}``), counted without building them.

    Examples
    --------
    >>> from bearing_cy.plumbing.limits import grid_size
    >>> grid_size({"load_kg": [0, 12, 22, 32], "width_mm": [0.3, 0.5], "race": "outer"})
    8
    """
    n = 1
    for v in dict(axes or {}).values():
        n *= len(v) if isinstance(v, (list, tuple)) else 1
    return n
