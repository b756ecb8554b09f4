"""The detection threshold of bearing_cy.signals.diagnosis per fault family, on the synthetic records of
tests/bearing_cy/signals/synth.py (docs/diagnostics.md), and the documentation figures.

    python scripts/diagnostics_sweep.py [--seeds 5] [--figures docs/figures]

For each family, mask (white noise; noise + a gear tone 10 dB over the bearing signal; the same
with cepstral pre-whitening; noise + a healthy bearing's ball-pass vibration, the lines at
1 - 5 x BPFO, 10 dB under and as strong as the bearing signal) and SNR, the verdicts of ``--seeds`` records: a letter per record
(o/i/b/c the fault found, n 'none' clear, ? 'none' not diagnosable). The threshold is the
lowest SNR from which every record is diagnosed right (fault ``none``: the masks alone, at the
power an outer-race signal would have; right is ``none``, clear or not diagnosable).
"""
from __future__ import annotations

import argparse
import math
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests", "bearing_cy", "signals"))
sys.path.insert(0, os.path.join(HERE, ".."))

from synth import FREQS, FS, record  # noqa: E402

from bearing_cy.signals.diagnosis import diagnose  # noqa: E402

FAULTS = ("outer", "inner", "ball", "cage", "none")
MASKS = (("noise", None, False, None), ("noise + gear", 10.0, False, None),
         ("noise + gear, pre-whitened", 10.0, True, None),
         ("noise + ball-pass vibration -10 dB", None, False, -10.0),
         ("noise + ball-pass vibration -6 dB", None, False, -6.0),
         ("noise + ball-pass vibration 0 dB", None, False, 0.0),
         ("noise + ball-pass vibration +10 dB", None, False, 10.0))


def sweep(seeds, snrs):
    out = []
    for mask, gear, pw, bp in MASKS:
        for fault in FAULTS:
            cells, thr, wrong = [], None, 0
            for snr in snrs:
                v = []
                for seed in range(seeds):
                    d = diagnose(record(fault, snr, seed=seed, gear_db=gear, ballpass_db=bp),
                                 FS, FREQS, prewhiten=pw)
                    v.append(d.fault[0] if d.fault != "none" else
                             ("n" if d.confidence == "clear" else "?"))
                    wrong += d.fault not in (fault, "none")
                cells.append("".join(v))
            for snr, c in zip(snrs[::-1], cells[::-1]):
                if any(ch != fault[0] for ch in c) and not (fault == "none" and set(c) <= {"n", "?"}):
                    break
                thr = snr
            out.append((mask, fault, thr, wrong, dict(zip(snrs, cells))))
    return out


def figures(outdir):
    from bearing_cy.defects import Defect
    from bearing_cy.scenario import Scenario
    from solvers import simulate
    from viz.figures import result_diagnosis_png
    paths = []
    for race in ("outer", "inner"):
        s = Scenario(bearing="skf6205", speed=1797 * 2 * math.pi / 60,
                     defects=(Defect(race, 0.18e-3),))
        r = simulate(s, duration=1.0, settle=0.2)
        paths.append(result_diagnosis_png(r, os.path.join(outdir, f"diagnosis_6205_{race}.png")))
    return paths


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--figures", default=None, help="also draw the docs figures into this folder")
    a = ap.parse_args(argv)
    snrs = [float(s) for s in np.arange(-20, 1, 2)]
    rows = sweep(a.seeds, snrs)
    print("| mask | fault | threshold (dB) | wrong verdicts | " +
          " | ".join(f"{s:g}" for s in snrs) + " |")
    print("|---|---|---:|---:|" + "---|" * len(snrs))
    for mask, fault, thr, wrong, cells in rows:
        print(f"| {mask} | {fault} | {thr if thr is not None else '-'} | {wrong} | "
              + " | ".join(cells[s] for s in snrs) + " |")
    if a.figures:
        for p in figures(a.figures):
            print("wrote", p)


if __name__ == "__main__":
    main()
