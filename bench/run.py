"""Speed and accuracy of every solver, side by side in one process run (no thresholds).

    python bench/run.py                      # full run: bench/results.json, docs/figures/bench.png
    python bench/run.py --smoke --json tmp   # CI: 0.02 s spans, two solvers, every JSON field
    python bench/report.py                   # docs/performance.md from the JSON

For the paper's default case (outer race, 0.5 mm, 22 kg, 1500 rpm), dry and lubricated, every
solver starts from the same settled state (RK4 from the static equilibrium over ``--settle`` s)
and integrates ``--duration`` s with outputs at 20 kHz. Only that span is timed. Errors are
against a fine reference (RK4 at 1e-7 s from the same state): the amplitude error of 1x-3x BPFO in
the 1 kHz instrument's velocity spectrum (%, the largest of the three) and the RMS error of the
decimated 1 kHz housing velocity (% of the reference's RMS). The Python-callback solvers run a
shorter span (``--py-span``; the NumPy RHS ``--np-span``), scaled per simulated second, and their
errors are taken on that span. Ratios are taken within this run.

Further sections: the CVODE accuracy-cost curve over rtol (atol scaled with it), the cost of one
kernel call (nogil C loop, :func:`bearing_cy._model.time_rhs`), cost against ball count and span
(with peak RSS, each in a fresh process), sweep throughput on 2 workers (extrapolated to the
paper's grid), and CVODE's levers (linear solver, Jacobian, order, method, tolerances per state).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import resource
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)
sys.path.insert(0, HERE)

import numpy as np  # noqa: E402

from bearing_cy.signals.spectra import amplitude_spectrum, decimate_to  # noqa: E402
from bearing_cy.scenario import Scenario  # noqa: E402
from bearing_cy.static import equilibrium  # noqa: E402
from solvers.integrators import make_integrator  # noqa: E402
from solvers.options import DEFAULT_RTOL, default_atol, default_rtol  # noqa: E402

OUTPUT_RATE = 20000.0
SENSOR_FS = 1000.0
REF_DT = 1e-7
CHUNK = 4096


# ---------------------------------------------------------------------------------------------
# one timed run from a given state

def scenario_for(lubricated, nb=8):
    """The default case; nb != 8 keeps the pitch circle and scales the ball diameter by 8/nb
    (so that the balls fit), for the cost-against-size measurement only."""
    s = Scenario(lubricated=lubricated)
    if nb != s.bearing.n_balls:
        b = dataclasses.replace(s.bearing, n_balls=nb, d=s.bearing.d * s.bearing.n_balls / nb)
        s = dataclasses.replace(s, bearing=b)
    return s


def _numpy_integrator(scenario, kernel, t0, y0, **opt):
    """solve_ivp with the pure-NumPy RHS (bench/numpy_model.py), the same event handling as the
    SciPy backend (its kinematic roots, mode flips and restarts)."""
    from numpy_model import NumpyModel
    from solvers.crosscheck import ScipyIntegrator

    class NumpyScipy(ScipyIntegrator):
        def __init__(self, *a, **k):
            self._model = NumpyModel(scenario)
            super().__init__(*a, **k)

        def _rhs(self, t, y):
            self._n_rhs += 1
            self._model.inside = self._k.modes.astype(bool)
            return self._model.rhs(t, y)

    opt.setdefault("rtol", DEFAULT_RTOL)
    opt.setdefault("atol", default_atol(kernel.nb, kernel.nz))
    return NumpyScipy(kernel, t0, y0, jacobian="dq", **opt)


def run_span(scenario, kernel, solver, t0, y0, span, **opt):
    """Integrate [t0, t0 + span] with outputs at OUTPUT_RATE; return (record, t, Y)."""
    n_out = int(round(span * OUTPUT_RATE))
    grid = t0 + np.arange(1, n_out + 1) / OUTPUT_RATE
    t_start = time.perf_counter()
    if solver == "numpy":
        integ = _numpy_integrator(scenario, kernel, t0, y0, **opt)
    else:
        integ = make_integrator(solver, kernel, t0, y0, **opt)
    rows = []
    for a in range(0, n_out, CHUNK):
        Y = integ.advance(grid[a:a + CHUNK])
        rows.append(Y)
        if len(Y) < len(grid[a:a + CHUNK]):
            break
    wall = time.perf_counter() - t_start
    Y = np.concatenate(rows) if rows else np.zeros((0, kernel.n))
    st = integ.stats()
    done = Y.shape[0] / OUTPUT_RATE
    rec = {"solver": solver, "options": {k: (v if np.isscalar(v) else "per-state")
                                         for k, v in opt.items()},
           "span_s": span, "status": int(integ.status), "message": str(integ.message),
           "wall_s": wall, "wall_per_sim_s": wall / span,
           "steps_per_sim_s": st["steps"] / span, "rhs_per_sim_s": st["rhs_evals"] / span,
           "jac_per_sim_s": st["jac_evals"] / span, "events": int(st["events"]),
           "events_per_sim_s": st["events"] / span,
           "err_test_fails": int(st.get("err_test_fails", 0)),
           "newton_fails": int(st.get("newton_fails", 0)),
           "lin_setups": int(st.get("lin_setups", 0)), "completed_s": done}
    return rec, grid[:Y.shape[0]], Y


def sensor_velocity(Y, nb):
    """Housing velocity at the 1 kHz instrument (anti-alias filtered, MODEL.md D8), m/s. The
    reduced model's states (4 columns: X_s, X_h, V_s, V_h) have it in column 3."""
    return decimate_to(Y[:, 3 if Y.shape[1] == 4 else 3 + nb], OUTPUT_RATE, SENSOR_FS)


def reduced_of(scenario):
    """The same scenario on the reduced model (``balls="quasistatic"``, docs/model.md §5b)."""
    return dataclasses.replace(scenario, options=dataclasses.replace(scenario.options,
                                                                     balls="quasistatic"))


def harmonic_amplitudes(v, f0, n=3):
    """1..n x f0 amplitudes in the velocity spectrum (mm/s), as tests/solvers/test_cvode.py."""
    f, A = amplitude_spectrum(v * 1e3, SENSOR_FS, window="hann")
    df = f[1] - f[0]
    return np.array([A[np.abs(f - h * f0) <= 1.01 * df].max() for h in range(1, n + 1)])


def errors(Y, Yref, nb, f0):
    """Spectral (1x-3x f0) and RMS errors of Y against the reference rows of the same times."""
    out = {"harmonic_err_pct": None, "harmonic_err_max_pct": None, "rms_err_pct": None,
           "harmonics_mm_s": None}
    m = Y.shape[0]
    if m < 200:
        return out
    v, vr = sensor_velocity(Y, nb), sensor_velocity(Yref[:m], nb)
    vr0, v0 = vr - vr.mean(), v - v.mean()
    out["rms_err_pct"] = float(100 * np.sqrt(np.mean((v0 - vr0) ** 2) / np.mean(vr0 ** 2)))
    a, ar = harmonic_amplitudes(v, f0), harmonic_amplitudes(vr, f0)
    e = 100 * np.abs(a - ar) / ar
    out["harmonic_err_pct"] = [float(x) for x in e]
    out["harmonic_err_max_pct"] = float(e.max())
    out["harmonics_mm_s"] = [float(x) for x in a]
    return out


# ---------------------------------------------------------------------------------------------
# sections

def settled_state(scenario, kernel, settle):
    """RK4 at 1e-6 s from the static equilibrium to t = settle (dry and the film element)."""
    y0 = equilibrium(scenario, 0.0, kernel)
    if settle <= 0:
        return 0.0, y0
    integ = make_integrator("rk4", kernel, 0.0, y0, dt=1e-6)
    return settle, integ.advance(np.array([settle]))[0]


def solver_table(lub, a, log):
    s = scenario_for(lub)
    k = s.kernel()
    nb = k.nb
    f0 = s.frequencies()["bpfo"]
    t0, y0 = settled_state(s, k, a.settle)
    log(f"  reference RK4 {REF_DT:g} s over {a.duration:g} s")
    ref, _, Yref = run_span(s, k, "rk4", t0, y0, a.duration, dt=REF_DT)
    rows = []
    if a.smoke:
        plan = [("rk4", {"dt": 1e-6}, a.duration, "rk4"),
                ("cvode", {}, a.duration, "cvode")]
    else:
        plan = [("rk4", {"dt": 1e-6}, a.duration, "rk4 1e-6")]
        if lub:
            # the film element: RK4 is stable and accurate at the paper's 1e-6 s
            plan = [("rk4", {"dt": 1e-6}, a.duration, "rk4 1e-6"),
                    ("rk4", {"dt": 2.5e-7}, a.duration, "rk4 2.5e-7")]
        plan += [("cvode", {}, a.duration, "cvode"),
                 ("sksundae", {}, a.py_span, "sksundae (Python callback)"),
                 ("scipy", {"method": "LSODA"}, a.py_span, "solve_ivp LSODA (Python callback)"),
                 ("numpy", {"method": "LSODA"}, a.np_span, "solve_ivp LSODA (NumPy RHS)")]
    # the reduced model from the same settled state (its shaft and housing), against the same
    # reference: CVODE at the project's defaults for it (Adams), and RK4 at 1e-6 s
    sr = reduced_of(s)
    kr = sr.kernel()
    yr = kr.reduce_state(y0)
    plan.insert(1 if not lub else 2, ("cvode", {}, a.duration, "reduced model, cvode", True))
    if not a.smoke:
        plan.append(("rk4", {"dt": 1e-6}, a.duration, "reduced model, rk4 1e-6", True))
    for item in plan:
        solver, opt, span, label = item[:4]
        reduced = len(item) > 4
        kk, ss, yy = (kr, sr, yr) if reduced else (k, s, y0)
        if solver in ("sksundae", "scipy", "cvode"):
            opt = {"rtol": default_rtol(kk), "atol": default_atol(nb, kk.nz, kk.spec.balls),
                   **opt}
        log(f"  {label} over {span:g} s")
        rec, _, Y = run_span(ss, kk, solver, t0, yy, span, **opt)
        rec["label"] = label
        rec["model"] = "reduced" if reduced else "full"
        rec.update(errors(Y, Yref, nb, f0))
        rows.append(rec)
    base = rows[0]["wall_per_sim_s"]          # RK4 at its accurate step
    npy = [r for r in rows if r["solver"] == "numpy"]
    for r in rows:
        r["x_vs_rk4"] = base / r["wall_per_sim_s"]
        r["x_vs_numpy"] = (npy[0]["wall_per_sim_s"] / r["wall_per_sim_s"]) if npy else None
    ref["label"] = f"reference rk4 {REF_DT:g}"
    return {"lubricated": lub, "settle_s": t0, "bpfo_hz": f0, "reference": ref, "rows": rows,
            "reference_harmonics_mm_s": [float(x) for x in
                                         harmonic_amplitudes(sensor_velocity(Yref, nb), f0)]
            if Yref.shape[0] >= 200 else None}, (s, k, t0, y0, Yref)


def rtol_curve(ctx, a, log, rtols, reduced=False):
    """CVODE over rtol, atol = default_atol * rtol / DEFAULT_RTOL; the cheapest within 1 %.
    ``reduced``: the reduced model from the same state, against the same (full) reference."""
    s, k, t0, y0, Yref = ctx
    f0 = s.frequencies()["bpfo"]
    if reduced:
        s = reduced_of(s)
        k = s.kernel()
        y0 = k.reduce_state(y0)
    pts = []
    if reduced:
        # the reduced model around its own default (3e-5, atol / 10)
        rtols = [r * default_rtol(k) / DEFAULT_RTOL for r in rtols]
    for rt in rtols:
        opt = {"rtol": rt, "atol": default_atol(k.nb, k.nz, k.spec.balls)
               * (rt / default_rtol(k))}
        log(f"  cvode{' reduced' if reduced else ''} rtol={rt:g}")
        rec, _, Y = run_span(s, k, "cvode", t0, y0, a.duration, **opt)
        rec["rtol"] = rt
        rec.update(errors(Y, Yref, k.nb, f0))
        pts.append(rec)
    ok = [p for p in pts if p["status"] == 0 and p["harmonic_err_max_pct"] is not None
          and p["harmonic_err_max_pct"] <= 1.0]
    best = min(ok, key=lambda p: p["wall_per_sim_s"]) if ok else None
    return {"points": pts, "cheapest_within_1pct": None if best is None else
            {"rtol": best["rtol"], "wall_per_sim_s": best["wall_per_sim_s"],
             "steps_per_sim_s": best["steps_per_sim_s"],
             "harmonic_err_max_pct": best["harmonic_err_max_pct"]}}


def levers(ctx, a, log):
    """CVODE options one at a time against the default (same run, same start)."""
    s, k, t0, y0, Yref = ctx
    f0 = s.frequencies()["bpfo"]
    atol = default_atol(k.nb, k.nz)
    base = {"rtol": DEFAULT_RTOL, "atol": atol}
    plan = [("default (BDF, arrowhead, analytic J)", {}),
            ("dense LU", {"linear_solver": "dense"}),
            ("difference-quotient J", {"jacobian": "dq"}),
            ("Adams", {"method": "adams"}),
            ("max order 2", {"max_order": 2}),
            ("max order 3", {"max_order": 3}),
            ("ball atol x10", {"atol": atol * np.where(
                (np.arange(k.n) < 2 * (2 + k.nb)) & (np.arange(k.n) % (2 + k.nb) >= 2), 10, 1)}),
            ("scalar atol 1e-9", {"atol": 1e-9}),
            ("Newton matrix kept longer (dgmax_lsetup 1.0)", {"dgmax_lsetup": 1.0}),
            ("Jacobian kept longer (jac_eval_frequency 200)", {"jac_eval_frequency": 200}),
            ("fused vector kernels", {"fused_ops": True}),
            ("first step 2e-6 s after each restart", {"first_step": 2e-6})]
    return _run_plan(plan, "lever", s, k, t0, y0, Yref, f0, base, a, log)


def _run_plan(plan, tag, s, k, t0, y0, Yref, f0, base, a, log):
    """CVODE on each (label, options) of a plan, from the same start against the same
    reference."""
    out = []
    for label, o in plan:
        log(f"  {tag}: {label}")
        rec, _, Y = run_span(s, k, "cvode", t0, y0, a.duration, **{**base, **o})
        rec["label"] = label
        rec.update(errors(Y, Yref, k.nb, f0))
        out.append(rec)
    return out


def reduced_levers(ctx, a, log):
    """The reduced model's CVODE options one at a time (same start, same reference)."""
    s, k, t0, y0, Yref = ctx
    f0 = s.frequencies()["bpfo"]
    s = reduced_of(s)
    k = s.kernel()
    y0 = k.reduce_state(y0)
    atol = default_atol(k.nb, k.nz, "quasistatic")
    base = {"rtol": default_rtol(k), "atol": atol}
    plan = [("default (Adams, dense LU, analytic J)", {}),
            ("BDF", {"method": "bdf"}),
            ("fixed-point iteration (no Jacobian)", {"nonlinear_solver": "fixedpoint"}),
            ("Adams max order 5", {"max_order": 5}),
            ("rtol 1e-4 with the full model's atol", {"rtol": DEFAULT_RTOL, "atol": atol * 10}),
            ("difference-quotient J", {"jacobian": "dq"}),
            ("velocity atol x10", {"atol": atol * np.array([1, 1, 10, 10])}),
            ("position atol x10", {"atol": atol * np.array([10, 10, 1, 1])}),
            ("Jacobian kept longer (jac_eval_frequency 200)", {"jac_eval_frequency": 200})]
    return _run_plan(plan, "reduced lever", s, k, t0, y0, Yref, f0, base, a, log)


def paper_grid(a, log):
    """The paper's grid (the reproduction's 72 cases, 4.2 s + 0.2 s each) with each model, on 2
    worker processes, through the reproduction's own runner (simulate + case_summary)."""
    from studies.shah2019.study import run_cases, study_cases
    dur, settle = (0.05, 0.02) if a.smoke else (4.2, 0.2)
    out = {}
    for balls in ("quasistatic", "dynamic"):
        grid = study_cases(balls=balls)[0]
        if a.smoke:
            grid = grid[:4]
        log(f"  paper grid, balls={balls}: {len(grid)} cases x ({dur:g} + {settle:g}) s, "
            f"2 workers")
        t = time.perf_counter()
        rows = run_cases(grid, duration=dur, settle=settle, workers=2, progress=False)
        wall = time.perf_counter() - t
        ok = [r for r in rows if r.get("status", -1) >= 0 and "lines" in r]
        out[balls] = {"cases": len(grid), "ok": len(ok), "duration_s": dur, "settle_s": settle,
                      "workers": 2, "wall_s": wall,
                      "case_wall_s_sum": float(sum(r.get("wall_s") or 0.0 for r in ok)),
                      "steps_sum": int(sum(r.get("steps") or 0 for r in ok)),
                      "load_avg_after": list(os.getloadavg())}
    return out


def diagnostics(a, log):
    """What limits CVODE's step: the same solver on variants of the physics (NOT defaults, never
    used for speed; MODEL.md's parameters stay as they are). Steps only, no error."""
    from bearing_cy.scenario import Options
    plan = [("default case", Scenario()),
            ("no defect", Scenario(defects=())),
            ("centrifugal force on (D7 option)", Scenario(options=Options(centrifugal=True))),
            ("dry damping beta 1e-4 s (10x the default)",
             Scenario(options=Options(dry_damping_value=1e-4)))]
    out = []
    for label, s in plan:
        k = s.kernel()
        t0, y0 = settled_state(s, k, a.settle)
        log(f"  diagnostic: {label}")
        rec, _, _ = run_span(s, k, "cvode", t0, y0, a.duration, rtol=DEFAULT_RTOL,
                             atol=default_atol(k.nb, k.nz))
        rec["label"] = label
        out.append(rec)
    return out


def step_profile(ctx, a):
    """Where CVODE's steps go: steps per defect-event interval and the step sizes (from the
    counters at every event: one advance per crossing interval)."""
    s, k, t0, y0, _ = ctx
    integ = make_integrator("cvode", k, t0, y0, rtol=DEFAULT_RTOL, atol=default_atol(k.nb, k.nz))
    n_out = int(round(a.duration * 2000))
    grid = t0 + np.arange(1, n_out + 1) / 2000.0     # 0.5 ms bins
    steps = []
    prev = 0
    for tt in grid:
        integ.advance(np.array([tt]))
        st = integ.stats()["steps"]
        steps.append(st - prev)
        prev = st
    ev = integ.events
    ev_t = np.asarray(ev["t"] if isinstance(ev, dict) else ev.t)
    steps = np.array(steps)
    # steps in the 0.5 ms bins just after a crossing, against the others
    after = np.zeros(n_out, dtype=bool)
    for te in ev_t:
        i = int(np.searchsorted(grid, te))
        after[i:i + 2] = True
    # which state limits each step (largest weighted local error), and where that ball is
    integ2 = make_integrator("cvode", k, t0, y0, rtol=DEFAULT_RTOL, atol=default_atol(k.nb, k.nz))
    h, q, idx = integ2._step_profile(t0 + a.duration)
    nb = k.nb
    kind = np.where(idx < 2, 0, np.where(idx < 2 + nb, 1, np.where(idx < 4 + nb, 2, 3)))
    kinds = {"shaft/housing position": int(np.sum(kind == 0)),
             "ball position": int(np.sum(kind == 1)),
             "shaft/housing velocity": int(np.sum(kind == 2)),
             "ball velocity": int(np.sum(kind == 3))}
    ball = np.where(kind == 1, idx - 2, np.where(kind == 3, idx - 4 - nb, -1))
    tt = t0 + np.cumsum(h)
    th = (k.spec.theta0 + k.spec.omega_c * tt + 2 * np.pi * ball / nb)
    ang = np.abs(np.degrees(np.angle(np.exp(1j * th))))[ball >= 0]
    zones = {"load zone |theta| < 45 deg": int(np.sum(ang < 45)),
             "zone edge 45-90 deg": int(np.sum((ang >= 45) & (ang < 90))),
             "unloaded side |theta| >= 90 deg": int(np.sum(ang >= 90))}
    edges = [0, 1e-6, 2e-6, 5e-6, 1e-5, 2e-5, 5e-5, 1e-4, 1.0]
    hist = np.histogram(h, bins=edges)[0]
    return {"bin_s": 5e-4, "steps_per_bin": steps.tolist(), "events": int(len(ev_t)),
            "limiting_state": kinds, "limiting_ball_zone": zones,
            "step_hist_edges_s": edges, "step_hist": hist.tolist(),
            "median_step_s": float(np.median(h)) if len(h) else None,
            "order_counts": np.bincount(q, minlength=6).tolist(),
            "mean_step_s": a.duration / max(1, steps.sum()),
            "steps_per_s_within_1ms_after_event": float(steps[after].sum() / (after.sum() * 5e-4))
            if after.any() else None,
            "steps_per_s_elsewhere": float(steps[~after].sum() / ((~after).sum() * 5e-4))
            if (~after).any() else None,
            "fraction_of_steps_within_1ms_after_event": float(steps[after].sum() / steps.sum())}


def rhs_cost(n_calls, log):
    from bearing_cy._model import time_rhs
    out = []
    for lub in (False, True):
        for nb in (8, 16, 32):
            s = scenario_for(lub, nb)
            k = s.kernel()
            y = equilibrium(s, 0.0, k)
            # 10^6 calls for the 8-ball RHS; 10^5 (best of 2) for the rest, to keep the run short
            rec = {"lubricated": lub, "nb": nb, "calls": n_calls}
            for what in ("rhs", "jac", "roots"):
                if nb == 8 and what == "rhs":
                    rec[f"{what}_ns"] = min(time_rhs(k, y, n_calls, what) for _ in range(3))
                else:
                    rec[f"{what}_ns"] = min(time_rhs(k, y, max(1, n_calls // 10), what)
                                            for _ in range(2))
                    rec[f"{what}_calls"] = max(1, n_calls // 10)
            log(f"  {'lub' if lub else 'dry'} nb={nb}: rhs {rec['rhs_ns']:.0f} ns")
            out.append(rec)
        # the reduced model (8 balls)
        s = reduced_of(scenario_for(lub, 8))
        k = s.kernel()
        y = equilibrium(s, 0.0, k)
        rec = {"lubricated": lub, "nb": 8, "model": "reduced", "calls": n_calls}
        for what in ("rhs", "jac", "roots"):
            rec[f"{what}_ns"] = min(time_rhs(k, y, max(1, n_calls // (1 if what == "rhs" else 10)),
                                             what) for _ in range(2))
        log(f"  reduced {'lub' if lub else 'dry'}: rhs {rec['rhs_ns']:.0f} ns")
        out.append(rec)
    return out


def _worker(spec):
    """Run in a fresh process: one simulate() call; print its cost and peak RSS as JSON."""
    from solvers import simulate
    s = scenario_for(spec["lubricated"], spec["nb"])
    t = time.perf_counter()
    r = simulate(s, solver=spec["solver"], duration=spec["duration"], settle=spec["settle"],
                 progress=False, **spec.get("options", {}))
    wall = time.perf_counter() - t
    st = r.stats
    rss_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(json.dumps({**spec, "wall_s": wall,
                      "wall_per_sim_s": wall / (spec["duration"] + spec["settle"]),
                      "steps_per_sim_s": st["steps"] / (spec["duration"] + spec["settle"]),
                      "status": r.status, "peak_rss_mb": rss_kb / 1024.0}))


def in_subprocess(spec):
    out = subprocess.run([sys.executable, os.path.abspath(__file__), "--worker", json.dumps(spec)],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def scaling(a, log):
    balls, spans = [], []
    nbs = (8, 16) if a.smoke else (8, 16, 32)
    # smoke: CVODE only, and the spans dry only (each point is a fresh process, ~1.5 s)
    solvers = ("cvode",) if a.smoke else ("cvode", "rk4")
    for lub in (False, True):
        for nb in nbs:
            for solver in solvers:
                dur = a.duration
                spec = {"lubricated": lub, "nb": nb, "solver": solver, "duration": dur,
                        "settle": 0.0}
                log(f"  {solver} {'lub' if lub else 'dry'} nb={nb}")
                balls.append(in_subprocess(spec))
    durs = (0.02, 0.04) if a.smoke else (1.0, 4.0, 16.0)
    for lub in (False,) if a.smoke else (False, True):
        for d in durs:
            log(f"  cvode {'lub' if lub else 'dry'} {d:g} s")
            spans.append(in_subprocess({"lubricated": lub, "nb": 8, "solver": "cvode",
                                        "duration": d, "settle": 0.0}))
    return {"balls": balls, "duration": spans,
            "note": "nb != 8 keeps the pitch circle and scales the ball diameter by 8/nb; "
                    "each point is a fresh process (simulate() with 20 kHz output, settle 0), "
                    "peak RSS of that process"}


def sweep_throughput(a, log):
    import tempfile
    from studies.sweep import run_sweep
    dur = 0.05 if a.smoke else a.duration
    base = {"duration": dur, "settle": 0.2}
    cases = [{**base, "load_kg": 0.0, "race": "outer", "width_mm": 0.3},
             {**base, "load_kg": 32.0, "race": "outer", "width_mm": 1.5, "lubricated": True},
             {**base, "load_kg": 12.0, "race": "inner", "width_mm": 0.5},
             {**base, "load_kg": 22.0, "race": "inner", "width_mm": 1.0, "lubricated": True}]
    if a.smoke:
        cases = cases[:2]
    log(f"  {len(cases)} cases on 2 workers, {dur:g} s + 0.2 s settle each")
    with tempfile.TemporaryDirectory() as d:
        t = time.perf_counter()
        rep = run_sweep(cases, os.path.join(d, "sweep.parquet"), workers=2, progress=False)
        wall = time.perf_counter() - t
    n_grid = 4 * 4 * 2 * 2      # loads x widths x dry/lubricated x races (studies.shah2019)
    cpm = 60.0 * len(cases) / wall
    return {"cases": len(cases), "workers": 2, "duration_s": dur, "settle_s": 0.2,
            "wall_s": wall, "cases_per_min": cpm, "paper_grid_cases": n_grid,
            "paper_grid_minutes_extrapolated": n_grid / cpm,
            "ok": int(sum(1 for r in rep.rows if r.get("ok"))),
            "note": "measured on these cases (outer/inner, dry/lubricated, 0-32 kg, 0.3-1.5 mm) "
                    "and extrapolated linearly to the paper's grid of "
                    f"{n_grid} cases (studies.shah2019)"}


# ---------------------------------------------------------------------------------------------

def _short(label):
    """A solver's label for the figure: the method and its step, without the explanation."""
    return (label.replace("solve_ivp LSODA", "LSODA").replace(" (Python callback)", " (py)")
            .replace(" (NumPy RHS)", " (NumPy)").split(" (acc")[0].split(" (lar")[0]
            .split(" (uns")[0])


def _label_points(ax, pts, fontsize=7.5):
    """Annotate points ``(x, y, text, colour)`` of a log-log axis so that no two labels and no
    label and point overlap: each label starts to the right of its point and is pushed up or
    down, in steps of its height, until its box is clear (the renderer measures the boxes)."""
    from matplotlib.text import Text
    fig = ax.figure
    renderer = fig.canvas.get_renderer()
    placed = []
    marker = []
    for x, y, _, _ in pts:                 # the points themselves, ~6 px squares
        px, py = ax.transData.transform((x, y))
        marker.append((px - 4, py - 4, px + 4, py + 4))
    order = sorted(range(len(pts)), key=lambda i: (-pts[i][1], pts[i][0]))
    texts = [None] * len(pts)
    for i in order:
        x, y, text, colour = pts[i]
        for k in (0, 1, -1, 2, -2, 3, -3, 4, -4, 5, -5, 6, -6):
            ann = ax.annotate(text, (x, y), xytext=(6, 2 + 11 * k), textcoords="offset points",
                              fontsize=fontsize, color=colour, va="center",
                              arrowprops=dict(arrowstyle="-", lw=0.5, color=colour, alpha=0.6)
                              if k else None)
            ann.update_positions(renderer)
            bb = Text.get_window_extent(ann, renderer)      # the text, not its leader line
            box = (bb.x0 - 1, bb.y0 - 1, bb.x1 + 1, bb.y1 + 1)
            clash = any(box[0] < o[2] and o[0] < box[2] and box[1] < o[3] and o[1] < box[3]
                        for o in placed + marker)
            inside = ax.bbox.x0 <= bb.x0 and bb.x1 <= ax.bbox.x1 + 40 and \
                ax.bbox.y0 <= bb.y0 and bb.y1 <= ax.bbox.y1
            if not clash and inside:
                break
            ann.remove()
        else:
            ann = ax.annotate(text, (x, y), xytext=(6, 2), textcoords="offset points",
                              fontsize=fontsize, color=colour, va="center")
            ann.update_positions(renderer)
            bb = Text.get_window_extent(ann, renderer)
            box = (bb.x0, bb.y0, bb.x1, bb.y1)
        placed.append(box)
        texts[i] = ann
    return texts


def plot(res, path):
    """The benchmark figure: accuracy against cost (dry, lubricated: every solver and CVODE's
    rtol curve, each point labelled without overlaps), the solvers side by side, cost against
    ball count and against span. Drawn from the JSON alone (``--replot``)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig = plt.figure(figsize=(13, 13), layout="constrained")
    gs = fig.add_gridspec(3, 2, height_ratios=[1.15, 0.9, 1.0])
    acc = [fig.add_subplot(gs[0, 0])]
    acc.append(fig.add_subplot(gs[0, 1], sharey=acc[0]))
    bars = fig.add_subplot(gs[1, :])
    balls, span = fig.add_subplot(gs[2, 0]), fig.add_subplot(gs[2, 1])
    _plot_accuracy(acc, res)
    _plot_solvers(bars, res)
    sc = res.get("scaling")
    if sc:
        _plot_scaling(balls, span, sc)
    # the layout first, then frozen: the labels are placed in its final pixels
    fig.set_dpi(110)
    fig.canvas.draw()
    fig.set_layout_engine("none")
    for ax in acc:
        _label_points(ax, ax._bench_labels)
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return fig


def _plot_accuracy(acc, res):
    """Accuracy against cost, dry and lubricated: every solver and CVODE's rtol curve (the
    points' labels kept on the axes, placed once the layout is fixed)."""
    floor = 1e-3
    for ax, c, tab in zip(acc, ("C0", "C1"), res["cases"]):
        name = "lubricated" if tab["lubricated"] else "dry"
        rows = [r for r in tab["rows"] if r["status"] == 0]
        x = [r["wall_per_sim_s"] for r in rows]
        y = [max(r["harmonic_err_max_pct"] or np.nan, floor) for r in rows]
        ax.scatter(x, y, color=c, zorder=3, label=f"solvers, {name}")
        pts = [(xi, yi, _short(r["label"]), c) for r, xi, yi in zip(rows, x, y)]
        cur = res.get("rtol_curve", {}).get(name)
        if cur:
            cp = [p for p in cur["points"] if p["status"] == 0]
            cx = [p["wall_per_sim_s"] for p in cp]
            cy = [max(p["harmonic_err_max_pct"] or np.nan, floor) for p in cp]
            ax.plot(cx, cy, "-", marker=".", color="0.35", alpha=0.8, zorder=2,
                    label="CVODE over rtol")
            pts += [(xi, yi, f"rtol {p['rtol']:g}", "0.35") for p, xi, yi in zip(cp, cx, cy)]
        ax.axhline(1.0, color="k", lw=0.5, ls="--")
        ax.set(xscale="log", yscale="log", xlabel="wall time per simulated second, s",
               title=f"accuracy against cost, {name}")
        ax.grid(alpha=0.25, which="both")
        ax.legend(fontsize=7.5, loc="upper right")
        # room for the labels right of the points; they are placed once the layout is fixed
        lo, hi = ax.get_xlim()
        ax.set_xlim(lo, hi * 6)
        ax._bench_labels = pts
    acc[0].set_ylabel("max error of 1x-3x BPFO against RK4 1e-7 s, %")


def _plot_solvers(bars, res):
    """The solvers side by side: wall time per simulated second, dry and lubricated."""
    labels, dry, lub = [], [], []
    rows_d = {_short(r["label"]): r for r in res["cases"][0]["rows"]}
    rows_l = {_short(r["label"]): r for r in res["cases"][1]["rows"]}
    for lab in dict.fromkeys(list(rows_d) + list(rows_l)):
        labels.append(lab)
        dry.append(rows_d[lab]["wall_per_sim_s"] if lab in rows_d else np.nan)
        lub.append(rows_l[lab]["wall_per_sim_s"] if lab in rows_l else np.nan)
    xx = np.arange(len(labels))
    bars.barh(xx - 0.2, dry, 0.4, label="dry", color="C0")
    bars.barh(xx + 0.2, lub, 0.4, label="lubricated", color="C1")
    for yy, vals in ((xx - 0.2, dry), (xx + 0.2, lub)):
        for yi, v in zip(yy, vals):
            if v == v:
                bars.text(v * 1.08, yi, f"{v:.3g} s", va="center", fontsize=7)
    bars.set_yticks(xx, labels, fontsize=8)
    bars.set(xscale="log", xlabel="wall time per simulated second, s",
             title="solvers side by side (one run; lower is faster)")
    bars.set_xlim(right=max(v for v in dry + lub if v == v) * 4)
    bars.legend(fontsize=8, loc="lower right")


def _plot_scaling(balls, span, sc):
    """Cost against the ball count and against the span (with the peak memory)."""
    for lub_, ls in ((False, "-"), (True, "--")):
        for solver, c in (("cvode", "C0"), ("rk4", "C3")):
            pts = [p for p in sc["balls"] if p["lubricated"] == lub_ and p["solver"] == solver]
            balls.plot([p["nb"] for p in pts], [p["wall_per_sim_s"] for p in pts],
                       ls, marker="o", color=c,
                       label=f"{solver} {'lubricated' if lub_ else 'dry'}")
    nb = np.array([8, 32])
    balls.plot(nb, 0.05 * nb / 8, ":", color="gray", label="linear in balls")
    balls.set(xscale="log", yscale="log", xlabel="balls",
              ylabel="wall per simulated second, s", title="cost against ball count")
    balls.legend(fontsize=7.5)
    for lub_, c in ((False, "C0"), (True, "C1")):
        pts = [p for p in sc["duration"] if p["lubricated"] == lub_]
        span.plot([p["duration"] for p in pts], [p["wall_per_sim_s"] for p in pts],
                  "-o", color=c, label=f"wall per sim s, {'lubricated' if lub_ else 'dry'}")
    ax2 = span.twinx()
    for lub_, c in ((False, "C0"), (True, "C1")):
        pts = [p for p in sc["duration"] if p["lubricated"] == lub_]
        ax2.plot([p["duration"] for p in pts], [p["peak_rss_mb"] for p in pts], ":s",
                 color=c, alpha=0.6, label=f"peak RSS, {'lubricated' if lub_ else 'dry'}")
    ax2.set_ylabel("peak RSS, MB (dotted)")
    span.set(xscale="log", xlabel="simulated span, s", ylabel="wall per simulated s",
             title="CVODE cost against span")
    h1, l1 = span.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    span.legend(h1 + h2, l1 + l2, fontsize=7.5, loc="upper left")


def _parser():
    """The command line of ``bench/run.py``."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--smoke", action="store_true", help="CI mode: 0.02 s spans, two solvers")
    ap.add_argument("--json", default=None, help="output JSON file, or a directory for "
                    "results.json (default bench/results.json; smoke: required)")
    ap.add_argument("--png", default=None, help="output PNG (default docs/figures/bench.png, "
                    "or next to the JSON in smoke mode)")
    ap.add_argument("--duration", type=float, default=1.0, help="span for CVODE and RK4, s")
    ap.add_argument("--settle", type=float, default=0.2, help="settling before the span, s")
    ap.add_argument("--py-span", type=float, default=0.05, help="span, Python-callback solvers")
    ap.add_argument("--np-span", type=float, default=0.01, help="span, NumPy-RHS solve_ivp")
    ap.add_argument("--skip", nargs="*", default=[],
                    choices=["curve", "levers", "profile", "diagnostics", "rhs", "scaling",
                             "sweep", "grid", "equivalence"])
    ap.add_argument("--note", default="", help="free text stored in the JSON (e.g. what changed)")
    ap.add_argument("--replot", action="store_true",
                    help="redraw the PNG from the JSON (--json, default bench/results.json); "
                         "no runs")
    ap.add_argument("--worker", default=None, help=argparse.SUPPRESS)
    return ap


def _git_commit():
    """This checkout's short commit hash ('' without git)."""
    try:
        return subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True).stdout.strip()
    except OSError:
        return ""


def main(argv=None):
    a = _parser().parse_args(argv)
    if a.worker:
        return _worker(json.loads(a.worker))
    if a.replot:
        jpath = a.json or os.path.join(HERE, "results.json")
        with open(jpath) as fh:
            res = json.load(fh)
        ppath = a.png or os.path.join(ROOT, "docs", "figures", "bench.png")
        plot(res, ppath)
        print(f"redrew {ppath} from {jpath}")
        return res
    if a.smoke:
        a.duration, a.settle, a.py_span, a.np_span = 0.02, 0.005, 0.02, 0.02
    jpath = a.json or os.path.join(HERE, "results.json")
    if os.path.isdir(jpath) or not jpath.endswith(".json"):
        os.makedirs(jpath, exist_ok=True)
        jpath = os.path.join(jpath, "results.json")
    ppath = a.png or (os.path.join(os.path.dirname(jpath), "bench.png") if (a.smoke or a.json)
                      else os.path.join(ROOT, "docs", "figures", "bench.png"))
    t_all = time.perf_counter()

    def log(msg):
        print(f"[{time.perf_counter() - t_all:7.1f} s] {msg}", file=sys.stderr, flush=True)

    commit = _git_commit()
    res = {"meta": {"smoke": a.smoke, "duration_s": a.duration, "settle_s": a.settle,
                    "py_span_s": a.py_span, "np_span_s": a.np_span, "reference_dt_s": REF_DT,
                    "output_rate_hz": OUTPUT_RATE, "sensor_fs_hz": SENSOR_FS,
                    "default_rtol": DEFAULT_RTOL, "cpus": os.cpu_count(),
                    "load_avg_start": list(os.getloadavg()), "python": platform.python_version(),
                    "machine": platform.machine(), "commit": commit, "note": a.note,
                    "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())},
           "cases": [], "rtol_curve": {}, "levers": {}, "step_profile": {}}
    rtols = [1e-3, 1e-4] if a.smoke else [3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5]
    for lub in (False, True):
        name = "lubricated" if lub else "dry"
        log(f"default case, {name}")
        tab, ctx = solver_table(lub, a, log)
        res["cases"].append(tab)
        if "curve" not in a.skip:
            res["rtol_curve"][name] = rtol_curve(ctx, a, log, rtols)
            res.setdefault("rtol_curve_reduced", {})[name] = rtol_curve(ctx, a, log, rtols,
                                                                        reduced=True)
        if "levers" not in a.skip and not a.smoke:
            res["levers"][name] = levers(ctx, a, log)
            res.setdefault("levers_reduced", {})[name] = reduced_levers(ctx, a, log)
        if "profile" not in a.skip:
            res["step_profile"][name] = step_profile(ctx, a)
    if "diagnostics" not in a.skip and not a.smoke:
        log("diagnostics (physics variants, dry)")
        res["diagnostics"] = diagnostics(a, log)
    if "rhs" not in a.skip:
        log("RHS cost")
        res["rhs_cost"] = rhs_cost(10 ** 4 if a.smoke else 10 ** 6, log)
    if "scaling" not in a.skip:
        log("scaling")
        res["scaling"] = scaling(a, log)
    if "sweep" not in a.skip:
        log("sweep throughput")
        res["sweep"] = sweep_throughput(a, log)
    if "grid" not in a.skip:
        log("the paper's grid, each model")
        res["paper_grid"] = paper_grid(a, log)
    if "equivalence" not in a.skip:
        log("equivalence: the reduced model against the full one on the paper's grid")
        from equivalence import run as run_equivalence
        res["equivalence"] = run_equivalence(*((0.3, 0.05) if a.smoke else (4.2, 0.2)),
                                             workers=2, smoke=a.smoke, log=log)
    res["meta"]["load_avg_end"] = list(os.getloadavg())
    res["meta"]["total_wall_s"] = time.perf_counter() - t_all
    os.makedirs(os.path.dirname(os.path.abspath(jpath)), exist_ok=True)
    with open(jpath, "w") as fh:
        json.dump(res, fh, indent=1, default=float)
    plot(res, ppath)
    log(f"wrote {jpath} and {ppath}")
    print_table(res)
    return res


def print_table(res):
    for tab in res["cases"]:
        print(f"\n=== default case, {'lubricated' if tab['lubricated'] else 'dry'} "
              f"(per simulated second; x = ratio of wall times in this run) ===")
        print(f"{'solver':<36}{'span':>6}{'wall s':>9}{'steps':>10}{'RHS':>10}{'Jac':>8}"
              f"{'ev':>6}{'1-3x %':>8}{'RMS %':>7}{'xRK4':>8}{'xNumPy':>8}")
        for r in tab["rows"]:
            fmt = (lambda v, w, p: f"{v:>{w}.{p}f}" if v is not None else f"{'-':>{w}}")
            print(f"{r['label'][:35]:<36}{r['span_s']:>6.3g}{r['wall_per_sim_s']:>9.3f}"
                  f"{r['steps_per_sim_s']:>10.0f}{r['rhs_per_sim_s']:>10.0f}"
                  f"{r['jac_per_sim_s']:>8.0f}{r['events']:>6d}"
                  f"{fmt(r['harmonic_err_max_pct'], 8, 2)}{fmt(r['rms_err_pct'], 7, 2)}"
                  f"{r['x_vs_rk4']:>8.2f}{fmt(r['x_vs_numpy'], 8, 0)}")


if __name__ == "__main__":
    main()
