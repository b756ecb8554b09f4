"""The paper's parametric study (Shah & Patel 2019, Figs. 14-20) with bearing_cy, and the trends
its conclusions state, checked one by one. Writes docs/figures/sweep_{outer,inner}.png and prints
a table.

    python bench/paper_trends.py [--duration 1.0]
"""
from __future__ import annotations

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from bearing_cy import Defect, G, Scenario  # noqa: E402
from solvers.sweep import grid, sweep  # noqa: E402
from viz.figures import sweep_png  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=1.0)
    ap.add_argument("--out", default="docs/figures")
    a = ap.parse_args(argv)
    loads = [0, 12, 22, 32]
    widths = [0.3e-3, 0.5e-3, 1.0e-3, 1.5e-3]
    res = {}
    for race in ("outer", "inner"):
        cases = grid(Scenario(defects=(Defect(race, 0.5e-3),)), load=[m * G for m in loads],
                     width=widths, lubricated=[False, True])
        rows = sweep(cases, duration=a.duration, settle=0.2)
        name = "BPFO" if race == "outer" else "BPFI"
        table = [{"load_kg": r["scenario"].load / G, "width_mm": r["scenario"].defects[0].width
                  * 1e3, "lubricated": r["scenario"].lubricated, **{k: v for k, v in r.items()
                                                                   if k != "scenario"}}
                 for r in rows]
        sweep_png(table, os.path.join(a.out, f"sweep_{race}.png"))
        A = np.array([r[f"1x{name}_mm_s"] for r in table]).reshape(len(loads), len(widths), 2)
        R = np.array([r["velocity_rms_mm_s"] for r in table]).reshape(len(loads), len(widths), 2)
        res[race] = (A, R)
        print(f"\n{race} race: 1x{name} amplitude, mm/s (rows: load kg; columns: width mm), "
              f"dry | lubricated")
        print("load  " + "  ".join(f"{w * 1e3:>6.1f}" for w in widths) + "  |  "
              + "  ".join(f"{w * 1e3:>6.1f}" for w in widths))
        for i, m in enumerate(loads):
            print(f"{m:>4}  " + "  ".join(f"{x:6.3f}" for x in A[i, :, 0]) + "  |  "
                  + "  ".join(f"{x:6.3f}" for x in A[i, :, 1]))

    def frac(x):
        return f"{100 * np.mean(x):.0f} %"
    Ao, Ro = res["outer"]
    Ai, Ri = res["inner"]
    print("\nThe paper's conclusions, case by case (share of the comparisons that agree):")
    print(f"  amplitude grows with defect size (each load, contact; next width): "
          f"outer {frac(np.diff(Ao, axis=1) > 0)}, inner {frac(np.diff(Ai, axis=1) > 0)}")
    print(f"  1xBPFO falls as the load grows (12 -> 22 -> 32 kg): "
          f"{frac(np.diff(Ao[1:], axis=0) < 0)}")
    print(f"  outer-race line above the inner-race one (same size, load, contact): "
          f"{frac(Ao > Ai)}")
    print(f"  lubricated below dry at the fault line: outer {frac(Ao[..., 1] < Ao[..., 0])}, "
          f"inner {frac(Ai[..., 1] < Ai[..., 0])}")
    print(f"  lubricated below dry in velocity RMS: outer {frac(Ro[..., 1] < Ro[..., 0])}, "
          f"inner {frac(Ri[..., 1] < Ri[..., 0])}")


if __name__ == "__main__":
    main()
