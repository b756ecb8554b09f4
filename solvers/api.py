"""The solver API: :func:`simulate` runs one scenario with any integrator and returns a Result.

A run is a few small steps: check every input (:func:`_checked_run`), build the kernel, the
initial state and the integrator (:func:`_start`), settle (:func:`_settle`), integrate the
output grid chunk by chunk (:func:`_integrate`), then assemble the :class:`Result`
(:func:`_result`) and hand it to the observers (:func:`_finish`).
"""
from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from bearing_cy.plumbing.validate import check_choice, check_real
from bearing_cy.rates import AUTO_RATES, output_rate_floor
from bearing_cy.scenario import Scenario
from bearing_cy.static import equilibrium

from .cost import check_run, estimate_run
from .impacts import fine_times as impact_times, merge as impact_merge, PeakTracker
from .integrators import make_integrator
from .options import SOLVERS, check_option_names, check_option_values, solver_options
from .progress import Progress
from .result import Result
from .stream import ChunkWriter, Tee

__all__ = ["simulate", "SolverError", "AliasingWarning", "MIN_SETTLE", "highest_fault_frequency",
           "check_output_rate", "resolve_output_rate", "validate_run"]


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


class AliasingWarning(UserWarning):
    """The output rate is below the scenario's alias-free floor
    (:func:`bearing_cy.rates.output_rate_floor`): spectra from these samples are aliased."""


KEEP = ("all", "none")
MIN_SETTLE = 1e-9           # s: the smallest settling time accepted (0 skips settling)
SETTLE_PIECE = 0.05         # s: settling advances in pieces (Ctrl-C, progress stay responsive)


def highest_fault_frequency(scenario):
    """The highest frequency the result's spectra are labelled with, Hz: the third harmonic of
    the fastest defect frequency plus its shaft sideband (3 max(BPFO, BPFI, 2 BSF) + f_r)."""
    f = scenario.frequencies()
    return 3.0 * max(f["bpfo"], f["bpfi"], 2.0 * f["bsf"]) + f["fr"]


@dataclass
class _Run:
    """A checked run: what :func:`simulate` was asked, in SI."""

    scenario: object
    solver: str
    duration: float
    settle: float
    output_rate: float
    chunk: int
    n_out: int
    keep_all: bool
    stream_to: object
    options: dict
    overwrite: bool = False


@dataclass
class _Outputs:
    """What the integration produced: the kept chunks, whether it stopped early, and the time
    of the first non-finite output row (None: all finite)."""

    chunks: list = field(default_factory=list)    # (t, y, f_in, f_out, acc) per chunk
    peak: object = None                           # solvers.impacts.PeakTracker
    failed: bool = False
    t_bad: float = None
    t_reached: float = None                       # s, where the integrator stopped


def _checked_run(scenario, solver, duration, settle, output_rate, chunk, keep, stream_to,
                 observer, options):
    """Every input checked in Python, before any compiled code runs."""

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
    # "auto" is at least the first AUTO_RATES entry: the checks below take that, and the
    # scenario's own rate (which needs its kernel) is found last, once every input has passed
    auto = isinstance(output_rate, str)
    output_rate = AUTO_RATES[0] if auto and output_rate.strip().lower() == "auto" else \
        resolve_output_rate(scenario, output_rate)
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
    check_option_values(solver, options, scenario.n_integrated)   # the names: above
    for meth in ("start", "chunk", "finish"):
        if observer is not None and not callable(getattr(observer, meth, None)):
            raise TypeError(f"observer must have start, chunk and finish methods (see "
                            f"docs/architecture.md); {type(observer).__name__} has no {meth}")
    if auto:
        output_rate = resolve_output_rate(scenario, "auto")
        n_out = int(round(duration * output_rate))
    return _Run(scenario, solver, duration, settle, output_rate, chunk, n_out, keep == "all",
                stream_to, dict(options))


def _check_cost(run, allow_large):
    """Refuse a run too large to finish (samples, steps, memory kept, disk), before the kernel
    is even built (:mod:`solvers.cost`)."""
    cost = estimate_run(run.scenario, run.solver, run.duration, run.settle, run.output_rate,
                        "all" if run.keep_all else "none", **run.options)
    check_run(cost, allow_large=allow_large, stream_to=run.stream_to)
    return cost


def validate_run(scenario=None, solver="cvode", duration=1.0, settle=0.2, output_rate="auto", *,
                 keep="all", stream_to=None, allow_large=False, chunk=4096, **options):
    """Every check :func:`simulate` makes before it builds anything, without running: the
    inputs (types, ranges, option names and values) and the cost (:mod:`solvers.cost`). Raises
    what simulate would raise (ValueError, TypeError, :class:`~bearing_cy.plumbing.limits.TooLargeError`);
    returns the cost estimate. A sweep validates every case with it before anything is written.

    Examples
    --------
    >>> from solvers.api import validate_run
    >>> validate_run(duration=0.5, output_rate=20000.0).samples
    10000
    """
    run = _checked_run(scenario, solver, duration, settle, output_rate, chunk, keep, stream_to,
                       None, dict(options))
    return _check_cost(run, allow_large)


def resolve_output_rate(scenario, output_rate, what="output_rate", fs_instrument=1000.0):
    """``output_rate`` checked (Hz, [100, 1e7]), or ``"auto"`` made a number: the first round
    rate at or above the scenario's alias-free floor (:func:`bearing_cy.rates.auto_output_rate`).

    Examples
    --------
    >>> from bearing_cy import Scenario
    >>> resolve_output_rate(Scenario(), "auto"), resolve_output_rate(Scenario(), 5e4)
    (20000.0, 50000.0)
    """
    if isinstance(output_rate, str):
        check_choice(what, output_rate, ("auto",))
        from bearing_cy.rates import auto_output_rate
        return auto_output_rate(scenario, fs_instrument)
    return check_real(what, output_rate, "Hz", 100.0, 1e7,
                      accepted="[100, 1e+07] or 'auto'")


def check_output_rate(scenario, output_rate, fs_instrument=1000.0, *, kernel=None, y0=None,
                      what="output_rate"):
    """ValueError if ``output_rate`` (Hz) is below the scenario's alias-free floor for an
    instrument at ``fs_instrument`` (Hz), or if the instrument cannot be decimated to from it;
    returns the :class:`bearing_cy.rates.OutputRateFloor`."""
    fl = output_rate_floor(scenario, fs_instrument, kernel=kernel, y0=y0)
    if output_rate < fl.floor:
        why = {"carried": f"the outputs carry the model's response up to {fl.f_carried:.6g} Hz "
                          f"(bearing_cy.rates), so samples below twice that alias",
               "fault": f"twice the highest fault frequency {fl.f_fault:.6g} Hz",
               "instrument": f"the instrument's own rate"}[fl.reason]
        raise ValueError(f"{what} (Hz) = {output_rate:g} is below the alias-free floor of this "
                         f"scenario, {fl.floor:.6g} Hz ({why}); accepted range "
                         f"[{fl.floor:.6g}, 1e+07]")
    from bearing_cy.signals.spectra import decimation_factors      # lazy: scipy.signal, ~1 s
    try:
        decimation_factors(output_rate, fs_instrument)
    except ValueError as e:
        raise ValueError(f"{what} (Hz) = {output_rate:g}: the {fs_instrument:g} Hz instrument "
                         f"cannot be decimated to from it ({e})") from None
    return fl


def _warn_if_aliased(run, kernel, y0):
    fl = output_rate_floor(run.scenario, kernel=kernel, y0=y0)
    if run.output_rate < fl.floor:
        import warnings
        warnings.warn(f"output_rate = {run.output_rate:g} Hz is below this scenario's "
                      f"alias-free floor {fl.floor:.6g} Hz (bearing_cy.rates): its spectra are "
                      f"aliased", AliasingWarning, stacklevel=3)


def _start(run, y0):
    """The kernel, the initial state (default: the static equilibrium) and the options the
    integrator gets (the project's defaults added: recorded in the Result)."""

    kernel = run.scenario.kernel()
    if y0 is None:
        y0 = equilibrium(run.scenario, 0.0, kernel)
    return kernel, y0, solver_options(run.solver, kernel, **run.options)


def _observers(run, observer):
    """The observer to call (the stream writer teed in front of the user's) and the writer."""
    if run.stream_to is None:
        return observer, None
    writer = ChunkWriter(run.stream_to, overwrite=run.overwrite, rows=run.n_out)
    return Tee(writer, observer), writer


def _free(integ):
    free = getattr(integ, "_free", None)
    if free is not None:
        free()            # C memory back now; events and stats stay readable


def _settle(integ, run, bar):
    """Advance through the settling time in pieces; False if the integration stopped."""
    if run.settle <= 0:
        return True
    n = max(2, int(math.ceil(run.settle / SETTLE_PIECE)) + 1)
    for ts in np.linspace(0, run.settle, n)[1:]:
        Y = integ.advance(np.array([ts]))
        bar.update(ts)
        if len(Y) < 1:
            return False
    return True


def _output_chunk(integ, kernel, tc, fine=None, peak=None):
    """States, contact forces and accelerations on the times ``tc``, cut before the first
    non-finite row (returned as ``t_bad``, None when all are finite); ``short``: the integrator
    stopped before the chunk's end. ``fine``: extra times inside the chunk, integrated too and
    handed to the ``peak`` tracker only (solvers.impacts)."""
    nb = kernel.nb
    m_req = len(tc)
    tm, is_out = impact_merge(tc, np.zeros(0) if fine is None else fine)
    Ym = integ.advance(tm)
    # (the reduced model's states come back in the full model's layout: the Result keeps it,
    # with the balls at their algebraic positions)
    Ym, fim, fom, accm = kernel.output_rows(tm[:len(Ym)], Ym)
    if peak is not None:
        good = np.isfinite(fim).all(axis=1) & np.isfinite(fom).all(axis=1)
        peak.rows(tm[:len(Ym)][good], fim[good], fom[good])
    keep = is_out[:len(Ym)]
    Y, fi, fo, acc = Ym[keep], fim[keep], fom[keep], accm[keep]
    tc = tc[:len(Y)]
    # a non-finite value is reported, never handed on (the integrators refuse NaN states;
    # this also covers forces and accelerations)
    ok = (np.isfinite(Y).all(axis=1) & np.isfinite(fi).all(axis=1)
          & np.isfinite(fo).all(axis=1) & np.isfinite(acc).all(axis=1))
    t_bad = None
    if not ok.all():
        k = int(np.argmin(ok))
        t_bad = float(tc[k])
        tc, Y, fi, fo, acc = tc[:k], Y[:k], fi[:k], fo[:k], acc[:k]
    return (tc, Y, fi, fo, acc), t_bad, len(Y) < m_req


def _integrate(integ, kernel, run, observer, bar):
    """Settle, then the output times chunk by chunk (not one n_out array: memory stays flat on
    long runs); every chunk goes to the observer with the events found since the last one."""
    out = _Outputs(peak=PeakTracker(run.settle))
    if not _settle(integ, run, bar):
        out.failed = True
        return out
    # peak contact forces: a fine grid around every defect passage (solvers.impacts)
    # (the reduced model's balls have no impact dynamics: its forces are quasi-static, so the
    # outputs and the event log's exact forces at each flip resolve their peak)
    fine = (np.zeros(0) if kernel.quasistatic else
            impact_times(run.scenario, run.settle, run.settle + run.n_out / run.output_rate))
    t_prev = run.settle
    n_ev_seen = 0
    for a in range(0, run.n_out, run.chunk):
        tc = run.settle + np.arange(a + 1, min(a + run.chunk, run.n_out) + 1) / run.output_rate
        arrays, t_bad, short = _output_chunk(integ, kernel, tc,
                                             fine[(fine > t_prev) & (fine < tc[-1])], out.peak)
        t_prev = tc[-1]
        tc, Y, fi, fo, acc = arrays
        if t_bad is not None:
            out.t_bad = t_bad
        if run.keep_all:
            out.chunks.append(arrays)
        if observer is not None:
            new = integ.events.select(slice(n_ev_seen, None))
            n_ev_seen += len(new)
            observer.chunk(tc, Y, fi, fo, acc[:, 0], acc[:, 1], new)
        bar.update(tc[-1] if len(tc) else run.settle)
        if short:
            out.failed = True
            break
    return out


def _result(integ, kernel, run, options, out, wall):
    """The Result of the run (the kept chunks; empty arrays with ``keep="none"``)."""
    nb, n = kernel.nb, kernel.n_full
    cols = list(zip(*out.chunks)) if out.chunks else [()] * 5
    shapes = ((0,), (0, n), (0, nb), (0, nb), (0, 2))
    t, y, f_in, f_out, acc = (np.concatenate(c) if c else np.zeros(s)
                              for c, s in zip(cols, shapes))
    events = integ.events
    out.peak.events(events)
    stats = dict(integ.stats())
    stats["events"] = len(events)
    stats["wall_s"] = wall
    status, message = int(integ.status), str(integ.message)
    out.t_reached = float(integ.t)
    if out.t_bad is not None:
        out.failed = True
        status, out.t_reached = -1, out.t_bad
        message = (f"NONFINITE: the state, a contact force or an acceleration became NaN or inf "
                   f"at t = {out.t_bad:.9g} s; the rows before it are kept")
    return Result(t=t, y=y, f_in=f_in, f_out=f_out, acc=acc, events=events, stats=stats,
                  status=status, message=message, solver=run.solver, scenario=run.scenario,
                  options={"duration": run.duration, "settle": run.settle,
                           "output_rate": run.output_rate,
                           **{k: (v.tolist() if isinstance(v, np.ndarray) else v)
                              for k, v in options.items()}}, peak=out.peak.as_dict())


def _finish(res, run, observer, writer):
    """Hand the Result to the observers; with ``keep="none"`` the run folder is written first
    and the Result becomes its memory maps, so that the other observers (e.g. the Rerun
    spectra) see the whole signal without it being in memory."""
    if observer is None:
        return res
    if writer is not None and not run.keep_all:
        try:
            writer.finish(res)
        except BaseException as exc:
            observer.abort(exc)
            raise
        observer.observers.remove(writer)
        res = Result.load(run.stream_to)
    observer.finish(res)
    return res


def simulate(scenario=None, solver="cvode", duration=1.0, settle=0.2, output_rate="auto",
             observer=None, progress=None, chunk=4096, raise_on_failure=True, y0=None,
             keep="all", stream_to=None, allow_large=False, overwrite=False, **options):
    """Simulate a scenario from its static equilibrium and return a :class:`Result`.

    Parameters
    ----------
    scenario : bearing_cy.scenario.Scenario, optional
        The case; default: the paper's default case (outer race, 0.5 mm, 22 kg, dry, 1500 rpm).
    solver : {"cvode", "rk4", "sksundae", "scipy"}
        ``cvode``: SUNDIALS CVODE from Cython (adaptive BDF, events at every defect entry,
        centre and exit). ``rk4``: fixed-step RK4, the paper's method (option ``dt``, default
        1e-6 s, dry and with the film element; 2.5e-7 s with the paper's film law,
        the steps their spectra need).
        ``sksundae`` and ``scipy``: independent cross-checks (slower).
    duration : float
        Simulated time kept after settling, s.
    settle : float
        Time discarded first, s (MODEL.md D6; default 0.2 s).
    output_rate : float or "auto"
        Output sample rate, Hz (outputs come from the solver's interpolant; the sensor signal is
        decimated from them with an anti-alias filter). "auto" (default): 20 kHz, or the first
        round rate above the scenario's alias-free floor where that is higher
        (:func:`bearing_cy.rates.auto_output_rate`); a number below the floor warns
        (``AliasingWarning``).
    observer : object, optional
        Receives ``start``, ``chunk`` and ``finish`` calls while the solve runs (see
        :class:`viz.RerunObserver`).
    progress : bool, None or a bar
        Show a progress bar on stderr; None: when stderr is a terminal (and the run is 0.5 s or
        longer). A :class:`solvers.progress.Progress` (or a share of one,
        ``Progress.child``): fill that bar instead, in simulated seconds, e.g. the bar of a
        whole job that writes files after the run; it is not closed here.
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
        Stream every chunk to this run folder (:class:`solvers.stream.ChunkWriter`): a new or
        empty folder, or a run folder of ours; its files appear when the run ends (an
        interrupted run leaves nothing).
    allow_large : bool
        Run even when the cost estimate (:mod:`solvers.cost`: samples, steps, memory kept) is
        above :data:`bearing_cy.plumbing.limits.LIMITS`; otherwise such a run is refused with a
        :class:`~bearing_cy.plumbing.limits.TooLargeError` (a ValueError) before it starts.
    overwrite : bool
        Let ``stream_to`` be a non-empty folder that is not ours (our files are added; nothing
        there is deleted).
    **options
        Passed to the integrator; names, defaults and checks per solver in
        :data:`solvers.options.OPTIONS`: ``rtol, atol, method ("bdf" | "adams"), max_step,
        first_step, max_num_steps, jacobian ("analytic" | "dq"), max_order, linear_solver
        ("arrowhead" | "dense"), lsetup_frequency, jac_eval_frequency, dgmax_lsetup,
        fused_ops`` (cvode); ``dt`` (rk4); ``method`` ("LSODA", "Radau", "BDF", ...) for scipy.
        Adaptive solvers default to ``rtol = 1e-4``, :func:`solvers.options.default_atol` and
        a ``max_step`` of half the shortest defect passage.

    Returns
    -------
    Result

    Warns
    -----
    AliasingWarning
        ``output_rate`` is below the scenario's alias-free floor
        (:func:`bearing_cy.rates.output_rate_floor`, about 13 kHz for the default case): the
        states and events are right, the spectra aliased. The CLI and the sweeps refuse it.

    Examples
    --------
    >>> from solvers import simulate
    >>> r = simulate(duration=0.02, settle=0.0, output_rate=20000.0)
    >>> r.success, r.t.shape
    (True, (400,))
    """
    run = _checked_run(scenario, solver, duration, settle, output_rate, chunk, keep, stream_to,
                       observer, options)
    run.overwrite = bool(overwrite)
    if run.stream_to is not None:             # a folder of the user's: refused before anything
        from bearing_cy.plumbing.output import check_output_dir
        check_output_dir(run.stream_to, "run", overwrite=run.overwrite, flag="stream_to")
    _check_cost(run, allow_large)
    kernel, y0, options = _start(run, y0)
    _warn_if_aliased(run, kernel, y0)
    wall0 = time.perf_counter()
    integ = make_integrator(run.solver, kernel, 0.0, y0, trusted=True, **options)
    if hasattr(progress, "start") and hasattr(progress, "update"):
        bar, own_bar = progress, False          # a job's bar: fill our share, the job closes it
    else:
        if progress is None:
            progress = sys.stderr.isatty() and run.duration + run.settle >= 0.5
        bar, own_bar = Progress(enabled=bool(progress)), True
    bar.start(run.settle + run.duration, run.solver)
    observer, writer = _observers(run, observer)
    if observer is not None:
        observer.start(run.scenario, kernel.nb)
    try:
        out = _integrate(integ, kernel, run, observer, bar)
    except BaseException as exc:
        # Ctrl-C or an error: free the C memory now (not when the traceback dies) and drop
        # any partial output file of the observers
        _free(integ)
        abort = getattr(observer, "abort", None)
        if abort is not None:
            abort(exc)
        raise
    finally:
        if own_bar:
            bar.close()
    wall = time.perf_counter() - wall0
    res = _result(integ, kernel, run, options, out, wall)
    _free(integ)
    res = _finish(res, run, observer, writer)
    if out.failed and raise_on_failure:
        flag = res.message.split(":")[0].strip()
        raise SolverError(f"{run.solver} failed at t = {out.t_reached:.9g} s: {res.message}",
                          flag, res.status, res, t=out.t_reached)
    return res
