"""Option checks shared by the integrators: TypeError for a wrong type, ValueError naming the
option, its unit and the accepted range for a wrong value (before any C code runs)."""
import math
import numbers

import numpy as np


def _real(name, value, accepted, lo=-math.inf, hi=math.inf, lo_open=False, hi_open=False,
          allow_inf=False):
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__}; "
                        f"accepted range {accepted}")
    v = float(value)
    if math.isnan(v) or (math.isinf(v) and not allow_inf) or v < lo or v > hi \
            or (lo_open and v == lo) or (hi_open and v == hi):
        raise ValueError(f"{name} = {value!r} is out of range; accepted range {accepted}")
    return v


def _integer(name, value, lo, hi):
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {type(value).__name__}; "
                        f"accepted range [{lo}, {hi}]")
    v = int(value)
    if v < lo or v > hi:
        raise ValueError(f"{name} = {v} is out of range; accepted range [{lo}, {hi}]")
    return v


def _choice(name, value, choices):
    """Case-insensitive choice; returns the canonical spelling."""
    if isinstance(value, str):
        for c in choices:
            if value.lower() == c.lower():
                return c
    raise ValueError(f"{name} = {value!r} is not accepted; choose one of: "
                     f"{', '.join(repr(c) for c in choices)}")


def _atol(value, n):
    acc = "(0, inf) or an array of n such values"
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return _real("atol", value, acc, 0.0, lo_open=True)
    try:
        a = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"atol must be a real number or an array of n = {n} real numbers "
                        f"({exc})") from None
    if a.ndim == 0:
        return _real("atol", float(a), acc, 0.0, lo_open=True)
    if a.ndim != 1 or a.shape[0] != n:
        raise ValueError(f"atol must be a scalar or a 1-D array of length n = {n}, got shape "
                         f"{a.shape}")
    if not np.all(np.isfinite(a) & (a > 0)):
        raise ValueError("atol entries must be finite and > 0; accepted range (0, inf) for each "
                         "of the n states")
    return a
