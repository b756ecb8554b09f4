"""The one validation vocabulary of the project: types first, then values, with messages naming
the field, its unit, the value given and the accepted range (or the choices, with the close
matches). The model, the solver options (:mod:`solvers.options`), the signal analysis and the
applications all check their inputs with these.
"""
from __future__ import annotations

import math
import numbers

import numpy as np


def _unit(unit: str) -> str:
    return f" ({unit})" if unit else ""


def check_real(name, value, unit="", lo=-math.inf, hi=math.inf, lo_open=False, hi_open=False,
               *, allow_inf=False, accepted=None):
    """Return ``float(value)`` or raise TypeError/ValueError naming ``name``, its unit and range.

    ``accepted`` replaces the range written from ``lo``/``hi`` in the message (e.g. "[0, inf),
    0 = no limit"); ``allow_inf`` lets +-inf through when the bounds allow it.

    Examples
    --------
    >>> check_real("speed", 10, "rad/s", 0.0, lo_open=True)
    10.0
    >>> check_real("speed", -1.0, "rad/s", 0.0, 1e4, lo_open=True)
    Traceback (most recent call last):
    ...
    ValueError: speed (rad/s) = -1.0 is out of range; accepted range (0, 10000]
    """
    lb = "(" if lo_open else "["
    rb = ")" if hi_open else "]"
    rng = accepted if accepted is not None else f"{lb}{lo:g}, {hi:g}{rb}"
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name}{_unit(unit)} must be a real number, got "
                        f"{type(value).__name__}; accepted range {rng}")
    v = float(value)
    if math.isnan(v) or (math.isinf(v) and not allow_inf):
        raise ValueError(f"{name}{_unit(unit)} must be finite, got {v}; accepted range {rng}")
    if v < lo or v > hi or (lo_open and v == lo) or (hi_open and v == hi):
        raise ValueError(f"{name}{_unit(unit)} = {v!r} is out of range; accepted range {rng}")
    return v


def check_int(name, value, unit="", lo=-2**63, hi=2**63 - 1):
    """Return ``int(value)`` or raise TypeError (not an integer) / ValueError (out of range)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name}{_unit(unit)} must be an integer, got {type(value).__name__}; "
                        f"accepted range [{lo}, {hi}]")
    v = int(value)
    if v < lo or v > hi:
        raise ValueError(f"{name}{_unit(unit)} = {v} is out of range; accepted range [{lo}, {hi}]")
    return v


def check_choice(name, value, choices, ignore_case=False):
    """Return ``value`` (its canonical spelling when ``ignore_case``) if it is one of
    ``choices``; else ValueError with the close matches and the choices."""
    if isinstance(value, str):
        for c in choices:
            if value == c or (ignore_case and value.lower() == c.lower()):
                return c
    hint = close_matches_hint(value, choices) if isinstance(value, str) else ""
    raise ValueError(f"{name} = {value!r} is not accepted{hint}; choose one of: "
                     f"{', '.join(choices)}")


def check_bool(name, value):
    """``value`` if it is True or False (numpy's too), else TypeError."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} = {value!r} must be True or False")
    return bool(value)


def close_matches(name, accepted):
    """Up to three of ``accepted`` close to ``name`` (difflib), best first."""
    import difflib
    return difflib.get_close_matches(str(name), list(accepted), n=3, cutoff=0.6)


def close_matches_hint(name, accepted):
    """'; did you mean 'x'?' from the close matches, or ''."""
    close = close_matches(name, accepted)
    return f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""


def unknown_name_message(what, name, accepted):
    """``what 'name' is not accepted; did you mean ...? Accepted: ...`` (the close matches from
    difflib, then every accepted name).

    Examples
    --------
    >>> unknown_name_message("cvode option", "rtoll", ("rtol", "atol"))
    "cvode option 'rtoll' is not accepted; did you mean 'rtol' or 'atol'? Accepted: rtol, atol"
    """
    accepted = list(accepted)
    hint = close_matches_hint(name, accepted) or "."
    return (f"{what} {name!r} is not accepted{hint} Accepted: "
            f"{', '.join(accepted) if accepted else 'none'}")


def reject_unknown_fields(cls):
    """Class decorator for a dataclass: an unknown keyword raises TypeError naming it, with the
    close matches (difflib) and the accepted fields, instead of Python's bare message."""
    import dataclasses
    import functools

    names = tuple(f.name for f in dataclasses.fields(cls) if f.init)
    init = cls.__init__

    @functools.wraps(init)
    def __init__(self, *args, **kw):
        for k in kw:
            if k not in names:
                hint = close_matches_hint(k, names) or "."
                raise TypeError(f"{cls.__name__}: unknown field {k!r}{hint} Accepted: "
                                f"{', '.join(names)}")
        init(self, *args, **kw)

    cls.__init__ = __init__
    return cls


# ---- signals (bearing_cy.signals.spectra): everything wrong with a rate or a signal is a ValueError
def _positive_hz(value, name, what):
    msg = f"{name} must be {what} in Hz, a finite number > 0; got {value!r}"
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(msg) from None
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(msg)
    return v


def positive_rate(value, name: str) -> float:
    """A sample rate, Hz: a finite number > 0 (ValueError otherwise, also for a non-number)."""
    return _positive_hz(value, name, "a sample rate")


def positive_freq(value, name: str) -> float:
    """A frequency, Hz: a finite number > 0 (ValueError otherwise, also for a non-number)."""
    return _positive_hz(value, name, "a frequency")


def signal_1d(x, name: str = "x", min_len: int = 2) -> np.ndarray:
    """A real, finite 1-D float64 signal of at least ``min_len`` samples."""
    a = np.asarray(x)
    if np.iscomplexobj(a):
        raise ValueError(f"{name} must be real-valued")
    a = np.asarray(a, dtype=np.float64)
    if a.ndim != 1:
        raise ValueError(f"{name} must be a 1-D signal; got shape {a.shape}")
    if a.size < min_len:
        raise ValueError(f"{name} needs at least {min_len} samples; got {a.size}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or infinite samples")
    return a
