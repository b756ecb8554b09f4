"""Fit the CWRU rig's sensor paths (docs/validation_cwru.md): one parameter set per sensor.

1. Background of each sensor: the median over records of the RMS in 500 Hz bands (0-6 kHz) of
   that sensor's channel where its own bearing is healthy and the faulty one far or quiet:
   DE sensor on the three fan-end records, FE sensor on the four drive-end ball records.
2. Own-path modal masses: one factor on the masses of the sensor's modes driven by its own
   bearing, so that the simulated RMS (with background) matches the measured in geometric mean
   over the calibration records: DE on OR007@6_1, OR007@3_1, IR007_1; FE on the fan-end
   OR007@6_1 and IR007_1.
3. Cross-path modal masses (the faulty bearing seen from the other end's sensor): one factor,
   on the other channel of the same calibration records.
Run: PYTHONPATH=. python3 scripts/calibrate_cwru.py /path/to/cwru
"""
import dataclasses
import math
import os
import sys

import numpy as np
from scipy.signal import welch

from bearing_cy.rigs import cwru
from bearing_cy.rigs.sensor import Background
from studies import cwru as W

D = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "..",
                                                        "shared", "data", "cwru")
BG_RECORDS = {"DE": ["12k_Fan_End_B007_1_283.mat", "12k_Fan_End_IR007_1_279.mat",
                     "12k_Fan_End_OR007@6_1_295.mat"],
              "FE": ["12k_Drive_End_B007_1_119.mat", "12k_Drive_End_B007_2_120.mat",
                     "12k_Drive_End_B014_1_186.mat", "12k_Drive_End_B021_1_223.mat"]}
CAL = {"DE": ["12k_Drive_End_OR007@6_1_131.mat", "12k_Drive_End_OR007@3_1_145.mat",
              "12k_Drive_End_IR007_1_106.mat"],
       "FE": ["12k_Fan_End_OR007@6_1_295.mat", "12k_Fan_End_IR007_1_279.mat"]}


def band_rms(x, fs=12000.0):
    f, P = welch(x - x.mean(), fs, nperseg=1024)
    df = f[1] - f[0]
    e = cwru.BAND_EDGES
    return np.array([math.sqrt(P[(f >= lo) & (f < hi)].sum() * df) for lo, hi in zip(e, e[1:])])


bg = {}
for s, files in BG_RECORDS.items():
    lv = np.array([band_rms(cwru.read_mat(os.path.join(D, f))[s]) for f in files])
    bg[s] = tuple(round(float(v), 4) for v in np.median(lv, axis=0))
    print(f"background {s}: {bg[s]}  (total {math.sqrt(sum(v * v for v in bg[s])):.4f} g)")
sensors = {s: dataclasses.replace(cwru.SENSORS[s], background=Background(cwru.BAND_EDGES, bg[s]))
           for s in cwru.ENDS}


def scaled(sens, src, k):
    modes = dict(sens.modes)
    modes[src] = tuple(dataclasses.replace(m, mass=m.mass * k) for m in modes[src])
    return dataclasses.replace(sens, modes=modes)


for rnd in range(2):
    for s in cwru.ENDS:
        other = "FE" if s == "DE" else "DE"
        own, cross = [], []
        for f in CAL[s]:
            c = cwru.parse_name(f)
            m = cwru.read_mat(os.path.join(D, f))
            c["rpm"] = m["rpm"]
            rec = W.simulate_record(c, duration=1.0, sensors=sensors, background_scale=1.0)
            bgr = sensors[s].background.total_rms
            ms, ss = np.std(m[s]), np.std(rec[s])
            own.append(math.sqrt(max(ss ** 2 - bgr ** 2, 1e-12) / max(ms ** 2 - bgr ** 2, 1e-12)))
            bgo = sensors[other].background.total_rms
            mo, so = np.std(m[other]), np.std(rec[other])
            cross.append(math.sqrt(max(so ** 2 - bgo ** 2, 1e-12) / max(mo ** 2 - bgo ** 2, 1e-12)))
            print(f"  {f}: {s} measured {ms:.3f} simulated {ss:.3f}; {other} measured {mo:.3f} "
                  f"simulated {so:.3f}")
        k_own = float(np.exp(np.mean(np.log(own))))
        k_cross = float(np.exp(np.mean(np.log(cross))))
        sensors[s] = scaled(sensors[s], s, k_own)
        sensors[other] = scaled(sensors[other], s, k_cross)
        print(f"round {rnd}: {s} own-path mass x{k_own:.3f}, cross path into {other} x{k_cross:.3f}")
for s in cwru.ENDS:
    print(s, {src: [(m.f, m.zeta, round(m.mass, 4)) for m in ms]
              for src, ms in sensors[s].modes.items()})
