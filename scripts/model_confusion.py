"""Diagnose our model's own records and print the confusion matrix (docs/diagnostics.md).

SKF 6205 at 1797 rpm (and the paper's bearing at 1500 rpm), 1 s after 0.2 s settling, the
housing acceleration at 12 kHz, with white sensor noise of 0, 0.25 and 0.5 x its RMS.

    PYTHONPATH=. python3 scripts/model_confusion.py
"""
import math
import sys

import numpy as np

from bearing_cy.defects import Defect
from bearing_cy.scenario import Scenario
from bearing_cy.signals.diagnosis import diagnose
from solvers import simulate

FAULTS = ("outer", "inner", "ball", "cage", "none")
KG = 9.80665


def cases():
    b = dict(bearing="skf6205", speed=1797 * 2 * math.pi / 60)
    for kg, lub in ((22, False), (12, True), (32, False), (0, False)):
        yield f"6205 healthy {kg} kg{' lub' if lub else ''}", "none", Scenario(
            **b, load=kg * KG, lubricated=lub, defects=())
    for race in ("outer", "inner"):
        for w in (0.1e-3, 0.18e-3):
            for kg, lub in ((22, False), (12, True)):
                yield (f"6205 {race} {w * 1e3:g} mm {kg} kg{' lub' if lub else ''}", race,
                       Scenario(**b, load=kg * KG, lubricated=lub, defects=(Defect(race, w),)))
    yield "shah2019 healthy 22 kg", "none", Scenario(load=22 * KG, defects=())
    yield "shah2019 outer 1.5 mm 22 kg", "outer", Scenario(load=22 * KG,
                                                           defects=(Defect("outer", 1.5e-3),))
    yield "shah2019 inner 0.5 mm 22 kg", "inner", Scenario(load=22 * KG,
                                                           defects=(Defect("inner", 0.5e-3),))


def main():
    M = {t: {f: 0 for f in FAULTS} for t in ("outer", "inner", "none")}
    for name, truth, s in cases():
        r = simulate(s, duration=1.0, settle=0.2)
        _, x = r.sensor("acceleration", 12000.0)
        fq = s.frequencies()
        for noise in (0.0, 0.25, 0.5):
            y = x + np.random.default_rng(7).normal(0.0, noise * x.std(), x.size)
            d = diagnose(y, 12000.0, fq)
            M[truth][d.fault] += 1
            bad = [ln["label"] for ln in d.lines if ln["family"] in ("BPFO", "BPFI", "BSF", "FTF")
                   and truth == "none"]
            print(f"{name:<32} noise {noise:<4g} -> {d.fault:<5} ({d.confidence})"
                  + (f"  fault labels on a healthy record: {bad}" if bad else ""), flush=True)
    print()
    print(f"{'truth / verdict':<16}" + "".join(f"{f:>7}" for f in FAULTS))
    for t, row in M.items():
        print(f"{t:<16}" + "".join(f"{row[f]:>7}" for f in FAULTS))
    return 0


if __name__ == "__main__":
    sys.exit(main())
