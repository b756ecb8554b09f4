"""What the housing sensor sees: spectra of simulated cases (MODEL.md D8-D9)."""
import re

import numpy as np
import pytest

from bearing_cy.defects import Defect
from bearing_cy.scenario import Options, Scenario
from solvers import simulate


# the paper's rigid kinematics: these tests read exact lines (slip smears them: MODEL.md D13)
NO_SLIP = Options(slip=0.0)


def _run(s, duration=1.0):
    return simulate(s, "cvode", duration=duration, settle=0.2)


@pytest.fixture(scope="module")
def outer():
    s = Scenario(options=NO_SLIP)
    return s, _run(s)


@pytest.fixture(scope="module")
def inner():
    s = Scenario(defects=(Defect("inner", 0.5e-3),), options=NO_SLIP)
    return s, _run(s)


@pytest.fixture(scope="module")
def healthy():
    s = Scenario(defects=(), options=NO_SLIP)
    return s, _run(s)


def amp_at(f, A, f0):
    df = f[1] - f[0]
    return A[np.abs(f - f0) <= 1.01 * df].max()


def test_outer_race_peaks_at_bpfo(outer):
    s, r = outer
    bpfo = s.frequencies()["bpfo"]
    # velocity spectrum at the 1 kHz instrument: the largest fault-band peak is a BPFO line,
    # and each harmonic's peak sits within one bin of h x BPFO
    f, A = r.spectrum(fs=1000.0)
    df = f[1] - f[0]
    table = r.peaks(fs=1000.0)
    fault = [p for p in table if not re.fullmatch(r"\d+xfr", p["label"])]    # not shaft lines
    assert re.fullmatch(r"\d+xBPFO", fault[0]["label"])
    n = 0
    for p in table:
        m = re.fullmatch(r"(\d+)xBPFO", p["label"])
        if m:
            n += 1
            assert abs(p["freq_hz"] - int(m.group(1)) * bpfo) <= df
    assert n >= 5          # 1..6 x BPFO lie below the instrument's 500 Hz
    # envelope spectrum (the diagnostic view): the top peak is 1xBPFO within one bin
    fe, Ae = r.envelope_spectrum()
    env = r.peaks(kind="envelope")
    assert env[0]["label"] == "1xBPFO"
    assert abs(env[0]["freq_hz"] - bpfo) <= fe[1] - fe[0]


def test_inner_race_bpfi_and_shaft_sidebands(inner):
    s, r = inner
    fr = s.frequencies()
    f, A = r.spectrum(fs=1000.0)
    floor = np.median(A)
    for f0 in (fr["bpfi"], fr["bpfi"] - fr["fr"], fr["bpfi"] + fr["fr"]):
        assert amp_at(f, A, f0) > 10 * floor
    labels = [p["label"] for p in r.peaks(fs=1000.0)[:10]]
    assert any(lb.endswith("BPFI") for lb in labels)
    assert any("BPFI+1xfr" in lb or "BPFI-1xfr" in lb for lb in labels)


def test_healthy_shows_varying_compliance_not_bpfi(healthy):
    s, r = healthy
    fr = s.frequencies()
    f, A = r.spectrum(fs=1000.0)
    vc = amp_at(f, A, s.bearing.n_balls * fr["ftf"])        # N_b x FTF, the VC frequency
    assert vc > 50 * np.median(A)
    assert amp_at(f, A, fr["bpfi"]) < 0.02 * vc
    assert len(r.events) == 0


def test_unbalance_puts_the_shaft_frequency_in(healthy):
    s, r0 = healthy
    f, A0 = r0.spectrum(fs=1000.0)
    amps = []
    for me in (1e-4, 2e-4):          # kg m (100 and 200 g mm)
        f, A = _run(s.with_(unbalance=me), duration=0.5).spectrum(fs=1000.0)
        amps.append(amp_at(f, A, 25.0))
    assert amps[0] > 100 * amp_at(*r0.spectrum(fs=1000.0), 25.0)
    # linear in m e: the shaft takes the unbalance through K_s and the housing rides along
    assert amps[1] / amps[0] == pytest.approx(2.0, rel=0.03)


def test_sensor_decimation_is_anti_aliased(outer):
    # the 20 kHz output has the housing mode near 1.8 kHz; picking every 20th sample would fold
    # it into the 1 kHz record, the FIR path must not
    s, r = outer
    t, v = r.sensor("velocity", fs=1000.0)
    naive = r.v_h[19::20][: len(v)]
    from bearing_cy.signals.spectra import amplitude_spectrum
    f, A = amplitude_spectrum(v, 1000.0)
    f2, A2 = amplitude_spectrum(naive, 1000.0)
    hi = f > 420
    assert A[hi].max() < 0.2 * A2[hi].max()
