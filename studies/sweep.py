"""Sweep engine: a grid or list of cases -> a resumable results table (Parquet, CSV on request),
on local cores or on a Dask cluster, optionally with each case's Result and an ML dataset.

A *case* is a flat dict of parameters laid over a base :class:`~bearing_cy.scenario.Scenario`.
Parameter names (SI unless the name says otherwise):

============================  =================================================================
scenario                      ``bearing`` (preset name), ``speed`` (rad/s), ``load`` (N),
                              ``lubricated``, ``unbalance`` (kg m), ``unbalance_phase`` (rad),
                              ``theta0`` (rad)
first defect                  ``race`` ("outer", "inner" or "none": healthy), ``width`` (m),
                              ``depth`` (m), ``angle`` (rad)
modelling options             ``housing``, ``weights``, ``dry_damping``, ``dry_damping_value``,
                              ``film_coupling``, ``ehl``, ``centrifugal`` (also as ``options.X``)
rig, lubricant                ``rig.K_s``, ``rig.M_h``, ... ``lubricant.eta0``, ... (SI)
run                           ``solver``, ``duration`` (s), ``settle`` (s), ``output_rate`` (Hz)
solver options                ``rtol``, ``atol``, ``dt`` (s), ``method``, ``max_step`` (s),
                              ``first_step`` (s), ``max_num_steps``, ``jacobian``,
                              ``max_order``, ``linear_solver`` (as :func:`solvers.simulate`)
CLI-unit aliases              ``rpm``, ``load_kg``, ``load_n``, ``width_mm``, ``depth_mm``,
                              ``angle_deg``, ``unbalance_gmm`` (converted to the SI name)
============================  =================================================================

The *case id* is the first 16 hex digits of the SHA-256 of the canonical case: the complete
scenario (``Scenario.to_dict()``), the run and solver options given and the metric settings, as
sorted JSON. Two specs of the same physical case share an id, so a case already in the table is
not recomputed.

Table schema (one row per case; Parquet ``<out>``, CSV on request):

* ``case_id`` (str), ``ok`` (bool), ``status`` (int: 0 on success, the SUNDIALS flag value of a
  solver failure, null when the case failed before the solver ran), ``error_type`` (str, e.g.
  ``SolverError``, ``ValueError``; null when ok), ``message`` (solver message or error text).
* parameters, resolved from the scenario: ``bearing``, ``speed`` (rad/s), ``rpm``, ``load`` (N),
  ``load_kg``, ``lubricated``, ``n_defects``, ``race``, ``width`` (m), ``width_mm``, ``depth``
  (m), ``depth_mm``, ``angle`` (rad), ``angle_deg`` (NaN for a healthy bearing), ``unbalance``
  (kg m), ``housing``, ``weights``, ``dry_damping``, ``dry_damping_value`` (NaN: the law's
  default), ``film_coupling``, ``ehl``, ``centrifugal``, any ``rig.X`` / ``lubricant.X`` given,
  ``solver``, ``duration``, ``settle``, ``output_rate``, and the solver options given (null where
  another case gave one and this case took the default); ``scenario_json`` (the whole scenario,
  ``Scenario.from_json`` rebuilds it) and ``options_json`` (solver options actually used).
* solver stats: ``steps``, ``rhs_evals``, ``jac_evals``, ``root_evals``, ``events``,
  ``err_test_fails``, ``newton_fails``, ... as the solver reports them, ``wall_s`` (solver wall
  time, s), ``case_wall_s`` (the whole case in the worker, s), ``worker`` (host:pid).
* amplitudes (housing velocity spectrum through the instrument at ``fs`` = 1 kHz by default,
  Hann window, mm/s, the largest bin within +-1 bin of the line, as
  :func:`solvers.sweep.summarize`):
  ``fault`` (BPFO, BPFI, or VC = N_b x FTF when healthy), ``fault_hz``, ``amp_1x_mm_s`` ..
  ``amp_<n>x_mm_s`` (harmonics of the fault frequency; NaN above the instrument's Nyquist),
  ``shaft_hz`` (f_s), ``amp_shaft_mm_s``.
* signal statistics, mean removed: ``velocity_rms_mm_s``, ``velocity_peak_mm_s``,
  ``velocity_kurtosis``, ``velocity_crest`` of the housing velocity at the instrument rate, and
  ``accel_rms_m_s2``, ``accel_peak_m_s2``, ``accel_kurtosis``, ``accel_crest`` of the housing
  acceleration at the output rate. Kurtosis is m4 / m2^2 (3 for Gaussian noise, 1.5 for a
  sine), crest factor peak / RMS (sqrt 2 for a sine).

Failed cases keep their parameters, NaN metrics and (solver failures) the stats up to the
failure.

Writing: each finished row is appended to ``<out>.journal.jsonl`` (flushed and fsync'ed) and the
Parquet file is rewritten atomically (temp file + ``os.replace``) every few seconds and at the
end, after which the journal is emptied. An interrupted or killed sweep therefore keeps every
finished row; the next run reads both files. One sweep at a time per table.

Dataset export (``dataset=DatasetSpec(...)``): for each successful case ``<dir>/<case_id>.npz``
holding

* ``x`` float32 (n_windows, n_channels, window): the housing signals ``channels``
  (acceleration m/s^2, velocity m/s, displacement m) at ``rate`` Hz (through the anti-alias
  filter of :meth:`Result.sensor`; raw when ``rate`` is the output rate), cut into windows of
  ``window`` samples every ``hop`` samples;
* ``t0`` float64 (n_windows,): time of each window's first sample, s (sample k of a window is at
  ``t0 + k / rate``); ``rate``, ``window``, ``hop`` and ``channels`` (str array);
* labels, (n_windows, window): ``in_defect`` uint8 (1 iff some ball is inside some defect, i.e.
  the sample time lies in an [entry, exit] interval of the event log), ``passage`` int32 (index
  of the latest-entered passage containing the sample, -1 if none), ``last_passage`` int32 (the
  latest passage entered at or before the sample, the "last impact", -1 if none), ``ball``
  int16 (ball of ``passage``, -1 if none);
* the passage table from ``Result.events``: ``passage_ball``, ``passage_defect``,
  ``passage_race`` (0 inner, 1 outer), ``passage_entry``, ``passage_exit`` (s; -inf / +inf when
  the ball was already inside at t = 0 or still inside at the end);
* ``case_id`` and ``params_json`` (the table row's parameters).

and ``<dir>/index.parquet``: one row per case file (``case_id``, ``file``, ``n_windows``,
``window``, ``hop``, ``rate``, ``channels`` and the parameter columns).
"""
from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import hashlib
import io
import json
import math
import multiprocessing as mp
import os
import socket
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from bearing_cy._io import atomic_path

from .api import Progress, SolverError, simulate

G = 9.80665
SCENARIO_FIELDS = ("bearing", "speed", "load", "lubricated", "unbalance", "unbalance_phase",
                   "theta0")
DEFECT_FIELDS = ("race", "width", "depth", "angle")
OPTION_FIELDS = ("housing", "weights", "dry_damping", "dry_damping_value", "film_coupling", "ehl",
                 "centrifugal")
RUN_FIELDS = ("solver", "duration", "settle", "output_rate")
SOLVER_OPTION_FIELDS = ("rtol", "atol", "dt", "method", "max_step", "first_step",
                        "max_num_steps", "jacobian", "max_order", "linear_solver")
# CLI-unit alias -> (SI name, factor)
ALIASES = {"rpm": ("speed", 2 * math.pi / 60), "load_kg": ("load", G), "load_n": ("load", 1.0),
           "width_mm": ("width", 1e-3), "depth_mm": ("depth", 1e-3),
           "angle_deg": ("angle", math.pi / 180), "unbalance_gmm": ("unbalance", 1e-6)}
RUN_DEFAULTS = {"solver": "cvode", "duration": 1.0, "settle": 0.2, "output_rate": 20000.0}
CHANNELS = ("acceleration", "velocity", "displacement")


def _sub_fields(prefix):
    from bearing_cy.scenario import Lubricant, Options, Rig
    cls = {"rig": Rig, "lubricant": Lubricant, "options": Options}[prefix]
    return tuple(f.name for f in dataclasses.fields(cls))


def accepted_names():
    """Every parameter name a case may use."""
    return (SCENARIO_FIELDS + DEFECT_FIELDS + OPTION_FIELDS + RUN_FIELDS + SOLVER_OPTION_FIELDS
            + tuple(ALIASES) + tuple(f"rig.{n}" for n in _sub_fields("rig"))
            + tuple(f"lubricant.{n}" for n in _sub_fields("lubricant"))
            + tuple(f"options.{n}" for n in _sub_fields("options")))


def canonical_params(params):
    """A case's parameters with CLI-unit aliases converted to their SI names, checked.

    Examples
    --------
    >>> p = canonical_params({"rpm": 1500, "load_kg": 10, "race": "inner"})
    >>> round(p["speed"], 4), round(p["load"], 4), p["race"]
    (157.0796, 98.0665, 'inner')
    """
    out = {}
    ok = set(accepted_names())
    for k, v in dict(params).items():
        if k not in ok:
            import difflib
            close = difflib.get_close_matches(str(k), accepted_names(), n=3, cutoff=0.6)
            hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
            # an unknown name is TypeError, as everywhere in the API (README, Errors)
            raise TypeError(f"sweep parameter {k!r} is not known{hint} Accepted: "
                            f"{', '.join(accepted_names())}")
        if k.startswith("options."):
            k = k[len("options."):]
        if k in ALIASES:
            name, factor = ALIASES[k]
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise TypeError(f"sweep parameter {k} must be a number, got {v!r}")
            k, v = name, float(v) * factor
        if k in out:
            raise ValueError(f"sweep parameter {k!r} given twice (an alias and its SI name?)")
        out[k] = v
    return out


def build_case(params, base=None):
    """(Scenario, run options) of one case: ``params`` (see the module docstring) laid over
    ``base`` (default ``Scenario()``). Raises ValueError / TypeError for a bad value."""
    from bearing_cy.defects import Defect
    from bearing_cy.scenario import Scenario
    p = canonical_params(params)
    s = base if base is not None else Scenario()
    sc = {k: p[k] for k in SCENARIO_FIELDS if k in p}
    opt = {k: p[k] for k in OPTION_FIELDS if k in p}
    rig = {k[4:]: v for k, v in p.items() if k.startswith("rig.")}
    lub = {k[10:]: v for k, v in p.items() if k.startswith("lubricant.")}
    dfx = {k: p[k] for k in DEFECT_FIELDS if k in p}
    if opt:
        sc["options"] = dataclasses.replace(s.options, **opt)
    if rig:
        sc["rig"] = dataclasses.replace(s.rig, **rig)
    if lub:
        sc["lubricant"] = dataclasses.replace(s.lubricant, **lub)
    if dfx:
        if dfx.get("race") == "none":
            sc["defects"] = ()
        else:
            d0 = s.defects[0] if s.defects else Defect()
            sc["defects"] = (dataclasses.replace(d0, **dfx),) + tuple(s.defects[1:])
    s = s.with_(**sc) if sc else s
    run = dict(RUN_DEFAULTS)
    run.update({k: p[k] for k in RUN_FIELDS if k in p})
    run.update({k: p[k] for k in SOLVER_OPTION_FIELDS if k in p})
    return s, run


def _jsonable(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.floating, np.integer, np.bool_)):
        return v.item()
    return v


def case_id(scenario, run, metrics=None):
    """Stable id of a case: 16 hex digits of the SHA-256 of its canonical JSON."""
    doc = {"scenario": scenario.to_dict(), "run": {k: _jsonable(v) for k, v in run.items()},
           "metrics": metrics or {}}
    txt = json.dumps(doc, sort_keys=True, default=_jsonable)
    return hashlib.sha256(txt.encode()).hexdigest()[:16]


def _bad_case_id(params):
    txt = json.dumps({"invalid": {k: _jsonable(v) for k, v in params.items()}}, sort_keys=True,
                     default=repr)
    return hashlib.sha256(txt.encode()).hexdigest()[:16]


def scenario_columns(s):
    """The table's parameter columns of a scenario (SI, plus rpm / kg / mm / degrees)."""
    d = s.defects[0] if s.defects else None
    nan = float("nan")
    o = s.options
    return {"bearing": s.bearing.name, "speed": float(s.speed),
            "rpm": float(s.speed) * 60 / (2 * math.pi), "load": float(s.load),
            "load_kg": float(s.load) / G, "lubricated": bool(s.lubricated),
            "n_defects": len(s.defects), "race": d.race if d else "none",
            "width": float(d.width) if d else nan, "width_mm": float(d.width) * 1e3 if d else nan,
            "depth": float(d.depth) if d else nan, "depth_mm": float(d.depth) * 1e3 if d else nan,
            "angle": float(d.angle) if d else nan,
            "angle_deg": math.degrees(d.angle) if d else nan,
            "unbalance": float(s.unbalance), "housing": o.housing, "weights": bool(o.weights),
            "dry_damping": o.dry_damping,
            "dry_damping_value": nan if o.dry_damping_value is None else float(o.dry_damping_value),
            "film_coupling": o.film_coupling, "ehl": o.ehl, "centrifugal": bool(o.centrifugal)}


def _param_columns(params, scenario, run):
    row = scenario_columns(scenario)
    for k, v in canonical_params(params).items():
        if k.startswith(("rig.", "lubricant.")):
            row[k] = float(v)
    for k, v in run.items():
        if k == "atol" and not np.isscalar(v):
            v = json.dumps(_jsonable(v))
        row[k] = float(v) if k in ("duration", "settle", "output_rate") else _jsonable(v)
    return row


# ----------------------------------------------------------------------------- metrics
def amplitude_at(f, A, f0, tol_bins=1.0):
    """Largest amplitude within ``tol_bins`` bins of ``f0`` (NaN when no bin is there).

    Examples
    --------
    >>> import numpy as np
    >>> from bearing_cy.analysis import amplitude_spectrum
    >>> t = np.arange(1000) / 1000.0
    >>> f, A = amplitude_spectrum(2.5 * np.sin(2 * np.pi * 50 * t), 1000.0)
    >>> round(amplitude_at(f, A, 50.4), 6)
    2.5
    """
    df = f[1] - f[0]
    sel = np.abs(f - f0) <= (tol_bins + 0.01) * df
    return float(A[sel].max()) if sel.any() else float("nan")


def signal_stats(x):
    """RMS, peak |x|, kurtosis m4/m2^2 and crest factor peak/RMS of ``x`` with its mean removed.

    Examples
    --------
    >>> import numpy as np
    >>> s = signal_stats(np.sin(2 * np.pi * np.arange(400) / 40))
    >>> round(s["rms"], 6), round(s["kurtosis"], 6), round(s["crest"], 6)
    (0.707107, 1.5, 1.414214)
    """
    x = np.asarray(x, dtype=float)
    if x.size == 0:
        nan = float("nan")
        return {"rms": nan, "peak": nan, "kurtosis": nan, "crest": nan}
    x = x - x.mean()
    m2 = float(np.mean(x * x))
    rms = math.sqrt(m2)
    peak = float(np.max(np.abs(x)))
    kurt = float(np.mean(x ** 4) / m2 ** 2) if m2 > 0 else float("nan")
    return {"rms": rms, "peak": peak, "kurtosis": kurt,
            "crest": peak / rms if rms > 0 else float("nan")}


def case_metrics(result, fs=1000.0, n_harmonics=3):
    """The table's amplitude and signal-statistic columns of one Result (see module docstring)."""
    from .sweep import fault_frequency
    s = result.scenario
    name, f0 = fault_frequency(s)
    f, A = result.spectrum(fs=fs)
    fr = s.frequencies()["fr"]
    out = {"fault": name, "fault_hz": float(f0)}
    for h in range(1, n_harmonics + 1):
        out[f"amp_{h}x_mm_s"] = amplitude_at(f, A, h * f0)
    out["shaft_hz"] = float(fr)
    out["amp_shaft_mm_s"] = amplitude_at(f, A, fr)
    _, v = result.sensor("velocity", fs)
    vs = signal_stats(v)
    out.update({"velocity_rms_mm_s": vs["rms"] * 1e3, "velocity_peak_mm_s": vs["peak"] * 1e3,
                "velocity_kurtosis": vs["kurtosis"], "velocity_crest": vs["crest"]})
    a = signal_stats(result.a_h)
    out.update({"accel_rms_m_s2": a["rms"], "accel_peak_m_s2": a["peak"],
                "accel_kurtosis": a["kurtosis"], "accel_crest": a["crest"]})
    return out


def _nan_metrics(n_harmonics):
    keys = (["fault_hz"] + [f"amp_{h}x_mm_s" for h in range(1, n_harmonics + 1)]
            + ["shaft_hz", "amp_shaft_mm_s", "velocity_rms_mm_s", "velocity_peak_mm_s",
               "velocity_kurtosis", "velocity_crest", "accel_rms_m_s2", "accel_peak_m_s2",
               "accel_kurtosis", "accel_crest"])
    return {"fault": None, **{k: float("nan") for k in keys}}


# ----------------------------------------------------------------------------- dataset
@dataclass(frozen=True)
class DatasetSpec:
    """Windowed, labelled signals for machine learning (schema: module docstring).

    Parameters
    ----------
    path : str
        Output folder.
    rate : float
        Sample rate of the signals, Hz (<= the cases' output rate; default 20 kHz).
    window : int
        Samples per window (default 2048).
    hop : int or None
        Samples between window starts (default: ``window``, no overlap).
    channels : tuple of str
        Housing signals: ``acceleration`` (m/s^2), ``velocity`` (m/s), ``displacement`` (m).
    """

    path: str
    rate: float = 20000.0
    window: int = 2048
    hop: object = None
    channels: tuple = ("acceleration",)

    def __post_init__(self):
        from bearing_cy._validate import check_real
        check_real("dataset rate", self.rate, "Hz", 100.0, 1e7)
        for nm in ("window", "hop"):
            v = getattr(self, nm)
            if v is None and nm == "hop":
                continue
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise ValueError(f"dataset {nm} (samples) = {v!r}; accepted: an integer >= 1")
        ch = (self.channels,) if isinstance(self.channels, str) else tuple(self.channels)
        if not ch or any(c not in CHANNELS for c in ch):
            raise ValueError(f"dataset channels = {self.channels!r}; choose from "
                             f"{', '.join(CHANNELS)}")
        object.__setattr__(self, "channels", ch)

    @property
    def step(self):
        return self.window if self.hop is None else int(self.hop)


def passages(events):
    """Defect passages of an event log: arrays ``ball, defect, race, entry, exit`` (s), in entry
    order. A ball inside at the start gets entry -inf, one still inside at the end exit +inf."""
    open_, rows = {}, []
    for i in np.argsort(events.t, kind="stable"):
        key = (int(events.ball[i]), int(events.defect[i]))
        if events.kind[i] > 0:
            open_[key] = (float(events.t[i]), int(events.race[i]))
        else:
            t_in, race = open_.pop(key, (-math.inf, int(events.race[i])))
            rows.append((key[0], key[1], race, t_in, float(events.t[i])))
    rows += [(b, d, race, t_in, math.inf) for (b, d), (t_in, race) in open_.items()]
    rows.sort(key=lambda r: r[3])
    cols = list(zip(*rows)) if rows else [()] * 5
    return {"ball": np.array(cols[0], dtype=np.int16), "defect": np.array(cols[1], dtype=np.int16),
            "race": np.array(cols[2], dtype=np.int8), "entry": np.array(cols[3], dtype=float),
            "exit": np.array(cols[4], dtype=float)}


def sample_labels(t, pas):
    """Per-sample labels at times ``t`` from :func:`passages`: ``in_defect``, ``passage``,
    ``last_passage``, ``ball``."""
    passage = np.full(t.shape, -1, dtype=np.int32)
    for k in range(len(pas["entry"])):      # entry order: the latest-entered passage wins
        passage[(t >= pas["entry"][k]) & (t <= pas["exit"][k])] = k
    last = (np.searchsorted(pas["entry"], t, side="right") - 1).astype(np.int32)
    ball = np.where(passage >= 0, pas["ball"][np.maximum(passage, 0)] if len(pas["ball"])
                    else -1, -1).astype(np.int16)
    return {"in_defect": (passage >= 0).astype(np.uint8), "passage": passage,
            "last_passage": last, "ball": ball}


def dataset_arrays(result, spec):
    """The arrays of one case's dataset file (schema: module docstring)."""
    sigs = []
    for ch in spec.channels:
        if abs(spec.rate - result.fs) <= 1e-9 * spec.rate:
            sigs.append(np.asarray(result.signal(ch)))
        else:
            sigs.append(result.sensor(ch, fs=spec.rate)[1])
    n = min(len(x) for x in sigs)
    X = np.stack([x[:n] for x in sigs])                   # (channels, n)
    t = result.t[0] + np.arange(n) / spec.rate
    step = spec.step
    n_win = (n - spec.window) // step + 1 if n >= spec.window else 0
    starts = np.arange(n_win) * step
    idx = starts[:, None] + np.arange(spec.window)[None, :]
    pas = passages(result.events)
    lab = sample_labels(t[idx], pas) if n_win else sample_labels(np.zeros((0, spec.window)), pas)
    return {"x": np.ascontiguousarray(X[:, idx].transpose(1, 0, 2), dtype=np.float32),
            "t0": t[starts], "rate": np.float64(spec.rate), "window": np.int64(spec.window),
            "hop": np.int64(step), "channels": np.array(spec.channels),
            **lab, **{f"passage_{k}": v for k, v in pas.items()}}


# ----------------------------------------------------------------------------- one case
def run_case(job):
    """Run one case in a worker and return ``{"row", "npz", "dataset"}`` (never raises for a
    failing case: the row records the error)."""
    t0 = time.perf_counter()
    row = dict(job["row"])
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    npz = data = None
    res = None
    try:
        res = simulate(job["scenario"], progress=False, **job["run"])
    except SolverError as e:
        row.update(ok=False, status=int(e.status), error_type="SolverError", message=str(e))
        if e.result is not None:
            row.update(_stats(e.result.stats))
        row.update(_nan_metrics(job["n_harmonics"]))
    except Exception as e:      # a bad option or a model error: record it, the sweep goes on
        row.update(ok=False, status=None, error_type=type(e).__name__, message=str(e))
        row.update(_nan_metrics(job["n_harmonics"]))
    if res is not None:
        try:
            row.update(ok=True, status=int(res.status), error_type=None, message=res.message)
            row.update(_stats(res.stats))
            row["options_json"] = json.dumps(res.options, default=_jsonable)
            row.update(case_metrics(res, job["fs"], job["n_harmonics"]))
            if job.get("keep_result"):
                buf = io.BytesIO()
                res.save(buf)
                npz = buf.getvalue()
            if job.get("dataset") is not None:
                data = dataset_arrays(res, job["dataset"])
        except Exception as e:
            row.update(ok=False, error_type=type(e).__name__, message=f"after the solve: {e}")
    row["case_wall_s"] = time.perf_counter() - t0
    return {"row": {k: _jsonable(v) for k, v in row.items()}, "npz": npz, "dataset": data}


def _stats(st):
    return {k: (float(v) if k == "wall_s" else int(v)) for k, v in st.items()
            if isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)}


# ----------------------------------------------------------------------------- executors
class _LazyFuture:
    def __init__(self, fn, args):
        self.fn, self.args, self._done, self._value = fn, args, False, None

    def result(self):
        if not self._done:
            self._value, self._done = self.fn(*self.args), True
        return self._value


class InlineExecutor:
    """Runs each job in this process when its result is asked for (``workers=1``)."""

    def submit(self, fn, *args):
        return _LazyFuture(fn, args)

    def as_completed(self, futures):
        yield from futures

    def close(self, cancel=False):
        pass


class LocalExecutor:
    """A process pool on this machine (fork start on Linux: workers inherit the imported
    compiled kernels and ``sys.path``)."""

    def __init__(self, workers):
        ctx = mp.get_context("fork") if sys.platform.startswith("linux") else None
        self.pool = cf.ProcessPoolExecutor(workers, mp_context=ctx)

    def submit(self, fn, *args):
        return self.pool.submit(fn, *args)

    def as_completed(self, futures):
        return cf.as_completed(futures)

    def close(self, cancel=False):
        if cancel:
            # Ctrl-C or a callback's exception: stop the running cases too, not only the queue
            for p in list(getattr(self.pool, "_processes", {}).values()):
                p.terminate()
        self.pool.shutdown(wait=True, cancel_futures=cancel)


class DaskExecutor:
    """Jobs on a Dask distributed cluster: ``scheduler`` is an address (``tcp://host:8786``) or
    a ``distributed.Client``. dask is imported here only. The workers need bearing_cy and solvers
    importable (installed, or the same ``sys.path``); results travel back to this process, so
    no shared file system is needed."""

    def __init__(self, scheduler):
        try:
            import distributed
        except ImportError as e:
            raise ImportError("a Dask scheduler needs dask.distributed: pip install "
                              "'bearing_cy[sweep]' (dask, distributed)") from e
        self._distributed = distributed
        if isinstance(scheduler, distributed.Client):
            self.client, self._own = scheduler, False
        else:
            self.client, self._own = distributed.Client(scheduler), True
        self._futures = []

    def submit(self, fn, *args):
        fut = self.client.submit(fn, *args, pure=False)
        self._futures.append(fut)
        return fut

    def as_completed(self, futures):
        return self._distributed.as_completed(futures)

    def close(self, cancel=False):
        if cancel and self._futures:
            self.client.cancel(self._futures)
        self._futures = []
        if self._own:
            self.client.close()


def make_executor(workers=None, scheduler=None, n_jobs=None):
    """The executor a sweep uses: Dask when ``scheduler`` is given, else a local process pool
    (``workers`` processes, default the CPU count) or, for one worker, this process."""
    if scheduler is not None:
        return DaskExecutor(scheduler)
    workers = workers or os.cpu_count() or 1
    if n_jobs is not None:
        workers = min(workers, max(1, n_jobs))
    return InlineExecutor() if workers == 1 else LocalExecutor(workers)


def _indexed(fn, i, job):
    # the index travels with the job: results are put back in order whatever the executor
    return i, fn(job)


def map_jobs(fn, jobs, *, workers=None, scheduler=None, progress=None, label="cases"):
    """``[fn(job) for job in jobs]`` on a sweep executor (:func:`make_executor`), in job order,
    with a progress bar; Ctrl-C or an error stops the running jobs too. For callers that want
    their own per-case summary instead of the table of :func:`run_sweep`."""
    jobs = list(jobs)
    if progress is None:
        progress = sys.stderr.isatty()
    bar = Progress(len(jobs), label, enabled=bool(progress))
    ex = make_executor(workers, scheduler, n_jobs=len(jobs))
    try:
        futs = [ex.submit(_indexed, fn, i, job) for i, job in enumerate(jobs)]
        out = [None] * len(jobs)
        for done, fut in enumerate(ex.as_completed(futs), 1):
            i, value = fut.result()
            out[i] = value
            bar.update(done)
    except BaseException:
        ex.close(cancel=True)
        raise
    ex.close()
    bar.close()
    return out


# ----------------------------------------------------------------------------- table
class ResultsTable:
    """The Parquet table of a sweep with its append-only journal (see module docstring)."""

    def __init__(self, path, flush_every=2.0):
        self.path = os.fspath(path)
        self.journal = self.path + ".journal.jsonl"
        self.flush_every = flush_every
        self.rows = {}
        self._last_flush = time.monotonic()
        self._fh = None

    def load(self):
        """Read the rows already there: Parquet, then the journal (newer)."""
        self.rows = {}
        if os.path.exists(self.path):
            import pyarrow.parquet as pq
            for r in pq.read_table(self.path).to_pylist():
                self.rows[r["case_id"]] = r
        if os.path.exists(self.journal):
            with open(self.journal) as fh:
                for line in fh:
                    line = line.strip()
                    if not line:
                        continue
                    try:
                        r = json.loads(line)
                    except json.JSONDecodeError:     # a line cut by a kill
                        continue
                    self.rows[r["case_id"]] = r
        return self.rows

    def add(self, row):
        self.rows[row["case_id"]] = row
        if self._fh is None:
            os.makedirs(os.path.dirname(os.path.abspath(self.path)), exist_ok=True)
            self._fh = open(self.journal, "a")
        self._fh.write(json.dumps(row, default=_jsonable) + "\n")
        self._fh.flush()
        os.fsync(self._fh.fileno())
        if time.monotonic() - self._last_flush >= self.flush_every:
            self.flush()

    def arrow(self, rows=None):
        import pyarrow as pa
        rows = list(self.rows.values()) if rows is None else rows
        cols = {}
        for k in _column_order(rows):
            vals = [r.get(k) for r in rows]
            try:
                cols[k] = pa.array(vals)
            except (pa.ArrowInvalid, pa.ArrowTypeError):
                # mixed types (a bad value of a failed case next to good ones): keep as text
                cols[k] = pa.array([v if v is None or isinstance(v, str) else json.dumps(v)
                                    for v in vals], type=pa.string())
        return pa.table(cols) if cols else pa.table({"case_id": pa.array([], pa.string())})

    def flush(self):
        """Rewrite the Parquet file atomically, then empty the journal."""
        import pyarrow.parquet as pq
        os.makedirs(os.path.dirname(os.path.abspath(self.path)), exist_ok=True)
        with atomic_path(self.path) as tmp:
            pq.write_table(self.arrow(), str(tmp))
        if self._fh is not None:
            self._fh.close()
            self._fh = None
        if os.path.exists(self.journal):
            os.remove(self.journal)
        self._last_flush = time.monotonic()

    def write_csv(self, path):
        import pyarrow.csv as pcsv
        with atomic_path(path) as tmp:
            pcsv.write_csv(self.arrow(), str(tmp))

    def close(self):
        if self._fh is not None:
            self._fh.close()
            self._fh = None


_HEAD = ("case_id", "ok", "status", "error_type", "message")


def _column_order(rows):
    """Union of the rows' keys in the documented order: status, parameters, run and solver
    options, JSON, stats, metrics, then anything else."""
    from bearing_cy.scenario import Scenario
    scen = list(scenario_columns(Scenario()))
    metrics = list(_nan_metrics(3))
    first = {}
    for r in rows:
        for k in r:
            first.setdefault(k, len(first))

    def rank(k):
        if k in _HEAD:
            return (0, _HEAD.index(k))
        if k in scen:
            return (1, scen.index(k))
        if k.startswith(("rig.", "lubricant.")):
            return (2, 0)
        if k in RUN_FIELDS:
            return (3, RUN_FIELDS.index(k))
        if k in SOLVER_OPTION_FIELDS:
            return (4, SOLVER_OPTION_FIELDS.index(k))
        if k in ("scenario_json", "options_json"):
            return (5, 0)
        if k.startswith("amp_") or k in metrics:
            return (7, 0)
        if k in ("worker", "case_wall_s"):
            return (8, 0)
        if k in ALIASES:
            return (1, len(scen))
        return (6, 0)

    return sorted(first, key=lambda k: (rank(k), first[k]))


# ----------------------------------------------------------------------------- the sweep
@dataclass
class SweepReport:
    """Outcome of :func:`run_sweep`: ``rows`` (this sweep's cases, in order), ``computed``
    (case ids run now), ``skipped`` (already in the table), ``failed`` (ids recorded with an
    error), ``lost`` (ids whose worker died: run again to resume), ``path``, ``wall_s``."""

    rows: list
    computed: list = field(default_factory=list)
    skipped: list = field(default_factory=list)
    failed: list = field(default_factory=list)
    lost: list = field(default_factory=list)
    path: str = ""
    wall_s: float = 0.0

    def to_pandas(self):
        import pandas as pd
        return pd.DataFrame(self.rows)


def expand(fixed=None, grid=None, cases=None):
    """Case parameter dicts: the Cartesian product of ``grid`` (name -> list of values, first
    name slowest) followed by the explicit ``cases``, each laid over ``fixed``.

    Examples
    --------
    >>> [c["load_kg"] for c in expand({"rpm": 1500}, {"load_kg": [12, 32]}, [{"load_kg": 0}])]
    [12, 32, 0]
    """
    import itertools
    fixed = dict(fixed or {})
    out = []
    if grid:
        names = list(grid)
        vals = [grid[n] if isinstance(grid[n], (list, tuple)) else [grid[n]] for n in names]
        for combo in itertools.product(*vals):
            out.append({**fixed, **dict(zip(names, combo))})
    for c in cases or ():
        out.append({**fixed, **dict(c)})
    if not grid and not cases and fixed:
        out.append(fixed)
    return out


def load_config(path):
    """Read a sweep TOML file: tables ``[base]`` (fixed parameters), ``[grid]`` (name = list of
    values) and ``[[case]]`` (explicit cases); returns the case parameter dicts.

    Examples
    --------
    >>> import os, tempfile
    >>> p = os.path.join(tempfile.mkdtemp(), "s.toml")
    >>> _ = open(p, "w").write('[base]\\nrpm = 1500\\n[grid]\\nload_kg = [12, 32]\\n')
    >>> load_config(p)
    [{'rpm': 1500, 'load_kg': 12}, {'rpm': 1500, 'load_kg': 32}]
    """
    import tomllib
    with open(path, "rb") as fh:
        doc = tomllib.load(fh)
    unknown = set(doc) - {"base", "grid", "case"}
    if unknown:
        raise ValueError(f"{path}: unknown table(s) {sorted(unknown)}; accepted: [base], [grid], "
                         f"[[case]]")
    return expand(doc.get("base"), doc.get("grid"), doc.get("case"))


def run_sweep(cases, out, *, base=None, workers=None, scheduler=None, results_dir=None,
              dataset=None, retry_failed=False, max_cases=None, progress=None, on_row=None,
              fs=1000.0, n_harmonics=3, csv=None):
    """Run a sweep into a resumable results table.

    Parameters
    ----------
    cases : iterable of dict
        Case parameters (names in the module docstring; :func:`expand`, :func:`load_config`).
    out : str or path
        The Parquet table. Cases already in it are not recomputed.
    base : Scenario, optional
        The scenario the parameters are laid over (default ``Scenario()``).
    workers : int, optional
        Local processes (default: the CPU count; 1 runs in this process).
    scheduler : str or distributed.Client, optional
        Run on this Dask cluster instead (same code path; dask imported only then).
    results_dir : str, optional
        Keep each case's Result there as ``<case_id>.npz`` (:meth:`Result.save`).
    dataset : DatasetSpec, optional
        Write windowed, labelled signals per case (module docstring).
    retry_failed : bool
        Recompute the cases the table records as failed.
    max_cases : int, optional
        Compute at most this many cases now (the rest on a later run).
    progress : bool or None
        Progress bar on stderr (None: when stderr is a terminal).
    on_row : callable, optional
        Called with each finished row after it is saved.
    fs, n_harmonics : float, int
        Instrument rate (Hz) and number of fault harmonics of the amplitude columns.
    csv : str, optional
        Also write the table as CSV here.

    Returns
    -------
    SweepReport

    Examples
    --------
    >>> import os, tempfile
    >>> from solvers.campaign import expand, run_sweep
    >>> out = os.path.join(tempfile.mkdtemp(), "t.parquet")
    >>> cases = expand({"duration": 0.05, "settle": 0.02}, {"load_kg": [12, 32]})
    >>> rep = run_sweep(cases, out, workers=1, progress=False)
    >>> len(rep.computed), all(r["ok"] for r in rep.rows), rep.rows[0]["fault"]
    (2, True, 'BPFO')
    >>> len(run_sweep(cases, out, workers=1, progress=False).computed)   # resumed: nothing to do
    0
    """
    wall0 = time.perf_counter()
    metrics = {"fs": float(fs), "n_harmonics": int(n_harmonics)}
    # resolve every case first: ids, parameter columns, early failures (bad values)
    order, seen, jobs, early = [], set(), {}, {}
    for params in cases:
        params = dict(params)
        canonical_params(params)       # an unknown name is a mistake in the spec: stop here
        try:
            s, run = build_case(params, base)
            if dataset is not None and dataset.rate > float(run["output_rate"]) * (1 + 1e-12):
                raise ValueError(f"dataset rate {dataset.rate:g} Hz is above the case's "
                                 f"output_rate {run['output_rate']:g} Hz")
            cid = case_id(s, run, metrics)
            row = {"case_id": cid, **_param_columns(params, s, run), "scenario_json": s.to_json()}
            job = {"scenario": s, "run": run, "row": row, "fs": metrics["fs"],
                   "n_harmonics": metrics["n_harmonics"], "keep_result": results_dir is not None,
                   "dataset": dataset}
        except (ValueError, TypeError) as e:
            cid = _bad_case_id(params)
            early[cid] = {"case_id": cid, "ok": False, "status": None,
                          "error_type": type(e).__name__, "message": str(e),
                          **{k: (json.dumps(_jsonable(v)) if not np.isscalar(v) else _jsonable(v))
                             for k, v in params.items()}}
            job = None
        if cid in seen:
            continue                                   # the same case twice
        seen.add(cid)
        order.append(cid)
        if job is not None:
            jobs[cid] = job

    table = ResultsTable(out)
    have = table.load()

    def needed(cid):
        r = have.get(cid)
        if r is None:
            return True
        if not r.get("ok"):
            return bool(retry_failed)
        if results_dir is not None and not os.path.exists(os.path.join(results_dir,
                                                                        f"{cid}.npz")):
            return True
        if dataset is not None and not os.path.exists(os.path.join(dataset.path, f"{cid}.npz")):
            return True
        return False

    todo = [c for c in order if needed(c)]
    skipped = [c for c in order if c not in todo]
    if max_cases is not None:
        todo = todo[:max(0, int(max_cases))]
    for d in (results_dir, dataset.path if dataset is not None else None):
        if d:
            os.makedirs(d, exist_ok=True)
    if progress is None:
        progress = sys.stderr.isatty()
    bar = Progress(len(todo), "sweep", enabled=bool(progress))
    computed, failed, lost = [], [], []

    def record(row, npz=None, data=None):
        cid = row["case_id"]
        if npz is not None:
            _atomic_bytes(os.path.join(results_dir, f"{cid}.npz"), npz)
        if data is not None:
            buf = io.BytesIO()
            np.savez_compressed(buf, case_id=np.array(cid),
                                params_json=np.array(json.dumps(_params_of(row))), **data)
            _atomic_bytes(os.path.join(dataset.path, f"{cid}.npz"), buf.getvalue())
        table.add(row)
        computed.append(cid)
        if not row.get("ok"):
            failed.append(cid)
        bar.update(len(computed) + len(lost))
        if on_row is not None:
            on_row(row)

    run_jobs = [c for c in todo if c in jobs]
    ex = make_executor(workers, scheduler, n_jobs=len(run_jobs)) if run_jobs else None
    cancel = True
    try:
        for cid in todo:
            if cid in early:
                record(early[cid])
        if ex is not None:
            futs = {ex.submit(run_case, jobs[c]): c for c in run_jobs}
            for fut in ex.as_completed(list(futs)):
                try:
                    out_ = fut.result()
                except Exception:       # the worker died (killed, crashed): not the case's fault
                    lost.append(futs[fut])
                    bar.update(len(computed) + len(lost))
                    continue
                record(out_["row"], out_["npz"], out_["dataset"])
        cancel = False
    finally:
        if ex is not None:
            ex.close(cancel=cancel)
        bar.close()
        # the table in this sweep's case order, rows of earlier sweeps after them
        table.rows = {**{c: table.rows[c] for c in order if c in table.rows}, **table.rows}
        table.flush()
        if csv:
            table.write_csv(csv)
        if dataset is not None:
            _write_index(dataset, table.rows)
    rows = [table.rows[c] for c in order if c in table.rows]
    return SweepReport(rows=rows, computed=computed, skipped=skipped, failed=failed, lost=lost,
                       path=table.path, wall_s=time.perf_counter() - wall0)


_NON_PARAMS = {"ok", "status", "error_type", "message", "worker", "case_wall_s", "options_json"}


def _params_of(row):
    stats_like = ("steps", "rhs_evals", "jac_evals", "root_evals", "events", "err_test_fails",
                  "newton_fails", "newton_iters", "lin_setups", "reinits", "wall_s")
    metric_like = set(_nan_metrics(50))
    return {k: v for k, v in row.items()
            if k not in _NON_PARAMS and k not in stats_like and k not in metric_like
            and not k.startswith("amp_")}


def _atomic_bytes(path, data):
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)


def _write_index(spec, rows):
    import pyarrow as pa
    import pyarrow.parquet as pq
    out = []
    for cid, r in rows.items():
        p = os.path.join(spec.path, f"{cid}.npz")
        if not r.get("ok") or not os.path.exists(p):
            continue
        with np.load(p, allow_pickle=False) as z:
            nw, win, hop = int(z["x"].shape[0]), int(z["window"]), int(z["hop"])
            rate, ch = float(z["rate"]), ",".join(str(c) for c in z["channels"])
        out.append({"case_id": cid, "file": f"{cid}.npz", "n_windows": nw, "window": win,
                    "hop": hop, "rate": rate, "channels": ch,
                    **{k: v for k, v in _params_of(r).items() if k != "case_id"}})
    if out:
        keys = []
        for r in out:
            keys += [k for k in r if k not in keys]
        with atomic_path(os.path.join(spec.path, "index.parquet")) as tmp:
            pq.write_table(pa.Table.from_pylist([{k: r.get(k) for k in keys} for r in out]),
                           str(tmp))
