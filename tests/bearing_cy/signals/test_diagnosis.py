"""bearing_cy.signals.diagnosis on signals whose truth is known: hand-computed kurtoses, the tree's
bands, and synthetic bearing records (tests/bearing_cy/signals/synth.py) swept in SNR and masked by
noise and a gear tone. The detection thresholds measured with scripts/diagnostics_sweep.py
(docs/diagnostics.md): every family was diagnosed right in 5 of 5 records from -8 dB SNR up;
these tests sit 4 dB above that, and 4 to 12 dB below it, where the verdict must be 'none'
(or 'not diagnosable'), never another fault."""
import doctest
import math

import numpy as np
import pytest

import bearing_cy.signals.diagnosis as diagnosis
from bearing_cy.signals.diagnosis import (
    band_kurtosis,
    cepstral_prewhiten,
    diagnose,
    kurtogram,
    sk_threshold,
)

from .synth import FREQS, FS, record

FAMILY = {"outer": "BPFO", "inner": "BPFI", "ball": "BSF", "cage": "FTF"}


# ------------------------------------------------------------------ kurtosis and the tree


def _am(fs, n, fc, fm, m):
    t = np.arange(n) / fs
    return (1.0 + m * np.cos(2 * np.pi * fm * t)) * np.cos(2 * np.pi * fc * t)


def test_tree_levels_and_bands():
    kg = kurtogram(np.random.default_rng(0).normal(size=2 ** 14), 16000.0)
    # 1/3-binary tree: 0, 1, log2 3, 2, 1 + log2 3, 3, ... up to log2(N) - 7 = 7
    want = sorted(set([0.0] + [float(k) for k in range(1, 8)]
                      + [k + math.log2(3.0) for k in range(0, 6)]))
    np.testing.assert_allclose(kg.levels, want)
    for lev, k in zip(kg.levels, kg.K):
        n_bands = 2 ** lev if lev == int(lev) else 3 * 2 ** (lev - math.log2(3.0))
        assert k.size == round(n_bands)
    assert kg.bandwidth == pytest.approx(8000.0 / kg.K[kg.index[0]].size)


@pytest.mark.parametrize("m", [0.0, 0.5])
def test_kurtosis_of_a_tone_and_of_an_am_carrier(m):
    # complex envelope c = (1 + m cos) e^{i phi}: K = E|c|^4 / (E|c|^2)^2 - 2 with
    # E|c|^2 = 1 + m^2/2, E|c|^4 = 1 + 3 m^2 + 3 m^4 / 8 (hand); a pure tone: -1
    fs, n = 16000.0, 2 ** 15
    x = _am(fs, n, 5000.0, 31.25, m)          # carrier in the middle of level-2 band [4k, 6k]
    want = (1 + 3 * m ** 2 + 3 * m ** 4 / 8) / (1 + m ** 2 / 2) ** 2 - 2
    kg = kurtogram(x, fs)
    lev2 = list(kg.levels).index(2.0)
    assert kg.K[lev2][2] == pytest.approx(want, abs=0.02)
    K, mm = band_kurtosis(x, fs, (4000.0, 6000.0))
    assert K == pytest.approx(want, abs=0.02)
    assert mm == round(n * 2000.0 / 8000.0)


def test_white_noise_is_not_impulsive():
    for seed in range(6):
        x = np.random.default_rng(seed).normal(size=12000)
        kg = kurtogram(x, 12000.0, min_bandwidth=500.0)
        assert kg.kurtosis < kg.threshold
        assert kg.bandwidth >= 500.0
        # the first and last band of a level are never chosen (their filters see the mirror)
        i, j = kg.index
        assert kg.K[i].size == 1 or 0 < j < kg.K[i].size - 1


def test_kurtogram_finds_the_resonance_the_impacts_ring():
    for f_res in (1200.0, 3000.0, 4300.0):
        from .synth import impulse_train
        rng = np.random.default_rng(3)
        x = impulse_train("outer", f_res=f_res, seed=3)
        x = x + rng.normal(0.0, x.std(), x.size)          # 0 dB SNR
        kg = kurtogram(x, FS, min_bandwidth=400.0)
        assert kg.band[0] < f_res < kg.band[1], (f_res, kg.band)
        assert kg.kurtosis > kg.threshold


def test_sk_threshold_by_hand():
    assert sk_threshold(10000) == pytest.approx(6.0 * 2.0 / 100.0)
    assert sk_threshold(2400, z=1.0, real=True) == pytest.approx(0.1)


def test_kurtogram_rejects():
    with pytest.raises(ValueError, match="256"):
        kurtogram(np.ones(100), 1000.0)
    with pytest.raises(ValueError, match="nlevel"):
        kurtogram(np.random.default_rng(0).normal(size=4096), 1000.0, nlevel=9)
    with pytest.raises(ValueError, match="min_bandwidth"):
        kurtogram(np.random.default_rng(0).normal(size=4096), 1000.0, min_bandwidth=600.0)


def test_cepstral_prewhitening_flattens_the_spectrum_keeps_the_phase():
    rng = np.random.default_rng(0)
    x = rng.normal(size=4096) + 50 * np.sin(2 * np.pi * 0.1 * np.arange(4096))
    y = cepstral_prewhiten(x)
    Y, X = np.fft.rfft(y), np.fft.rfft(x - x.mean())
    mag = np.abs(Y[1:])
    np.testing.assert_allclose(mag, mag[0], rtol=1e-9)
    np.testing.assert_allclose(np.angle(Y[1:] * np.conj(X[1:])), 0.0, atol=1e-9)
    assert y.std() == pytest.approx(x.std())


# ------------------------------------------------------------------ verdicts


@pytest.mark.parametrize("fault", ["outer", "inner", "ball", "cage"])
def test_each_fault_is_diagnosed_above_its_threshold(fault):
    for seed in (0, 1):
        d = diagnose(record(fault, -4.0, seed=seed), FS, FREQS)
        assert (d.fault, d.band_source) == (fault, "kurtogram"), d.summary()
        assert d.confidence in ("clear", "partial") and d.impulsive
        ev = d.evidence[FAMILY[fault]]
        assert ev["fundamental"] and ev["n_harmonics"] >= 2
        # each harmonic present sits within the band of h x F
        F = FREQS[FAMILY[fault].lower()]
        for r in ev["harmonics"]:
            h = int(r["label"].split("x")[0])
            assert abs(r["freq_hz"] - h * F) <= 0.05 * FREQS["fr"] + 1.0
    if fault == "inner":                      # BPFI +- fr: the shaft's modulation
        assert any(abs(r["freq_hz"] - (FREQS["bpfi"] + s * FREQS["fr"])) <= 1.5
                   for r in ev["sidebands"] for s in (-1, 1))


@pytest.mark.parametrize("fault", ["outer", "inner", "ball", "cage"])
def test_a_strong_gear_tone_does_not_hide_the_fault(fault):
    # a gear mesh (and its 2nd harmonic) 10 dB above the bearing signal: the kurtogram avoids it
    x = record(fault, -4.0, seed=5, gear_db=10.0)
    d = diagnose(x, FS, FREQS)
    assert d.fault == fault, d.summary()
    for g in (808.65, 1617.3):
        assert not d.band[0] < g < d.band[1]
    dp = diagnose(x, FS, FREQS, prewhiten=True)
    assert dp.prewhitened and dp.fault in (fault, "none")


@pytest.mark.parametrize("fault", ["outer", "inner", "ball", "cage", "none"])
def test_far_below_threshold_never_a_wrong_fault(fault):
    for snr in (-20.0, -16.0, -12.0):
        for seed in (0, 1):
            d = diagnose(record(fault, snr, seed=seed), FS, FREQS)
            assert d.fault in ("none", fault), (snr, seed, d.summary())
            if snr <= -16.0:
                assert d.fault == "none" or fault == "none"
            if d.fault == "none":
                assert d.confidence in ("clear", "not diagnosable")


def test_white_noise_is_healthy_and_has_no_fault_line():
    for seed in range(4):
        d = diagnose(np.random.default_rng(100 + seed).normal(size=12000), FS, FREQS)
        assert (d.fault, d.confidence, d.impulsive) == ("none", "clear", False)
        assert not [r for r in d.lines if r["family"] != "fr"]


def test_a_ball_pass_comb_without_impacts_is_not_a_fault():
    # the trap: a healthy bearing's varying compliance modulates at N_b FTF = BPFO. A resonance
    # carrier modulated smoothly at BPFO and 2 BPFO gives strong BPFO lines in the SES, but it
    # is not impulsive: the verdict is none
    n = 12000
    t = np.arange(n) / FS
    bp = FREQS["bpfo"]
    x = (1 + 0.4 * np.cos(2 * np.pi * bp * t) + 0.2 * np.cos(4 * np.pi * bp * t + 1.0)) \
        * np.sin(2 * np.pi * 3000 * t)
    x = x + np.random.default_rng(0).normal(0.0, 0.05, n)
    d = diagnose(x, FS, FREQS, band=(2500.0, 3500.0))
    assert d.evidence["BPFO"]["fundamental"] and d.evidence["BPFO"]["n_harmonics"] >= 2
    assert (d.fault, d.confidence, d.impulsive) == ("none", "clear", False)
    assert "varying compliance" in d.reason
    assert diagnose(x, FS, FREQS).fault == "none"        # the kurtogram's band: none either


def test_explicit_band_overrides_the_kurtogram():
    x = record("outer", 0.0, seed=2)
    d = diagnose(x, FS, FREQS, band=(2000.0, 4000.0))
    assert (d.band, d.band_source, d.kurtogram, d.fault) == ((2000.0, 4000.0), "given", None,
                                                             "outer")
    # a band far from the resonance holds noise only: not impulsive
    d2 = diagnose(x, FS, FREQS, band=(5000.0, 5800.0))
    assert d2.fault == "none"


def test_diagnosis_document_and_rejects():
    d = diagnose(record("inner", 0.0, seed=4), FS, FREQS)
    doc = d.to_dict()
    assert doc["fault"] == "inner" and doc["band_source"] == "kurtogram"
    assert set(doc["evidence"]) == {"BPFO", "BPFI", "BSF", "FTF"}
    assert doc["evidence"]["BPFI"]["sidebands"]
    assert all("snr_db" in r for r in doc["lines"])
    import json
    json.dumps(doc)
    assert d.summary().splitlines()[0].startswith("diagnosis: inner")
    with pytest.raises(ValueError, match="bpfi"):
        diagnose(np.ones(1000), FS, {"fr": 30.0, "ftf": 12.0, "bsf": 70.0, "bpfo": 107.0})
    with pytest.raises(ValueError, match="prominence_db"):
        diagnose(record("outer", 0.0), FS, FREQS, prominence_db=-3)


def test_docstring_examples_run():
    res = doctest.testmod(diagnosis, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert res.attempted > 8 and res.failed == 0


# ------------------------------------------------------------------ the healthy ball-pass comb


def _comb_moments(power):
    """Hand: the squared envelope p = (1 + cos)^(2 power) of a carrier whose amplitude is
    (1 + cos)^power; its kurtosis K = E p^2 / (E p)^2 - 2 and cyclic content I = Var p / (E p)^2
    (a deterministic signal: I = K + 1, so rho = I / K = 1 + 1 / K)."""
    th = np.linspace(0.0, 2 * np.pi, 200001)[:-1]
    p = (1 + np.cos(th)) ** (2 * power)
    return np.mean(p ** 2) / np.mean(p) ** 2 - 2, np.var(p) / np.mean(p) ** 2


@pytest.mark.parametrize("power, smooth", [(2, True), (3, False)])
def test_smoothness_of_a_ball_pass_comb_by_hand(power, smooth):
    # a 3 kHz carrier modulated at BPFO by (1 + cos)^power: the comb's rho = I / K from the SES
    # lines and the band's kurtosis, against the moments of the modulation by hand; (1 + cos)^2
    # (rho 2.60) is a smooth modulation, (1 + cos)^3 (rho 1.86) peaked enough for impacts
    n = 12000
    t = np.arange(n) / FS
    a = (1 + np.cos(2 * np.pi * FREQS["bpfo"] * t)) ** power
    x = a * np.sin(2 * np.pi * 3000 * t) + np.random.default_rng(0).normal(0.0, 0.01, n)
    d = diagnose(x, FS, FREQS, band=(2300.0, 3700.0))
    K, I = _comb_moments(power)
    ev = d.evidence["BPFO"]
    assert d.kurtosis == pytest.approx(K, rel=0.02)
    assert ev["cyclic_content"] == pytest.approx(I, rel=0.02)
    assert ev["rho"] == pytest.approx(I / K, rel=0.03)
    assert ev["impulsive_comb"] is (not smooth)
    assert (ev["rho"] > diagnosis.RHO_MAX) is smooth


def test_ball_pass_ratio_by_hand():
    # carrier amplitude 1 + mu cos(BPFO): the SES line at BPFO is 2 mu (E0 = 1 + mu^2 / 2), so the
    # comb's in-band power A / 4 = mu / 2; raw lines a_k at k BPFO carry sum a_k^2 / 2:
    # R = mu / sum a_k^2 = 0.5 / 0.3125 = 1.6
    n, mu, ak = 12000, 0.5, (0.5, 0.25)
    t = np.arange(n) / FS
    F = FREQS["bpfo"]
    x = (1 + mu * np.cos(2 * np.pi * F * t)) * np.sin(2 * np.pi * 3000 * t)
    x += sum(a * np.cos(2 * np.pi * (k + 1) * F * t + 0.3) for k, a in enumerate(ak))
    x += np.random.default_rng(1).normal(0.0, 0.01, n)
    ev = diagnose(x, FS, FREQS, band=(2500.0, 3500.0)).evidence["BPFO"]
    assert ev["ball_pass_ratio"] == pytest.approx(mu / sum(a * a for a in ak), rel=0.01)
    assert ev["modulation_depth"] == pytest.approx(2 * mu / (1 + mu ** 2 / 2), rel=0.01)


def test_a_healthy_ball_pass_vibration_is_not_a_fault():
    # the lines at 1 - 5 x BPFO a healthy bearing's varying compliance gives, 10 dB over the
    # bearing signal an outer race would have, in noise: the rule before this one called 5 of
    # 5 such records 'outer'; none of them is a fault
    for seed in (0, 1):
        d = diagnose(record("none", -4.0, seed=seed, ballpass_db=10.0), FS, FREQS)
        assert d.fault == "none", d.summary()
    # an outer-race fault over a ball-pass vibration 10 dB weaker than itself stays a fault;
    # one 10 dB stronger is within the healthy expectation (the rule's stated limit)
    d = diagnose(record("outer", -4.0, seed=2, ballpass_db=-10.0), FS, FREQS)
    assert d.fault == "outer" and d.evidence["BPFO"]["impact_ratio"] >= diagnosis.IMPACT_RATIO_MIN
    d = diagnose(record("outer", -4.0, seed=2, ballpass_db=10.0), FS, FREQS)
    assert d.fault == "none" and not d.evidence["BPFO"]["above_healthy"]
    assert "healthy bearing's ball-pass vibration" in d.reason
