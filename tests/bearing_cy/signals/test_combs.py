"""Comb hypotheses (issue 21): slip, jitter, masks, aliases, two faults, and the measured set.

The synthetic records are built independently of the diagnosis (synth.py); the aliases are
built from the 6205's own ratios: 3 and 6 BSF lie within 1.4 % of 2 and 4 BPFO."""
import math
import os

import numpy as np
import pytest

from bearing_cy.signals import diagnosis
from bearing_cy.signals.diagnosis import diagnose

from .synth import FREQS, FS, record

FAMILY = {"outer": "BPFO", "inner": "BPFI", "ball": "BSF", "cage": "FTF"}


@pytest.mark.parametrize("fault", ["outer", "inner", "ball", "cage"])
@pytest.mark.parametrize("slip,jitter", [(0.0, 0.0), (0.01, 0.01), (0.02, 0.02)])
def test_each_family_found_through_slip_and_jitter(fault, slip, jitter):
    d = diagnose(record(fault, -2.0, seed=3, slip=slip, jitter=jitter), FS, FREQS)
    assert d.fault == fault, d.reason
    assert d.faults[0]["fault"] == fault
    ev = d.evidence[FAMILY[fault]]
    # the fitted fundamental follows the slip (cage and balls lag; the inner race gains)
    F0 = {"outer": FREQS["bpfo"], "inner": FREQS["bpfi"], "ball": 2 * FREQS["bsf"],
          "cage": FREQS["ftf"]}[fault]
    want = F0 * (1 - slip) if fault != "inner" else FREQS["bpfi"] + slip * FREQS["bpfo"]
    assert abs(ev["comb_fundamental_hz"] - want) <= 0.003 * want + 1.0
    # no line carries another fault family
    assert {r["family"] for r in d.lines} <= {FAMILY[fault], "fr", None}


@pytest.mark.parametrize("fault", ["outer", "inner", "ball"])
def test_found_behind_a_gear_tone_with_slip(fault):
    d = diagnose(record(fault, 0.0, seed=5, slip=0.015, gear_db=10.0), FS, FREQS)
    assert d.fault == fault, d.reason


def _comb(F, harmonics, fs=FS, n=12000, seed=0, amps=None):
    """A carrier at 3 kHz whose envelope holds exactly the given harmonics of F (sharp
    impacts band-limited to those lines), in a little noise."""
    t = np.arange(n) / fs
    env = np.ones(n)
    for i, k in enumerate(harmonics):
        env += (amps[i] if amps else 0.6) * np.cos(2 * np.pi * k * F * t)
    env = np.clip(env, 0.0, None) ** 2          # impulsive (sharper than a cosine)
    rng = np.random.default_rng(seed)
    return np.sqrt(env) * np.sin(2 * np.pi * 3000.0 * t) + 0.05 * rng.normal(size=n)


def test_a_bpfo_comb_is_not_called_ball():
    # a textbook BPFO comb, 1-4 x at falling strength, on the 6205: 2 and 4 BPFO sit near 3 and
    # 6 BSF, the old nearest-label rule gave the ball family the larger score
    x = _comb(FREQS["bpfo"], [1, 2, 3, 4], amps=[0.9, 0.7, 0.55, 0.45])
    d = diagnose(x, FS, FREQS, band=(2000.0, 4000.0))
    assert d.evidence["BSF"]["pattern"] == "none" or d.evidence["BSF"]["alias"]
    assert d.fault in ("outer", "none") and "ball" not in [f["fault"] for f in d.faults]


def test_a_bsf_comb_is_not_called_outer():
    # the ball's lines at 1-6 x BSF: 3 and 6 BSF are where a BPFO comb slipped by 1.4 % puts
    # its 2nd and 4th harmonics
    x = _comb(FREQS["bsf"], [1, 2, 3, 4, 5, 6], amps=[0.4, 0.9, 0.4, 0.7, 0.3, 0.5])
    d = diagnose(x, FS, FREQS, band=(2000.0, 4000.0))
    assert "outer" not in [f["fault"] for f in d.faults]
    assert not [r for r in d.lines if r["family"] == "BPFO"]


def test_two_families_present_together():
    a = record("outer", 0.0, seed=1)
    b = record("inner", 0.0, seed=2)
    d = diagnose(a + b, FS, FREQS)
    found = {f["fault"] for f in d.faults}
    assert found == {"outer", "inner"}, d.reason
    assert d.fault in found
    # each line carries one family, and only the ones found
    assert {r["family"] for r in d.lines} <= {"BPFO", "BPFI", "fr", None}


def test_white_noise_none_and_no_fault_label():
    rng = np.random.default_rng(11)
    for _ in range(3):
        d = diagnose(rng.normal(size=24000), FS, FREQS)
        assert d.fault == "none" and not d.faults
        assert not [r for r in d.lines if r["family"] in FAMILY.values()]


def test_the_margin_between_two_rivals():
    # two combs wanting the same lines: within PARTIAL_RATIO of each other, not told apart
    ev = {k: {"score": 0.0, "raw_score": 0.0, "pattern": "none", "fault_like": False}
          for k in FAMILY.values()}
    base = {"pattern": "clear", "fault_like": True, "n_harmonics": 4, "n_eval": 5,
            "sidebands": [], "slip": 0.0, "comb_fundamental_hz": 100.0,
            "modulation_depth": 1.0}
    rivals = {k: [] for k in FAMILY.values()}
    rivals["BPFO"] = ["BSF"]
    for s1, want in ((100.0 / 1.49, "not diagnosable"), (100.0 / 1.51, "partial"),
                     (100.0 / 2.01, "clear")):
        ev["BPFO"] = dict(base, score=100.0, raw_score=100.0)
        ev["BSF"] = {"score": 0.0, "raw_score": s1, "pattern": "none", "fault_like": False,
                     "raw_pattern": "clear"}
        fault, conf, _, faults = diagnosis._verdict(ev, rivals, True, 1.0, 0.1)
        assert conf == want and (fault == "outer") == (want != "not diagnosable")


def test_low_speed_and_high_rate_do_not_crash():
    x = record("outer", 0.0)
    fq = {k: v * 2.0 / 1797.0 for k, v in FREQS.items()}          # 2 rpm
    d = diagnose(x, FS, fq)
    assert d.fault == "none" and d.confidence == "not diagnosable"
    d = diagnose(x, 1e7, FREQS)
    assert d.fault == "none"


def test_band_metrics_table():
    d = diagnose(record("outer", 0.0), FS, FREQS)
    rows = [r for r in d.band_metrics if r["family"] == "BPFO"]
    assert rows and rows[0]["band"] == "1xBPFO"
    assert all(0.0 <= r["power_ratio"] <= 1.0 for r in d.band_metrics)
    # the outer-race comb holds more of the spectrum's power than the inner race's bands
    po = sum(r["power_ratio"] for r in rows)
    pi = sum(r["power_ratio"] for r in d.band_metrics if r["family"] == "BPFI")
    assert po > 3 * pi
    assert "band_metrics" in d.to_dict()


# ------------------------------------------------------------------ measured records (CWRU)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
CWRU = os.environ.get("BEARING_CY_CWRU") or os.path.join(ROOT, "..", "shared", "data", "cwru")


@pytest.mark.parametrize("name,var,bearing,want", [
    ("12k_Drive_End_IR007_1_106.mat", "X106_DE_time", "skf6205", "inner"),
    ("12k_Drive_End_OR007@6_1_131.mat", "X131_DE_time", "skf6205", "outer"),
    ("12k_Fan_End_OR007@6_1_295.mat", "X295_FE_time", "skf6203", "outer"),
])
def test_measured_cwru_records(name, var, bearing, want):
    path = os.path.join(CWRU, name)
    if not os.path.isfile(path):
        pytest.skip(f"the measured CWRU records are not here: {os.path.abspath(CWRU)} "
                    f"(<repo>/../shared/data/cwru, or set BEARING_CY_CWRU)")
    from bearing_cy.geometry import preset
    from bearing_cy.signals.readers import load_signal
    s = load_signal(path, var=var, fs=12000.0)
    x = s.x[:60000]                                  # 5 s keep the test fast
    d = diagnose(x, 12000.0, preset(bearing).frequencies(s.rpm * 2 * math.pi / 60))
    assert d.fault == want, d.reason
    assert d.confidence == "clear"
