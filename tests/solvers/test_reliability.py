"""Reliability: solver failures raise SolverError with the flag and the time reached, Ctrl-C
stops a long C integration promptly and leaves nothing behind, every output file is written
atomically, long runs stream with flat memory, and constructing many solvers does not leak.

No timing thresholds: the only time bound is a generous hang guard on Ctrl-C.
"""
import ast
import inspect
import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import solvers.api as api
from bearing_cy import Defect, Scenario
from bearing_cy.plumbing.output import atomic_write
from bearing_cy.static import equilibrium
from solvers import Result, SolverError, simulate
from solvers.npyfile import npy_info

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True)
def _sigint_raises(sigint_raises):
    """Every test here sends SIGINT (tests/conftest.py)."""


def _no_temp_files(d):
    return [p.name for p in Path(d).iterdir() if ".tmp" in p.name or p.name.endswith(".old")]


# ----------------------------------------------------------------------------------------------
# solver failures: SolverError with SUNDIALS' flag name, the time reached, the partial result

@pytest.mark.parametrize("solver, opts, flag, status", [
    ("cvode", dict(max_num_steps=5), "CV_TOO_MUCH_WORK", -1),
    ("cvode", dict(rtol=1e-15, atol=1e-30), "CV_TOO_MUCH_WORK", -1),
    ("sksundae", dict(max_num_steps=5), "CV_TOO_MUCH_WORK", -1),
    ("rk4", dict(dt=1e-4), "RK4_NONFINITE", -1),
])
def test_solver_failure_raises_with_flag_and_time(solver, opts, flag, status):
    with pytest.raises(SolverError) as e:
        simulate(Scenario(), solver, duration=0.01, settle=0.0, output_rate=1e4, **opts)
    err = e.value
    assert err.flag == flag and err.status == status
    assert flag in str(err) and f"t = {err.t:.9g} s" in str(err)
    part = err.result
    assert not part.success and part.message.startswith(flag)
    assert 0.0 <= err.t <= 0.01
    assert len(part.t) < 100 and np.all(part.t <= err.t + 1e-12)
    for a in (part.t, part.y, part.f_in, part.f_out, part.acc):   # nothing non-finite kept
        assert np.all(np.isfinite(a))
    # the partial result is returned instead when asked for
    r = simulate(Scenario(), solver, duration=0.01, settle=0.0, output_rate=1e4,
                 raise_on_failure=False, **opts)
    assert r.status == status and r.message.startswith(flag) and len(r.t) == len(part.t)


def test_non_finite_output_is_reported_not_propagated(monkeypatch):
    """A NaN appearing in the outputs (here injected into one state row) stops the run with
    NONFINITE at that time; the rows before it are kept and are finite."""
    real = api.make_integrator

    class Poisoned:
        def __init__(self, integ):
            self.integ = integ

        def advance(self, t_out):
            Y = self.integ.advance(t_out)
            bad = np.flatnonzero(np.asarray(t_out) > 0.004)
            if len(bad):
                Y = Y.copy()
                Y[bad[0], 3] = np.nan
            return Y

        def __getattr__(self, k):
            return getattr(self.integ, k)

    monkeypatch.setattr(api, "make_integrator", lambda *a, **k: Poisoned(real(*a, **k)))
    with pytest.raises(SolverError) as e:
        simulate(Scenario(), duration=0.01, settle=0.0, output_rate=1e4, chunk=16)
    assert e.value.flag == "NONFINITE"
    assert 0.004 < e.value.t <= 0.0042
    part = e.value.result
    assert np.all(np.isfinite(part.y)) and part.t[-1] < e.value.t


# ----------------------------------------------------------------------------------------------
# Ctrl-C

def _interrupt_after(delay):
    main = threading.main_thread().ident
    box = {}

    def fire():
        signal.pthread_kill(main, signal.SIGINT)
        box["sent"] = time.perf_counter()

    th = threading.Timer(delay, fire)
    th.start()
    return th, box


class _Running:
    """An observer that says when the integration is under way (its first chunk was handed
    out): the Ctrl-C of the test is sent then, not after a fixed delay that a busy machine can
    spend still building the kernel."""

    def __init__(self):
        self.event = threading.Event()

    def start(self, scenario, nb):
        pass

    def chunk(self, *args):
        self.event.set()

    def finish(self, result):
        pass


def _interrupt_when(event, timeout=120.0):
    """SIGINT to the main thread as soon as ``event`` is set (bounded wait)."""
    main = threading.main_thread().ident
    box = {}

    def fire():
        if event.wait(timeout):
            box["sent"] = time.perf_counter()
            signal.pthread_kill(main, signal.SIGINT)

    th = threading.Thread(target=fire, daemon=True)
    th.start()
    return th, box


@pytest.mark.parametrize("solver, lubricated", [("cvode", False), ("cvode", True),
                                                ("rk4", False)])
def test_ctrl_c_stops_promptly_frees_memory_and_leaves_no_file(solver, lubricated, tmp_path,
                                                               monkeypatch):
    made = []
    real = api.make_integrator
    monkeypatch.setattr(api, "make_integrator",
                        lambda *a, **k: made.append(real(*a, **k)) or made[-1])
    run = tmp_path / "run"
    running = _Running()
    th, box = _interrupt_when(running.event)
    try:
        with pytest.raises(KeyboardInterrupt):
            simulate(Scenario(lubricated=lubricated), solver, duration=100.0, settle=0.3,
                     stream_to=run, keep="none", progress=False, observer=running)
        caught = time.perf_counter()
    finally:
        running.event.set()              # a run that failed otherwise: let the thread end
        th.join(130)
    assert "sent" in box, "the integration never handed out a chunk"
    latency = caught - box["sent"]
    print(f"Ctrl-C latency {solver} {'lubricated' if lubricated else 'dry'}: "
          f"{1e3 * latency:.1f} ms")
    assert latency < 30.0                         # a hang guard, not a timing requirement
    assert not run.exists() and os.listdir(tmp_path) == []      # no partial output
    if solver == "cvode":
        assert made[0].y is None                  # C memory freed at once (_free)
    # the next run works
    assert simulate(Scenario(), solver, duration=0.005, settle=0.0).success


def test_ctrl_c_inside_one_long_cvode_call():
    """A single output time far away: the right-hand side polls the signal handlers, CVODE
    stops, the integrator restarts cleanly from where CVODE was and can go on."""
    from solvers._cvode import CvodeIntegrator
    s = Scenario(lubricated=True)
    integ = CvodeIntegrator(s.kernel(), 0.0, equilibrium(s), max_num_steps=10**8)
    th, box = _interrupt_after(0.3)
    try:
        with pytest.raises(KeyboardInterrupt):
            integ.advance([50.0])                 # ~25 s of wall time if not interrupted
        caught = time.perf_counter()
    finally:
        th.cancel()
        th.join()
    print(f"Ctrl-C latency inside one CVode call: {1e3 * (caught - box['sent']):.1f} ms")
    assert caught - box["sent"] < 1.0
    assert 0.0 < integ.t < 50.0 and integ.partial[0].shape == (0,)
    t = integ.t
    Y = integ.advance([t + 1e-4, t + 2e-4])
    assert integ.status == 0 and np.all(np.isfinite(Y))


# ----------------------------------------------------------------------------------------------
# atomic output files

def test_atomic_write_crash_mid_write_leaves_old_file_and_no_temp(tmp_path):
    p = tmp_path / "summary.json"
    p.write_text('{"old": 1}')
    with pytest.raises(RuntimeError):
        with atomic_write(p) as fh:
            fh.write('{"new": ')
            raise RuntimeError("crash halfway")
    assert p.read_text() == '{"old": 1}'
    assert _no_temp_files(tmp_path) == []
    q = tmp_path / "absent.json"
    with pytest.raises(KeyboardInterrupt):
        with atomic_write(q) as fh:
            fh.write("{")
            raise KeyboardInterrupt
    assert not q.exists() and _no_temp_files(tmp_path) == []
    with atomic_write(q) as fh:
        fh.write("{}")
    assert json.loads(q.read_text()) == {} and _no_temp_files(tmp_path) == []
    umask = os.umask(0)
    os.umask(umask)
    assert (q.stat().st_mode & 0o777) == 0o666 & ~umask     # as open() would make it


def _half_then_crash(method=False):
    """A writer that writes part of its file, then fails (a simulated crash mid-write)."""
    def writer(*a, **k):
        file = a[1] if method else a[0]
        name = file if isinstance(file, (str, os.PathLike)) else file.name
        with open(name, "wb") as fh:
            fh.write(b"PK\x03\x04 half a file")
        raise OSError("disk full (simulated)")
    return writer


def test_result_save_crash_keeps_the_old_file(tmp_path, monkeypatch):
    r = simulate(duration=0.005, settle=0.0)
    p = tmp_path / "result.npz"
    r.save(p)
    good = p.read_bytes()
    monkeypatch.setattr(np, "savez_compressed", _half_then_crash())
    with pytest.raises(OSError, match="simulated"):
        r.save(p)
    assert p.read_bytes() == good and _no_temp_files(tmp_path) == []
    monkeypatch.undo()
    assert Result.load(p).t.shape == r.t.shape


def test_result_save_refuses_what_is_neither_a_path_nor_a_file(tmp_path):
    """An old save turned any object into a file name ('<_io.BytesIO object at 0x...>.npz' in
    the working folder): now only a path or an open binary file is accepted."""
    r = simulate(duration=0.01, settle=0.0)
    with pytest.raises(TypeError, match="path must be"):
        r.save(object())
    assert os.listdir(tmp_path) == []
    import io
    buf = io.BytesIO()
    r.save(buf)                                   # an open binary file: written as it is
    assert buf.getvalue()[:2] == b"PK" and os.listdir(tmp_path) == []


@pytest.mark.parametrize("solver", ["cvode", "rk4", "sksundae", "scipy"])
def test_every_registered_integrator_follows_the_protocol(solver):
    """make_integrator gives every solver of the registry the same interface, with events an
    EventLog (the compiled CVODE driver's dict is converted), and the same first passage."""
    from solvers import EventLog, Integrator, make_integrator
    s = Scenario()
    k = s.kernel()
    integ = make_integrator(solver, k, 0.0, equilibrium(s, 0.0, k))
    Y = integ.advance(np.array([5e-3, 1e-2]))
    assert Y.shape == (2, k.n) and integ.status == 0 and integ.t >= 1e-2 - 1e-12
    assert isinstance(integ, Integrator) and isinstance(integ.events, EventLog)
    ev = integ.events
    assert len(ev) >= 1 and integ.stats()["rhs_evals"] > 0
    # the first event is kinematic: the same time (to 1e-9 s) whichever integrator found it
    ref = make_integrator("rk4", k, 0.0, equilibrium(s, 0.0, k))
    ref.advance(np.array([1e-2]))
    assert abs(ev.t[0] - ref.events.t[0]) < 1e-9


def test_png_crash_leaves_no_file(tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    from viz.figures import velocity_spectrum_png
    r = simulate(duration=0.05, settle=0.0)
    monkeypatch.setattr(Figure, "savefig", _half_then_crash(method=True))
    with pytest.raises(OSError):
        velocity_spectrum_png(r, tmp_path / "v.png")
    assert os.listdir(tmp_path) == []


def test_cli_outputs_are_atomic(tmp_path, monkeypatch):
    from studies.cli import main
    import pandas as pd
    out = tmp_path / "out"
    monkeypatch.setattr(pd.DataFrame, "to_csv", _half_then_crash(method=True))
    # the CLI reports the failed write without a traceback and exits 1
    assert main(["simulate", "--duration", "0.05", "--settle", "0", "--out", str(out),
                 "--no-progress"]) == 1
    # summary.json, run.toml and signal.npz were complete before the crash; signal.csv is
    # absent, and the set's manifest says it is incomplete
    assert sorted(n for n in os.listdir(out) if not n.startswith(".")) == [
        "run.json", "run.toml", "signal.npz", "summary.json"]
    json.loads((out / "summary.json").read_text())
    assert json.loads((out / "run.json").read_text())["complete"] is False
    monkeypatch.undo()
    monkeypatch.setattr(Result, "save", lambda self, p: (_ for _ in ()).throw(KeyboardInterrupt))
    # (the folder holds the first run's files: replacing them needs --overwrite)
    assert main(["simulate", "--duration", "0.05", "--settle", "0", "--out", str(out),
                 "--no-progress", "--overwrite"]) == 130
    assert _no_temp_files(out) == [] and "result.npz" not in os.listdir(out)


# ----------------------------------------------------------------------------------------------
# streaming long runs

def test_stream_to_round_trip_and_memory_maps(tmp_path):
    s = Scenario(defects=(Defect("inner", 1e-3),))
    r = simulate(s, duration=0.05, settle=0.01, chunk=300)
    run = tmp_path / "run"
    q = simulate(s, duration=0.05, settle=0.01, chunk=300, stream_to=run, keep="none")
    assert isinstance(q.y, np.memmap) and not q.y.flags.writeable
    for k in ("t", "y", "f_in", "f_out", "acc"):
        np.testing.assert_array_equal(getattr(q, k), getattr(r, k))
        assert npy_info(run / f"{k}.npy")[0] == getattr(r, k).shape
    np.testing.assert_array_equal(q.events.t, r.events.t)
    assert q.peaks()[:3] == r.peaks()[:3] and q.scenario == s and q.stats["steps"] > 0
    # keep="all" with stream_to: both; a second run replaces the folder atomically
    q2 = simulate(s, duration=0.02, settle=0.0, stream_to=run)
    assert isinstance(q2.y, np.ndarray) and not isinstance(q2.y, np.memmap)
    assert Result.load(run).t.shape == q2.t.shape and _no_temp_files(tmp_path) == []


def test_stream_keeps_the_partial_run_of_a_failure(tmp_path):
    run = tmp_path / "run"
    with pytest.raises(SolverError) as e:
        simulate(duration=0.01, settle=0.0, max_num_steps=5, stream_to=run, keep="none")
    assert Result.load(run).t.shape == e.value.result.t.shape
    assert Result.load(run).message.startswith("CV_TOO_MUCH_WORK")


_RSS_SCRIPT = textwrap.dedent("""
    import sys, json, tempfile, os
    sys.path.insert(0, {root!r})
    from solvers import simulate
    duration, keep = float(sys.argv[1]), sys.argv[2]
    d = tempfile.mkdtemp()
    r = simulate(duration=duration, settle=0.0, output_rate=1e5, progress=False,
                 stream_to=os.path.join(d, "run"), keep=keep)
    hwm = [int(l.split()[1]) for l in open("/proc/self/status") if l.startswith("VmHWM")][0]
    print(json.dumps({{"hwm_kb": hwm, "n": len(r.t)}}))
""")


def _peak_rss_mb(duration, keep):
    script = _RSS_SCRIPT.format(root=str(ROOT))
    out = subprocess.run([sys.executable, "-c", script, str(duration), keep], check=True,
                         capture_output=True, text=True, timeout=600).stdout
    d = json.loads(out.strip().splitlines()[-1])
    assert d["n"] == round(duration * 1e5)
    return d["hwm_kb"] / 1024


def test_streamed_run_peak_memory_is_flat():
    """Peak RSS (VmHWM, in a fresh process) of a streamed run at 100 kHz: 2 s against 0.5 s.
    The 1.5 s more hold 150k x 39 doubles = 47 MB; keeping them (the control) shows it."""
    short = _peak_rss_mb(0.5, "none")
    long_ = _peak_rss_mb(2.0, "none")
    kept = _peak_rss_mb(2.0, "all")
    print(f"peak RSS streamed 0.5 s {short:.1f} MB, 2 s {long_:.1f} MB; kept 2 s {kept:.1f} MB")
    assert long_ - short < 12.0
    assert kept - short > 40.0            # the measurement does see the arrays when kept


# ----------------------------------------------------------------------------------------------
# many solvers: no leak

def _rss_mb():
    with open("/proc/self/status") as fh:
        return [int(x.split()[1]) for x in fh if x.startswith("VmRSS")][0] / 1024


def test_10000_solvers_keep_rss_flat():
    from solvers._cvode import CvodeIntegrator
    from solvers._rk4 import Rk4Integrator
    s = Scenario(defects=(Defect("outer", 0.5e-3), Defect("inner", 0.5e-3)))
    k, y0 = s.kernel(), equilibrium(s)
    t1 = np.array([1e-6, 2e-6])

    def churn(n):
        for i in range(n):
            integ = CvodeIntegrator(k, 0.0, y0, linear_solver="dense" if i % 2 else "arrowhead")
            if i % 10 == 0:
                integ.advance(t1)            # CVODE's work arrays and the event buffer too
            if i % 3 == 0:
                integ._free()
            Rk4Integrator(k, 0.0, y0)

    churn(1000)                              # warm-up: allocator pools, caches
    before = _rss_mb()
    churn(10000)
    after = _rss_mb()
    print(f"RSS before {before:.1f} MB, after 10,000 solvers {after:.1f} MB")
    assert after - before < 8.0              # one CvodeIntegrator holds ~20 kB of C memory


def _keyword_defaults(cls):
    """Keyword arguments of an integrator and their defaults: from inspect (Python classes) or
    from the signature Cython embeds as the class docstring's first line (embedsignature=True)."""
    try:
        params = inspect.signature(cls.__init__).parameters
        if list(params)[-2:] != ["args", "kwargs"]:
            return {k: p.default for k, p in list(params.items())[4:]}   # self, kernel, t0, y0
    except (TypeError, ValueError):
        pass
    first = cls.__doc__.splitlines()[0]
    inner = first[first.index("(") + 1:first.rindex(")")]
    out = {}
    for p in inner.split(","):
        if "=" in p:                                         # "double dt=1e-6"
            name, default = p.split("=", 1)
            try:
                out[name.split()[-1]] = ast.literal_eval(default.strip())
            except (ValueError, SyntaxError):
                out[name.split()[-1]] = default.strip()
    return out


@pytest.mark.parametrize("solver", ["cvode", "rk4", "sksundae", "scipy"])
def test_options_table_matches_the_integrators(solver):
    """simulate() rejects unknown option names before any C code runs, so the options table's
    names must be the integrator's keyword list (a missing name would refuse a real option, an
    extra one would reach the integrator as an unexpected keyword), and the defaults the table
    states must be the integrator's own, except those simulate always passes (``applied``)."""
    from solvers.integrators import integrator_class
    from solvers.options import OPTIONS
    kw = _keyword_defaults(integrator_class(solver))
    assert set(OPTIONS[solver]) == set(kw)
    for name, opt in OPTIONS[solver].items():
        if not opt.applied:
            assert kw[name] == opt.default, (solver, name, kw[name], opt.default)
    # the default tolerance is the table's, for a caller who builds the integrator directly
    from solvers.options import DEFAULT_RTOL
    if "rtol" in kw:
        assert kw["rtol"] == DEFAULT_RTOL, (solver, kw["rtol"])
