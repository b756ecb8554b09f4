"""Issue 25: the reduced model's CVODE levers, one at a time, against the full model's RK4, side by
side in one process (ratios within the run; no thresholds).

    python bench/levers.py                  # bench/levers.json
    python bench/levers.py --span 0.3 --repeat 1 --json /tmp/l.json   # a quick look

The paper's default case (outer race, 0.5 mm, 22 kg, 1500 rpm) with the current defaults
(centrifugal force on, slip 0.01), dry and lubricated (the film element). Every run starts from
the same state (the full model's RK4 at 1e-6 s over ``--settle`` s from the static equilibrium;
the reduced model takes its shaft and housing part) and integrates ``--span`` s with outputs at
20 kHz; only that span is timed, ``--repeat`` times interleaved; the ratios are of the
process's CPU time (best of the repeats; the wall time, noisier on a shared machine, is kept
beside it). Errors: the 1x-3x BPFO amplitudes (the model's lines, with the cage's mean
slip) of the 1 kHz instrument's velocity spectrum, against the full model's RK4 at 1e-6 s (the
paper's solver, the 1x row) from the same state.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)
sys.path.insert(0, HERE)

import numpy as np  # noqa: E402

from bearing_cy.scenario import Scenario  # noqa: E402
from run import errors, reduced_of, settled_state  # noqa: E402
from solvers.options import default_atol, solver_options  # noqa: E402

OUTPUT_RATE = 20000.0
Q_ATOL = default_atol(8, 0, "quasistatic")


def plan():
    """(label, model, solver, extra options) in table order; the first row is the baseline."""
    a = Q_ATOL
    return [
        ("full, RK4 1e-6 s", "full", "rk4", {}),
        ("full, CVODE (defaults)", "full", "cvode", {}),
        ("reduced, CVODE (defaults: output='steps')", "reduced", "cvode", {}),
        ("reduced, one CVode call per output (output='normal', the former default)", "reduced",
         "cvode", {"output": "normal"}),
        ("full, CVODE, output='steps'", "full", "cvode", {"output": "steps"}),
        ("reduced, Adams max order 5", "reduced", "cvode", {"max_order": 5}),
        ("reduced, BDF", "reduced", "cvode", {"method": "bdf"}),
        ("reduced, shaft velocity atol x10", "reduced", "cvode",
         {"atol": a * np.array([1, 1, 10, 1])}),
        ("reduced, both velocities' atol x10", "reduced", "cvode",
         {"atol": a * np.array([1, 1, 10, 10])}),

    ]


def one(s_full, k_full, s_red, k_red, model, solver, extra, t0, y0, span):
    from solvers._cvode import CvodeIntegrator
    from solvers.integrators import make_integrator
    k = k_full if model == "full" else k_red
    y = y0 if model == "full" else k_red.reduce_state(y0)
    grid = t0 + np.arange(1, int(round(span * OUTPUT_RATE)) + 1) / OUTPUT_RATE
    t = time.perf_counter()
    c = time.process_time()
    if solver == "cvode":
        opts = solver_options("cvode", k)
        opts.update(extra)
        integ = CvodeIntegrator(k, t0, y, **opts)
    else:
        integ = make_integrator(solver, k, t0, y, **extra)
    Y = np.concatenate([integ.advance(grid[a:a + 4096]) for a in range(0, len(grid), 4096)])
    wall = time.perf_counter() - t
    cpu = time.process_time() - c
    st = integ.stats()
    return wall, cpu, st, Y, int(integ.status)


def run(span=1.0, settle=0.2, repeat=3, log=print):
    out = {"span_s": span, "settle_s": settle, "repeat": repeat, "cases": {},
           "commit": _commit(), "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
           "cpus": os.cpu_count(), "load_avg_start": list(os.getloadavg()),
           "machine": platform.machine()}
    for lub in (False, True):
        s = Scenario(lubricated=lub)
        k = s.kernel()
        sr = reduced_of(s)
        kr = sr.kernel()
        f0 = s.frequencies()["bpfo"]
        t0, y0 = settled_state(s, k, settle)
        rows = [{"label": lb, "model": m, "solver": sv,
                 "options": {q: (v if np.isscalar(v) else [float(x) for x in v])
                             for q, v in ex.items()}, "walls_s": []}
                for lb, m, sv, ex in plan()]
        Ys = [None] * len(rows)
        for rep in range(repeat):
            for i, (lb, m, sv, ex) in enumerate(plan()):
                wall, cpu, st, Y, status = one(s, k, sr, kr, m, sv, ex, t0, y0, span)
                r = rows[i]
                r["walls_s"].append(wall)
                r.setdefault("cpus_s", []).append(cpu)
                r.update({"steps": int(st["steps"]), "rhs_evals": int(st["rhs_evals"]),
                          "jac_evals": int(st.get("jac_evals", 0)),
                          "root_evals": int(st.get("root_evals", 0)),
                          "err_test_fails": int(st.get("err_test_fails", 0)),
                          "events": int(st["events"]), "status": status})
                Ys[i] = Y
                log(f"  {'lub' if lub else 'dry'} rep {rep}: {lb}: {wall:.3f} s, "
                    f"{st['steps']} steps")
        # ratios of the CPU time of this process (best of the repeats): on a shared machine
        # it is far less noisy than the wall time, which is kept beside it
        base = min(rows[0]["cpus_s"])
        basew = min(rows[0]["walls_s"])
        for i, r in enumerate(rows):
            r["wall_s"] = min(r["walls_s"])
            r["cpu_s"] = min(r["cpus_s"])
            r["cpu_per_sim_s"] = r["cpu_s"] / span
            r["wall_per_sim_s"] = r["wall_s"] / span
            r["x_rk4"] = base / r["cpu_s"]
            r["x_rk4_wall"] = basew / r["wall_s"]
            r["us_per_step"] = 1e6 * r["cpu_s"] / max(r["steps"], 1)
            e = errors(Ys[i], Ys[0], k.nb, f0)
            r["err_1_3x_pct"] = e["harmonic_err_pct"]
            r["err_max_pct"] = e["harmonic_err_max_pct"]
            r["lines_mm_s"] = e["harmonics_mm_s"]
        out["cases"]["lubricated" if lub else "dry"] = {"bpfo_hz": f0, "rows": rows}
    out["load_avg_end"] = list(os.getloadavg())
    return out


def _commit():
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                              capture_output=True, text=True).stdout.strip()
    except OSError:
        return "unknown"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--span", type=float, default=1.0)
    ap.add_argument("--settle", type=float, default=0.2)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", default=os.path.join(HERE, "levers.json"))
    a = ap.parse_args(argv)
    doc = run(a.span, a.settle, a.repeat)
    with open(a.json, "w") as fh:
        json.dump(doc, fh, indent=1)
    for case, d in doc["cases"].items():
        for r in d["rows"]:
            print(f"{case:10s} {r['label'][:60]:60s} {r['cpu_s']:.3f} s  x{r['x_rk4']:.2f}  "
                  f"{r['steps']:8d} steps  err {r['err_max_pct']:.3f} %")
    print(f"wrote {a.json}")


if __name__ == "__main__":
    main()
