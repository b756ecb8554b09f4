"""Sensitivity of the simulated CWRU drive-end record to the assumed radial load and axial
preload (docs/validation_cwru.md): RMS and kurtosis of OR007@6, OR007@12 and IR007 at 1 hp.
Run: PYTHONPATH=. python3 scripts/cwru_sensitivity.py
"""
import numpy as np

from bearing_cy.rigs import cwru
from studies import cwru as W

CASES = [("OR007@6", {"fault": "outer", "clock": 6}), ("OR007@12", {"fault": "outer", "clock": 12}),
         ("IR007", {"fault": "inner"})]
F0 = cwru.radial_load("DE")
print(f"nominal radial load {F0:.1f} N at {np.degrees(cwru.load_angle('DE')):.1f} deg from 6 "
      f"toward 3 o'clock, axial preload {cwru.AXIAL_PRELOAD['DE']:g} N, clearance "
      f"{cwru.CLEARANCE['DE'] * 1e6:g} um before it")
print(f"{'variant':<28}" + "".join(f"{n + ' rms':>14}{'kurt':>7}" for n, _ in CASES))
variants = [("load x0.5", {"load": 0.5 * F0}, None), ("nominal", {}, None),
            ("load x2", {"load": 2 * F0}, None), ("no preload", {}, 0.0),
            ("preload 50 N", {}, 50.0), ("preload 200 N", {}, 200.0)]
for name, kw, fa in variants:
    old = dict(cwru.AXIAL_PRELOAD)
    if fa is not None:
        cwru.AXIAL_PRELOAD.update(DE=fa, FE=fa)
    row = f"{name:<28}"
    for _, c in CASES:
        rec = W.simulate_record({"end": "DE", "size_in": 0.007, "hp": 1, **c, **kw},
                                duration=1.0, seed=0)
        row += f"{np.std(rec['DE']):14.3f}{W.kurtosis(rec['DE']):7.2f}"
    cwru.AXIAL_PRELOAD.update(old)
    print(row, flush=True)
