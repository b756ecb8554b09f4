"""The paper's default case (Shah & Patel 2019): outer race, 0.5 mm wide, 22 kg, dry, 1500 rpm.

Runs a short record with CVODE and prints the strongest labelled velocity lines at the 1 kHz
instrument: the outer-race defect shows as BPFO (77.3 Hz) and its harmonics.

    python examples/paper_case.py [DURATION_S]
"""
import sys

from bearing_cy import Scenario
from solvers import simulate


def main(duration=0.5):
    s = Scenario.from_units(rpm=1500, load_kg=22, race="outer", width_mm=0.5, depth_mm=0.1,
                            lubricated=False)
    r = simulate(s, solver="cvode", duration=duration, settle=0.1, output_rate=20e3)
    print(f"{r.solver}: {r.message}; BPFO = {s.frequencies()['bpfo']:.2f} Hz")
    for p in r.peaks()[:5]:
        print(f"  {p['label']:<12} {p['freq_hz']:8.2f} Hz  {p['amplitude']:.4g} mm/s")
    return r


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 0.5)
