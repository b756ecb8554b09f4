"""Where the reduced model's CVODE steps go (issue 25, deliverable 1), measured.

    python bench/steps.py                 # bench/steps.json (dry and lubricated, 1 s each)
    python bench/steps.py --span 0.2      # a quick look

The paper's default case (outer race, 0.5 mm, 22 kg, 1500 rpm, the current defaults:
centrifugal force on, slip 0.01) on the reduced model (``balls="quasistatic"``) under CVODE at
its defaults, from its static equilibrium after ``--settle`` s. CVODE runs one internal step at
a time (``CvodeIntegrator._step_profile(full=True)``), which gives per step: its size and
order, the state whose weighted local error estimate |ele_i| ewt_i is the largest (the one
that limits the step: CVodeGetEstLocalErrors, CVodeGetErrWeights), the running error-test and
Newton failures, and which contacts carry load at its end. From these:

- steps and error-test failures within windows after each defect event (entry, strike, exit:
  the kinematic roots, each a restart) and after each contact onset or loss (a contact's
  load leaving or reaching zero between two steps), against the rest;
- the limiting state, the step sizes and the orders;
- the cost per step split into the model (RHS, Jacobian and root calls, at their cost in a
  nogil C loop, :func:`bearing_cy._model.time_rhs`) and SUNDIALS (the rest of the CPU time of
  an ordinary ``advance`` run with 20 kHz outputs, best of 3, in the same process).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)

import numpy as np  # noqa: E402

from bearing_cy.scenario import Scenario  # noqa: E402
from bearing_cy.static import equilibrium  # noqa: E402
from solvers.options import solver_options  # noqa: E402

OUTPUT_RATE = 20000.0
WINDOWS_S = (1e-4, 5e-4, 1e-3)
STATES = ("X_s", "X_h", "V_s", "V_h")


def reduced(lubricated):
    s = Scenario(lubricated=lubricated)
    return dataclasses.replace(s, options=dataclasses.replace(s.options, balls="quasistatic"))


def integrator(k, t0, y0, **extra):
    """A CvodeIntegrator with the project's defaults for ``k`` and ``extra`` on top (levers
    that are not in solvers.options' table go straight to the integrator)."""
    from solvers._cvode import CvodeIntegrator
    opts = solver_options("cvode", k)
    opts.update(extra)
    return CvodeIntegrator(k, t0, y0, **opts)


def settled(s, k, settle):
    y0 = equilibrium(s, 0.0, k)
    y0 = k.reduce_state(y0) if len(y0) != k.n else y0
    if settle <= 0:
        return 0.0, y0
    integ = integrator(k, 0.0, y0)
    return settle, integ.advance(np.array([settle]))[0]


def timed_advance(k, t0, y0, span, rate=OUTPUT_RATE, **extra):
    """An ordinary advance over ``span`` with outputs at ``rate``: wall time and counters."""
    grid = t0 + np.arange(1, int(round(span * rate)) + 1) / rate
    best = None
    for _ in range(3):          # the process's CPU time, best of 3: the machine is shared
        t = time.process_time()
        integ = integrator(k, t0, y0, **extra)
        Y = np.concatenate([integ.advance(grid[a:a + 4096]) for a in range(0, len(grid), 4096)])
        c = time.process_time() - t
        best = c if best is None else min(best, c)
    wall = best
    return wall, integ.stats(), grid, Y


def near(t, marks, window):
    """Steps ending within ``window`` s after any of ``marks`` (sorted)."""
    if not len(marks):
        return np.zeros(len(t), dtype=bool)
    i = np.searchsorted(marks, t, side="right") - 1
    ok = i >= 0
    out = np.zeros(len(t), dtype=bool)
    out[ok] = (t[ok] - marks[i[ok]]) <= window
    return out


def profile(lubricated, span, settle, log=print):
    s = reduced(lubricated)
    k = s.kernel()
    t0, y0 = settled(s, k, settle)
    integ = integrator(k, t0, y0)
    P = integ._step_profile(t0 + span, full=True)
    st = integ.stats()
    ev = integ.events
    ev_t = np.asarray(ev["t"])
    ev_kind = np.asarray(ev["kind"])
    t, h = P["t"], P["h"]
    n = len(t)
    etf = np.diff(np.concatenate([[0], P["etf"]]))      # error-test failures before each step
    ncf = np.diff(np.concatenate([[0], P["ncf"]]))
    cm = P["contacts"]
    change = np.concatenate([[0], cm[1:] ^ cm[:-1]])
    gained = np.concatenate([[0], cm[1:] & ~cm[:-1]])
    onset_t = t[gained != 0]
    loss_t = t[(change != 0) & (gained == 0)]
    out = {"lubricated": lubricated, "span_s": span, "steps": int(n),
           "steps_per_s": n / span, "err_test_fails": int(etf.sum()),
           "newton_fails": int(ncf.sum()), "events": int(len(ev_t)),
           "events_per_s": len(ev_t) / span,
           "contact_onsets_per_s": len(onset_t) / span, "contact_losses_per_s": len(loss_t) / span,
           "median_step_s": float(np.median(h)), "mean_step_s": span / max(n, 1),
           "order_counts": np.bincount(P["q"], minlength=13).tolist(),
           "limiting_state": {STATES[i]: int(np.sum(P["idx"] == i)) for i in range(4)},
           "step_hist_edges_s": [0, 1e-6, 2e-6, 5e-6, 1e-5, 2e-5, 5e-5, 1e-4, 1.0],
           "windows": {}}
    out["step_hist"] = np.histogram(h, bins=out["step_hist_edges_s"])[0].tolist()
    marks = {"any event": ev_t, "entry": ev_t[ev_kind > 0], "strike": ev_t[ev_kind == 0],
             "exit": ev_t[ev_kind < 0], "contact onset": onset_t, "contact loss": loss_t}
    out["windows"] = _windows(t, P, etf, marks, t0, span)
    out["steps_to_half_median_after_restart"] = _restart_ramp(t, h, ev_t)
    out["cost"] = _cost(s, k, t0, y0, span)
    log(f"  {'lubricated' if lubricated else 'dry'}: {n} steps, {len(ev_t)} events, "
        f"{out['cost']['us_per_step']:.2f} us/step (model {out['cost']['model_us_per_step']:.2f})")
    return out


def _windows(t, P, etf, marks, t0, span):
    """The steps near each kind of mark, per window of WINDOWS_S (a step of :func:`profile`)."""
    n = len(t)
    windows = {}
    for w in WINDOWS_S:
        d = {}
        for name, m in marks.items():
            sel = near(t, np.sort(m), w)
            # the time covered by the windows (overlaps merged), against the rest
            cover = _covered(np.sort(m), w, t0, t0 + span)
            d[name] = {"steps": int(sel.sum()), "share_pct": 100.0 * sel.sum() / max(n, 1),
                       "err_test_fails": int(etf[sel].sum()),
                       "time_share_pct": 100.0 * cover / span,
                       "steps_per_s_inside": float(sel.sum() / cover) if cover > 0 else None,
                       "steps_per_s_outside": float((~sel).sum() / (span - cover))
                       if span > cover else None,
                       "limiting_state": {STATES[i]: int(np.sum(P["idx"][sel] == i))
                                          for i in range(4)}}
        windows[f"{w:g}"] = d
    return windows


def _restart_ramp(t, h, ev_t):
    """Steps after each restart until the step is back to half the median: the restart's price
    (a step of :func:`profile`)."""
    n = len(t)
    idx_after = np.searchsorted(t, ev_t, side="right")
    ramp = []
    med = np.median(h)
    for j, i0 in enumerate(idx_after):
        i = i0
        while i < n and h[i] < 0.5 * med and (j + 1 >= len(ev_t) or t[i] < ev_t[j + 1]):
            i += 1
        ramp.append(i - i0)
    return {"mean": float(np.mean(ramp)) if ramp else None,
            "median": float(np.median(ramp)) if ramp else None,
            "sum_share_pct": 100.0 * float(np.sum(ramp)) / max(n, 1)}


def _cost(s, k, t0, y0, span):
    """The cost split: an ordinary run with 20 kHz outputs, and the kernel's calls at their
    cost; then the outputs' share, the same run at 1 kHz (a step of :func:`profile`)."""
    from bearing_cy._model import time_rhs
    wall, st2, _, _ = timed_advance(k, t0, y0, span)
    y = equilibrium(s, 0.0, k)
    y = k.reduce_state(y) if len(y) != k.n else y
    ns = {w: _cpu_ns(time_rhs, k, y, w) for w in ("rhs", "jac", "roots")}
    model_s = 1e-9 * (ns["rhs"] * (st2["rhs_evals"] + st2.get("lin_rhs_evals", 0))
                      + ns["jac"] * st2["jac_evals"] + ns["roots"] * st2["root_evals"])
    cost = {"wall_s": wall, "wall_per_sim_s": wall / span, "steps": int(st2["steps"]),
            "us_per_step": 1e6 * wall / max(st2["steps"], 1),
            "rhs_evals": int(st2["rhs_evals"]), "jac_evals": int(st2["jac_evals"]),
            "root_evals": int(st2["root_evals"]), "kernel_ns": ns,
            "model_us_per_step": 1e6 * model_s / max(st2["steps"], 1),
            "sundials_us_per_step": 1e6 * (wall - model_s) / max(st2["steps"], 1),
            "outputs": int(round(span * OUTPUT_RATE))}
    # the outputs' share: the same run with outputs at 1 kHz (the instrument's rate)
    wall1, st1, _, _ = timed_advance(k, t0, y0, span, rate=1000.0)
    cost["wall_1khz_outputs_s"] = wall1
    cost["steps_1khz_outputs"] = int(st1["steps"])
    return cost


def _cpu_ns(time_rhs, k, y, what, n=200000):
    """One kernel call's CPU time, ns (best of 3 nogil loops of ``n`` calls)."""
    best = None
    for _ in range(3):
        c = time.process_time()
        time_rhs(k, y, n, what)
        c = 1e9 * (time.process_time() - c) / n
        best = c if best is None else min(best, c)
    return best


def _covered(marks, w, lo, hi):
    tot, end = 0.0, -np.inf
    for m in marks:
        a, b = max(m, end, lo), min(m + w, hi)
        if b > a:
            tot += b - a
        end = max(end, m + w)
    return tot


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--span", type=float, default=1.0)
    ap.add_argument("--settle", type=float, default=0.2)
    ap.add_argument("--json", default=os.path.join(HERE, "steps.json"))
    a = ap.parse_args(argv)
    doc = {"span_s": a.span, "settle_s": a.settle, "cases": [profile(lub, a.span, a.settle)
                                                            for lub in (False, True)]}
    with open(a.json, "w") as fh:
        json.dump(doc, fh, indent=1)
    print(f"wrote {a.json}")


if __name__ == "__main__":
    main()
