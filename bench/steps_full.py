"""Issue 25: which state limits the FULL model's CVODE step at its converged defaults (0.5 s
after 0.2 s of settling, the default case, dry and lubricated; bench/steps_full.json).

    python bench/steps_full.py
"""
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.dirname(HERE))

import numpy as np  # noqa: E402

from bearing_cy import Scenario  # noqa: E402
from run import settled_state  # noqa: E402
from solvers._cvode import CvodeIntegrator  # noqa: E402
from solvers.options import solver_options  # noqa: E402

SPAN = 0.5


def profile(lub):
    s = Scenario(lubricated=lub)
    k = s.kernel()
    t0, y0 = settled_state(s, k, 0.2)
    integ = CvodeIntegrator(k, t0, y0, **solver_options("cvode", k))
    P = integ._step_profile(t0 + SPAN, full=True)
    nb, idx = k.nb, P["idx"]
    kind = np.select([idx < 2, idx < 2 + nb, idx < 4 + nb, idx < 4 + 2 * nb],
                     ["shaft/housing position", "ball position", "shaft/housing velocity",
                      "ball velocity"], "film force")
    u, c = np.unique(kind, return_counts=True)
    ball = np.where((idx >= 2) & (idx < 2 + nb), idx - 2,
                    np.where((idx >= 4 + nb) & (idx < 4 + 2 * nb), idx - 4 - nb, -1))
    th = k.spec.theta0 + k.spec.omega_c * P["t"] + 2 * np.pi * ball / nb
    ang = np.abs(np.degrees(np.angle(np.exp(1j * th))))[ball >= 0]
    ev = np.asarray(integ.events["t"])
    j = np.searchsorted(ev, P["t"], side="right") - 1
    near = np.zeros(len(P["t"]), bool)
    near[j >= 0] = (P["t"][j >= 0] - ev[j[j >= 0]]) <= 1e-3
    return {"steps_per_s": len(idx) / SPAN, "limiting": {str(a): int(b) for a, b in zip(u, c)},
            "ball_zone": {"|theta|<45": int(np.sum(ang < 45)),
                          "45-90": int(np.sum((ang >= 45) & (ang < 90))),
                          ">=90": int(np.sum(ang >= 90))},
            "share_within_1ms_after_event_pct": float(100 * near.mean()),
            "etf_per_s": int(P["etf"][-1]) / SPAN,
            "median_step_us": 1e6 * float(np.median(P["h"]))}


if __name__ == "__main__":
    out = {("lubricated" if lub else "dry"): profile(lub) for lub in (False, True)}
    print(out)
    with open(os.path.join(HERE, "steps_full.json"), "w") as fh:
        json.dump(out, fh, indent=1)
