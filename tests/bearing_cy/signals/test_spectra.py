"""Tests of bearing_cy.signals.spectra against references that do not come from the code itself:
known sinusoid amplitudes, known tone frequencies, hand-computed band tables, synthetic
bearing signals whose fault frequency is known, and a brute-force peak attribution."""

import doctest

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import bearing_cy.signals.spectra as analysis
from bearing_cy.signals.spectra import (
    Band,
    amplitude_spectrum,
    analyze_signal,
    decimate_to,
    default_envelope_band,
    envelope_spectrum,
    fault_bands,
    peak_table,
    top_peak,
    velocity_spectrum_mm_s,
)

# CWRU 6205-2RS JEM SKF drive-end bearing at 1797 rpm: multiples of the shaft speed
# from the CWRU data-centre table.
FR = 1797.0 / 60.0  # 29.95 Hz
BPFO = 3.5848 * FR  # 107.36 Hz
BPFI = 5.4152 * FR  # 162.19 Hz
BSF = 2.3568 * FR  # 70.59 Hz
FTF = 0.39828 * FR  # 11.93 Hz


# ------------------------------------------------------------------ amplitude spectrum


@pytest.mark.parametrize("n", [1000, 1001])
@pytest.mark.parametrize("window, rtol", [("hann", 5e-3), ("flattop", 5e-3), ("boxcar", 1e-3)])
def test_on_bin_sinusoid_reads_its_amplitude(window, rtol, n):
    fs, a, k = 2000.0, 1.7, 123
    f0 = k * fs / n  # exactly on bin k
    t = np.arange(n) / fs
    x = a * np.sin(2 * np.pi * f0 * t + 0.3)
    f, A = amplitude_spectrum(x, fs, window=window)
    assert f.shape == A.shape == (n // 2 + 1,)
    np.testing.assert_allclose(np.diff(f), fs / n, rtol=1e-12)
    assert f[0] == 0.0
    assert f[k] == pytest.approx(f0, rel=1e-12)
    assert A[k] == pytest.approx(a, rel=rtol)
    assert np.argmax(A) == k


def test_flattop_reads_amplitude_between_bins():
    # The reason to offer flattop: half a bin off, the reading still holds.
    fs, n, a = 1000.0, 1000, 0.8
    t = np.arange(n) / fs
    f, A = amplitude_spectrum(a * np.cos(2 * np.pi * 100.5 * t), fs, window="flattop")
    assert A.max() == pytest.approx(a, rel=5e-3)


def test_two_tones_and_offset_removed():
    fs, n = 1000.0, 4000
    t = np.arange(n) / fs
    x = 3.0 + 1.0 * np.sin(2 * np.pi * 50 * t) + 0.25 * np.sin(2 * np.pi * 120 * t)
    f, A = amplitude_spectrum(x, fs)
    assert A[f == 50.0][0] == pytest.approx(1.0, rel=5e-3)
    assert A[f == 120.0][0] == pytest.approx(0.25, rel=5e-3)
    assert A[0] < 1e-9  # detrend removed the offset
    f2, A2 = amplitude_spectrum(x, fs, detrend=False)
    assert A2[0] == pytest.approx(3.0, rel=1e-9)


def test_window_tuple_and_array():
    fs, n = 1000.0, 1000
    t = np.arange(n) / fs
    x = 2.0 * np.sin(2 * np.pi * 40 * t)
    _, A1 = amplitude_spectrum(x, fs, window=("kaiser", 8.0))
    _, A2 = amplitude_spectrum(x, fs, window=np.ones(n))
    assert A1[40] == pytest.approx(2.0, rel=5e-3)
    assert A2[40] == pytest.approx(2.0, rel=1e-9)
    with pytest.raises(ValueError, match="length"):
        amplitude_spectrum(x, fs, window=np.ones(n - 1))


def test_velocity_spectrum_in_mm_s():
    fs = 1000.0
    t = np.arange(1000) / fs
    f, A = velocity_spectrum_mm_s(2.5e-3 * np.sin(2 * np.pi * 25 * t), fs)  # 2.5 mm/s
    assert A[f == 25.0][0] == pytest.approx(2.5, rel=5e-3)


@pytest.mark.parametrize("bad", [0.0, -1.0, np.nan, "x"])
def test_spectrum_rejects_bad_rate(bad):
    with pytest.raises(ValueError, match="fs"):
        amplitude_spectrum(np.ones(16), bad)


def test_spectrum_rejects_bad_signal():
    with pytest.raises(ValueError, match="1-D"):
        amplitude_spectrum(np.ones((4, 4)), 1.0)
    with pytest.raises(ValueError, match="NaN"):
        amplitude_spectrum(np.array([1.0, np.nan, 2.0]), 1.0)


# ------------------------------------------------------------------ decimation


def _rel_level_db(y, x):
    return 20 * np.log10(np.std(y) / np.std(x))


@pytest.mark.parametrize("f_tone", [520.0, 700.0, 3300.0])
def test_decimation_suppresses_tones_above_output_nyquist(f_tone):
    fs_in, fs_out = 20000.0, 1000.0
    t = np.arange(int(2 * fs_in)) / fs_in
    x = np.sin(2 * np.pi * f_tone * t)
    y = decimate_to(x, fs_in, fs_out)
    assert y.size == 2000
    # Picking every 20th sample would alias these tones at full amplitude.
    assert _rel_level_db(x[::20][100:-100], x) > -1.0
    assert _rel_level_db(y[100:-100], x) < -60.0


def test_decimation_keeps_in_band_tone_without_delay():
    fs_in, fs_out = 20000.0, 1000.0
    t = np.arange(int(2 * fs_in)) / fs_in
    x = np.sin(2 * np.pi * 100 * t + 0.4) + 0.5 * np.sin(2 * np.pi * 3300 * t)
    y = decimate_to(x, fs_in, fs_out)
    t_out = np.arange(y.size) / fs_out
    ref = np.sin(2 * np.pi * 100 * t_out + 0.4)
    # point by point against the undelayed tone: amplitude within 1 % and no shift
    assert np.max(np.abs(y - ref)[100:-100]) < 0.01


def test_decimation_rational_factor_and_axis():
    fs_in, fs_out = 48000.0, 12800.0  # 4/15
    t = np.arange(4800) / fs_in
    x = np.stack([np.sin(2 * np.pi * 1000 * t), np.cos(2 * np.pi * 2000 * t)], axis=0)
    y = decimate_to(x.T, fs_in, fs_out, axis=0)
    assert y.shape == (1280, 2)
    t_out = np.arange(1280) / fs_out
    assert np.max(np.abs(y[100:-100, 0] - np.sin(2 * np.pi * 1000 * t_out[100:-100]))) < 1e-3
    assert np.max(np.abs(y[100:-100, 1] - np.cos(2 * np.pi * 2000 * t_out[100:-100]))) < 1e-3


def test_decimation_same_rate_is_a_copy():
    x = np.arange(10.0)
    y = decimate_to(x, 1000.0, 1000.0)
    np.testing.assert_array_equal(x, y)
    assert y is not x


@pytest.mark.parametrize(
    "fs_in, fs_out, name",
    [(1000.0, 2000.0, "fs_out"), (1000.0, 0.0, "fs_out"), (0.0, 10.0, "fs_in"), (-5.0, 1.0, "fs_in"),
     (1000.0, -1.0, "fs_out")],
)
def test_decimation_rejects_bad_rates(fs_in, fs_out, name):
    with pytest.raises(ValueError, match=name) as exc:
        decimate_to(np.ones(100), fs_in, fs_out)
    assert "Hz" in str(exc.value)


def test_decimation_rejects_irrational_ratio():
    with pytest.raises(ValueError, match="fraction"):
        decimate_to(np.ones(100), 1000.0, 1000.0 / 1.0001234)


# ------------------------------------------------------------------ envelope


def _bearing_signal(f_fault, fs=12000.0, duration=1.0, fr=FR, depth=0.2, f_res=3000.0, zeta=0.05,
                    noise=0.3, seed=1):
    """Impacts at f_fault (0.5 % timing jitter), each ringing a damped f_res resonance,
    impact amplitude modulated at fr with `depth`, plus a strong shaft tone and white noise."""
    rng = np.random.default_rng(seed)
    n = int(fs * duration)
    t = np.arange(n) / fs
    x = 2.0 * np.sin(2 * np.pi * fr * t)  # unbalance, far below the band
    period = 1.0 / f_fault
    base = np.arange(0.0, duration, period)
    tk = base + rng.normal(0.0, 0.005 * period, base.size)
    sigma = zeta * 2 * np.pi * f_res
    span = int(8.0 / sigma * fs)  # ring-down to exp(-8)
    for tkk in tk:
        i0 = int(np.ceil(tkk * fs))
        if i0 >= n:
            continue
        seg = t[i0:i0 + span] - tkk
        ak = 1.0 + depth * np.cos(2 * np.pi * fr * tkk)
        x[i0:i0 + span] += ak * np.exp(-sigma * seg) * np.sin(2 * np.pi * f_res * seg)
    return x + rng.normal(0.0, noise, n)


@pytest.fixture(scope="module")
def outer_race():
    return _bearing_signal(BPFO, depth=0.2)


@pytest.fixture(scope="module")
def inner_race():
    return _bearing_signal(BPFI, depth=0.8, seed=2)


def _bands(fs=12000.0):
    return fault_bands(FR, FTF, BSF, BPFO, BPFI, fs=fs)


def test_envelope_outer_race_top_peak_is_bpfo(outer_race):
    fs = 12000.0
    f, A = envelope_spectrum(outer_race, fs)
    df = f[1] - f[0]
    table = peak_table(f, A, _bands(fs))
    top = top_peak(table)
    assert top["label"] == "1xBPFO"
    assert abs(top["freq_hz"] - BPFO) <= df
    # and it is the largest line of the whole envelope spectrum below 1 kHz
    sel = (f > 5.0) & (f < 1000.0)
    assert abs(f[sel][np.argmax(A[sel])] - top["freq_hz"]) <= 0.5 * df
    # the raw spectrum of the same signal shows nothing special at BPFO
    f2, A2 = amplitude_spectrum(outer_race, fs)
    raw = peak_table(f2, A2, _bands(fs))
    assert top_peak(raw)["label"] == "1xfr"


def test_envelope_inner_race_bpfi_and_fr_sidebands(inner_race):
    fs = 12000.0
    f, A = envelope_spectrum(inner_race, fs)
    df = f[1] - f[0]
    rows = {r["label"]: r for r in peak_table(f, A, _bands(fs))}
    floor = np.median(A[(f > 5.0) & (f < 1000.0)])
    bpfi = rows["1xBPFI"]
    assert abs(bpfi["freq_hz"] - BPFI) <= df
    assert bpfi["amplitude"] > 10 * floor
    side = [rows[k] for k in ("1xBPFI-1xfr", "1xBPFI+1xfr") if k in rows]
    assert max(s["amplitude"] for s in side) > 5 * floor
    for s, sign in zip(side, (-1, 1)):
        assert abs(s["freq_hz"] - (BPFI + sign * FR)) <= df
    # the BPFO family must not light up on an inner-race signal
    assert "1xBPFO" not in rows or rows["1xBPFO"]["amplitude"] < 0.2 * bpfi["amplitude"]


def test_envelope_of_am_carrier_reads_modulation_amplitude():
    fs = 12000.0
    t = np.arange(24000) / fs
    x = (1.0 + 0.3 * np.cos(2 * np.pi * 50 * t)) * np.sin(2 * np.pi * 2500 * t)
    f, A = envelope_spectrum(x, fs, band=(2000.0, 3000.0))
    assert A[f == 50.0][0] == pytest.approx(0.3, rel=0.01)


def test_default_envelope_band_rule():
    assert default_envelope_band(1000.0) == (125.0, 375.0)
    assert default_envelope_band(12000.0) == (1500.0, 4500.0)
    assert default_envelope_band(48000.0) == (2000.0, 18000.0)
    assert default_envelope_band(200000.0) == (2000.0, 75000.0)


@pytest.mark.parametrize("band", [(-1.0, 100.0), (200.0, 100.0), (100.0, 6000.1), (100.0, 7000.0), (np.nan, 10.0),
                                  (1.0,), (100.0, 100.0)])
def test_envelope_rejects_bad_band(band):
    with pytest.raises(ValueError, match="band"):
        envelope_spectrum(np.random.default_rng(0).normal(size=2000), 12000.0, band=band)


def test_envelope_edge_bands_and_squared_envelope():
    # a band from 0 Hz is a low-pass, one to fs/2 a high-pass, (0, fs/2) no filter at all
    fs = 12000.0
    t = np.arange(24000) / fs
    m = 0.3
    x = (1.0 + m * np.cos(2 * np.pi * 50 * t)) * np.sin(2 * np.pi * 2500 * t)
    for band in ((0.0, 4000.0), (1000.0, 6000.0), (0.0, 6000.0)):
        f, A = envelope_spectrum(x, fs, band=band)
        assert A[f == 50.0][0] == pytest.approx(m, rel=0.01)
    # squared envelope (1 + m cos)^2 = 1 + m^2/2 + 2 m cos + m^2/2 cos 2: lines 2m and m^2/2
    f, A = envelope_spectrum(x, fs, band=(2000.0, 3000.0), squared=True)
    assert A[f == 50.0][0] == pytest.approx(2 * m, rel=0.01)
    assert A[f == 100.0][0] == pytest.approx(m * m / 2, rel=0.02)


def test_envelope_rejects_bad_order_and_short_signal():
    x = np.random.default_rng(0).normal(size=2000)
    with pytest.raises(ValueError, match="order"):
        envelope_spectrum(x, 12000.0, order=0)
    with pytest.raises(ValueError, match="samples"):
        envelope_spectrum(x[:20], 12000.0)


# ------------------------------------------------------------------ fault bands


def test_fault_bands_matlab_sidebands_hand_computed():
    fr, ftf, bsf, bpfo, bpfi = 10.0, 4.0, 23.0, 35.0, 65.0
    bands = fault_bands(fr, ftf, bsf, bpfo, bpfi, width=1.0)
    by = {b.label: b for b in bands}
    # fr 10/20/30, FTF 4/8/12, BSF 23/46/69 +- 4, BPFO 35/70/105, BPFI 65/130/195 +- 10
    assert len(bands) == 3 + 3 + 9 + 3 + 9 == len(by)
    assert by["1xBSF-1xFTF"] == Band("1xBSF-1xFTF", 19.0, 18.5, 19.5, "BSF")
    assert by["3xBSF+1xFTF"].centre == 73.0
    assert by["2xBPFI+1xfr"] == Band("2xBPFI+1xfr", 140.0, 139.5, 140.5, "BPFI")
    assert not any(k.startswith(("1xBPFO+", "1xBPFO-", "1xFTF+", "1xFTF-")) for k in by)


def test_fault_bands_fr_sidebands_hand_computed():
    fr, ftf, bsf, bpfo, bpfi = 10.0, 4.0, 23.0, 35.0, 65.0
    bands = fault_bands(fr, ftf, bsf, bpfo, bpfi, width=1.0, sidebands="fr")
    by = {b.label: b for b in bands}
    # FTF-fr (-6) and 2xFTF-fr (-2) are negative and dropped: 4 x 9 + 3 - 2
    assert len(bands) == 37 and len(by) == 37
    assert "1xFTF-1xfr" not in by and "2xFTF-1xfr" not in by
    assert by["3xFTF-1xfr"] == Band("3xFTF-1xfr", 2.0, 1.5, 2.5, "FTF")
    assert by["2xBPFI+1xfr"] == Band("2xBPFI+1xfr", 140.0, 139.5, 140.5, "BPFI")
    assert by["3xBPFO-1xfr"].centre == 95.0
    assert by["2xBSF-1xfr"].centre == 36.0
    assert by["1xBSF"].centre == 23.0
    assert [by[f"{h}xfr"].centre for h in (1, 2, 3)] == [10.0, 20.0, 30.0]
    assert by["3xfr"].family == "fr"
    centres = [b.centre for b in bands]
    assert centres == sorted(centres)


def test_fault_bands_default_width_fs_cut_and_include():
    bands = fault_bands(FR, FTF, BSF, BPFO, BPFI, fs=400.0)
    for b in bands:
        assert b.hi - b.lo == pytest.approx(0.1 * FR, rel=1e-12)
        assert b.centre <= 200.0
    labels = {b.label for b in bands}
    assert "1xBPFI+1xfr" in labels  # 192.1 Hz
    assert "2xBPFO" not in labels  # 214.7 Hz > fs/2
    only = fault_bands(FR, None, None, BPFO, None, n_harmonics=2, n_sidebands=2, include=("bpfo",),
                       sidebands="fr")
    assert [b.label for b in only] == [
        # 29.95, 47.46, 59.90, 77.41, 107.36, 137.31 Hz
        "1xfr", "1xBPFO-2xfr", "2xfr", "1xBPFO-1xfr", "1xBPFO", "1xBPFO+1xfr",
        # 154.83, 167.26, 184.78, 214.73, 244.68, 274.63 Hz
        "2xBPFO-2xfr", "1xBPFO+2xfr", "2xBPFO-1xfr", "2xBPFO", "2xBPFO+1xfr", "2xBPFO+2xfr"]
    assert only[4].centre == pytest.approx(107.3648)
    assert [b.label for b in fault_bands(FR, FTF, BSF, BPFO, BPFI, n_harmonics=1, n_sidebands=0,
                                         shaft=False)] == ["1xFTF", "1xBSF", "1xBPFO", "1xBPFI"]


@pytest.mark.parametrize(
    "kwargs, match",
    [({"width": -1.0}, "width"), ({"n_harmonics": 0}, "n_harmonics"), ({"n_sidebands": -1}, "n_sidebands"),
     ({"include": ("BPFX",)}, "BPFX"), ({"fs": 0.0}, "fs")],
)
def test_fault_bands_rejects(kwargs, match):
    with pytest.raises(ValueError, match=match):
        fault_bands(FR, FTF, BSF, BPFO, BPFI, **kwargs)
    with pytest.raises(ValueError, match="fr"):
        fault_bands(0.0, FTF, BSF, BPFO, BPFI)


@settings(max_examples=60, deadline=None)
@given(
    fr=st.floats(1.0, 100.0),
    mult=st.tuples(st.floats(0.3, 0.5), st.floats(1.5, 3.0), st.floats(2.5, 4.0), st.floats(4.0, 7.0)),
    n_h=st.integers(1, 5),
    n_s=st.integers(0, 3),
    width=st.one_of(st.none(), st.floats(0.01, 50.0)),
)
def test_fault_bands_property(fr, mult, n_h, n_s, width):
    bands = fault_bands(fr, *(m * fr for m in mult), n_harmonics=n_h, n_sidebands=n_s, width=width)
    w = 0.1 * fr if width is None else width
    assert len({b.label for b in bands}) == len(bands)
    for b in bands:
        assert b.lo <= b.centre <= b.hi
        assert b.hi - b.lo == pytest.approx(w, rel=1e-9, abs=1e-12)
        assert b.centre > 0


# ------------------------------------------------------------------ peak table


def test_peak_table_overlap_attributes_to_nearest_centre():
    f = np.arange(0.0, 300.0, 0.5)
    A = np.full_like(f, 1e-3)
    A[f == 100.0] = 5.0  # inside both bands, nearer to "b"
    A[f == 92.0] = 1.0  # only in "a"
    bands = [Band("a", 95.0, 90.0, 101.0, "x"), Band("b", 99.0, 97.0, 102.0, "y")]
    table = peak_table(f, A, bands)
    assert [(r["label"], r["family"], r["freq_hz"], r["amplitude"]) for r in table] == [
        ("b", "y", 100.0, 5.0), ("a", "x", 92.0, 1.0)]
    # SNR over the flat floor of 1e-3: 20 log10(5000) and 20 log10(1000) dB
    assert table[0]["snr_db"] == pytest.approx(20 * np.log10(5000.0), abs=1e-9)
    assert table[1]["snr_db"] == pytest.approx(60.0, abs=1e-9)


def test_peak_table_significance_threshold_is_the_rule():
    f = np.arange(0.0, 400.0, 1.0)
    A = np.full_like(f, 0.01)
    # lines 20 dB, 13.5 dB and 14.5 dB over the floor
    A[100], A[200], A[300] = 0.1, 0.01 * 10 ** (13.5 / 20), 0.01 * 10 ** (14.5 / 20)
    bands = [(f"L{k}", float(k), k - 2.0, k + 2.0) for k in (100, 200, 300)]
    labels = [r["label"] for r in peak_table(f, A, bands)]
    assert labels == ["L100", "L300"]            # 14 dB default: 13.5 dB is not a line
    assert {r["label"] for r in peak_table(f, A, bands, prominence_db=13.0)} == {"L100", "L200",
                                                                                 "L300"}
    assert [r["label"] for r in peak_table(f, A, bands, prominence_db=18.0)] == ["L100"]
    assert analysis.DEFAULT_PROMINENCE_DB == 14.0
    # a monotone spectrum has no local maximum: no line at all
    assert peak_table(f, np.linspace(0.0, 1.0, f.size), bands) == []
    with pytest.raises(ValueError, match="prominence_db"):
        peak_table(f, A, bands, prominence_db=-1.0)
    with pytest.raises(ValueError, match="min_rel"):
        peak_table(f, A, bands, min_rel=2.0)
    with pytest.raises(ValueError, match="increasing"):
        peak_table(f[::-1], A, bands)
    assert [r["label"] for r in peak_table(f, A, bands, min_rel=0.6)] == ["L100"]
    assert top_peak(peak_table(f, A, bands))["label"] == "L100"
    assert top_peak([]) is None


def test_peak_table_floor_follows_the_noise_under_a_line_comb():
    # a comb of lines every 20 bins over a floor that rises tenfold: each line is read
    # against its own neighbourhood's median
    f = np.arange(0.0, 1000.0, 1.0)
    floor = np.where(f < 500, 0.01, 0.1)
    A = floor.copy()
    k = np.arange(20, 1000, 20)
    k = k[np.abs(k - 500) > 40]              # not across the step
    A[k] = 10 * floor[k]                     # 20 dB everywhere
    rows = peak_table(f, A, [(f"c{j}", float(j), j - 1.0, j + 1.0) for j in k])
    assert len(rows) == k.size
    np.testing.assert_allclose([r["snr_db"] for r in rows], 20.0, atol=1e-9)


def _hann_sine(fs, n, lines, noise=1e-7, seed=0):
    t = np.arange(n) / fs
    x = sum(a * np.sin(2 * np.pi * f0 * t + 0.7) for f0, a in lines)
    x = x + np.random.default_rng(seed).normal(0.0, noise, n)
    return amplitude_spectrum(x, fs)


def test_leakage_and_main_lobe_of_a_stronger_line_are_not_lines():
    # a line half-way between bins, far above a very low floor: its Hann side lobes are local
    # maxima tens of dB over the floor, but they are its leakage, not lines
    f, A = _hann_sine(1000.0, 1000, [(100.5, 1.0)])
    bands = [(f"b{k}", float(k), k - 0.4, k + 0.4, f"F{k}") for k in range(90, 112)]
    rows = peak_table(f, A, bands)
    assert len(rows) == 1 and rows[0]["freq_hz"] == pytest.approx(100.5, abs=0.05)
    # a second, weaker real line two bins away sits in the stronger line's main lobe: dropped
    f, A = _hann_sine(1000.0, 1000, [(100.0, 1.0), (102.0, 0.3)])
    rows = peak_table(f, A, bands)
    assert len(rows) == 1 and rows[0]["freq_hz"] == pytest.approx(100.0, abs=0.25)
    # ... while the same line eight bins away is a line of its own
    f, A = _hann_sine(1000.0, 1000, [(100.0, 1.0), (108.0, 0.3)])
    rows = peak_table(f, A, bands)
    np.testing.assert_allclose([r["freq_hz"] for r in rows], [100.0, 108.0], atol=0.02)
    assert rows[1]["amplitude"] == pytest.approx(0.3, rel=5e-3)


def test_nearest_centre_then_carrier_then_lowest_harmonic():
    fq = {"fr": FR, "ftf": FTF, "bsf": BSF, "bpfo": 9 * FTF, "bpfi": BPFI}
    bands = analysis.spectrum_bands(fq, 500.0)
    assert "9xFTF" not in {b.label for b in bands}      # FTF stops below N_b x FTF = BPFO
    # 5 x FTF = 59.65 Hz and 2 x fr = 59.90 Hz: on a 0.25 Hz grid the line at 5 x FTF is
    # nearer its own centre by more than half a bin ...
    f = np.arange(0.0, 500.0, 0.25)
    A = np.full_like(f, 1e-3)
    A[np.argmin(np.abs(f - 5 * FTF))] = 1.0
    (row,) = peak_table(f, A, bands)
    assert (row["label"], row["family"], row["harmonic"], row["sideband"]) == ("5xFTF", "FTF", 5, 0)
    # ... on a 1 Hz grid both centres lie within half a bin of the 60 Hz line: the lower
    # harmonic names it; and a carrier goes before a sideband it cannot be told from
    f = np.arange(0.0, 500.0, 1.0)
    A = np.full_like(f, 1e-3)
    A[60] = 1.0
    assert [r["label"] for r in peak_table(f, A, bands)] == ["2xfr"]
    side = [("1xBPFI+1xfr", 100.4, 99.0, 101.8, "BPFI"), ("4xBPFO", 99.6, 98.2, 101.0, "BPFO")]
    A = np.full_like(f, 1e-3)
    A[100] = 1.0
    assert [r["label"] for r in peak_table(f, A, side)] == ["4xBPFO"]


def test_spectrum_bands_reach_fmax_with_matlab_sidebands():
    # the lubricated inner-race case of the paper's bearing: a line at 3 x BPFI + 2 fr =
    # 3 x 122.72 + 2 x 25 = 418.16 Hz must have a band (MATLAB's bearingFaultBands searches
    # BPFI +- k fr, BSF +- k FTF)
    fq = {"fr": 25.0, "ftf": 9.66, "bsf": 52.18, "bpfo": 77.28, "bpfi": 122.72}
    by = {b.label: b for b in analysis.spectrum_bands(fq, 500.0)}
    assert by["3xBPFI+2xfr"].centre == pytest.approx(418.16)
    assert by["2xBSF+1xFTF"].centre == pytest.approx(2 * 52.18 + 9.66)
    assert "1xBSF+2xFTF" not in by and "1xBPFO+1xfr" not in by
    assert "6xBPFO" in by and "7xBPFO" not in by         # 463.7 Hz in, 541 Hz out
    assert max(b.centre for b in by.values()) <= 500.0
    assert "19xfr" in by and "21xfr" not in by
    assert [k for k in by if k.endswith("xFTF") and "BSF" not in k] == [
        f"{h}xFTF" for h in range(1, 8)]                # below N_b FTF = BPFO (8 balls)


@pytest.mark.parametrize("fr", [1e-6, 1e-3, 0.5])
def test_spectrum_bands_stay_finite_at_very_low_speed(fr):
    fq = {"fr": fr, "ftf": 0.4 * fr, "bsf": 2.4 * fr, "bpfo": 3.6 * fr, "bpfi": 5.4 * fr}
    bands = analysis.spectrum_bands(fq, 500.0)
    per = {}
    for b in bands:
        per.setdefault((b.family, "+" in b.label or "-" in b.label), 0)
        per[(b.family, "+" in b.label or "-" in b.label)] += 1
    assert max(v for (fam, side), v in per.items() if not side) <= analysis.MAX_HARMONICS
    assert len(bands) <= 5 * analysis.MAX_HARMONICS * 5


# ------------------------------------------------------------------ analyze_signal


def test_analyze_signal_outer_race(outer_race):
    freqs = {"fr": FR, "ftf": FTF, "bsf": BSF, "bpfo": BPFO, "bpfi": BPFI}
    res = analyze_signal(outer_race, 12000.0, FR, freqs)
    assert res.band == (1500.0, 4500.0)
    assert res.table[0]["label"] == "1xBPFO"
    assert abs(res.table[0]["freq_hz"] - BPFO) <= res.f[1] - res.f[0]
    assert {b.label for b in res.bands} >= {"1xBPFO", "2xBPFI+1xfr", "3xfr"}
    f, A, table, bands, band = res  # plain unpacking works
    assert table is res.table
    upper = analyze_signal(outer_race, 12000.0, FR, {"BPFO": BPFO}, band=(2000.0, 4000.0))
    assert upper.band == (2000.0, 4000.0)
    assert {b.family for b in upper.bands} == {"fr", "BPFO"}


def test_analyze_signal_rejects_inconsistent_fr(outer_race):
    with pytest.raises(ValueError, match="fr"):
        analyze_signal(outer_race, 12000.0, FR, {"fr": 2 * FR, "bpfo": BPFO})
    with pytest.raises(ValueError, match="bpfo"):
        analyze_signal(outer_race, 12000.0, FR, {"fr": FR})


def test_docstring_examples_run():
    res = doctest.testmod(analysis, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert res.attempted > 10 and res.failed == 0


def test_line_amplitude_without_scalloping_less_the_noise():
    # a sinusoid of amplitude 0.3 half-way between two bins (hann peak reads 0.85 x 0.3) in
    # white noise: the main lobe's power less the floor gives 0.3 back
    from bearing_cy.signals.spectra import amplitude_spectrum, line_amplitude
    fs, n = 1000.0, 4000
    t = np.arange(n) / fs
    x = 0.3 * np.sin(2 * np.pi * 100.125 * t) + np.random.default_rng(4).normal(0.0, 0.2, n)
    f, A = amplitude_spectrum(x, fs)
    assert line_amplitude(f, A, 99.5, 100.5) == pytest.approx(0.3, rel=0.03)
    assert A[(f > 99.5) & (f < 100.5)].max() < 0.28
    assert line_amplitude(f, A, 300.0, 301.0) < 0.02           # noise only


def test_a_sideband_needs_its_carrier():
    # 2xB +- 1 present with their carrier: kept; 3xB + 1 alone (its carrier searched, absent): not
    # that family's line
    from bearing_cy.signals.spectra import peak_table
    f = np.arange(0.0, 400.0, 1.0)
    A = np.full_like(f, 0.01)
    A[[200, 190, 210, 310]] = [1.0, 0.5, 0.5, 0.5]
    bands = [("2xB", 200.0, 198.0, 202.0, "B"), ("2xB-1xr", 190.0, 188.0, 192.0, "B"),
             ("2xB+1xr", 210.0, 208.0, 212.0, "B"), ("3xB", 300.0, 298.0, 302.0, "B"),
             ("3xB+1xr", 310.0, 308.0, 312.0, "B")]
    assert sorted(r["label"] for r in peak_table(f, A, bands)) == ["2xB", "2xB+1xr", "2xB-1xr"]
    # without the carrier's band in the search the sideband is labelled
    assert [r["label"] for r in peak_table(f, A, bands[4:])] == ["3xB+1xr"]
