"""Issue 25: the paper's grid (72 cases, 4.2 s + 0.2 s settling each) on the reduced model, timed
through the reproduction's own runner on 2 worker processes (bench/grid_time.json).

    python bench/grid_time.py [--repeat 2]

The wall time is the machine's at the time (it is shared: the load average is recorded before
and after); the CPU time summed over the cases' own runs (simulate + reading) is beside it.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))


def run(repeat=1, workers=2):
    from studies.shah2019.study import run_cases, study_cases
    grid = study_cases(balls="quasistatic")[0]
    out = {"cases": len(grid), "duration_s": 4.2, "settle_s": 0.2, "workers": workers,
           "runs": []}
    for _ in range(repeat):
        la = list(os.getloadavg())
        t = time.perf_counter()
        rows = run_cases(grid, duration=4.2, settle=0.2, workers=workers, progress=False)
        wall = time.perf_counter() - t
        ok = [r for r in rows if r.get("status", -1) >= 0 and "lines" in r]
        out["runs"].append({"wall_s": wall, "ok": len(ok), "load_avg_before": la,
                            "load_avg_after": list(os.getloadavg()),
                            "case_wall_s_sum": float(sum(r.get("wall_s") or 0 for r in ok)),
                            "steps_sum": int(sum(r.get("steps") or 0 for r in ok))})
        print(out["runs"][-1])
    return out


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=1)
    a = ap.parse_args()
    doc = run(a.repeat)
    with open(os.path.join(HERE, "grid_time.json"), "w") as fh:
        json.dump(doc, fh, indent=1)
