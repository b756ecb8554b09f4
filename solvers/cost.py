"""The cost of a run, estimated from its inputs before anything is integrated.

:func:`estimate_run` counts what a :func:`solvers.simulate` call will produce and do: output
samples, the bytes it keeps in memory (``keep="all"``) or streams to disk (``stream_to``), and
the integrator steps (exactly for RK4, ``span / dt``; for the adaptive solvers from the measured
rate of :data:`ADAPTIVE_STEPS_PER_S`). :func:`check_run` refuses it against
:data:`bearing_cy.plumbing.limits.LIMITS` with a :class:`~bearing_cy.plumbing.limits.TooLargeError` naming the
input, the estimate and the limit, unless ``allow_large``; a streamed run is also refused when
the disk holding its folder has less room than it will write.
"""
from __future__ import annotations

import math
import os
import shutil
from dataclasses import dataclass

from bearing_cy.plumbing.limits import TooLargeError, check_limit, format_bytes

__all__ = ["RunCost", "estimate_run", "check_run", "ADAPTIVE_STEPS_PER_S"]

#: steps per simulated second of CVODE (and the other adaptive solvers) on the default case,
#: rounded up from docs/performance.md (79,227 dry, 76,146 lubricated, 8 balls)
ADAPTIVE_STEPS_PER_S = 1e5


@dataclass(frozen=True)
class RunCost:
    """What one run costs. ``samples`` (output rows), ``row_bytes`` (bytes of one row: time,
    state, the per-ball forces, two accelerations), ``memory`` (peak bytes held with
    ``keep="all"``: the chunks and their concatenation), ``disk`` (bytes a streamed run writes),
    ``steps`` (integrator steps), ``steps_exact`` (True for RK4), ``span`` (simulated s,
    settling included)."""

    samples: int
    row_bytes: int
    memory: int
    disk: int
    steps: float
    steps_exact: bool
    span: float
    solver: str


def _state_size(scenario):
    n = getattr(scenario, "state_size", None)
    if isinstance(n, int) and n > 0:
        return n
    return 2 * (2 + scenario.bearing.n_balls)


def estimate_run(scenario, solver="cvode", duration=1.0, settle=0.2, output_rate=20000.0,
                 keep="all", dt=None, **options):
    """Estimate the cost of ``simulate(scenario, solver, duration, settle, output_rate, keep,
    dt=..., **options)`` (arguments already validated).

    Examples
    --------
    >>> from bearing_cy import Scenario
    >>> from solvers.cost import estimate_run
    >>> c = estimate_run(Scenario(), "rk4", duration=1.0, settle=0.2, output_rate=20000.0)
    >>> c.samples, c.steps, c.row_bytes
    (20000, 1200000.0, 312)
    """
    nb = scenario.bearing.n_balls
    n = _state_size(scenario)
    samples = int(round(float(duration) * float(output_rate)))
    row = 8 * (1 + n + 2 * nb + 2)
    span = float(duration) + float(settle)
    if solver == "rk4":
        if dt is None:
            from .options import DRY_RK4_DT, LUBRICATED_RK4_DT
            dt = LUBRICATED_RK4_DT if scenario.lubricated else DRY_RK4_DT
        steps, exact = math.ceil(span / float(dt) - 1e-9), True
    else:
        steps, exact = ADAPTIVE_STEPS_PER_S * span, False
        # an option that bounds the step raises the count: CVODE takes at least span / max_step
        # steps (max_step = 0 or inf is no bound); first_step and max_num_steps do not lower it
        hmax = options.get("max_step")
        if hmax is not None and not isinstance(hmax, bool):
            hmax = float(hmax)
            if 0.0 < hmax < math.inf:
                steps = max(steps, math.ceil(span / hmax - 1e-9))
    memory = 2 * samples * row if keep == "all" else 0
    return RunCost(samples=samples, row_bytes=row, memory=memory, disk=samples * row,
                   steps=float(steps), steps_exact=exact, span=span, solver=solver)


def _free_bytes(path):
    p = os.path.abspath(os.fspath(path))
    while p and not os.path.exists(p):
        parent = os.path.dirname(p)
        if parent == p:
            break
        p = parent
    try:
        return shutil.disk_usage(p).free
    except OSError:
        return None


def check_run(cost, *, allow_large=False, stream_to=None, names=None):
    """Refuse a run whose :class:`RunCost` is above the limits (:mod:`bearing_cy.plumbing.limits`).

    Parameters
    ----------
    cost : RunCost
    allow_large : bool
        Lift the limits (long but legitimate work); the disk room is still checked.
    stream_to : path, optional
        The run folder of a streamed run (its disk's free room is checked).
    names : dict, optional
        How the caller's user spells the inputs (``{"duration": "--duration", ...}``).

    Raises
    ------
    bearing_cy.plumbing.limits.TooLargeError

    Examples
    --------
    >>> from bearing_cy import Scenario
    >>> from solvers.cost import estimate_run, check_run
    >>> c = estimate_run(Scenario(), "rk4", duration=1.0, settle=0.2, output_rate=2e4, dt=1e-15)
    >>> try:
    ...     check_run(c)
    ... except ValueError as e:
    ...     print(str(e)[:60])
    the RK4 steps (settle + duration) / dt is 1.2e+15 steps; the
    """
    nm = {"duration": "duration", "settle": "settle", "output_rate": "output_rate",
          "dt": "dt", "stream_to": "stream_to", "allow": "allow_large=True"}
    nm.update(names or {})
    check_limit("samples", cost.samples, f"the output ({nm['duration']} * {nm['output_rate']})",
                allow_large=allow_large,
                hint=f"a lower {nm['output_rate']} or a shorter {nm['duration']}")
    if cost.steps_exact:
        what = f"the RK4 steps ({nm['settle']} + {nm['duration']}) / {nm['dt']}"
    else:
        what = (f"the {cost.solver} steps, estimated at the larger of {ADAPTIVE_STEPS_PER_S:.0e} "
                f"per simulated second and (settle + duration) / max_step over {nm['settle']} + "
                f"{nm['duration']} = {cost.span:g} s,")
    check_limit("steps", cost.steps, what, allow_large=allow_large,
                hint=f"a shorter {nm['settle']} + {nm['duration']}")
    if cost.memory:
        check_limit("memory", cost.memory, f"the memory kept by {cost.samples:.3g} samples of "
                    f"{cost.row_bytes} bytes (twice, while they are joined)",
                    allow_large=allow_large,
                    hint=f"{nm['stream_to']} DIR keeps nothing in memory")
    if stream_to is not None:
        free = _free_bytes(stream_to)
        if free is not None and cost.disk > free:
            raise TooLargeError(
                f"the run streams {format_bytes(cost.disk)} to {os.fspath(stream_to)!r}, but "
                f"its disk has {format_bytes(free)} free; free some room, or a lower "
                f"{nm['output_rate']} or a shorter {nm['duration']}", "disk", cost.disk, free,
                nm["stream_to"])
    return cost

