"""Bearing diagnosis from a vibration record: band from the fast kurtogram, squared envelope
spectrum, significant lines, and a verdict with its evidence.

Plain numpy/scipy (model layer; nothing compiled), SI units: Hz, s, the signal's own unit.

The chain (docs/diagnostics.md):

1. optional cepstral pre-whitening (:func:`cepstral_prewhiten`, Sawalhi & Randall; the
   second method of Smith & Randall's CWRU benchmark, MSSP 64-65, 2015): the amplitude
   spectrum is set to one, so discrete tones (gears, shaft harmonics) and resonances lose
   their weight and impulses stand out;
2. the demodulation band: :func:`kurtogram`, Antoni's fast kurtogram (MSSP 21, 2007), a
   1/3-binary tree of quasi-analytic filters; the spectral kurtosis of each band's complex
   envelope; the band of largest kurtosis wins (an explicit band overrides it);
3. the squared envelope spectrum (SES) of that band
   (:func:`bearing_cy.signals.spectra.envelope_spectrum` with ``squared=True``);
4. its significant lines, labelled (:func:`bearing_cy.signals.spectra.peak_table` over
   :func:`bearing_cy.signals.spectra.spectrum_bands`: harmonics as far as the band allows,
   BPFI +- 1, 2 fr, BSF +- FTF);
5. the verdict (:func:`diagnose`): ``fault`` in ``outer, inner, ball, cage, none`` with the
   evidence per family and a confidence ``clear / partial / not diagnosable`` by the rule of
   :data:`RULES`.

A fault is impulsive: a comb of ball-pass lines alone is *not* a fault, because a healthy
bearing's varying compliance puts a line at ``N_b FTF = BPFO`` too.  So no fault is called
unless the demodulation band is impulsive: its spectral kurtosis significantly above the
Gaussian value 0 (:func:`sk_threshold`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np
from scipy import signal as _sig

from ..plumbing.validate import positive_freq as _positive_freq
from ..plumbing.validate import positive_rate as _positive_rate
from ..plumbing.validate import signal_1d as _signal_1d
from .spectra import (check_band, check_prominence, amplitude_spectrum, band_analytic,
                       envelope_spectrum, line_amplitude, line_floor, significant_lines,
                       spectrum_bands)

__all__ = ["FAULTS", "FAMILY_OF", "RULES", "SK_Z_CRIT", "RHO_MAX", "IMPACT_RATIO_MIN",
           "Kurtogram", "Diagnosis", "kurtogram", "cepstral_prewhiten", "sk_threshold",
           "band_kurtosis", "diagnose"]

#: The verdicts, and the fault-frequency family that names each fault.
FAULTS = ("outer", "inner", "ball", "cage", "none")
FAMILY_OF = {"outer": "BPFO", "inner": "BPFI", "ball": "BSF", "cage": "FTF"}
_FAULT_OF = {v: k for k, v in FAMILY_OF.items()}

#: Critical z-score of the spectral kurtosis: a band is impulsive when its kurtosis exceeds
#: ``SK_Z_CRIT`` standard deviations of the Gaussian-noise estimate (2 / sqrt(M) for M
#: complex envelope samples).  Measured on white noise, 100 records each of 4096, 12000,
#: 48000 and 120000 samples: the chosen band's z was at most 4.5 (99th percentile 4.4).
SK_Z_CRIT = 6.0

#: A comb is *impulsive*, the signature of impacts, when its smoothness rho = I / K is at most
#: RHO_MAX: I is the comb's cyclic content in the squared envelope spectrum (sum over the
#: family's lines in the band of (A / E0)^2 / 2, A a line's SES amplitude, E0 the mean squared
#: envelope: the normalised variance of the periodic part of the squared envelope), K the
#: band's kurtosis.  For a periodic signal of share s of the band's power in Gaussian noise
#: I = K + s^2 whatever the noise, so rho = 1 + 1 / K_s with K_s the periodic part's own
#: kurtosis; impacts of random strength (K > I) read rho < 1.  rho <= 2.5 means K_s >= 2/3.
#: Measured (docs/diagnostics.md): healthy 6205 records whose band holds the varying-
#: compliance harmonics 1.65 - 4.2; the synthetic faults up to 2.25 (-8 dB SNR); our model's
#: faults at most 0.55.
RHO_MAX = 2.5

#: The healthy expectation of a ball-pass comb.  A healthy bearing's load zone modulates the
#: band at N_b FTF = BPFO too (its unloaded balls strike the race as they enter it), and the
#: same passage drives the varying-compliance vibration, the raw spectrum's lines at
#: 1 - 5 x BPFO.  The ball-pass ratio R is the comb's in-band power, A_SES(1xBPFO) / 4 (a
#: pulse train carrying the share s of the band's power E0 / 2 has A_SES = 2 s E0), over the
#: power of those raw lines; its *impact ratio* Q = R / max(1, rho)^2 discounts a comb that is
#: partly a smooth modulation (1 / rho^2 = (K_s / (1 + K_s))^2).  A BPFO comb is a fault only
#: when Q >= IMPACT_RATIO_MIN.  Measured on 784 records of our model (docs/diagnostics.md:
#: healthy 6205 at 1730 - 1797 rpm, 0 - 32 kg, dry and lubricated, rtol 1e-4 and 1e-6, sensor
#: noise 0 - 1 x RMS; faults 0.1 and 0.18 mm): healthy at most 0.58 (0.29 with noise up to
#: 0.5 x RMS), outer-race faults at least 1.00 (0.1 mm, dry, 22 kg); the synthetic outer-race
#: records (no ball-pass vibration) at least 2.7.
IMPACT_RATIO_MIN = 0.7

#: The stated rule of the confidence levels (in the manner of Smith & Randall 2015: Y clear,
#: P partial, N not diagnosable).
RULES = {
    "impulsive": "the demodulation band's spectral kurtosis K exceeds sk_threshold(M) = "
                 "SK_Z_CRIT * 2 / sqrt(M), M = samples of its complex envelope",
    "present": "a line is present when it is significant (peak_table: prominence_db over the "
               "local median floor) and labelled with the family's band",
    "impulsive comb": "the family's comb is the signature of impacts: rho = I / K <= RHO_MAX, "
                      "I the comb's cyclic content (sum over its lines in the band of "
                      "(A / E0)^2 / 2, A the line's SES amplitude, E0 the mean squared "
                      "envelope), K the band's kurtosis; else a smooth modulation",
    "above healthy": "BPFO only: the impact ratio Q = R / max(1, rho)^2 >= IMPACT_RATIO_MIN, "
                     "R the comb's in-band power A_SES(1xBPFO) / 4 over the power of the raw "
                     "spectrum's lines at 1-5 x BPFO (the ball-pass vibration a healthy "
                     "bearing has)",
    "fault-like": "a family whose pattern is at least partial, whose comb is impulsive and, "
                  "for BPFO, above the healthy expectation",
    "clear": "impulsive, the family fault-like with its fundamental (ball: 1x or 2x BSF) and "
             ">= 3 of its first 5 harmonics present (as many as the band holds if fewer), "
             "inner race and ball also a modulation sideband (BPFI +- fr, BSF +- FTF), and "
             "its score at least twice any other fault-like or unpatterned family's",
    "partial": "impulsive, the family fault-like, leading the score by a factor 1.5, and "
               "with its fundamental and a second harmonic or a modulation sideband, or 3 "
               "harmonics",
    "not diagnosable": "impulsive but no family fault-like, or two within a factor 1.5 of "
                       "each other; or not impulsive while a fault family other than BPFO "
                       "has a 'partial' pattern",
    "none": "fault 'none': not impulsive, or impulsive with only a healthy ball-pass comb "
            "(confidence 'clear' unless the line above applies), or impulsive with no "
            "fault-like family (confidence 'not diagnosable')",
    "score": "sum of the snr_db of the family's present harmonics among the first 5, plus "
             "half the snr_db of its present sidebands",
}

_N_EVAL = 5                 # harmonics of a family that the rule looks at
_N_EVAL_CAGE = 3            # the cage's: 4 x and 5 x FTF fall near 2 x fr, BSF on many bearings


# ----------------------------------------------------------------------------------- kurtosis

def _kurt(c) -> float:
    """Kurtosis of a complex envelope, E|c|^4 / (E|c|^2)^2 - 2 (real signal: - 3), mean
    removed; 0 for a signal without power."""
    c = np.asarray(c)
    c = c - c.mean()
    p = (c.real * c.real + c.imag * c.imag) if np.iscomplexobj(c) else c * c
    E = p.mean()
    if not E > 0.0:
        return 0.0
    return float(np.mean(p * p) / (E * E) - (2.0 if np.iscomplexobj(c) else 3.0))


def sk_threshold(m, z=SK_Z_CRIT, real=False) -> float:
    """Spectral kurtosis above which a band of ``m`` envelope samples is impulsive.

    The kurtosis estimate of ``m`` samples of stationary Gaussian noise has standard deviation
    ``2 / sqrt(m)`` for a complex envelope (``sqrt(24 / m)`` for a real signal): a band is
    impulsive when its kurtosis exceeds ``z`` such deviations.

    Examples
    --------
    >>> round(sk_threshold(10000), 3)
    0.12
    """
    m = max(int(m), 1)
    return float(z * (math.sqrt(24.0 / m) if real else 2.0 / math.sqrt(m)))


def band_kurtosis(x, fs, band, order=4):
    """Spectral kurtosis of the complex envelope of ``x`` in ``band`` (Hz), the
    Butterworth band-pass of :func:`bearing_cy.signals.spectra.envelope_spectrum`; returns
    ``(K, m)`` with ``m`` the equivalent number of independent envelope samples
    ``N (hi - lo) / (fs / 2)``.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.random.default_rng(0).normal(size=20000)
    >>> K, m = band_kurtosis(x, 10000.0, (1000.0, 2000.0))
    >>> m, abs(K) < sk_threshold(m)
    (4000, True)
    """
    fs = _positive_rate(fs, "fs")
    x = _signal_1d(x, "x", 64)
    K, m, _ = _band_stats(x, fs, check_band(band, fs), order)
    return K, m


def _band_stats(x, fs, band, order=4):
    """(K, m, E0): the band's kurtosis (the ends' filter start-up left out), its equivalent
    number of envelope samples, and the mean of its squared envelope (the level the SES
    lines are measured against)."""
    lo, hi = band
    c = band_analytic(x, fs, band, order)
    m = int(round(x.size * (hi - lo) / (fs / 2.0)))
    # the record ends carry the filter's start-up: leave 2 % out at each end
    e = x.size // 50
    p = c.real * c.real + c.imag * c.imag
    return _kurt(c[e:x.size - e]), m, float(p.mean())


# ----------------------------------------------------------------------------------- kurtogram

@dataclass(frozen=True)
class Kurtogram:
    """The fast kurtogram of a signal (Antoni 2007).

    Attributes
    ----------
    levels : ndarray
        The levels ``0, 1, 1.6, 2, 2.6, ...`` (``k`` and ``k + log2(3) - 1``); level ``l``
        splits ``[0, fs/2]`` into bands of ``fs / 2**(l + 1)``.
    K : list of ndarray
        Spectral kurtosis of each band's complex envelope, one array per level, bands in
        frequency order (level 0: the kurtosis of the raw real signal).
    m : ndarray
        Envelope samples per band at each level (what the kurtosis was estimated from).
    fs : float
    level : float
        Level of the chosen band.
    band : (float, float)
        The chosen band, Hz.
    kurtosis : float
        Its spectral kurtosis.
    min_bandwidth : float
        Narrowest band that could be chosen, Hz.
    """

    levels: np.ndarray
    K: list
    m: np.ndarray
    fs: float
    level: float
    band: tuple
    kurtosis: float
    min_bandwidth: float
    index: tuple = field(default=(0, 0))

    @property
    def bandwidth(self) -> float:
        return self.band[1] - self.band[0]

    @property
    def centre(self) -> float:
        return 0.5 * (self.band[0] + self.band[1])

    @property
    def threshold(self) -> float:
        """:func:`sk_threshold` of the chosen band."""
        i = self.index[0]
        return sk_threshold(self.m[i], real=(i == 0))

    def allowed(self):
        """Per level, a boolean array: the bands the selection could choose (at least
        ``min_bandwidth`` wide, and not the first or last band of a split level)."""
        out = []
        for k in self.K:
            bw = self.fs / 2.0 / k.size
            ok = np.full(k.size, bw >= self.min_bandwidth * (1 - 1e-9))
            if k.size > 1:
                ok[0] = ok[-1] = False
            out.append(ok)
        return out

    def matrix(self, ncols=None):
        """The kurtogram as a (levels x ncols) image, each band repeated over its columns
        (as Antoni's display), negative values clipped to 0."""
        n = int(ncols or 3 * 2 ** int(math.ceil(self.levels[-1])))
        out = np.zeros((len(self.K), n))
        for i, k in enumerate(self.K):
            rep = np.repeat(np.clip(k, 0.0, None), int(math.ceil(n / k.size)))
            out[i] = rep[:n] if rep.size >= n else np.resize(rep, n)
        return out

    def to_dict(self) -> dict:
        return {"level": float(self.level), "band_hz": [float(self.band[0]), float(self.band[1])],
                "kurtosis": float(self.kurtosis), "threshold": self.threshold,
                "min_bandwidth_hz": float(self.min_bandwidth),
                "levels": [float(v) for v in self.levels]}


def _filters():
    """Antoni's analytic generating filters: a 16th-order low-pass modulated to fs/8 (h) and
    its quadrature mirror (g) for the binary split; a 24th-order one at fs/12, fs/4, 5 fs/12
    (h1, h2, h3) for the ternary split.  Short filters are enough (and keep transients short)."""
    n = 16
    h = _sig.firwin(n + 1, 0.4) * np.exp(2j * np.pi * np.arange(n + 1) * 0.125)
    k = np.arange(2, n + 2)
    g = h[np.mod(1 - k, n)] * (-1.0) ** (1 - k)
    n3 = 3 * n // 2
    h1 = _sig.firwin(n3 + 1, 2.0 / 3.0 * 0.4) * np.exp(2j * np.pi * np.arange(n3 + 1) * 0.25 / 3)
    h2 = h1 * np.exp(2j * np.pi * np.arange(n3 + 1) / 6.0)
    h3 = h1 * np.exp(2j * np.pi * np.arange(n3 + 1) / 3.0)
    return h, g, (h1, h2, h3)


def kurtogram(x, fs, nlevel=None, *, min_bandwidth=None):
    """Fast kurtogram (Antoni, MSSP 21 (2007) 108-124) and the band of largest kurtosis.

    The 1/3-binary tree: every node (a complex signal whose band sits in ``[0, rate/2]``)
    is split in two by the quasi-analytic filters ``h`` and ``g`` and decimated by 2
    (levels 1, 2, 3, ...), and, for the intermediate levels ``k + log2(3) - 1`` (1.6, 2.6,
    ...), in three by ``h1, h2, h3`` and decimated by 3.  The high half of a binary split
    is shifted back by ``(-1)**n`` so that every node keeps its band in frequency order.
    Each band's kurtosis is ``E|c|^4 / (E|c|^2)^2 - 2`` of its complex envelope ``c``
    (level 0: the raw real signal, ``- 3``), the filter start-up left out.  The band of
    largest kurtosis is chosen among the bands at least ``min_bandwidth`` wide, except the
    first and last band of each level (1, 1.6, ...): there the short filters overlap the
    mirror image across 0 Hz or fs/2, and white noise reads a kurtosis well above 0.

    Parameters
    ----------
    x : array_like
        Real 1-D signal, at least 256 samples.
    fs : float
        Sample rate, Hz.
    nlevel : int, optional
        Deepest level; default and upper limit ``floor(log2(N)) - 7`` (at least 128
        envelope samples per band), and no deeper than ``min_bandwidth`` allows.
    min_bandwidth : float, optional, keyword-only
        Narrowest band that may be chosen, Hz (default: none, ``fs / 2**(nlevel + 1)``).
        :func:`diagnose` asks for 3 x the highest fault frequency, so that the band holds
        the fault's modulation sidebands.

    Returns
    -------
    Kurtogram

    Examples
    --------
    A 2.5 kHz resonance rung 100 times a second, in noise, at 12 kHz: the band chosen holds
    the resonance.

    >>> import numpy as np
    >>> fs = 12000.0
    >>> rng = np.random.default_rng(0)
    >>> t = np.arange(12000) / fs
    >>> tau = np.mod(t, 0.01)
    >>> x = np.exp(-1500 * tau) * np.sin(2 * np.pi * 2500 * tau) + 0.2 * rng.normal(size=t.size)
    >>> kg = kurtogram(x, fs)
    >>> bool(kg.band[0] < 2500 < kg.band[1]), bool(kg.kurtosis > kg.threshold)
    (True, True)
    """
    fs = _positive_rate(fs, "fs")
    x = _signal_1d(x, "x", 256)
    nlevel, min_bandwidth = _kurtogram_depth(x.size, fs, nlevel, min_bandwidth)
    levels, K, m = _filter_bank_kurtosis(x, nlevel)
    bw_min = fs / 2.0 ** (nlevel + 1) if min_bandwidth is None else min_bandwidth
    best, (i, j) = _best_band(levels, K, fs, bw_min)
    bw = fs / 2.0 / K[i].size
    return Kurtogram(levels=levels, K=K, m=m, fs=fs, level=float(levels[i]),
                     band=(j * bw, (j + 1) * bw), kurtosis=best, min_bandwidth=float(bw_min),
                     index=(i, j))


def _kurtogram_depth(n, fs, nlevel, min_bandwidth):
    """``(nlevel, min_bandwidth)`` of a kurtogram of ``n`` samples, checked: the deepest level
    the record (and the narrowest band asked for) allows by default."""
    top = int(math.floor(math.log2(n))) - 7
    if top < 1:
        raise ValueError(f"x has {n} samples; the kurtogram needs at least 256")
    if min_bandwidth is not None:
        min_bandwidth = _positive_freq(min_bandwidth, "min_bandwidth")
        if min_bandwidth > fs / 2.0:
            raise ValueError(f"min_bandwidth = {min_bandwidth:g} Hz exceeds fs/2 = {fs / 2:g} Hz")
        top = min(top, max(1, int(math.floor(math.log2(fs / (2.0 * min_bandwidth)) + 1e-9))))
    if nlevel is None:
        nlevel = top
    else:
        if isinstance(nlevel, bool) or not isinstance(nlevel, (int, np.integer)) or nlevel < 1:
            raise ValueError(f"nlevel must be an integer >= 1; got {nlevel!r}")
        if nlevel > top:
            raise ValueError(f"nlevel = {nlevel} is too deep for {n} samples"
                             + (f" and min_bandwidth = {min_bandwidth:g} Hz" if min_bandwidth
                                else "") + f"; at most {top}")
        nlevel = int(nlevel)
    return nlevel, min_bandwidth


def _filter_bank_kurtosis(x, nlevel):
    """``(levels, K, m)``: the kurtosis of every band of the fast kurtogram's binary and
    ternary filter bank down to ``nlevel`` (Antoni 2007), levels sorted, ``m`` the samples
    each band's kurtosis is read on."""
    n = x.size
    h, g, (h1, h2, h3) = _filters()
    lh, l3 = h.size, h1.size
    x = x - x.mean()

    levels, K, m = [0.0], [np.array([_kurt(x)])], [n]
    nodes = [x.astype(np.complex128)]
    for k in range(nlevel):
        if k + math.log2(3.0) <= nlevel:          # ternary split of level k -> k + 1.585
            ks = []
            for c in nodes:
                for hh in (h1, h2, h3):
                    y = _sig.lfilter(hh, 1.0, c)[2::3]
                    ks.append(_kurt(y[l3 - 1:]))
            levels.append(k + math.log2(3.0))
            K.append(np.array(ks))
            m.append(max(1, nodes[0].size // 3 - l3 + 1))
        new = []
        for c in nodes:                            # binary split of level k -> k + 1
            a = _sig.lfilter(h, 1.0, c)[1::2]
            d = _sig.lfilter(g, 1.0, c)[1::2]
            d = d * (-1.0) ** np.arange(1, d.size + 1)
            new += [a, d]
        nodes = new
        levels.append(float(k + 1))
        K.append(np.array([_kurt(c[lh - 1:]) for c in nodes]))
        m.append(max(1, nodes[0].size - lh + 1))
    levels = np.array(levels)
    order = np.argsort(levels, kind="stable")
    levels = levels[order]
    K = [K[i] for i in order]
    m = np.array([m[i] for i in order])
    return levels, K, m


def _best_band(levels, K, fs, bw_min):
    """``(kurtosis, (level index, band index))`` of the most impulsive band no narrower than
    ``bw_min``."""
    best, where = -np.inf, (0, 0)
    for i, (lev, k) in enumerate(zip(levels, K)):
        bw = fs / 2.0 / k.size
        if bw < bw_min * (1 - 1e-9):
            continue
        # not the first and last band of a level: their short quasi-analytic filters reach
        # over 0 Hz (fs/2) into the band's mirror image, so even white noise reads a
        # kurtosis far above 0 there (z about 14 at level 1 for 48000 samples)
        cand = k if k.size == 1 else k[1:-1]
        if cand.size == 0:
            continue
        j = int(np.argmax(cand)) + (0 if k.size == 1 else 1)
        if k[j] > best + 1e-12:                   # ties: the wider band (lower level)
            best, where = float(k[j]), (i, j)
    return best, where


def cepstral_prewhiten(x):
    """Cepstral pre-whitening: the signal with its amplitude spectrum set to one.

    ``irfft(X / |X|)``, the simplest form of the real-cepstrum liftering of Sawalhi & Randall
    (all quefrencies but zero removed), used by Smith & Randall's CWRU benchmark before the
    envelope analysis of the whole band: discrete tones, their harmonics and the resonances'
    shapes lose their weight, the impulses (whose phases line up) remain.  The result is
    scaled to the input's RMS.

    Parameters
    ----------
    x : array_like
        Real 1-D signal.

    Returns
    -------
    ndarray

    Examples
    --------
    >>> import numpy as np
    >>> x = np.zeros(64); x[10] = 1.0          # an impulse is white already
    >>> y = cepstral_prewhiten(x)
    >>> int(np.argmax(np.abs(y)))
    10
    """
    x = _signal_1d(x, "x", 4)
    x = x - x.mean()
    X = np.fft.rfft(x)
    mag = np.abs(X)
    ok = mag > mag.max() * 1e-12
    Y = np.zeros_like(X)
    Y[ok] = X[ok] / mag[ok]
    Y[0] = 0.0
    y = np.fft.irfft(Y, x.size)
    s = y.std()
    return y * (x.std() / s) if s > 0 else y


# ----------------------------------------------------------------------------------- verdict

@dataclass
class Diagnosis:
    """The verdict of :func:`diagnose` and everything it rests on.

    Attributes
    ----------
    fault : str
        ``outer``, ``inner``, ``ball``, ``cage`` or ``none``.
    confidence : str
        ``clear``, ``partial`` or ``not diagnosable`` (rule: :data:`RULES`).
    reason : str
        One sentence: why.
    evidence : dict
        Per family (``BPFO``, ``BPFI``, ``BSF``, ``FTF``): ``harmonics`` and ``sidebands``
        present (label, freq_hz, snr_db), ``n_harmonics`` present among the first
        ``n_eval``, ``fundamental`` (bool), ``score``, ``pattern`` (``clear``, ``partial``
        or ``none``).
    impulsive : bool
    kurtosis, kurtosis_threshold : float
        Spectral kurtosis of the demodulation band and the :func:`sk_threshold` it beats.
    band : (float, float)
        Demodulation band, Hz.
    band_source : str
        ``kurtogram`` or ``given``.
    prewhitened : bool
    lines : list of dict
        Significant labelled lines of the SES (:func:`bearing_cy.signals.spectra.peak_table`).
    f, A : ndarray
        The squared envelope spectrum (0-pk, signal units squared) up to ``fmax``.
    kurtogram : Kurtogram or None
    freqs : dict
    prominence_db : float
    """

    fault: str
    confidence: str
    reason: str
    evidence: dict
    impulsive: bool
    kurtosis: float
    kurtosis_threshold: float
    band: tuple
    band_source: str
    prewhitened: bool
    lines: list
    f: np.ndarray
    A: np.ndarray
    kurtogram: Optional[Kurtogram]
    freqs: dict
    prominence_db: float
    bands: list = field(default_factory=list)
    faults: list = field(default_factory=list)
    band_metrics: list = field(default_factory=list)

    def to_dict(self) -> dict:
        """JSON-ready summary: verdict, rule, evidence, band, lines (no arrays)."""
        return {
            "fault": self.fault, "confidence": self.confidence, "reason": self.reason,
            "impulsive": bool(self.impulsive), "spectral_kurtosis": float(self.kurtosis),
            "kurtosis_threshold": float(self.kurtosis_threshold),
            "band_hz": [float(self.band[0]), float(self.band[1])],
            "band_source": self.band_source, "prewhitened": bool(self.prewhitened),
            "prominence_db": float(self.prominence_db),
            "kurtogram": None if self.kurtogram is None else self.kurtogram.to_dict(),
            "faults": self.faults,
            "evidence": self.evidence,
            "band_metrics": self.band_metrics,
            "lines": self.lines,
            "spectrum": "squared envelope spectrum, 0-pk amplitude, signal units squared",
        }

    def __repr__(self):
        """The verdict and its evidence in a few lines (:meth:`summary`); the arrays stay in
        the attributes (``f``, ``A``, ``kurtogram``)."""
        return (f"Diagnosis({self.fault!r}, {self.confidence!r}; {len(self.lines)} lines, band "
                f"{self.band[0]:.0f}-{self.band[1]:.0f} Hz)\n" + self.summary())

    def summary(self) -> str:
        """A few lines of text, the verdict first."""
        out = [f"diagnosis: {self.fault} ({self.confidence}): {self.reason}"]
        out.append(f"  demodulation band {self.band[0]:.0f}-{self.band[1]:.0f} Hz "
                   f"({self.band_source}{', pre-whitened' if self.prewhitened else ''}), "
                   f"spectral kurtosis {self.kurtosis:.3g} (impulsive above "
                   f"{self.kurtosis_threshold:.3g})")
        for fam in ("BPFO", "BPFI", "BSF", "FTF"):
            ev = self.evidence[fam]
            if not ev["harmonics"] and not ev["sidebands"]:
                continue
            hs = ", ".join(f"{r['label']} {r['snr_db']:.0f} dB" for r in ev["harmonics"])
            sb = ", ".join(f"{r['label']} {r['snr_db']:.0f} dB" for r in ev["sidebands"])
            comb = f"depth {ev['modulation_depth']:.2f}" + (
                f", smoothness {ev['rho']:.2g}" if ev["rho"] is not None else "")
            if fam == "BPFO" and ev.get("impact_ratio") is not None:
                comb += f", impact ratio {ev['impact_ratio']:.2g}"
            out.append(f"  {_FAULT_OF[fam]:<5} ({fam}): {ev['pattern']}"
                       + ("" if ev["fault_like"] or ev["pattern"] == "none" else " (not fault-like)")
                       + f", score {ev['score']:.0f} ({comb}); {hs or 'no harmonic'}"
                       + (f"; sidebands {sb}" if sb else ""))
        return "\n".join(out)


def _empty_evidence(fam, fq):
    return {"fault": _FAULT_OF[fam], "frequency_hz": float(fq[fam.lower()]),
            "comb_fundamental_hz": 0.0, "slip": 0.0, "n_eval": 0, "harmonics": [],
            "sidebands": [], "n_harmonics": 0, "fundamental": False, "score": 0.0,
            "raw_score": 0.0, "pattern": "none", "alias": False, "modulation_depth": 0.0,
            "cyclic_content": 0.0, "rho": None, "impulsive_comb": False, "fault_like": False}


def _why_not(e):
    """Why a patterned family is not fault-like, in words."""
    if not e["impulsive_comb"]:
        return (f"a smooth modulation, not impacts (cyclic content {e['cyclic_content']:.2g} "
                f"= {e['rho']:.2g} x the kurtosis > {RHO_MAX:g} x)" if e["rho"] is not None
                else "a smooth modulation, not impacts (no excess kurtosis)")
    q, r = e.get("impact_ratio"), e.get("ball_pass_ratio")
    return (f"within a healthy bearing's ball-pass vibration (impact ratio {q:.2g} < "
            f"{IMPACT_RATIO_MIN:g}: comb power {r:.2g} x that of the 1-5 x BPFO lines"
            + (f", smoothness {e['rho']:.2g}" if e["rho"] is not None and e["rho"] > 1 else "")
            + ")")


# ------------------------------------------------------------------------- comb hypotheses

#: The slip window of a comb's fundamental, relative to its nominal value: rolling elements
#: lag the kinematic speed by a few tenths of a per cent to a few per cent (slip), and a
#: tachometer reads the speed to a fraction of a per cent; -3 % ... +1 % (issue 21).
SLIP_WINDOW = (-0.03, 0.01)
#: The inner race turns with the shaft: when the balls slip by s, it meets them s x BPFO more
#: often, so its comb moves up (+1.3 % at 2 % slip on a 6205): its window is -1 % ... +2 %.
SLIP_WINDOW_INNER = (-0.01, 0.02)
#: A harmonic's tolerance grows with its order ``k``: ``TOL_BINS`` bins plus
#: ``HARMONIC_TOL * k * F`` (the speed wanders during the record and the impacts jitter, so a
#: comb fitted with one slip still scatters by a few tenths of a per cent per line).
HARMONIC_TOL = 0.003
TOL_BINS = 1.5
#: The shaft comb (k x fr) is read off the tachometer: a narrow window, the same tolerance law.
SHAFT_SLIP = 0.005
SHAFT_TOL = 0.001
#: What each fitted quantity costs the comb that fits it, dB: a line's position inside its
#: tolerance window is a free parameter (the largest of w noise bins is biased upward), and so
#: is the comb's slip.  A hypothesis's score is the sum over its present lines of
#: weight x (snr_db - LINE_PENALTY_DB), less SLIP_PENALTY_DB for its slip.
LINE_PENALTY_DB = 6.0
#: ... and the comb's freedom as a whole (its slip, its tolerances, its sidebands) is priced by
#: the spectrum itself: the same comb fitted at fundamentals off every nominal value, 0.75 -
#: 0.93 and 1.07 - 1.3 x nominal, scores by chance (a dense spectrum of many lines fits any
#: comb a little).  Their median is taken off the comb's score; a comb is significant when it
#: scores above the NULL_QUANTILE of them (better than all but the best tenth).
NULL_RATIOS = tuple(np.r_[np.linspace(0.75, 0.93, 12), np.linspace(1.07, 1.3, 12)])
NULL_QUANTILE = 0.9
#: A comb that keeps less than this share of its score once the lines of the combs ranked above
#: it are taken away is a subset or an alias of them: it loses.
ALIAS_KEEP = 0.5
#: The comparison rule: confidence 'clear' needs the comb's score to be at least CLEAR_RATIO x
#: that of any comb that shares lines with it (its rival for those lines), 'partial'
#: PARTIAL_RATIO x; within PARTIAL_RATIO of each other two rivals are not told apart.
CLEAR_RATIO = 2.0
PARTIAL_RATIO = 1.5
#: A second fault is called when its comb scores at least this share of the first's.
SECONDARY_SHARE = 0.35
#: Highest harmonic a comb claims lines for (labels), beyond the ones it is judged on.
_N_CLAIM = 12


@dataclass
class _Comb:
    """A fitted comb: its family, fundamental (Hz, after slip), slip, the lines it claims and
    the score they give it."""
    family: str
    nominal: float
    F: float = 0.0
    slip: float = 0.0
    lines: list = field(default_factory=list)     # (peak index, label, harmonic, sideband, weight)
    score: float = 0.0
    raw_score: float = 0.0
    n_eval: int = 5
    slots: list = field(default_factory=list)     # (centre, tol, label, k, s, weight, scored)
    pattern: str = "none"
    raw_pattern: str = "none"
    null: float = 0.0
    null0: float = 0.0
    bar: float = 0.0
    significant: bool = False
    raw_significant: bool = False
    alias: bool = False
    accepted: bool = False


def _comb_slots(fam, F, fq, f_use, df, n_eval):
    """The line positions of a comb of fundamental F: (centre, tolerance, label, harmonic,
    signed sideband, weight, scored).  Scored lines are those the comb is judged on: the
    first ``n_eval`` harmonics and their required sidebands; the others only take labels."""
    out = []
    tol_frac = SHAFT_TOL if fam == "fr" else HARMONIC_TOL
    scale = F / fq[{"BPFO": "bpfo", "BPFI": "bpfi", "BSF": "bsf", "FTF": "ftf",
                    "fr": "fr"}[fam]] / (2.0 if fam == "BSF" else 1.0)

    def tol(order_hz):
        return TOL_BINS * df + tol_frac * order_hz

    if fam == "BSF":
        # judged on 2 x BSF (the data centre's ball-defect frequency): its harmonics are the
        # even BSF multiples; the odd ones (a ball strikes both races) and the +- FTF cage
        # modulation are supporting lines
        bsf, ftf = F / 2.0, fq["ftf"] * scale
        if ftf <= f_use:                  # the cage's modulation of the ball's impacts
            out.append((ftf, tol(ftf), "1xFTF", 0, 0, 0.0, True))
        for m in range(1, 2 * _N_CLAIM + 1):
            c = m * bsf
            if c > f_use:
                break
            k = m // 2
            even = m % 2 == 0
            scored = even and k <= n_eval
            out.append((c, tol(c), f"{m}xBSF", m, 0, 1.0 if even else 0.0, scored or
                        (m <= 2 * n_eval)))
            if even:
                for sgn in (-1, 1):
                    cs = c + sgn * ftf
                    if 0 < cs <= f_use:
                        out.append((cs, tol(c) + tol_frac * ftf,
                                    f"{m}xBSF{'+' if sgn > 0 else '-'}1xFTF", m, sgn, 0.5,
                                    scored))
        return out
    nmax = _N_CLAIM if fam != "fr" else MAX_HARMONICS_FR
    if fam == "FTF":
        nb = max(2, int(round(fq["bpfo"] / fq["ftf"])))
        nmax = min(nmax, nb - 1)          # the N_b-th cage harmonic is the ball-pass line
    for k in range(1, nmax + 1):
        c = k * F
        if c > f_use:
            break
        scored = k <= n_eval
        out.append((c, tol(c), f"{k}x{fam}", k, 0, 1.0, scored))
        if fam == "BPFO":
            # none required; an outer-race comb may carry the cage's and the shaft's
            # modulation (a fault outside the load zone, a bent shaft)
            for sname, sp in (("FTF", fq["ftf"] * scale), ("fr", fq["fr"])):
                for sgn in (-1, 1):
                    cs = c + sgn * sp
                    if 0 < cs <= f_use:
                        out.append((cs, tol(c) + tol_frac * sp,
                                    f"{k}xBPFO{'+' if sgn > 0 else '-'}1x{sname}", k,
                                    sgn * (1 if sname == "fr" else 100), 0.5, scored))
        if fam == "BPFI":
            fr = fq["fr"]
            for m in (1, 2):
                for sgn in (-1, 1):
                    cs = c + sgn * m * fr
                    if 0 < cs <= f_use:
                        out.append((cs, tol(c) + tol_frac * m * fr,
                                    f"{k}xBPFI{'+' if sgn > 0 else '-'}{m}xfr", k, sgn * m,
                                    0.5, scored))
    return out


MAX_HARMONICS_FR = 50


def _fill(slots, pf, psnr, free):
    """Assign to each slot the strongest free line within its tolerance (a line fills one
    slot: carriers first, in slot order); sidebands count only with their carrier.  Returns
    (score, [(slot index, line index)])."""
    used, got, carriers = set(), [], set()
    order = sorted(range(len(slots)), key=lambda i: (slots[i][4] != 0, i))
    for i in order:
        c, t, label, k, s, w, scored = slots[i]
        if s != 0 and k not in carriers:
            continue
        a = np.searchsorted(pf, c - t, "left")
        b = np.searchsorted(pf, c + t, "right")
        best, bj = -1.0, -1
        for j in range(a, b):
            if free[j] and j not in used and psnr[j] > best:
                best, bj = psnr[j], j
        if bj < 0:
            continue
        used.add(bj)
        got.append((i, bj))
        if s == 0:
            carriers.add(k)
    score = sum(slots[i][5] * (psnr[j] - LINE_PENALTY_DB) for i, j in got if slots[i][6])
    return score, got


def _fit(fam, nominal, fq, f_use, df, pf, psnr, free, n_eval, coarse=1.0):
    """The comb of ``fam`` that scores most over the slip window (one slip for all its lines)."""
    lo, hi = ((-SHAFT_SLIP, SHAFT_SLIP) if fam == "fr" else
              SLIP_WINDOW_INNER if fam == "BPFI" else SLIP_WINDOW)
    n_top = max(1, min(n_eval, int(f_use // max(nominal, 1e-300))))
    step = coarse * 0.5 * df / (max(n_top, 1) * nominal)
    n = int(min(4001, max(3, math.ceil((hi - lo) / step) + 1)))
    grid = np.unique(np.concatenate([np.linspace(lo, hi, n), [0.0]]))
    best = None
    for e in grid:
        F = nominal * (1.0 + e)
        slots = _comb_slots(fam, F, fq, f_use, df, n_eval)
        sc, got = _fill(slots, pf, psnr, free)
        # ties go to the smaller slip
        key = (round(sc, 9), -abs(e))
        if best is None or key > best[0]:
            best = (key, e, F, slots, got, sc)
    _, e, F, slots, got, sc = best
    return e, F, slots, got, sc


def _pattern(fam, comb, pf, psnr):
    """clear / partial / none, from the comb's present scored lines (module RULES)."""
    if fam == "BSF":
        hs = {s[3] // 2 for (i, _) in comb.lines for s in [comb.slots[i]]
              if s[4] == 0 and s[3] > 0 and s[3] % 2 == 0 and s[6]}
    else:
        hs = {comb.slots[i][3] for (i, _) in comb.lines
              if comb.slots[i][4] == 0 and comb.slots[i][6]}
    side = [i for (i, _) in comb.lines if comb.slots[i][4] != 0 and comb.slots[i][6]]
    fundamental = 1 in hs
    need = min(3, comb.n_eval)
    needs_sb = fam in ("BPFI", "BSF")
    if fundamental and len(hs) >= need and (side or not needs_sb):
        return "clear", hs, side, fundamental
    if (fundamental and (len(hs) >= 2 or side)) or len(hs) >= 3:
        return "partial", hs, side, fundamental
    return "none", hs, side, fundamental


def _comb_amplitudes(f, A, fl, slots, f_use):
    """SES amplitude (main-lobe power less the noise, :func:`line_amplitude`) at each of a
    comb's slots in the band, each bin counted once: {label: amplitude}."""
    amp, used = {}, set()
    step = float(f[1] - f[0]) if f.size > 1 else 1.0
    for c, t, label, k, s, w, scored in slots:
        if c > f_use:
            continue
        sel = np.flatnonzero((f >= c - t) & (f <= c + t))
        if sel.size == 0:
            continue
        kk = int(sel[np.argmax(A[sel])])
        j = [i for i in range(max(kk - 2, 0), min(kk + 3, f.size)) if i not in used]
        used.update(j)
        amp[label] = (line_amplitude(f[j], A[j], f[j[0]] - step, f[j[-1]] + step, fl[j])
                      if j else 0.0)
    return amp


def _ball_pass_ratio(x, fs, fq, F, A1):
    """In-band power of the BPFO comb, A_SES(1xBPFO) / 4 (``A1``), over the power of the
    record's raw lines at 1-5 x the fitted ball-pass frequency ``F``; inf when the record
    has no ball-pass line."""
    pc = A1 / 4.0
    if pc <= 0.0:
        return 0.0
    fr_, Ar = amplitude_spectrum(x, fs)
    flr = line_floor(Ar)
    w = max(0.05 * fq["fr"], 1.5 * float(fr_[1] - fr_[0]))
    pv = sum(0.5 * line_amplitude(fr_, Ar, k * F - w, k * F + w, flr) ** 2 for k in range(1, 6)
             if k * F + w < fr_[-1])
    return math.inf if pv <= 0.0 else float(pc / pv)


def band_metrics(f, A, fq, combs, fmax):
    """The fault-band metrics of a squared envelope spectrum, in the manner of MATLAB's
    ``faultBandMetrics``: for each family's first harmonics (centred on the fitted comb,
    width 0.1 fr as ``bearingFaultBands``), the peak amplitude and its frequency, the band
    RMS and the band's share of the spectrum's power up to ``fmax``."""
    rows = []
    if f.size < 2:
        return rows
    step = float(f[1] - f[0])
    enbw = 1.5                                  # hann, bins
    P = A * A / 2.0 / enbw
    keep = (f > 0) & (f <= fmax)
    total = float(P[keep].sum())
    half = max(0.05 * fq["fr"], step)
    for fam in ("BPFO", "BPFI", "BSF", "FTF"):
        c = combs[fam]
        F = c.F if c.F > 0 else c.nominal
        for k in range(1, c.n_eval + 1):
            cen = k * F
            if cen > fmax:
                break
            sel = np.flatnonzero((f >= cen - half) & (f <= cen + half))
            if sel.size == 0:
                continue
            j = int(sel[np.argmax(A[sel])])
            pb = float(P[sel].sum())
            lab = f"{2 * k}xBSF" if fam == "BSF" else f"{k}x{fam}"
            rows.append({"family": fam, "fault": _FAULT_OF[fam], "band": lab,
                         "centre_hz": float(cen), "lo_hz": float(cen - half),
                         "hi_hz": float(cen + half), "peak_hz": float(f[j]),
                         "peak_amplitude": float(A[j]), "band_rms": math.sqrt(pb),
                         "power_ratio": pb / total if total > 0 else 0.0})
    return rows


_FAMS = ("BPFO", "BPFI", "BSF", "FTF")


def _hypotheses(f, A, fq, f_use, prom, floor_bins):
    """Fit every comb to the significant lines, then take their lines in rank order: each
    comb, refitted on the lines the combs ranked above it left, claims its lines if it still
    has a pattern and is no alias.  Returns (peaks, combs, claim, rivals)."""
    pk = significant_lines(f, A, prom, floor_bins=floor_bins)
    order = np.argsort(pk["freq_hz"], kind="stable")
    pf, psnr = pk["freq_hz"][order], pk["snr_db"][order]
    pbin, pamp = pk["bin"][order], pk["amplitude"][order]
    df = float(f[1] - f[0])
    nominal = {"BPFO": fq["bpfo"], "BPFI": fq["bpfi"], "BSF": 2.0 * fq["bsf"], "FTF": fq["ftf"],
               "fr": fq["fr"]}
    free = np.ones(pf.size, bool)
    combs, raw_sets = _first_fits(nominal, fq, f_use, df, pf, psnr, free)
    # the fault combs by their score, then the shaft's lines (a tachometer's comb explains
    # what no fault comb took; first, it would take 5 x BPFO = 17.9 fr on a 6205)
    # the cage's lines are also those of every modulation a ball carries: it claims last
    rank = sorted(_FAMS, key=lambda k: -combs[k].raw_score) + ["fr"]
    claim = {}
    for fam in rank:
        c = combs[fam]
        e, F, slots, got, sc = _fit(fam, c.nominal, fq, f_use, df, pf, psnr, free, c.n_eval)
        c.F, c.slip, c.slots, c.lines = F, e, slots, got
        if fam != "fr" and not free.all():
            # the chance score on the lines left to it
            nulls = [_fit(fam, c.nominal * r, fq, f_use, df, pf, psnr, free, c.n_eval,
                          coarse=3.0)[4] for r in NULL_RATIOS]
            c.null = float(np.median(nulls)) if nulls else 0.0
            c.bar = float(np.quantile(nulls, NULL_QUANTILE)) if nulls else 0.0
        c.significant = bool(got) and sc > c.bar
        c.score = max(0.0, sc - c.null) if got else 0.0
        if fam == "fr":
            c.accepted = bool(got)
        elif fam == "FTF" and any(
                (combs[o].accepted or (o == "BSF" and combs[o].raw_significant
                                       and _n_harmonics(combs[o]) >= 2))
                and any("FTF" in combs[o].slots[i][2] for i, _ in combs[o].lines)
                for o in _FAMS[:3]):
            # a comb found above carries the cage's modulation (+- FTF): the FTF lines are
            # that modulation, demodulated, not a cage fault. A ball comb does so even when it
            # ranks below the cage's: a pitted ball is carried round by the cage, so its
            # impacts are always modulated at FTF, while a cage fault makes no 2 x BSF comb
            # (two of its harmonics at least: one line and its sidebands can be FTF multiples)
            c.pattern, *_ = _pattern(fam, c, pf, psnr)
            c.alias, c.accepted = True, False
        else:
            c.pattern, *_ = _pattern(fam, c, pf, psnr)
            c.alias = bool(c.raw_score > 0 and c.score < ALIAS_KEEP * c.raw_score)
            c.accepted = (c.pattern != "none" and not c.alias and c.score > 0.0
                          and c.significant)
        if c.accepted:
            for i, j in got:
                free[j] = False
                claim[j] = (fam, i)
    rivals = _rivals(combs, raw_sets, fq, f_use, df, pf, psnr)
    peaks = {"freq_hz": pf, "snr_db": psnr, "bin": pbin, "amplitude": pamp}
    return peaks, combs, claim, rivals, rank


def _first_fits(nominal, fq, f_use, df, pf, psnr, free):
    """Every comb fitted on all the significant lines (``pf``, ``psnr``), with its chance
    score: ``(combs, the line indices each took)``."""
    combs, raw_sets = {}, {}
    for fam in _FAMS + ("fr",):
        n_max = _N_EVAL_CAGE if fam == "FTF" else (MAX_HARMONICS_FR if fam == "fr" else _N_EVAL)
        n_eval = max(1, min(n_max, int(math.floor(f_use / nominal[fam]))))
        c = _Comb(family=fam, nominal=nominal[fam], n_eval=n_eval)
        e, F, slots, got, sc = _fit(fam, nominal[fam], fq, f_use, df, pf, psnr, free, n_eval)
        if fam != "fr":
            # the chance score of this comb on this spectrum: the same comb, with the same
            # freedom, at fundamentals off every nominal value (NULL_RATIOS)
            nulls = [_fit(fam, nominal[fam] * r, fq, f_use, df, pf, psnr, free, n_eval,
                          coarse=3.0)[4] for r in NULL_RATIOS]
            c.null = float(np.median(nulls)) if nulls else 0.0
            c.null0 = c.null
            c.bar = float(np.quantile(nulls, NULL_QUANTILE)) if nulls else 0.0
            c.raw_significant = bool(got) and sc > c.bar
        c.raw_score = max(0.0, sc - c.null) if got else 0.0
        if fam != "fr":
            c.lines, c.slots = got, slots
            c.raw_pattern = _pattern(fam, c, pf, psnr)[0]
        c.F, c.slip, c.slots, c.lines = F, e, slots, got
        raw_sets[fam] = {j for _, j in got}
        combs[fam] = c
    return combs, raw_sets


def _rivals(combs, raw_sets, fq, f_use, df, pf, psnr):
    """Each fault comb's rivals: refitted without a comb's lines (as it first fitted them),
    it keeps less than ALIAS_KEEP of its score."""
    rivals = {k: [] for k in _FAMS}
    for k in _FAMS:
        ck = combs[k]
        if ck.raw_score <= 0:
            continue
        for r in _FAMS:
            if r == k or not (raw_sets[k] & raw_sets[r]):
                continue
            fr_ = np.ones(pf.size, bool)
            fr_[list(raw_sets[r])] = False
            sc = _fit(k, ck.nominal, fq, f_use, df, pf, psnr, fr_, ck.n_eval)[4]
            if sc - ck.null0 < ALIAS_KEEP * ck.raw_score:
                rivals[k].append(r)
    return rivals


def _n_harmonics(c):
    """The ball comb's harmonics among its fitted lines: the even BSF multiples (2 x BSF and
    its multiples), neither the odd ones, nor FTF, nor sidebands."""
    return sum(1 for i, _ in c.lines
               if c.slots[i][4] == 0 and c.slots[i][3] > 0 and c.slots[i][3] % 2 == 0)


def _line_rows(peaks, combs, claim, faults):
    """The significant lines, labelled after the verdict: a line of a fault found takes its
    comb's label; a line of the shaft comb ``kxfr``; a line of a ball-pass comb that is no
    fault ``kxVC`` (the varying compliance, N_b FTF, as the sweep names it); every other
    line is labelled by its frequency alone (family None)."""
    rows = []
    for j in np.argsort(-peaks["amplitude"], kind="stable"):
        fk = float(peaks["freq_hz"][j])
        lab, fam, h, s = f"{fk:.1f} Hz", None, 0, 0
        if j in claim:
            cf, i = claim[j]
            slot = combs[cf].slots[i]
            if cf in faults:
                lab, fam, h, s = slot[2], cf, slot[3], (slot[4] if abs(slot[4]) < 100 else slot[4] // 100)
            elif cf == "fr":
                lab, fam, h = slot[2], "fr", slot[3]
            elif cf == "BPFO" and slot[4] == 0:
                lab, fam, h = f"{slot[3]}xVC", "VC", slot[3]
        rows.append({"label": lab, "family": fam, "harmonic": int(h), "sideband": int(s),
                     "freq_hz": fk, "amplitude": float(peaks["amplitude"][j]),
                     "snr_db": float(peaks["snr_db"][j])})
    return rows


def _evidence(fam, c, peaks, stats, bp, fq):
    pf, psnr, pamp = peaks["freq_hz"], peaks["snr_db"], peaks["amplitude"]
    pattern, hs, side, fundamental = _pattern(fam, c, pf, psnr)
    if not c.accepted:
        pattern = "none"
    keep = lambda i, j: {"label": c.slots[i][2], "freq_hz": float(pf[j]),
                         "amplitude": float(pamp[j]), "snr_db": float(psnr[j])}
    harm = [keep(i, j) for i, j in sorted(c.lines, key=lambda q: c.slots[q[0]][0])
            if c.slots[i][4] == 0 and c.slots[i][3] > 0]
    sb = [keep(i, j) for i, j in sorted(c.lines, key=lambda q: c.slots[q[0]][0])
          if c.slots[i][4] != 0 or c.slots[i][3] == 0]
    m1, I, rho = stats
    impulsive_comb = bool(rho <= RHO_MAX)
    q = bp / max(1.0, rho) ** 2
    above = bool(q >= IMPACT_RATIO_MIN) if fam == "BPFO" else True
    ev = {"fault": _FAULT_OF[fam], "frequency_hz": float(fq[fam.lower()]),
          "comb_fundamental_hz": float(c.F), "slip": float(c.slip), "n_eval": c.n_eval,
          "harmonics": harm, "sidebands": sb, "n_harmonics": len(hs),
          "fundamental": bool(fundamental), "score": float(c.score),
          "raw_score": float(c.raw_score), "pattern": pattern, "raw_pattern": c.raw_pattern,
          "alias": bool(getattr(c, "alias", False)),
          "modulation_depth": m1, "cyclic_content": I,
          "rho": rho if math.isfinite(rho) else None, "impulsive_comb": impulsive_comb,
          "fault_like": bool(pattern != "none" and impulsive_comb and above)}
    if fam == "BPFO":
        ev["ball_pass_ratio"] = bp if math.isfinite(bp) else None
        ev["impact_ratio"] = q if math.isfinite(q) else None
        ev["above_healthy"] = above
    return ev


def _verdict(ev, rivals, impulsive, kurt, thr):
    """(fault, confidence, reason, faults): the verdict by the rule of :data:`RULES`."""
    ks = f"spectral kurtosis {kurt:.3g} {'>' if impulsive else '<='} {thr:.3g}"
    patterned = [k for k in sorted(_FAMS, key=lambda k: -ev[k]["score"])
                 if ev[k]["pattern"] != "none"]
    if not impulsive:
        odd = [k for k in patterned if k != "BPFO"]
        if odd:
            return "none", "not diagnosable", (
                f"not impulsive ({ks}) although the {odd[0]} comb shows a pattern"), []
        extra = (" (ball-pass lines without impulsiveness: the varying compliance of a "
                 "healthy bearing)" if "BPFO" in patterned else "")
        return "none", "clear", f"not impulsive ({ks}){extra}", []
    cands = [k for k in patterned if ev[k]["fault_like"]]
    if not cands:
        if patterned == ["BPFO"]:
            return "none", "clear", (
                f"impulsive ({ks}), but the BPFO comb is " + _why_not(ev["BPFO"])), []
        if patterned:
            return "none", "not diagnosable", (
                f"impulsive ({ks}); the {patterned[0]} comb is " + _why_not(ev[patterned[0]])), []
        return "none", "not diagnosable", f"impulsive ({ks}) but no fault family's comb", []
    faults = []
    for k in cands:
        e = ev[k]
        # its rivals: the combs that wanted the same lines and are not found on their own
        riv = [r for r in rivals[k] if r not in patterned]
        r = max(riv, key=lambda q: ev[q]["raw_score"]) if riv else None
        s0, s1 = e["raw_score"], (ev[r]["raw_score"] if r else 0.0)
        if s1 > 0 and s0 < PARTIAL_RATIO * s1:
            conf = "not diagnosable"
            why = (f"the {r} comb needs the same lines and scores as much or nearly "
                   f"({s0:.0f} against {s1:.0f}, under {PARTIAL_RATIO:g} x)")
        else:
            conf = "clear" if e["pattern"] == "clear" and s0 >= CLEAR_RATIO * s1 else "partial"
            why = (f"{e['n_harmonics']} of the first {e['n_eval']} harmonics"
                   + (f" and {len(e['sidebands'])} sideband(s)" if e["sidebands"] else "")
                   + f" (slip {100 * e['slip']:+.2f} %), score {e['score']:.0f}"
                   + (f" against {s1:.0f} for the {r} comb on the same lines" if r else "")
                   + f"; modulation depth {e['modulation_depth']:.2f}")
        faults.append({"fault": _FAULT_OF[k], "family": k, "confidence": conf,
                       "score": e["score"], "fundamental_hz": e["comb_fundamental_hz"],
                       "slip": e["slip"], "rival": r, "reason": why})
    found = [x for x in faults if x["confidence"] != "not diagnosable"]
    # a stronger comb that is no fault (a ball-pass comb within a healthy bearing's
    # vibration, a smooth modulation) leaves a weaker fault comb undecided: its lines may be
    # that comb's intermodulation
    strong = [k for k in patterned if not ev[k]["fault_like"]]
    if found and strong:
        k = strong[0]
        s_top = max(x["score"] for x in found)
        if s_top < PARTIAL_RATIO * ev[k]["score"]:
            x = max(found, key=lambda q: q["score"])
            return "none", "not diagnosable", (
                f"impulsive ({ks}); the strongest comb, {k} (score {ev[k]['score']:.0f}), is "
                f"{_why_not(ev[k])}, and the {x['family']} comb (score {x['score']:.0f}) is "
                f"not {PARTIAL_RATIO:g} x stronger"), []
    # a second fault explains a fair share of what the first does, or it is not called
    if found:
        s_top = max(x["score"] for x in found)
        found = [x for x in found if x["score"] >= SECONDARY_SHARE * s_top]
    if not found:
        x = faults[0]
        return "none", "not diagnosable", f"impulsive ({ks}); {x['family']}: {x['reason']}", []
    rank = {"clear": 0, "partial": 1}
    found.sort(key=lambda x: (rank[x["confidence"]], -x["score"]))
    top = found[0]
    more = (f"; also {', '.join(x['fault'] + ' (' + x['confidence'] + ')' for x in found[1:])}"
            if len(found) > 1 else "")
    return top["fault"], top["confidence"], (
        f"impulsive ({ks}); {top['family']}: {top['reason']}{more}"), found


def _checked_freqs(freqs):
    """The fault frequencies ``fr, ftf, bsf, bpfo, bpfi`` of ``freqs``, lower-case keys, each
    a positive number (Hz)."""
    fq = {str(k).lower(): v for k, v in dict(freqs).items()}
    for k in ("fr", "ftf", "bsf", "bpfo", "bpfi"):
        if k not in fq:
            raise ValueError(f"freqs must give {k!r} (Hz)")
        fq[k] = _positive_freq(fq[k], f"freqs[{k!r}]")
    return fq


def _demodulation_band(y, fs, fq, band, nlevel, min_bandwidth):
    """``(band, source, kurtogram, kurtosis, threshold)``: the band given, or the fast
    kurtogram's (no narrower than three times the highest fault rate)."""
    if band is not None:
        band = check_band(band, fs)
        kurt, m = band_kurtosis(y, fs, band)
        return band, "given", None, kurt, sk_threshold(m)
    if min_bandwidth is None:
        min_bandwidth = min(3.0 * max(fq["bpfi"], fq["bpfo"], 2.0 * fq["bsf"]), fs / 4.0)
    kg = kurtogram(y, fs, nlevel, min_bandwidth=min_bandwidth)
    return kg.band, "kurtogram", kg, kg.kurtosis, kg.threshold


def _family_evidence(x, y, fs, band, f, A, fq, combs, peaks, f_use):
    """Each family's evidence: its comb's lines against the band's energy and kurtosis."""
    K_e, _, E0 = _band_stats(y, fs, band)
    fl = line_floor(A)
    ev = {}
    for fam in _FAMS:
        c = combs[fam]
        amp = _comb_amplitudes(f, A, fl, c.slots, f_use)
        I = sum(0.5 * (a / E0) ** 2 for a in amp.values()) if E0 > 0 else 0.0
        first = ("1xBSF", "2xBSF") if fam == "BSF" else (f"1x{fam}",)
        m1 = max((amp.get(lb, 0.0) for lb in first), default=0.0) / E0 if E0 > 0 else 0.0
        rho = I / K_e if K_e > 0 else (0.0 if I == 0.0 else math.inf)
        # the healthy expectation is read on the record as recorded (pre-whitening levels
        # the ball-pass lines with everything else)
        bp = (_ball_pass_ratio(x, fs, fq, c.F, amp.get("1xBPFO", 0.0))
              if fam == "BPFO" else 0.0)
        ev[fam] = _evidence(fam, c, peaks, (float(m1), float(I), float(rho)), bp, fq)
    return ev


def diagnose(x, fs, freqs, band=None, *, prewhiten=False, prominence_db=None, fmax=None,
             nlevel=None, min_bandwidth=None, floor_bins=None):
    """Is there a bearing fault in ``x``, and which one: the verdict with its evidence.

    Parameters
    ----------
    x : array_like
        The vibration record (acceleration is the usual), real 1-D, at least 256 samples.
    fs : float
        Sample rate, Hz.
    freqs : mapping
        ``fr, ftf, bsf, bpfo, bpfi`` in Hz (``Bearing.frequencies(omega_s)``).
    band : (float, float), optional
        Demodulation band, Hz; default: the fast kurtogram's (:func:`kurtogram`).
    prewhiten : bool, optional, keyword-only
        Cepstral pre-whitening first (:func:`cepstral_prewhiten`).
    prominence_db : float, optional, keyword-only
        Significance of a line (:func:`bearing_cy.signals.spectra.peak_table`, default 14 dB).
    fmax : float, optional, keyword-only
        Highest frequency of the SES searched, Hz (default ``min(fs / 2, 5 BPFI)``).
    nlevel, min_bandwidth : optional, keyword-only
        Passed to :func:`kurtogram`; ``min_bandwidth`` defaults to
        ``min(3 max(BPFI, BPFO, 2 BSF), fs / 4)``.
    floor_bins : int, optional, keyword-only
        Running-median floor width, bins.

    Returns
    -------
    Diagnosis

    Examples
    --------
    An outer-race fault of a 6205 at 1797 rpm: a 3 kHz resonance rung at BPFO, 1 % jitter,
    in noise:

    >>> import numpy as np
    >>> from bearing_cy.geometry import preset
    >>> fq = preset("skf6205").frequencies(1797 * 2 * np.pi / 60)
    >>> fs, rng = 12000.0, np.random.default_rng(1)
    >>> t = np.arange(12000) / fs
    >>> x = 0.2 * rng.normal(size=t.size)
    >>> for tk in np.arange(0, 1, 1 / fq["bpfo"]) + rng.normal(0, 0.01 / fq["bpfo"], 108):
    ...     s = t - tk
    ...     x += (s >= 0) * np.exp(-900 * np.abs(s)) * np.sin(2 * np.pi * 3000 * s)
    >>> d = diagnose(x, fs, fq)
    >>> d.fault, d.confidence
    ('outer', 'clear')
    >>> diagnose(rng.normal(size=12000), fs, fq).fault
    'none'
    """
    fs = _positive_rate(fs, "fs")
    x = _signal_1d(x, "x", 256)
    fq = _checked_freqs(freqs)
    fmax = min(fs / 2.0, 5.0 * fq["bpfi"]) if fmax is None else min(_positive_freq(fmax, "fmax"),
                                                                     fs / 2.0)
    y = cepstral_prewhiten(x) if prewhiten else x
    band, source, kg, kurt, thr = _demodulation_band(y, fs, fq, band, nlevel, min_bandwidth)
    impulsive = bool(kurt > thr)
    f, A = envelope_spectrum(y, fs, band=band, squared=True)
    keep = f <= fmax
    f, A = f[keep], A[keep]
    bands = spectrum_bands(fq, fmax)
    prom = check_prominence(prominence_db)
    # the envelope of a band of width B holds modulations up to B only
    f_use = min(fmax, band[1] - band[0])
    common = dict(impulsive=impulsive, kurtosis=float(kurt), kurtosis_threshold=float(thr),
                  band=(float(band[0]), float(band[1])), band_source=source,
                  prewhitened=bool(prewhiten), f=f, A=A, kurtogram=kg, freqs=fq,
                  prominence_db=prom, bands=bands)
    unresolved = _unresolved(f, fq, fs / x.size, fmax, band, f_use)
    if unresolved:
        return Diagnosis(fault="none", confidence="not diagnosable", reason=unresolved,
                         evidence={fam: _empty_evidence(fam, fq) for fam in _FAMS}, lines=[],
                         **common)
    peaks, combs, claim, rivals, _ = _hypotheses(f, A, fq, f_use, prom, floor_bins)
    ev = _family_evidence(x, y, fs, band, f, A, fq, combs, peaks, f_use)
    fault, conf, reason, faults = _verdict(ev, rivals, impulsive, kurt, thr)
    lines = _line_rows(peaks, combs, claim, {x["family"] for x in faults})
    return Diagnosis(fault=fault, confidence=conf, reason=reason, evidence=ev, lines=lines,
                     faults=faults, band_metrics=band_metrics(f, A, fq, combs, f_use), **common)


def _unresolved(f, fq, resolution, fmax, band, f_use):
    """Why the squared envelope spectrum ``f`` cannot resolve the fault frequencies (too
    short, too slow, or sampled far faster than the fault rates need: no comb can be fitted),
    or None when it can."""
    df = float(f[1] - f[0]) if f.size > 1 else math.inf
    lowest = min(fq["ftf"], fq["bpfo"], fq["bpfi"], 2.0 * fq["bsf"])
    if not (f.size < 16 or lowest < 2.0 * df or f_use < 2.0 * lowest):
        return None
    return (f"the squared envelope spectrum cannot resolve the fault frequencies: "
            f"{f.size} bin(s) of {resolution:.3g} Hz up to {fmax:.3g} Hz, the lowest "
            f"fault frequency {lowest:.3g} Hz, the band {band[1] - band[0]:.3g} Hz "
            f"wide (a longer record, or a rate nearer the fault's, is needed)")
