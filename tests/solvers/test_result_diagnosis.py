"""Our own model as an accelerometer: SKF 6205 (CWRU drive end) at 1797 rpm with 0.18 mm outer
and inner race defects and healthy, the housing acceleration written at 12 kHz by
Result.write_signal, read back as a measured record (bearing_cy.signals.load_signal) and
diagnosed (bearing_cy.signals.diagnosis). The truth is the scenario's defect.

The healthy bearing is the trap: its varying compliance and the strikes of its unloaded balls
entering the load zone put a ball-pass comb (N_b FTF = BPFO) in the squared envelope spectrum,
with a significant kurtosis; the verdict must stay 'none' at either tolerance, either load,
dry or lubricated, with and without sensor noise, while the 0.1 mm outer-race fault (the
weakest comb against the bearing's own ball-pass vibration) is still found."""
import math

import numpy as np
import pytest

from bearing_cy.defects import Defect
from bearing_cy.signals.diagnosis import IMPACT_RATIO_MIN, diagnose
from bearing_cy.scenario import Options, Scenario
from bearing_cy.signals.readers import load_signal
from solvers import simulate

RPM = 1797.0


def _run(defects, load_kg=22.0, lubricated=False, slip=None, **options):
    o = Options() if slip is None else Options(slip=slip)
    s = Scenario(bearing="skf6205", speed=RPM * 2 * math.pi / 60, defects=defects,
                 load=load_kg * 9.80665, lubricated=lubricated, options=o)
    return simulate(s, duration=1.0, settle=0.2, **options)


@pytest.fixture(scope="module")
def records(tmp_path_factory):
    d = tmp_path_factory.mktemp("acc")
    out = {}
    for name, defects in (("outer", (Defect("outer", 0.18e-3),)),
                          ("inner", (Defect("inner", 0.18e-3),)), ("healthy", ())):
        r = _run(defects)
        out[name] = (r, r.write_signal(d / f"{name}.npz", fs=12000.0))
    return out


def test_written_record_is_the_instrument_signal(records):
    r, path = records["outer"]
    sig = load_signal(path)
    assert (sig.fs, sig.rpm, sig.var) == (12000.0, RPM, "acceleration")
    _, x = r.sensor("acceleration", 12000.0)
    np.testing.assert_array_equal(sig.x, x)
    assert sig.x.size == 12000                       # 1 s at 12 kHz


@pytest.mark.parametrize("name, fault", [("outer", "outer"), ("inner", "inner"),
                                         ("healthy", "none")])
def test_verdicts_on_the_simulated_6205(records, name, fault):
    r, path = records[name]
    sig = load_signal(path)
    freqs = r.scenario.bearing.frequencies(sig.rpm * 2 * math.pi / 60)
    d = diagnose(sig.x, sig.fs, freqs)
    assert d.fault == fault, d.summary()
    if fault != "none":
        assert d.confidence == "clear", d.summary()
        fam = {"outer": "BPFO", "inner": "BPFI"}[fault]
        ev = d.evidence[fam]
        assert ev["fundamental"] and ev["n_harmonics"] >= 3
        assert abs(ev["harmonics"][0]["freq_hz"] / int(ev["harmonics"][0]["label"][0])
                   - freqs[fam.lower()]) <= 1.0
        # the other defect family is not what the evidence points at
        other = {"BPFO": "BPFI", "BPFI": "BPFO"}[fam]
        assert d.evidence[other]["score"] < 0.5 * ev["score"]
    if fault == "inner":
        sb = d.evidence["BPFI"]["sidebands"]
        assert any(abs(s["freq_hz"] - (freqs["bpfi"] + k * freqs["fr"])) <= 1.0
                   for s in sb for k in (-1, 1))
    assert d.fault == r.diagnose(fs=12000.0).fault


def test_healthy_with_sensor_noise_is_healthy(records, tmp_path):
    # with sensor noise the kurtogram picks 1-2 kHz, where the housing mode carries the
    # varying-compliance harmonics of BPFO: a clean BPFO comb at a kurtosis just above the
    # noise threshold (0.33 against 0.27), which the rule before this one called 'outer'; it
    # is a smooth modulation within a healthy bearing's ball-pass vibration: none
    r, _ = records["healthy"]
    _, x = r.sensor("acceleration", 12000.0)
    p = r.write_signal(tmp_path / "h.mat", fs=12000.0, noise=0.5 * float(x.std()), seed=3)
    sig = load_signal(p)
    assert sig.var == "SIM_DE_time" and sig.rpm == RPM
    d = diagnose(sig.x, sig.fs, r.scenario.frequencies())
    assert d.fault == "none", d.summary()
    assert not [ln for ln in d.lines if ln["family"] in ("BPFI", "BSF", "FTF")]


def test_write_signal_formats_and_rejects(records, tmp_path):
    r, _ = records["healthy"]
    sig = load_signal(r.write_signal(tmp_path / "v.csv", "velocity", fs=6000.0))
    assert sig.fs == pytest.approx(6000.0, rel=1e-9) and sig.rpm is None
    _, v = r.sensor("velocity", 6000.0)
    np.testing.assert_allclose(sig.x, v, rtol=1e-8, atol=1e-12)
    with pytest.raises(ValueError, match="quantity"):
        r.write_signal(tmp_path / "x.npz", "jerk")
    with pytest.raises(ValueError, match="noise"):
        r.write_signal(tmp_path / "x.npz", noise=-1.0)
    with pytest.raises(ValueError, match=".wav"):
        r.write_signal(tmp_path / "x.wav")


# the cases where the rule before this one called a healthy bearing 'outer' (rtol 1e-6, dry;
# lubricated, the balls' entry strikes; sensor noise that moves the band onto the varying-
# compliance harmonics), and the faults nearest the healthy expectation
ROBUST = {
    "healthy, rtol 1e-6": ((), dict(rtol=1e-6), "none"),
    "healthy, 12 kg, lubricated": ((), dict(load_kg=12.0, lubricated=True), "none"),
    # the weakest outer fault: clear on periodic impacts (slip 0); at the default slip its
    # smeared comb is only "partial" in a 1 s record (2 of the first 5 BPFO harmonics), so
    # the slipping case is the 0.18 mm one
    "outer 0.1 mm, slip 0": ((Defect("outer", 0.10e-3),), dict(slip=0.0), "outer"),
    "outer 0.18 mm": ((Defect("outer", 0.18e-3),), {}, "outer"),
    "outer 0.18 mm, lubricated": ((Defect("outer", 0.18e-3),), dict(lubricated=True), "outer"),
    "inner 0.18 mm, 12 kg, lubricated": ((Defect("inner", 0.18e-3),),
                                         dict(load_kg=12.0, lubricated=True), "inner"),
}


@pytest.fixture(scope="module")
def robust():
    out = {}
    for name, (defects, kw, _) in ROBUST.items():
        _, x = _run(defects, **kw).sensor("acceleration", 12000.0)
        out[name] = x
    return out


@pytest.mark.parametrize("name", list(ROBUST))
def test_verdicts_are_robust(robust, name, records):
    fault = ROBUST[name][2]
    # the model's own lines (its cage's mean slip included), as Result.diagnose gives them
    freqs = records["healthy"][0].scenario.frequencies()
    x = robust[name]
    for noise in (0.0, 0.25, 0.5):
        y = x + np.random.default_rng(7).normal(0.0, noise * x.std(), x.size)
        d = diagnose(y, 12000.0, freqs)
        assert d.fault == fault, (noise, d.summary())
        ev = d.evidence["BPFO"]
        if fault == "outer":
            assert ev["impact_ratio"] >= IMPACT_RATIO_MIN and d.confidence == "clear"
        elif ev["pattern"] != "none":
            # a healthy ball-pass comb: present, but no fault
            assert not ev["fault_like"]
            assert ev["impact_ratio"] is not None and ev["impact_ratio"] < IMPACT_RATIO_MIN \
                or not ev["impulsive_comb"]


def test_the_default_bearing_healthy_is_none():
    # the paper's bearing (shah2019, 1500 rpm, 22 kg, dry) without its defect: the verdict the
    # main job's summary gives a healthy bearing
    r = simulate(Scenario(defects=()), duration=1.0, settle=0.2)
    d = r.diagnose(fs=12000.0)
    assert d.fault == "none", d.summary()
    assert not [ln for ln in d.lines if ln["family"] in ("BPFI", "BSF")]


def test_the_wide_outer_race_defect_is_not_called_inner():
    # issue 19: the paper's outer-race 1.5 mm defect, 22 kg, dry, was diagnosed "inner
    # (partial)" at 4.096 s. Its BPFO comb is the strongest in the squared envelope spectrum
    # but, by its impact ratio, within the ball-pass vibration the wide defect itself makes;
    # the weaker BPFI-like comb is its intermodulation: never a wrong fault.
    s = Scenario(defects=(Defect("outer", 1.5e-3),), load=22.0 * 9.80665)
    d = simulate(s, duration=1.0, settle=0.2).diagnose(fs=12000.0)
    assert d.fault in ("outer", "none"), d.summary()
    assert d.evidence["BPFO"]["pattern"] == "clear"
    assert d.evidence["BPFO"]["score"] > d.evidence["BPFI"]["score"]
    assert not [ln for ln in d.lines if ln["family"] in ("BPFI", "BSF", "FTF")]
