"""Parameter sweeps: many scenarios, in parallel processes, with a progress bar."""
from __future__ import annotations

import itertools

import numpy as np

from .api import SolverError, simulate


def fault_frequency(scenario):
    """(name, Hz) of the line a scenario's first defect excites: BPFO or BPFI; for a healthy
    bearing the varying-compliance line N_b x FTF."""
    fr = scenario.frequencies()
    if not scenario.defects:
        return "VC", scenario.bearing.n_balls * fr["ftf"]
    return ("BPFO", fr["bpfo"]) if scenario.defects[0].race == "outer" else ("BPFI", fr["bpfi"])


def summarize(result, fs=1000.0, n_harmonics=3):
    """Amplitudes a sweep reports for one result: velocity (mm/s, at the instrument rate fs) at
    1..n x the fault frequency, and the velocity RMS."""
    s = result.scenario
    name, f0 = fault_frequency(s)
    f, A = result.spectrum(fs=fs)
    df = f[1] - f[0]
    amps = {f"{h}x{name}_mm_s": float(A[np.abs(f - h * f0) <= 1.01 * df].max())
            for h in range(1, n_harmonics + 1)}
    _, v = result.sensor("velocity", fs)
    return {"fault": name, "fault_hz": f0, **amps,
            "velocity_rms_mm_s": float(np.std(v) * 1e3),
            "steps": result.stats.get("steps"), "events": result.stats.get("events"),
            "wall_s": result.stats.get("wall_s"), "status": result.status,
            "message": result.message}


def _one(job):
    scenario, kw = job
    try:
        r = simulate(scenario, progress=False, **kw)
        return summarize(r)
    except SolverError as e:
        return {"status": e.status, "message": str(e)}


def sweep(scenarios, solver="cvode", duration=1.0, settle=0.2, workers=None, progress=None,
          **options):
    """Simulate many scenarios and summarise each one.

    Parameters
    ----------
    scenarios : iterable of Scenario
    solver, duration, settle, **options
        As :func:`solvers.simulate`.
    workers : int or None
        Processes (default: the CPU count). 1 runs in this process.
    progress : bool or None
        Progress bar on stderr (None: when stderr is a terminal).

    Returns
    -------
    list of dict
        One per scenario, in order: ``scenario`` and the fields of :func:`summarize`
        (``1xBPFO_mm_s`` ..., ``velocity_rms_mm_s``, ``steps``, ``status``, ...). A failed case
        keeps its ``status`` and ``message`` instead of stopping the sweep.

    Examples
    --------
    >>> from bearing_cy import Scenario, G
    >>> from solvers.sweep import sweep
    >>> rows = sweep([Scenario(load=m * G) for m in (12, 32)], duration=0.1, workers=1)
    >>> rows[0]["fault"], rows[0]["1xBPFO_mm_s"] > 0
    ('BPFO', True)
    """
    scenarios = list(scenarios)
    kw = dict(solver=solver, duration=duration, settle=settle, **options)
    from .campaign import map_jobs
    rows = map_jobs(_one, [(s, kw) for s in scenarios], workers=workers, progress=progress,
                    label="sweep")
    return [{"scenario": s, **row} for s, row in zip(scenarios, rows)]


def grid(base, **axes):
    """Scenarios on a grid: ``grid(Scenario(), load=[...], lubricated=[False, True])``.
    Axis ``width`` / ``depth`` change the first defect."""
    names = list(axes)
    out = []
    for values in itertools.product(*(axes[n] for n in names)):
        s = base
        for n, v in zip(names, values):
            if n in ("width", "depth", "race", "angle"):
                d = s.defects[0]
                s = s.with_(defects=(type(d)(**{**d.__dict__, n: v}),) + tuple(s.defects[1:]))
            else:
                s = s.with_(**{n: v})
        out.append(s)
    return out
