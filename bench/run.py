"""Speed, measured side by side in one run (no thresholds: machines are noisy).

    python bench/run.py [--duration 1.0] [--short 0.05] [--repeat 1]

For the paper's default case (outer race 0.5 mm, 22 kg, 1500 rpm), dry and lubricated, it runs
every solver from the same static equilibrium and prints wall time per simulated second, steps,
RHS evaluations, Jacobians and events, and each solver's speed as a ratio to RK4 (the paper's
method: dt = 1e-6 s dry, 2.5e-7 s lubricated, the step its spectrum needs there). The Python-callback
cross-checks (scikit-sundae, SciPy) run a shorter span and are scaled per simulated second.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from bearing_cy.scenario import Scenario  # noqa: E402
from solvers import simulate  # noqa: E402


def run(scenario, solver, duration, **opt):
    t0 = time.perf_counter()
    r = simulate(scenario, solver=solver, duration=duration, settle=0.0, output_rate=20000.0,
                 progress=False, **opt)
    wall = time.perf_counter() - t0
    st = r.stats
    return {"solver": solver, "span": duration, "wall_per_s": wall / duration,
            "steps_per_s": st["steps"] / duration, "rhs_per_s": st["rhs_evals"] / duration,
            "jac_per_s": st["jac_evals"] / duration, "events": st["events"],
            "opts": ",".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                             for k, v in opt.items())}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=1.0, help="span for cvode and rk4, s")
    ap.add_argument("--short", type=float, default=0.05, help="span for sksundae/scipy, s")
    ap.add_argument("--no-python-backends", action="store_true")
    a = ap.parse_args(argv)
    for lub in (False, True):
        s = Scenario(lubricated=lub)
        # RK4 at the step that gives the converged spectrum: 1e-6 s dry; lubricated 2.5e-7 s
        # (5e-7 s is stable but ~10 % off at 1x-3x BPFO; 1e-6 s chatters)
        rows = [run(s, "rk4", a.duration, dt=2.5e-7 if lub else 1e-6)]
        if lub:
            rows.append(run(s, "rk4", a.duration, dt=5e-7))
        rows += [run(s, "cvode", a.duration),
                 run(s, "cvode", a.duration, rtol=1e-3),
                 run(s, "cvode", a.duration, method="adams")]
        if not a.no_python_backends:
            rows.append(run(s, "sksundae", a.short))
            rows.append(run(s, "scipy", a.short, ))
        ref = rows[0]["wall_per_s"]
        print(f"\n=== default case, {'lubricated' if lub else 'dry'} "
              f"(per simulated second; ratio = RK4 wall / solver wall) ===")
        print(f"{'solver':<10}{'options':<16}{'span s':>7}{'wall s':>9}{'steps':>11}{'RHS':>11}"
              f"{'Jac':>9}{'events':>8}{'x RK4':>8}")
        for r in rows:
            print(f"{r['solver']:<10}{r['opts']:<16}{r['span']:>7.3g}{r['wall_per_s']:>9.3f}"
                  f"{r['steps_per_s']:>11.0f}{r['rhs_per_s']:>11.0f}{r['jac_per_s']:>9.0f}"
                  f"{r['events']:>8d}{ref / r['wall_per_s']:>8.2f}")


if __name__ == "__main__":
    main()
