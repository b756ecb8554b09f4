"""Validation helpers: types first, then values, with messages naming field, unit and range."""
from __future__ import annotations

import math
import numbers


def _unit(unit: str) -> str:
    return f" ({unit})" if unit else ""


def check_real(name, value, unit, lo=-math.inf, hi=math.inf, lo_open=False, hi_open=False):
    """Return ``float(value)`` or raise TypeError/ValueError naming ``name``, its unit and range."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name}{_unit(unit)} must be a real number, got {type(value).__name__}")
    v = float(value)
    lb = "(" if lo_open else "["
    rb = ")" if hi_open else "]"
    rng = f"{lb}{lo:g}, {hi:g}{rb}"
    if not math.isfinite(v):
        raise ValueError(f"{name}{_unit(unit)} must be finite, got {v}; accepted range {rng}")
    if v < lo or v > hi or (lo_open and v == lo) or (hi_open and v == hi):
        raise ValueError(f"{name}{_unit(unit)} = {v:g} is out of range; accepted range {rng}")
    return v


def check_int(name, value, unit, lo, hi):
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name}{_unit(unit)} must be an integer, got {type(value).__name__}")
    v = int(value)
    if v < lo or v > hi:
        raise ValueError(f"{name}{_unit(unit)} = {v} is out of range; accepted range [{lo}, {hi}]")
    return v


def check_choice(name, value, choices):
    if not isinstance(value, str) or value not in choices:
        hint = close_matches_hint(value, choices) if isinstance(value, str) else ""
        raise ValueError(f"{name} = {value!r} is not accepted{hint}; choose one of: "
                         f"{', '.join(choices)}")
    return value


def check_bool(name, value):
    if not isinstance(value, bool):
        raise TypeError(f"{name} must be True or False, got {value!r}")
    return value


def close_matches_hint(name, accepted):
    """'; did you mean 'x'?' from difflib's close matches, or ''."""
    import difflib
    close = difflib.get_close_matches(str(name), list(accepted), n=3, cutoff=0.6)
    return f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""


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
