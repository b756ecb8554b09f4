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
    from bearing_cy._validate import close_matches_hint
    hint = close_matches_hint(value, choices) if isinstance(value, str) else ""
    raise ValueError(f"{name} = {value!r} is not accepted{hint}; choose one of: "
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


_METHODS = {"cvode": ("bdf", "adams"), "sksundae": ("BDF", "Adams"),
            "scipy": ("LSODA", "Radau", "BDF", "RK45", "RK23", "DOP853")}


def validate_options(solver, options, n):
    """Check the values of ``simulate``'s solver options in Python, before any compiled code
    runs (the integrators check them again). ``options`` names were checked already."""
    o = options
    if "rtol" in o:
        _real("rtol", o["rtol"], "(0, 1)", 0.0, 1.0, lo_open=True, hi_open=True)
    if "atol" in o:
        _atol(o["atol"], n)
    if "method" in o:
        _choice("method", o["method"], _METHODS[solver])
    if "jacobian" in o:
        _choice("jacobian", o["jacobian"], ("analytic", "dq"))
    if "linear_solver" in o:
        _choice("linear_solver", o["linear_solver"], ("arrowhead", "dense"))
    if "max_num_steps" in o:
        _integer("max_num_steps", o["max_num_steps"], 1, 2**31 - 1)
    if "max_order" in o:
        adams = str(o.get("method", "bdf")).lower() == "adams"
        _integer("max_order", o["max_order"], 0, 12 if adams else 5)
    if "dt" in o:
        _real("dt (s)", o["dt"], "(0, 1e-3]", 0.0, 1e-3, lo_open=True)
    # CVODE's Newton-matrix reuse knobs (0 = SUNDIALS' defaults)
    for k in ("lsetup_frequency", "jac_eval_frequency"):
        if k in o:
            _integer(k, o[k], 0, 2**31 - 1)
    if "dgmax_lsetup" in o:
        _real("dgmax_lsetup", o["dgmax_lsetup"], "[0, inf), 0 = SUNDIALS' 0.3", 0.0)
    if "fused_ops" in o and not isinstance(o["fused_ops"], (bool, np.bool_)):
        raise TypeError(f"fused_ops = {o['fused_ops']!r}: give True or False")
    if solver == "scipy":
        if "max_step" in o:
            _real("max_step", o["max_step"], "(0, inf] s", 0.0, lo_open=True, allow_inf=True)
        if o.get("first_step") is not None:
            _real("first_step", o["first_step"], "(0, inf) s", 0.0, lo_open=True)
    else:
        if "max_step" in o:
            _real("max_step", o["max_step"], "[0, inf) s, 0 = no limit", 0.0)
        if "first_step" in o:
            _real("first_step", o["first_step"], "[0, inf) s, 0 = CVODE's estimate", 0.0)
