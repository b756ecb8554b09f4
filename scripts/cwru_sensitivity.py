"""Sensitivity of the simulated CWRU drive-end record to the assumed radial load and operating
clearance (docs/validation_cwru.md): RMS and kurtosis of OR007@6, OR007@3 and IR007 at 1 hp.
Run: PYTHONPATH=. python3 scripts/cwru_sensitivity.py
"""
import dataclasses

import numpy as np

from bearing_cy.rigs import cwru
from studies import cwru as W

CASES = [("OR007@6", {"fault": "outer", "clock": 6}), ("OR007@3", {"fault": "outer", "clock": 3}),
         ("IR007", {"fault": "inner"})]
F0 = cwru.radial_load("DE")
print(f"nominal radial load {F0:.1f} N at {np.degrees(cwru.load_angle('DE')):.1f} deg from 6 "
      f"toward 3 o'clock, clearance {cwru.CLEARANCE['DE'] * 1e6:g} um")
print(f"{'variant':<28}" + "".join(f"{n + ' rms':>14}{'kurt':>7}" for n, _ in CASES))
variants = [("load x0.5", {"load": 0.5 * F0}, None), ("nominal", {}, None),
            ("load x2", {"load": 2 * F0}, None), ("clearance 0 um", {}, 0.0),
            ("clearance 6 um", {}, 6e-6), ("clearance 12 um (CN)", {}, 12e-6)]
for name, kw, pd in variants:
    old = dict(cwru.CLEARANCE)
    if pd is not None:
        cwru.CLEARANCE["DE"] = pd
    row = f"{name:<28}"
    for _, c in CASES:
        rec = W.simulate_record({"end": "DE", "size_in": 0.007, "hp": 1, **c, **kw},
                                duration=1.0, seed=0)
        row += f"{np.std(rec['DE']):14.3f}{W.kurtosis(rec['DE']):7.2f}"
    cwru.CLEARANCE.update(old)
    print(row, flush=True)
