"""The solver API: :func:`simulate` runs one scenario with any backend and returns a Result."""
from __future__ import annotations

import math
import os
import sys
import time

import numpy as np

from bearing_cy._validate import check_choice, check_real
from .impacts import PeakTracker, fine_times as impact_times, merge as impact_merge
from .result import EventLog, Result

SOLVERS = ("cvode", "rk4", "sksundae", "scipy")


class SolverError(RuntimeError):
    """An integration failed. ``flag`` is SUNDIALS' flag name (``CV_TOO_MUCH_WORK``,
    ``CV_ERR_FAILURE``, ``CV_CONV_FAILURE``, ``CV_RHSFUNC_FAIL`` ...) or the backend's
    (``RK4_NONFINITE``, ``SCIPY_FAILED``, ``NONFINITE``), ``status`` its value, ``t`` the time
    reached (s), ``result`` the partial :class:`~solvers.result.Result` up to the failure (every
    finite row computed before it)."""

    def __init__(self, message, flag, status, result=None, t=None):
        super().__init__(message)
        self.flag = flag
        self.status = status
        self.result = result
        self.t = t


# Options each integrator takes (simulate(**options)); a name not here is refused before any C
# runs, with the close matches suggested. tests/solvers/test_reliability.py checks these lists
# against the integrators' signatures.
SOLVER_OPTIONS = {
    "cvode": ("rtol", "atol", "method", "max_step", "first_step", "max_num_steps", "jacobian",
              "max_order", "linear_solver", "lsetup_frequency", "jac_eval_frequency",
              "dgmax_lsetup", "fused_ops"),
    "rk4": ("dt",),
    "sksundae": ("rtol", "atol", "method", "max_num_steps", "max_step", "first_step",
                 "jacobian"),
    "scipy": ("method", "rtol", "atol", "max_step", "first_step", "jacobian"),
}
KEEP = ("all", "none")


def unknown_name_message(what, name, accepted):
    """``what`` 'name' is not accepted, with the close matches (difflib) and the accepted list."""
    import difflib
    close = difflib.get_close_matches(str(name), accepted, n=3, cutoff=0.6)
    hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else "."
    return (f"{what} {name!r} is not accepted{hint} Accepted: "
            f"{', '.join(accepted) if accepted else 'none'}")


def check_option_names(solver, options):
    """TypeError naming an option ``solver`` does not take, with the close matches."""
    accepted = SOLVER_OPTIONS[solver]
    for k in options:
        if k not in accepted:
            others = [s for s, names in SOLVER_OPTIONS.items() if k in names]
            also = f" (it is an option of {', '.join(others)})" if others else ""
            raise TypeError(unknown_name_message(f"{solver} option", k, accepted) + also)


def highest_fault_frequency(scenario):
    """The highest frequency the result's spectra are labelled with, Hz: the third harmonic of
    the fastest defect frequency plus its shaft sideband (3 max(BPFO, BPFI, 2 BSF) + f_r)."""
    f = scenario.frequencies()
    return 3.0 * max(f["bpfo"], f["bpfi"], 2.0 * f["bsf"]) + f["fr"]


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


MIN_SETTLE = 1e-9           # s: the smallest settling time accepted (0 skips settling)
DEFAULT_RTOL = 1e-4     # cheapest within 1 % on 1x-3x BPFO: bench/run.py, docs/performance.md
LUBRICATED_RK4_DT = 2.5e-7   # s; for the legacy and paper film laws (c_EHL across the approach)


def default_atol(nb, nz=0):
    """Per-state absolute tolerances for the adaptive solvers, SI.

    Shaft and housing: 1e-10 m and 1e-6 m/s, 0.1-1 % of the in-band motion a housing sensor
    sees (0.1-1 um, 0.01-0.1 mm/s on the ball path). Balls: 1e-9 m and 1e-5 m/s; a ball matters
    through its contact force, and 1 nm is 0.03 % of a ~3 um Hertz deflection. Film forces
    (``nz`` = 2 nb states with the film element): 3e-3 N, the film force that an unloaded
    film's stiffness (k_EHL(q_reg), about 3e6 N/m) turns into 1e-9 m of compression, the balls'
    atol. With rtol = DEFAULT_RTOL (1e-4) these are the cheapest setting that keeps the 1x-3x
    BPFO amplitudes of the default case within 1 % of RK4 at 2.5e-7 s, dry and lubricated,
    over an rtol scan with atol scaled with it (measured: 0.63 % dry, 0.60 % lubricated at
    62k / 92k steps per simulated second; 3e-4 gave 1.1 % dry, 0.6-2 % lubricated; bench/run.py
    repeats the scan, docs/performance.md).
    """
    return np.array([1e-10] * 2 + [1e-9] * nb + [1e-6] * 2 + [1e-5] * nb + [3e-3] * nz)


def _event_log(ev):
    """Integrators report events as an EventLog or a dict of arrays (the C driver)."""
    return ev if isinstance(ev, EventLog) else EventLog.from_dict(ev)


def shortest_passage(kernel):
    """The shortest time a ball takes to cross a defect window, 2 h / |omega_rel| (s), or
    None without defects."""
    p = kernel.info
    out = None
    for d in p.get("defects", ()):
        w = abs(p["omega_c"] - (p["omega_s"] if d["race"] == "inner" else 0.0))
        if w > 0:
            tp = 2.0 * d["half_angle"] / w
            out = tp if out is None else min(out, tp)
    return out


def solver_options(solver, kernel, **options):
    """``options`` with the defaults :func:`make_integrator` applies: ``rtol = DEFAULT_RTOL``,
    ``atol = default_atol(nb, nz)`` and ``max_step`` = half the shortest defect passage
    (:func:`shortest_passage`: a root function that changed sign twice within one step would be
    missed) for the adaptive solvers; ``dt = LUBRICATED_RK4_DT`` for RK4 on the legacy and
    paper film laws."""
    check_choice("solver", solver, SOLVERS)
    check_option_names(solver, options)
    if solver != "rk4":
        options.setdefault("rtol", DEFAULT_RTOL)
        options.setdefault("atol", default_atol(kernel.nb, kernel.nz))
        tp = shortest_passage(kernel)
        if tp is not None:
            options.setdefault("max_step", 0.5 * tp)
    elif kernel.info.get("coupling", "dry") in ("legacy", "paper"):
        # c_EHL across the whole approach needs a finer step: 1e-6 s chatters, 5e-7 s is ~10 %
        # off; the film element (the default) is stable and accurate at 1e-6 s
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
             observer=None, progress=None, chunk=4096, raise_on_failure=True, y0=None,
             keep="all", stream_to=None, **options):
    """Simulate a scenario from its static equilibrium and return a :class:`Result`.

    Parameters
    ----------
    scenario : bearing_cy.scenario.Scenario, optional
        The case; default: the paper's default case (outer race, 0.5 mm, 22 kg, dry, 1500 rpm).
    solver : {"cvode", "rk4", "sksundae", "scipy"}
        ``cvode``: SUNDIALS CVODE from Cython (adaptive BDF, events at every defect entry,
        centre and exit). ``rk4``: fixed-step RK4, the paper's method (option ``dt``, default
        1e-6 s, dry and with the film element; 2.5e-7 s with the legacy and paper film laws,
        the steps their spectra need).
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
        Raise :class:`SolverError` (with the SUNDIALS flag name, the time reached and the
        partial result) when the integration fails; False returns the partial result with
        ``status`` and ``message``.
    y0 : array_like, optional
        Initial state; default: the static equilibrium.
    keep : {"all", "none"}
        ``"all"``: the Result holds every sample in memory. ``"none"``: nothing is accumulated
        (needs ``stream_to``); the Result's arrays are memory maps of the streamed files, so
        memory stays flat however long the run.
    stream_to : str or Path, optional
        Stream every chunk to this run folder (:class:`solvers.stream.ChunkWriter`); it appears
        when the run ends (atomically; an interrupted run leaves nothing).
    **options
        Passed to the integrator: ``rtol, atol, method ("bdf" | "adams"), max_step,
        first_step, max_num_steps, jacobian ("analytic" | "dq"), max_order, linear_solver
        ("arrowhead" | "dense")`` (cvode); ``dt`` (rk4); ``method`` ("LSODA", "Radau", "BDF",
        ...) for scipy. Adaptive solvers default to ``rtol = 1e-4``, :func:`default_atol` and
        a ``max_step`` of half the shortest defect passage.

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
    check_option_names(solver, options)
    duration = check_real("duration", duration, "s", 0.0, 1e4, lo_open=True)
    settle = check_real("settle", settle, "s", 0.0, 1e4)
    if 0.0 < settle < MIN_SETTLE:
        # a settle far below any time scale of the model only reaches CVODE as round-off (a
        # subnormal 5e-324 s made it fail with CV_ILL_INPUT): refuse it, as a range
        raise ValueError(f"settle (s) = {settle!r} is out of range; accepted: 0 or "
                         f"[{MIN_SETTLE:g}, 1e+04]")
    output_rate = check_real("output_rate", output_rate, "Hz", 100.0, 1e7)
    f_hi = highest_fault_frequency(scenario)
    if output_rate < 2.0 * f_hi:
        raise ValueError(f"output_rate (Hz) = {output_rate:g} is below twice the highest fault "
                         f"frequency of this scenario (3 x max(BPFO, BPFI, 2 BSF) + f_r = "
                         f"{f_hi:.6g} Hz); accepted range [{2 * f_hi:.6g}, 1e+07]")
    if isinstance(chunk, bool) or not isinstance(chunk, int) or not 1 <= chunk <= 10**7:
        raise ValueError(f"chunk (samples) = {chunk!r} is out of range; accepted: an integer in "
                         f"[1, 1e7]")
    n_out = int(round(duration * output_rate))
    if n_out < 2:
        raise ValueError(f"duration * output_rate = {duration * output_rate:g} samples; need >= 2")
    check_choice("keep", keep, KEEP)
    if keep == "none" and stream_to is None:
        raise ValueError("keep = 'none' needs stream_to = a run folder: the samples would be "
                         "lost")
    if stream_to is not None and not isinstance(stream_to, (str, os.PathLike)):
        raise TypeError(f"stream_to must be a path (str or os.PathLike), got "
                        f"{type(stream_to).__name__}")
    from ._options import validate_options
    validate_options(solver, options, scenario.n_states)
    for meth in ("start", "chunk", "finish"):
        if observer is not None and not callable(getattr(observer, meth, None)):
            raise TypeError(f"observer must have start, chunk and finish methods (see "
                            f"docs/architecture.md); {type(observer).__name__} has no {meth}")

    kernel = scenario.kernel()
    if y0 is None:
        y0 = equilibrium(scenario, 0.0, kernel)
    options = solver_options(solver, kernel, **options)     # recorded in the Result
    wall0 = time.perf_counter()
    integ = make_integrator(solver, kernel, 0.0, y0, **options)
    if progress is None:
        progress = sys.stderr.isatty() and duration + settle >= 0.5
    bar = Progress(settle + duration, f"{solver}", enabled=bool(progress))

    writer = None
    if stream_to is not None:
        from .stream import ChunkWriter, Tee
        writer = ChunkWriter(stream_to)
        observer = Tee(writer, observer)
    keep_all = keep == "all"
    t_bad = None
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
        # the output times chunk by chunk (not one n_out array: memory flat on long runs)
        ts_, ys_, fi_, fo_, acc_ = [], [], [], [], []
        nb = kernel.nb
        # peak contact forces: a fine grid around every defect passage (solvers.impacts)
        fine = impact_times(scenario, settle, settle + n_out / output_rate)
        tracker = PeakTracker(settle)
        t_prev = settle
        if not failed:
            for a in range(0, n_out, chunk):
                tc = settle + np.arange(a + 1, min(a + chunk, n_out) + 1) / output_rate
                m_req = len(tc)
                tm, is_out = impact_merge(tc, fine[(fine > t_prev) & (fine < tc[-1])])
                t_prev = tc[-1]
                Ym = integ.advance(tm)
                fim, fom, dYm = kernel.on_grid(tm[:len(Ym)], Ym)
                tracker.rows(tm[:len(Ym)], fim, fom)
                keep = is_out[:len(Ym)]
                Y, fi, fo, dY = Ym[keep], fim[keep], fom[keep], dYm[keep]
                tc = tc[:len(Y)]
                acc = dY[:, [2 + nb, 3 + nb]]
                # a non-finite value is reported, never handed on (the integrators refuse NaN
                # states; this also covers forces and accelerations)
                ok = (np.isfinite(Y).all(axis=1) & np.isfinite(fi).all(axis=1)
                      & np.isfinite(fo).all(axis=1) & np.isfinite(acc).all(axis=1))
                if not ok.all():
                    k = int(np.argmin(ok))
                    t_bad = float(tc[k])
                    tc, Y, fi, fo, acc = tc[:k], Y[:k], fi[:k], fo[:k], acc[:k]
                if keep_all:
                    ts_.append(tc); ys_.append(Y); fi_.append(fi); fo_.append(fo)
                    acc_.append(acc)
                if observer is not None:
                    new = _event_log(integ.events).select(slice(n_ev_seen, None))
                    n_ev_seen += len(new)
                    observer.chunk(tc, Y, fi, fo, acc[:, 0], acc[:, 1], new)
                bar.update(tc[-1] if len(tc) else settle)
                if len(Y) < m_req:
                    failed = True
                    break
    except BaseException as exc:
        # Ctrl-C or an error: free the C memory now (not when the traceback dies) and drop
        # any partial output file of the observers
        free = getattr(integ, "_free", None)
        if free is not None:
            free()
        abort = getattr(observer, "abort", None)
        if abort is not None:
            abort(exc)
        raise
    finally:
        bar.close()
    wall = time.perf_counter() - wall0

    n = kernel.n
    cat = (lambda xs, shape: np.concatenate(xs) if xs else np.zeros(shape))
    events = _event_log(integ.events)
    tracker.events(events)
    stats = dict(integ.stats())
    stats["events"] = len(events)
    stats["wall_s"] = wall
    status, message, t_reached = int(integ.status), str(integ.message), float(integ.t)
    if t_bad is not None:
        failed = True
        status, t_reached = -1, t_bad
        message = (f"NONFINITE: the state, a contact force or an acceleration became NaN or inf "
                   f"at t = {t_bad:.9g} s; the rows before it are kept")
    free = getattr(integ, "_free", None)
    if free is not None:
        free()            # C memory back now; events and stats stay readable
    res = Result(t=cat(ts_, (0,)), y=cat(ys_, (0, n)), f_in=cat(fi_, (0, nb)),
                 f_out=cat(fo_, (0, nb)), acc=cat(acc_, (0, 2)), events=events, stats=stats,
                 status=status, message=message, solver=solver,
                 scenario=scenario,
                 options={"duration": duration, "settle": settle, "output_rate": output_rate,
                          **{k: (v.tolist() if isinstance(v, np.ndarray) else v)
                             for k, v in options.items()}}, peak=tracker.as_dict())
    if observer is not None:
        if writer is not None and not keep_all:
            # the run folder first; then the Result is its memory maps and the other observers
            # (e.g. the Rerun spectra) see the whole signal without it being in memory
            try:
                writer.finish(res)
            except BaseException as exc:
                observer.abort(exc)
                raise
            observer.observers.remove(writer)
            res = Result.load(stream_to)
        observer.finish(res)
    if failed and raise_on_failure:
        flag = res.message.split(":")[0].strip()
        raise SolverError(f"{solver} failed at t = {t_reached:.9g} s: {res.message}", flag,
                          res.status, res, t=t_reached)
    return res
