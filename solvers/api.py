"""The solver API: :func:`simulate` runs one scenario with any backend and returns a Result."""
from __future__ import annotations

import math
import sys
import time

import numpy as np

from bearing_cy._validate import check_choice, check_real
from .result import EventLog, Result

SOLVERS = ("cvode", "rk4", "sksundae", "scipy")


class SolverError(RuntimeError):
    """An integration failed. ``flag`` is SUNDIALS' flag name (or the backend's), ``status`` its
    value, ``result`` the partial :class:`~solvers.result.Result` up to the failure."""

    def __init__(self, message, flag, status, result=None):
        super().__init__(message)
        self.flag = flag
        self.status = status
        self.result = result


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


DEFAULT_RTOL = 3e-4     # cheapest within 1 % on 1x-3x BPFO: bench/run.py, docs/performance.md
LUBRICATED_RK4_DT = 2.5e-7   # s; dry contacts take the paper's 1e-6 s


def default_atol(nb):
    """Per-state absolute tolerances for the adaptive solvers, SI.

    Shaft and housing: 3e-10 m and 3e-6 m/s, 0.3 % of the in-band motion a housing sensor sees
    (0.1-1 um, 0.1-1 mm/s). Balls: 3e-9 m and 3e-5 m/s; a ball matters through its contact force,
    and 3 nm is 0.1 % of a ~3 um Hertz deflection. These are 1e-10/1e-9/1e-6/1e-5 scaled with
    rtol from 1e-4 to 3e-4: bench/run.py's accuracy-cost curve over rtol (atol scaled with it)
    finds 3e-4 the cheapest setting that keeps the 1x-3x BPFO amplitudes of the default case
    within 1 % of RK4 at 1e-7 s, dry and lubricated (docs/performance.md).
    """
    return np.array([3e-10] * 2 + [3e-9] * nb + [3e-6] * 2 + [3e-5] * nb)


def _event_log(ev):
    """Integrators report events as an EventLog or a dict of arrays (the C driver)."""
    return ev if isinstance(ev, EventLog) else EventLog.from_dict(ev)


def solver_options(solver, kernel, **options):
    """``options`` with the defaults :func:`make_integrator` applies: ``rtol = DEFAULT_RTOL``
    and ``atol = default_atol(nb)`` for the adaptive solvers, ``dt = LUBRICATED_RK4_DT`` for
    RK4 on lubricated contacts."""
    check_choice("solver", solver, SOLVERS)
    if solver != "rk4":
        options.setdefault("rtol", DEFAULT_RTOL)
        options.setdefault("atol", default_atol(kernel.nb))
    elif kernel.info.get("coupling", "dry") != "dry":
        # the film's damping needs a finer step: 1e-6 s chatters, 5e-7 s is ~10 % off
        options.setdefault("dt", LUBRICATED_RK4_DT)
    return options


def make_integrator(solver, kernel, t0, y0, **options):
    """Build the integrator of ``solver`` (see :data:`SOLVERS`) with the defaults of
    :func:`solver_options`."""
    options = solver_options(solver, kernel, **options)
    if solver == "cvode":
        from ._cvode import CvodeIntegrator
        return CvodeIntegrator(kernel, t0, y0, **options)
    if solver == "rk4":
        from ._rk4 import Rk4Integrator
        return Rk4Integrator(kernel, t0, y0, **options)
    if solver == "sksundae":
        from .backends import SksundaeIntegrator
        return SksundaeIntegrator(kernel, t0, y0, **options)
    from .backends import ScipyIntegrator
    return ScipyIntegrator(kernel, t0, y0, **options)


def simulate(scenario=None, solver="cvode", duration=1.0, settle=0.2, output_rate=20000.0,
             observer=None, progress=None, chunk=4096, raise_on_failure=True, y0=None, **options):
    """Simulate a scenario from its static equilibrium and return a :class:`Result`.

    Parameters
    ----------
    scenario : bearing_cy.scenario.Scenario, optional
        The case; default: the paper's default case (outer race, 0.5 mm, 22 kg, dry, 1500 rpm).
    solver : {"cvode", "rk4", "sksundae", "scipy"}
        ``cvode``: SUNDIALS CVODE from Cython (adaptive BDF, events at every defect entry and
        exit). ``rk4``: fixed-step RK4, the paper's method (option ``dt``, default 1e-6 s
        dry and 2.5e-7 s lubricated, the steps its spectrum needs).
        ``sksundae`` and ``scipy``: independent cross-checks (slower).
    duration : float
        Simulated time kept after settling, s.
    settle : float
        Time discarded first, s (MODEL.md D6; default 0.2 s).
    output_rate : float
        Output sample rate, Hz (outputs come from the solver's interpolant; the sensor signal is
        decimated from them with an anti-alias filter).
    observer : object, optional
        Receives ``start``, ``chunk`` and ``finish`` calls while the solve runs (see
        :class:`viz.RerunObserver`).
    progress : bool or None
        Show a progress bar on stderr; None: when stderr is a terminal.
    chunk : int
        Output samples per chunk handed to the observer (bounds memory of streaming).
    raise_on_failure : bool
        Raise :class:`SolverError` (with the SUNDIALS flag name and the partial result) when the
        integration fails; False returns the partial result with ``status`` and ``message``.
    y0 : array_like, optional
        Initial state; default: the static equilibrium.
    **options
        Passed to the integrator: ``rtol, atol, method ("bdf" | "adams"), max_step,
        first_step, max_num_steps, jacobian ("analytic" | "dq"), max_order, linear_solver
        ("arrowhead" | "dense")`` (cvode); ``dt`` (rk4); ``method`` ("LSODA", "Radau", "BDF",
        ...) for scipy. Adaptive solvers default to ``rtol = 3e-4`` and :func:`default_atol`.

    Returns
    -------
    Result

    Examples
    --------
    >>> from solvers import simulate
    >>> r = simulate(duration=0.02, settle=0.0, output_rate=10000.0)
    >>> r.success, r.t.shape
    (True, (200,))
    """
    from bearing_cy.scenario import Scenario
    from bearing_cy.static import equilibrium

    if scenario is None:
        scenario = Scenario()
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario must be a bearing_cy.scenario.Scenario, got "
                        f"{type(scenario).__name__}")
    check_choice("solver", solver, SOLVERS)
    duration = check_real("duration", duration, "s", 0.0, 1e4, lo_open=True)
    settle = check_real("settle", settle, "s", 0.0, 1e4)
    output_rate = check_real("output_rate", output_rate, "Hz", 100.0, 1e7)
    if not isinstance(chunk, int) or chunk < 1:
        raise ValueError(f"chunk (samples) must be a positive integer, got {chunk!r}")
    n_out = int(round(duration * output_rate))
    if n_out < 2:
        raise ValueError(f"duration * output_rate = {duration * output_rate:g} samples; need >= 2")

    kernel = scenario.kernel()
    if y0 is None:
        y0 = equilibrium(scenario, 0.0, kernel)
    options = solver_options(solver, kernel, **options)     # recorded in the Result
    wall0 = time.perf_counter()
    integ = make_integrator(solver, kernel, 0.0, y0, **options)
    if progress is None:
        progress = sys.stderr.isatty() and duration + settle >= 0.5
    bar = Progress(settle + duration, f"{solver}", enabled=bool(progress))

    if observer is not None:
        observer.start(scenario, kernel.nb)
    try:
        n_ev_seen = 0
        failed = False
        # settling: advance in pieces so that Ctrl-C and the progress bar stay responsive
        if settle > 0:
            for ts in np.linspace(0, settle, max(2, int(math.ceil(settle / 0.05)) + 1))[1:]:
                Y = integ.advance(np.array([ts]))
                bar.update(ts)
                if len(Y) < 1:
                    failed = True
                    break
        grid = settle + np.arange(1, n_out + 1) / output_rate
        ts_, ys_, fi_, fo_, acc_ = [], [], [], [], []
        nb = kernel.nb
        if not failed:
            for a in range(0, n_out, chunk):
                tc = grid[a:a + chunk]
                Y = integ.advance(tc)
                tc = tc[:len(Y)]
                fi, fo, dY = kernel.on_grid(tc, Y)
                acc = dY[:, [2 + nb, 3 + nb]]
                ts_.append(tc); ys_.append(Y); fi_.append(fi); fo_.append(fo); acc_.append(acc)
                if observer is not None:
                    new = _event_log(integ.events).select(slice(n_ev_seen, None))
                    n_ev_seen += len(new)
                    observer.chunk(tc, Y, fi, fo, acc[:, 0], acc[:, 1], new)
                bar.update(tc[-1] if len(tc) else settle)
                if len(Y) < len(grid[a:a + chunk]):
                    failed = True
                    break
    finally:
        # Ctrl-C: leave the terminal tidy; the integrator frees its C memory itself
        bar.close()
    wall = time.perf_counter() - wall0

    n = kernel.n
    cat = (lambda xs, shape: np.concatenate(xs) if xs else np.zeros(shape))
    events = _event_log(integ.events)
    stats = dict(integ.stats())
    stats["events"] = len(events)
    stats["wall_s"] = wall
    res = Result(t=cat(ts_, (0,)), y=cat(ys_, (0, n)), f_in=cat(fi_, (0, nb)),
                 f_out=cat(fo_, (0, nb)), acc=cat(acc_, (0, 2)), events=events, stats=stats,
                 status=int(integ.status), message=str(integ.message), solver=solver,
                 scenario=scenario,
                 options={"duration": duration, "settle": settle, "output_rate": output_rate,
                          **{k: (v.tolist() if isinstance(v, np.ndarray) else v)
                             for k, v in options.items()}})
    if observer is not None:
        observer.finish(res)
    if failed and raise_on_failure:
        flag = res.message.split(":")[0].strip()
        raise SolverError(f"{solver} failed at t = {integ.t:.9g} s: {res.message}", flag,
                          res.status, res)
    return res
