"""A measured record diagnosed: a CWRU drive-end record with an inner-race fault (0.007 in,
1 hp, 1772 rpm), read from ``<repo>/../shared/data/cwru`` (or the folder given, or the one
``BEARING_CY_CWRU`` names), and diagnosed by the kurtogram and the squared envelope spectrum.

    python examples/measured_record.py [CWRU_FOLDER]
"""
import os
import sys

from bearing_cy.geometry import preset
from bearing_cy.signals import diagnose, load_signal
from bearing_cy.units import RPM

HERE = os.path.dirname(os.path.abspath(__file__))
CWRU = os.environ.get("BEARING_CY_CWRU") or os.path.join(os.path.dirname(os.path.dirname(HERE)),
                                                         "shared", "data", "cwru")
RECORD = "12k_Drive_End_IR007_1_106.mat"


def main(folder=CWRU, seconds=2.0):
    path = os.path.join(folder, RECORD)
    if not os.path.exists(path):
        print(f"{path} is absent: nothing to diagnose")
        return None
    sig = load_signal(path, fs=12000.0)   # the drive-end channel and its rpm; CWRU's 12 kHz
    n = int(seconds * sig.fs)
    freqs = preset("skf6205").frequencies(sig.rpm * RPM)
    d = diagnose(sig.x[:n], sig.fs, freqs)
    print(f"{RECORD} ({sig.var}): {n} samples at {sig.fs:g} Hz, {sig.rpm:g} rpm")
    print(d.summary())
    return d


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else CWRU)
