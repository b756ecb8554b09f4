"""CVODE's Newton linear solver, dense LU against the arrowhead solver, side by side in one run.

    python bench/linsolve.py [--duration 1.0] [--repeat 3]

For the paper's default case (outer race 0.5 mm, 22 kg, 1500 rpm), dry and lubricated, it runs
CVODE (the solver API's defaults: BDF, rtol 1e-4, per-state atol) from the static equilibrium with
``linear_solver="dense"`` and ``"arrowhead"``, alternating them ``--repeat`` times, and prints the
best wall time per simulated second, steps, RHS evaluations, Jacobians and linear-solver setups,
and the ratio dense wall / arrowhead wall. It also checks that both give the same events, and
reports how far apart the housing velocities are, next to how far the dense solver moves when
y0 is changed by one ulp (CVODE's step selection amplifies rounding: the two solvers cannot agree
more closely than that). No thresholds: machines are noisy.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from bearing_cy.scenario import Scenario  # noqa: E402
from bearing_cy.static import equilibrium  # noqa: E402
from solvers import simulate  # noqa: E402

SOLVERS = ("dense", "arrowhead")


def run(scenario, linear_solver, duration, y0=None):
    t0 = time.perf_counter()
    r = simulate(scenario, solver="cvode", duration=duration, settle=0.0, output_rate=20000.0,
                 progress=False, y0=y0, linear_solver=linear_solver)
    return time.perf_counter() - t0, r


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=1.0, help="simulated span, s")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each solver (best is kept)")
    a = ap.parse_args(argv)
    for lub in (False, True):
        s = Scenario(lubricated=lub)
        best = {ls: np.inf for ls in SOLVERS}
        res = {}
        for _ in range(max(1, a.repeat)):
            for ls in SOLVERS:
                wall, r = run(s, ls, a.duration)
                best[ls] = min(best[ls], wall)
                res[ls] = r
        y1 = equilibrium(s).copy()
        y1[0] = np.nextafter(y1[0], np.inf)
        _, r_ulp = run(s, "dense", a.duration, y0=y1)

        print(f"\n=== default case, {'lubricated' if lub else 'dry'}, {a.duration:g} s "
              f"(best of {a.repeat}; per simulated second) ===")
        print(f"{'linear solver':<15}{'wall s':>9}{'steps':>10}{'RHS':>10}{'Jac':>8}"
              f"{'LS setups':>11}{'events':>8}")
        for ls in SOLVERS:
            st = res[ls].stats
            d = a.duration
            print(f"{ls:<15}{best[ls] / d:>9.3f}{st['steps'] / d:>10.0f}{st['rhs_evals'] / d:>10.0f}"
                  f"{st['jac_evals'] / d:>8.0f}{st['lin_setups'] / d:>11.0f}{st['events']:>8d}")
        print(f"speed-up (dense wall / arrowhead wall): {best['dense'] / best['arrowhead']:.2f}x")
        ed, ea = res["dense"].events.t, res["arrowhead"].events.t
        same = len(ed) == len(ea) and (len(ed) == 0 or np.max(np.abs(ed - ea)) <= 1e-12)
        vd = res["dense"].v_h
        ptp = np.ptp(vd)
        diff = np.max(np.abs(res["arrowhead"].v_h - vd)) / ptp
        ulp = np.max(np.abs(r_ulp.v_h - vd)) / ptp
        print(f"events identical (1e-12 s): {same};  max |v_h arrowhead - v_h dense| = "
              f"{diff:.2e} of peak-to-peak (dense with y0 moved 1 ulp: {ulp:.2e})")


if __name__ == "__main__":
    main()
