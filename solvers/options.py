"""The solver options table: per solver, every option's name, default and check.

:data:`OPTIONS` is read by :func:`solvers.simulate` (names, checks and defaults), by the command
line (help texts) and by the sweeps (the accepted parameter names). An option's check runs in
Python before any compiled code: TypeError for a wrong type, ValueError naming the option, its
unit and the accepted range for a wrong value.

The project's defaults that differ from an integrator's own are applied by
:func:`solver_options` (``Option.applied``): ``rtol = default_rtol(kernel)`` (DEFAULT_RTOL,
or REDUCED_RTOL for the reduced model), ``atol =
default_atol(nb, nz)`` and ``max_step`` = half the shortest defect passage
(:func:`shortest_passage`) for the adaptive solvers, and RK4's ``dt`` (1e-6 s, the paper's, dry
and with the film element; :data:`LUBRICATED_RK4_DT` with the paper's film law). The
other defaults are the integrators' own, stated here too (tests/solvers/test_reliability.py
checks them against the signatures).

Examples
--------
>>> from solvers.options import OPTIONS, DEFAULT_RTOL
>>> from bearing_cy import Scenario
>>> OPTIONS["cvode"]["rtol"].default_for(Scenario().kernel()) == DEFAULT_RTOL == 1e-4
True
>>> sorted(OPTIONS["rk4"])
['dt']
"""
from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

from bearing_cy.plumbing.validate import (check_bool, check_choice, check_int, check_real,
                                  unknown_name_message)

DEFAULT_RTOL = 1e-4     # cheapest within 1 % on 1x-3x BPFO: bench/run.py, docs/performance.md
REDUCED_RTOL = 3e-5     # the reduced model's (balls="quasistatic"): see default_rtol
DRY_RK4_DT = 1e-6       # s: the paper's step (also right for the film element)
LUBRICATED_RK4_DT = 2.5e-7   # s: the paper's film law, c_EHL across the whole approach
#                              (1e-6 s chatters, 5e-7 s ~10 % off)
INT_MAX = 2**31 - 1


def default_atol(nb, nz=0, balls="dynamic"):
    """Per-state absolute tolerances for the adaptive solvers, SI.

    Each state's atol is scaled to the signal it must resolve (issue 19). Shaft and housing:
    1e-12 m and 1e-9 m/s, 0.002-0.02 % of a healthy bearing's housing motion (about 2-5e-5
    m/s RMS, a few nm in band) and of the smallest fault line of the paper's grid (~0.004
    mm/s): the solver's error otherwise excites the lightly damped shaft-and-housing mode
    (Q ~ 80, ~400 Hz); at the former 1e-10 m and 1e-6 m/s the healthy velocity RMS came out
    +88 % (22 kg) to +590 % (32 kg) off with the centrifugal force on, and a lubricated
    defect's 0.004 mm/s 1x line 1.6 %. Balls: 1e-9 m and 1e-5 m/s; a ball matters through its
    contact force, and 1 nm is 0.03 % of a ~3 um Hertz deflection. Film forces (``nz`` = 2 nb
    states with the film element): 3e-3 N, about 1e-9 m of an unloaded film's compression at
    its tangent (-dP/dh_c ~ 3-9e6 N/m at q_reg). With rtol = DEFAULT_RTOL (1e-4) these keep
    the velocity RMS and the 1x-3x fault lines (the ball-pass lines when healthy) within 1 %
    of a converged reference (rtol 1e-6, atol / 100) across the paper's grid, for 1.1-1.9x
    the steps of the former setting (bench/tolerances.py, bench/tolerances.json;
    docs/performance.md). In the reduced model (``balls="quasistatic"``) neither balls nor
    films have a state: [X_s, X_h, V_s, V_h], 3e-12 m and 3e-8 m/s with :func:`default_rtol`
    (a third of its former setting: the 2x ball-pass line at no load was 1.7 % off).
    """
    if balls == "quasistatic":
        return np.array([3e-12] * 2 + [3e-8] * 2)
    return np.array([1e-12] * 2 + [1e-9] * nb + [1e-9] * 2 + [1e-5] * nb + [3e-3] * nz)


def default_rtol(kernel):
    """CVODE's rtol for a kernel: DEFAULT_RTOL (1e-4) for the full model, REDUCED_RTOL (3e-5)
    for the reduced model, with a tenth of the atol (:func:`default_atol`). Its steps are cheap
    (4 states) and the loose setting left up to 9 % of solver error on the small lines of the
    paper's grid (a 1xBPFO of 0.004 mm/s at 32 kg, the healthy bearing's RMS of 0.013 mm/s:
    the 1e-6 m/s atol is a quarter of them); at 3e-5 with atol / 10 the solver's share stays
    within 0.3 % on the lines for about 25 % more steps (bench/equivalence.py)."""
    return REDUCED_RTOL if getattr(kernel, "quasistatic", False) else DEFAULT_RTOL


def default_method(kernel):
    """CVODE's multistep family for a kernel: BDF for the full model (its balls' contact modes
    and the film states are stiff), Adams for the reduced model (``balls="quasistatic"``:
    shaft and housing only, its fastest mode the housing's on the bearing near 1.4 kHz, not
    stiff), where it takes about a third fewer steps than BDF for a smaller error
    (docs/performance.md)."""
    return "adams" if getattr(kernel, "quasistatic", False) else "bdf"


def default_output(kernel):
    """How CVODE delivers the outputs: ``"steps"`` for the reduced model (one internal step
    per call, every output within it interpolated at once: no CVode call and no root
    evaluation per output; 7-11 % less CPU at 20 kHz outputs for the same steps, issue 25,
    bench/levers.py), ``"normal"`` (one CV_NORMAL call per output) for the full model, whose
    results stay as they were."""
    return "steps" if getattr(kernel, "quasistatic", False) else "normal"


def shortest_passage(kernel):
    """The shortest time a ball takes to cross a defect window, 2 h / |omega_rel| (s), or
    None without defects."""
    p = kernel.spec
    out = None
    for d in p.defects:
        if d.kind == "ball":
            w = d.rho * p.omega_c
        else:
            w = abs(p.omega_c - (p.omega_s if d.race == "inner" else 0.0))
        if p.slip.on:
            w *= 1.1          # the wander's fastest passages are at most a few % faster
        if w > 0:
            tp = 2.0 * d.half_angle / w
            out = tp if out is None else min(out, tp)
    return out


def default_max_step(kernel):
    """Half the shortest defect passage (s; None without defects): a root function that
    changed sign twice within one step (a ball entering and leaving) would be missed."""
    tp = shortest_passage(kernel)
    return None if tp is None else 0.5 * tp


# ---- checks: check(name, value, options, n) -> the value to use --------------------------------
def check_rtol(name, v, o, n):
    return check_real(name, v, "", 0.0, 1.0, lo_open=True, hi_open=True, accepted="(0, 1)")


def check_atol(name, value, o, n):
    """A scalar > 0 or an array of ``n`` such values."""
    acc = "(0, inf) or an array of n such values"
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return check_real(name, value, "", 0.0, lo_open=True, accepted=acc)
    try:
        a = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be a real number or an array of n = {n} real numbers "
                        f"({exc})") from None
    if a.ndim == 0:
        return check_real(name, float(a), "", 0.0, lo_open=True, accepted=acc)
    if a.ndim != 1 or a.shape[0] != n:
        raise ValueError(f"{name} must be a scalar or a 1-D array of length n = {n}, got shape "
                         f"{a.shape}")
    if not np.all(np.isfinite(a) & (a > 0)):
        raise ValueError(f"{name} entries must be finite and > 0; accepted range (0, inf) for "
                         f"each of the n states")
    return a


def choice(*choices):
    """A case-insensitive choice; the check returns the canonical spelling."""
    def check(name, v, o, n):
        return check_choice(name, v, choices, ignore_case=True)
    check.choices = choices
    return check


def integer(lo, hi=INT_MAX):
    def check(name, v, o, n):
        return check_int(name, v, "", lo, hi)
    return check


def real(unit, lo, accepted, lo_open=False, allow_inf=False):
    def check(name, v, o, n):
        return check_real(name, v, unit, lo, lo_open=lo_open, allow_inf=allow_inf,
                          accepted=accepted)
    return check


def check_max_order(name, v, o, n):
    adams = str(o.get("method", "bdf")).lower() == "adams"
    return check_int(name, v, "", 0, 12 if adams else 5)


def check_dt(name, v, o, n):
    return check_real(name, v, "s", 0.0, 1e-3, lo_open=True, accepted="(0, 1e-3]")


def check_flag(name, v, o, n):
    return check_bool(name, v)


def check_first_step_scipy(name, v, o, n):
    return None if v is None else check_real(name, v, "s", 0.0, lo_open=True,
                                             accepted="(0, inf) or None")


@dataclass(frozen=True)
class Option:
    """One solver option: ``default`` (a value, or a function of the kernel for the defaults
    that depend on the case), ``check(name, value, options, n)``, ``doc`` (unit and meaning),
    and ``applied``: :func:`solver_options` passes the default to the integrator (the project's
    default, not the integrator's own)."""

    default: object
    check: object
    doc: str
    applied: bool = False

    def default_for(self, kernel):
        return self.default(kernel) if callable(self.default) else self.default


_RTOL = Option(default_rtol, check_rtol, "relative tolerance (default 1e-4; 3e-5 for the "
               "reduced model)", applied=True)
_ATOL = Option(lambda k: default_atol(k.nb, k.nz, k.spec.balls), check_atol,
               "absolute tolerance(s), SI per state (default: solvers.options.default_atol)",
               applied=True)
_JACOBIAN = Option("analytic", choice("analytic", "dq"),
                   "analytic: the kernel's Jacobian; dq: difference quotients")
_MAX_STEP_0 = Option(default_max_step, real("s", 0.0, "[0, inf), 0 = no limit"),
                     "largest step, s (default: half the shortest defect passage)",
                     applied=True)
_FIRST_STEP_0 = Option(0.0, real("s", 0.0, "[0, inf), 0 = CVODE's estimate"),
                       "first step, s")
_MAX_NUM_STEPS = Option(100000, integer(1), "most internal steps between two outputs")

OPTIONS = {
    "cvode": {
        "rtol": _RTOL, "atol": _ATOL,
        "method": Option(default_method, choice("bdf", "adams"),
                         "linear multistep method (default: bdf; adams for the reduced model, "
                         "which is not stiff)", applied=True),
        "max_step": _MAX_STEP_0, "first_step": _FIRST_STEP_0, "max_num_steps": _MAX_NUM_STEPS,
        "jacobian": _JACOBIAN,
        "max_order": Option(0, check_max_order, "largest order, 0 = CVODE's (BDF 5, Adams 12)"),
        "linear_solver": Option("arrowhead", choice("arrowhead", "dense"),
                                "arrowhead: O(N_b) structure-exploiting; dense: SUNDIALS' LU"),
        # the Newton-matrix reuse knobs (0 = SUNDIALS' defaults)
        "lsetup_frequency": Option(0, integer(0), "steps between linear-solver setups"),
        "jac_eval_frequency": Option(0, integer(0), "steps between Jacobian evaluations"),
        "dgmax_lsetup": Option(0.0, real("", 0.0, "[0, inf), 0 = SUNDIALS' 0.3"),
                               "gamma change that forces a setup"),
        "fused_ops": Option(False, check_flag, "fused N_Vector operations"),
        "nonlinear_solver": Option("newton", choice("newton", "fixedpoint"),
                                   "newton (with the linear solver); fixedpoint: functional "
                                   "iteration, no Jacobian (non-stiff problems)"),
        "output": Option(default_output, choice("normal", "steps"),
                         "normal: a CVode call per output; steps: outputs interpolated after "
                         "each internal step (default for the reduced model)", applied=True),
    },
    "rk4": {
        # dry and the film element: the integrator's own 1e-6 s (None: not passed)
        "dt": Option(lambda k: LUBRICATED_RK4_DT
                     if k.spec.coupling == "paper" else None, check_dt,
                     "step, s (1e-6 dry and film element, the paper's; 2.5e-7 with the paper's "
                     "film law)", applied=True),
    },
    "sksundae": {
        "rtol": _RTOL, "atol": _ATOL,
        "method": Option("BDF", choice("BDF", "Adams"), "linear multistep method"),
        "max_num_steps": _MAX_NUM_STEPS, "max_step": _MAX_STEP_0, "first_step": _FIRST_STEP_0,
        "jacobian": _JACOBIAN,
    },
    "scipy": {
        "method": Option("LSODA", choice("LSODA", "Radau", "BDF", "RK45", "RK23", "DOP853"),
                         "solve_ivp's method"),
        "rtol": _RTOL, "atol": _ATOL,
        "max_step": Option(lambda k: default_max_step(k) or math.inf,
                           real("s", 0.0, "(0, inf]", lo_open=True, allow_inf=True),
                           "largest step, s (default: half the shortest defect passage)",
                           applied=True),
        "first_step": Option(None, check_first_step_scipy, "first step, s; None: the solver's"),
        "jacobian": _JACOBIAN,
    },
}
SOLVERS = tuple(OPTIONS)


def option_names(solver=None):
    """The option names of ``solver``; None: of every solver, in table order, each once."""
    if solver is not None:
        return tuple(OPTIONS[solver])
    out = []
    for table in OPTIONS.values():
        out += [k for k in table if k not in out]
    return tuple(out)


def check_option_names(solver, options):
    """TypeError naming an option ``solver`` does not take, with the close matches."""
    check_choice("solver", solver, SOLVERS)
    accepted = option_names(solver)
    for k in options:
        if k not in accepted:
            others = [s for s in SOLVERS if k in OPTIONS[s]]
            also = f" (it is an option of {', '.join(others)})" if others else ""
            raise TypeError(unknown_name_message(f"{solver} option", k, accepted) + also)


def validate_options(solver, options, n):
    """Check the names and values of ``solver``'s options in Python, before any compiled code
    runs; ``n`` is the state size."""
    check_option_names(solver, options)
    check_option_values(solver, options, n)


def check_option_values(solver, options, n):
    """Check the values of ``solver``'s options, their names checked already
    (:func:`check_option_names`); ``n`` is the state size."""
    table = OPTIONS[solver]
    for k, v in options.items():
        table[k].check(k, v, options, n)


def solver_options(solver, kernel, **options):
    """``options`` (checked already: :func:`validate_options`) with the project's defaults
    (``Option.applied``) added where not given."""
    for k, opt in OPTIONS[solver].items():
        if opt.applied and k not in options:
            d = opt.default_for(kernel)
            if d is not None:
                options[k] = d
    return options
