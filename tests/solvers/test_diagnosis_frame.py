import numpy as np

from bearing_cy.signals.diagnosis import diagnose
from solvers.diagnosis_frame import band_metrics_frame

FQ = {"fr": 29.95, "ftf": 11.93, "bpfo": 107.36, "bpfi": 162.19, "bsf": 70.58}


def test_band_metrics_frame_matches_the_list():
    fs, t = 12000.0, np.arange(12000) / 12000.0
    env = 1.0 + 0.8 * np.cos(2 * np.pi * FQ["bpfo"] * t)
    x = env * np.sin(2 * np.pi * 3000.0 * t) + 0.05 * np.random.default_rng(1).normal(size=t.size)
    d = diagnose(x, fs, FQ, band=(2000.0, 4000.0))
    df = band_metrics_frame(d)
    assert len(df) == len(d.band_metrics)
    top = df.loc[df["power_ratio"].idxmax()]
    # the one modulation line, 0.8 x the carrier's mean square: the 1xBPFO band holds the power
    assert top["band"] == "1xBPFO" and abs(top["peak_hz"] - FQ["bpfo"]) <= 1.0
    assert df.attrs["units"]["peak_hz"] == "Hz"
