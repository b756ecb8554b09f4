"""Signal analysis for bearing vibration: decimation, spectra, envelope, fault bands, peaks.

Plain numpy in, numpy out; SI units (s, Hz, m/s) unless a name says otherwise
(``velocity_spectrum_mm_s``).  Nothing here imports the compiled model, so the
module can analyse measured signals (see :mod:`bearing_cy.signals.readers`) on its own.

The chain follows MODEL.md D8/D9:

1. :func:`decimate_to` brings a finely integrated signal to the instrument rate
   through an anti-alias FIR filter (never by picking samples);
2. :func:`amplitude_spectrum` / :func:`velocity_spectrum_mm_s` give the
   single-sided peak amplitude spectrum, corrected for the window's coherent gain;
3. :func:`envelope_spectrum` band-passes, demodulates (Hilbert) and transforms
   the envelope;
4. :func:`fault_bands` / :func:`spectrum_bands` build the fault bands (harmonics and
   sidebands in the style of MATLAB ``bearingFaultBands``) and :func:`peak_table`, the one
   line finder of the project, labels the *significant* lines only: a local maximum that
   stands ``prominence_db`` above the local median floor and is not the leakage of a
   stronger line; :func:`analyze_signal` does 3 and 4 in one call.

The verdict (which fault, with what evidence and confidence) and the band selection by the
fast kurtogram are in :mod:`bearing_cy.signals.diagnosis`.
"""

from __future__ import annotations

import functools
import math
import re
from fractions import Fraction
from typing import NamedTuple

import numpy as np
from scipy import ndimage as _ndi
from scipy import signal as _sig

from ..plumbing.validate import positive_freq as _positive_freq
from ..plumbing.validate import positive_rate as _positive_rate
from ..plumbing.validate import signal_1d as _signal_1d

__all__ = [
    "Band",
    "EnvelopeAnalysis",
    "FAULT_NAMES",
    "ENVELOPE_LO_CAP_HZ",
    "DEFAULT_PROMINENCE_DB",
    "significant_lines",
    "DEFAULT_FLOOR_BINS",
    "MAX_HARMONICS",
    "decimate_to",
    "decimation_factors",
    "amplitude_spectrum",
    "velocity_spectrum_mm_s",
    "default_envelope_band",
    "envelope_spectrum",
    "band_analytic",
    "fault_bands",
    "spectrum_bands",
    "line_floor",
    "line_amplitude",
    "peak_table",
    "top_peak",
    "analyze_signal",
]

#: Fault-frequency families known to :func:`fault_bands`, in output order for ties.
FAULT_NAMES = ("FTF", "BSF", "BPFO", "BPFI")

#: Upper limit (Hz) of the default envelope band's lower edge, see :func:`default_envelope_band`.
ENVELOPE_LO_CAP_HZ = 2000.0

#: Default significance of a spectral line, dB: its amplitude over the local median floor
#: (:func:`line_floor`); 14 dB is a factor 5 in amplitude.  Measured on white noise (1 s at
#: 12 kHz, squared envelope spectrum, the 98 bands of a 6205 at 1797 rpm up to 5 x BPFI):
#: a fault band got a label in 35 % of 150 records at 10 dB, 3 % at 12 dB, none at 14 dB.
DEFAULT_PROMINENCE_DB = 14.0

#: Default width of the running-median floor of :func:`line_floor`, bins (odd).
DEFAULT_FLOOR_BINS = 41

#: Most harmonics per family that :func:`spectrum_bands` builds, however low the speed.
MAX_HARMONICS = 50

# Anti-alias filter of decimate_to: flat (ripple 1e-4) up to 0.8 of the output
# Nyquist frequency, >= 80 dB down from the output Nyquist frequency on, so that
# nothing above fs_out/2 can alias into the band.
_DECIM_ATTEN_DB = 80.0
_DECIM_PASS_FRAC = 0.8
# Largest relative sample-rate error accepted from the rational approximation.
_DECIM_RATE_RTOL = 1e-4


class Band(NamedTuple):
    """A labelled frequency band (all frequencies in Hz).

    Attributes
    ----------
    label : str
        E.g. ``"1xBPFO"``, ``"2xBPFI+1xfr"``, ``"3xfr"``.
    centre : float
        Centre frequency, Hz.
    lo, hi : float
        Band edges, Hz (``hi - lo`` is the full width).
    family : str
        ``"FTF"``, ``"BSF"``, ``"BPFO"``, ``"BPFI"`` or ``"fr"`` (shaft harmonics).
        Sidebands carry the family of their carrier.
    """

    label: str
    centre: float
    lo: float
    hi: float
    family: str


class EnvelopeAnalysis(NamedTuple):
    """Result of :func:`analyze_signal`.

    Attributes
    ----------
    f : ndarray
        Frequency axis of the envelope spectrum, Hz.
    A : ndarray
        Envelope spectrum, peak amplitude in the units of the signal.
    table : list of dict
        :func:`peak_table` of ``A`` over ``bands``: the significant lines, strongest first.
    bands : list of Band
        The bands that were searched.
    band : tuple of float
        The band-pass ``(lo, hi)`` in Hz used before demodulation.
    """

    f: np.ndarray
    A: np.ndarray
    table: list
    bands: list
    band: tuple


# --------------------------------------------------------------------------- decimation


def decimation_factors(fs_in, fs_out):
    """``(up, down)`` of :func:`decimate_to` from ``fs_in`` to ``fs_out`` (Hz): checked before
    any data is read, so that a rate the instrument cannot be reached from is refused up front.

    Examples
    --------
    >>> decimation_factors(20000.0, 1000.0), decimation_factors(12500.0, 1000.0)
    ((1, 20), (2, 25))
    """
    fs_in = _positive_rate(fs_in, "fs_in")
    fs_out = _positive_rate(fs_out, "fs_out")
    if fs_out > fs_in:
        raise ValueError(
            f"fs_out must be in (0, fs_in] = (0, {fs_in:g}] Hz (this function only downsamples); "
            f"got fs_out = {fs_out:g} Hz"
        )
    if fs_out == fs_in:
        return 1, 1
    ratio = Fraction(fs_out / fs_in).limit_denominator(1000)
    up, down = ratio.numerator, ratio.denominator
    achieved = fs_in * up / down
    if up == 0 or abs(achieved - fs_out) > _DECIM_RATE_RTOL * fs_out:
        raise ValueError(
            f"fs_out = {fs_out:g} Hz: fs_out / fs_in = {fs_out / fs_in:.8g} is not close to a fraction "
            f"with denominator <= 1000 (best {up}/{down} gives {achieved:.8g} Hz); choose fs_out so that "
            f"fs_out / fs_in is such a fraction"
        )
    return up, down


def decimate_to(x, fs_in, fs_out, axis=-1):
    """Downsample ``x`` from ``fs_in`` to ``fs_out`` through an anti-alias filter.

    The rate change is the rational factor ``up/down =
    Fraction(fs_out / fs_in).limit_denominator(1000)`` applied by
    :func:`scipy.signal.resample_poly` with a linear-phase Kaiser FIR filter
    designed here: passband ripple 1e-4 (0.001 dB) up to ``0.4 fs_out``, at
    least 80 dB attenuation from ``fs_out / 2`` on, so no component above the
    output Nyquist frequency can alias.  The filter delay is compensated (output
    sample ``k`` is at time ``k / fs_out``, same origin as the input).  Content
    between ``0.4 fs_out`` and ``0.5 fs_out`` is partly attenuated; treat
    ``[0, 0.4 fs_out]`` as the usable band.  The mean is removed before padding
    and restored (``padtype="mean"``) so a static offset does not ring at the
    ends; the first and last ``~numtaps / (2 down)`` output samples still carry
    the edge transient of a finite record.

    Parameters
    ----------
    x : array_like
        Real signal; several signals may be stacked along other axes.
    fs_in : float
        Input sample rate, Hz (> 0).
    fs_out : float
        Output sample rate, Hz, ``0 < fs_out <= fs_in``.
    axis : int, optional
        Time axis of ``x``.

    Returns
    -------
    y : ndarray
        Decimated signal (float64), ``ceil(n * up / down)`` samples along ``axis``.

    Raises
    ------
    ValueError
        For non-positive rates, ``fs_out > fs_in``, or a ratio ``fs_out / fs_in``
        that no fraction with denominator <= 1000 matches within 1e-4 relative.

    Examples
    --------
    >>> import numpy as np
    >>> fs_in = 20000.0
    >>> t = np.arange(int(fs_in)) / fs_in
    >>> x = np.sin(2 * np.pi * 100 * t) + np.sin(2 * np.pi * 3300 * t)
    >>> y = decimate_to(x, fs_in, 1000.0)
    >>> y.shape
    (1000,)
    >>> # the 3.3 kHz tone is gone, the 100 Hz tone kept (away from the record ends)
    >>> t_out = np.arange(y.size) / 1000.0
    >>> bool(np.max(np.abs(y - np.sin(2 * np.pi * 100 * t_out))[100:-100]) < 1e-3)
    True
    """
    up, down = decimation_factors(fs_in, fs_out)
    fs_in, fs_out = float(fs_in), float(fs_out)
    x = np.asarray(x, dtype=np.float64)
    if x.ndim == 0 or x.shape[axis] == 0:
        raise ValueError("x must have at least one sample along axis")
    if fs_out == fs_in:
        return x.copy()
    if up == down:
        return x.copy()

    # Design at the upsampled rate; resample_poly scales by `up` itself.
    fs_up = fs_in * up
    nyq_up = fs_up / 2.0
    f_stop = fs_out / 2.0
    f_pass = _DECIM_PASS_FRAC * f_stop
    numtaps, beta = _sig.kaiserord(_DECIM_ATTEN_DB, (f_stop - f_pass) / nyq_up)
    numtaps |= 1  # odd length -> integer group delay, which resample_poly removes
    h = _sig.firwin(numtaps, 0.5 * (f_pass + f_stop), window=("kaiser", beta), fs=fs_up)
    return _sig.resample_poly(x, up, down, axis=axis, window=h, padtype="mean")


# --------------------------------------------------------------------------- spectra


def _window_array(window, n: int) -> np.ndarray:
    if isinstance(window, str) or isinstance(window, tuple):
        # fftbins=True: the periodic (DFT-even) window, whose coherent gain is exact on bins.
        return _sig.get_window(window, n, fftbins=True).astype(np.float64)
    w = np.asarray(window, dtype=np.float64)
    if w.shape != (n,):
        raise ValueError(f"window array must have the signal's length {n}; got shape {w.shape}")
    return w


def amplitude_spectrum(x, fs, window="hann", detrend=True):
    """Single-sided peak amplitude spectrum, corrected for the window's coherent gain.

    ``A = 2 |rfft(w x)| / sum(w)`` (the DC bin, and the Nyquist bin of an even
    length, are not doubled).  A sinusoid ``a sin(2 pi f0 t)`` with ``f0`` on a
    bin reads ``a`` at that bin for any window; off-bin it reads ``a`` less the
    window's scalloping loss (about 15 % for hann at half a bin, below 0.1 %
    for ``"flattop"``, which is the window to read amplitudes with).

    Parameters
    ----------
    x : array_like
        Real 1-D signal.
    fs : float
        Sample rate, Hz.
    window : str, tuple or array_like, optional
        Anything :func:`scipy.signal.get_window` accepts (``"hann"``,
        ``"flattop"``, ``"boxcar"``, ``("kaiser", 8.0)``, ...), used in its
        periodic form, or an array of ``len(x)`` weights.
    detrend : bool or {"constant", "linear"}, optional
        Remove the mean (``True`` / ``"constant"``) or a straight line
        (``"linear"``) before windowing, so a static offset does not leak
        through the window into the low bins.  ``False`` keeps the signal as is.

    Returns
    -------
    f : ndarray
        Frequencies ``k fs / N``, ``k = 0 .. N // 2``, Hz.
    A : ndarray
        Peak amplitude in the units of ``x``.

    Examples
    --------
    >>> import numpy as np
    >>> fs, n = 1000.0, 1000
    >>> t = np.arange(n) / fs
    >>> f, A = amplitude_spectrum(0.5 + 2.0 * np.sin(2 * np.pi * 50 * t), fs)
    >>> float(f[1] - f[0]), float(f[np.argmax(A)]), round(float(A.max()), 6)
    (1.0, 50.0, 2.0)
    """
    fs = _positive_rate(fs, "fs")
    x = _signal_1d(x, "x")
    if detrend is True:
        detrend = "constant"
    if detrend not in (False, None, "constant", "linear"):
        raise ValueError(f"detrend must be True, False, 'constant' or 'linear'; got {detrend!r}")
    if detrend:
        x = _sig.detrend(x, type=detrend)
    n = x.size
    w = _window_array(window, n)
    gain = w.sum()
    if not gain > 0.0:
        raise ValueError("window must have a positive sum (coherent gain)")
    A = np.abs(np.fft.rfft(w * x)) / gain
    # Single-sided: fold the negative frequencies onto the positive ones, except
    # where a bin is its own mirror (DC and, for even n, Nyquist).
    A[1:] *= 2.0
    if n % 2 == 0:
        A[-1] /= 2.0
    f = np.fft.rfftfreq(n, d=1.0 / fs)
    return f, A


def velocity_spectrum_mm_s(v, fs, window="hann"):
    """Amplitude spectrum of a velocity signal in m/s, returned in mm/s.

    Convenience for MODEL.md D9 (the paper reports velocity amplitudes in mm/s);
    same conventions as :func:`amplitude_spectrum`.

    Parameters
    ----------
    v : array_like
        Velocity, m/s, 1-D.
    fs : float
        Sample rate, Hz.
    window : str, tuple or array_like, optional
        See :func:`amplitude_spectrum`.

    Returns
    -------
    f : ndarray
        Frequency, Hz.
    A : ndarray
        Peak velocity amplitude, mm/s.

    Examples
    --------
    >>> import numpy as np
    >>> fs = 1000.0
    >>> t = np.arange(2000) / fs
    >>> f, A = velocity_spectrum_mm_s(1e-3 * np.sin(2 * np.pi * 80 * t), fs)
    >>> round(float(A[f == 80.0][0]), 6)  # 1 mm/s
    1.0
    """
    f, A = amplitude_spectrum(np.asarray(v, dtype=np.float64) * 1e3, fs, window=window)
    return f, A


# --------------------------------------------------------------------------- envelope


def default_envelope_band(fs):
    """Default band-pass of :func:`envelope_spectrum`, in Hz.

    ``lo = min(fs / 8, 2 kHz)``, ``hi = 3 fs / 8``.  The band scales with the
    sample rate for slow instruments (1 kHz -> 125-375 Hz, 12 kHz -> 1.5-4.5 kHz,
    which holds the drive-end resonances of CWRU 12 kHz data) and stops at
    ``3 fs / 8`` to stay clear of the acquisition anti-alias roll-off.  The
    lower edge never rises above 2 kHz, so that for fast data (48 kHz -> 2-18 kHz)
    the band still contains the 2-10 kHz structural resonances that bearing
    impacts typically excite, while shaft harmonics and other low-order lines
    stay below it.  Pass ``band=(lo, hi)`` to use a known resonance instead.

    Parameters
    ----------
    fs : float
        Sample rate, Hz.

    Returns
    -------
    (lo, hi) : tuple of float
        Band edges, Hz.

    Examples
    --------
    >>> default_envelope_band(1000.0), default_envelope_band(12000.0), default_envelope_band(48000.0)
    ((125.0, 375.0), (1500.0, 4500.0), (2000.0, 18000.0))
    """
    fs = _positive_rate(fs, "fs")
    return (min(fs / 8.0, ENVELOPE_LO_CAP_HZ), 3.0 * fs / 8.0)


def check_band(band, fs: float) -> tuple:
    try:
        lo, hi = (float(b) for b in band)
    except (TypeError, ValueError):
        raise ValueError(f"band must be a pair (lo, hi) in Hz; got {band!r}") from None
    nyq = fs / 2.0
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo < hi <= nyq):
        raise ValueError(
            f"band = ({lo:g}, {hi:g}) Hz must satisfy 0 <= lo < hi <= fs/2 = {nyq:g} Hz"
        )
    return (lo, hi)


def envelope_spectrum(x, fs, band=None, order=4, window="hann", *, squared=False):
    """Envelope spectrum: band-pass, Hilbert envelope, amplitude spectrum of the envelope.

    Steps: zero-phase Butterworth band-pass (second-order sections,
    :func:`scipy.signal.sosfiltfilt`, so the effective order is ``2 * 2 * order``
    and impacts are not shifted), envelope ``|hilbert(x_bp)|`` (``squared=True``:
    the squared envelope ``|hilbert(x_bp)|**2``, whose spectrum, the SES, is what
    Smith & Randall's benchmark reads), mean removed, then :func:`amplitude_spectrum`
    (0-pk amplitudes).  Periodic impacts that excite a resonance inside the band show
    up at their repetition rate (BPFO, BPFI, ...) and its harmonics, with sidebands
    from any amplitude modulation.  A band from 0 Hz is a low-pass, one up to
    ``fs / 2`` a high-pass, ``(0, fs / 2)`` the whole signal (the kurtogram's level 0).

    Parameters
    ----------
    x : array_like
        Real 1-D signal (acceleration is the usual choice).
    fs : float
        Sample rate, Hz.
    band : (float, float), optional
        Band-pass edges ``(lo, hi)`` in Hz with ``0 <= lo < hi <= fs / 2``.
        Default :func:`default_envelope_band`: ``(min(fs / 8, 2 kHz), 3 fs / 8)``.
    order : int, optional
        Butterworth prototype order (>= 1).
    window : str, tuple or array_like, optional
        Window of the final spectrum, see :func:`amplitude_spectrum`.
    squared : bool, optional, keyword-only
        The squared envelope spectrum (SES) instead of the envelope's.

    Returns
    -------
    f : ndarray
        Frequency, Hz.
    A : ndarray
        0-pk amplitude of the envelope's components, units of ``x`` (``squared``:
        units of ``x`` squared).

    Raises
    ------
    ValueError
        For an invalid band or order, or a signal too short for the filter.

    Examples
    --------
    A 3 kHz carrier whose amplitude is modulated at 100 Hz shows a 100 Hz line:

    >>> import numpy as np
    >>> fs = 12000.0
    >>> t = np.arange(12000) / fs
    >>> x = (1 + 0.5 * np.cos(2 * np.pi * 100 * t)) * np.sin(2 * np.pi * 3000 * t)
    >>> f, A = envelope_spectrum(x, fs)
    >>> float(f[np.argmax(A)]), round(float(A.max()), 2)
    (100.0, 0.5)
    """
    fs = _positive_rate(fs, "fs")
    x = _signal_1d(x, "x")
    band = default_envelope_band(fs) if band is None else check_band(band, fs)
    env = np.abs(band_analytic(x, fs, band, order))
    if squared:
        env = env * env
    # The envelope's mean is the carrier's average level, not a modulation.
    env -= env.mean()
    return amplitude_spectrum(env, fs, window=window, detrend=False)


def band_analytic(x, fs, band, order=4):
    """The analytic signal of ``x`` band-passed to ``band``: the complex envelope that
    :func:`envelope_spectrum` and the diagnosis (:mod:`bearing_cy.signals.diagnosis`) read.

    Zero-phase Butterworth band-pass (:func:`scipy.signal.sosfiltfilt`; a band from
    0 Hz is a low-pass, one up to ``fs / 2`` a high-pass, ``(0, fs / 2)`` the whole
    signal less its mean), then :func:`scipy.signal.hilbert`.

    Parameters
    ----------
    x : array_like
        Real 1-D signal.
    fs : float
        Sample rate, Hz.
    band : (float, float)
        ``(lo, hi)`` in Hz, ``0 <= lo < hi <= fs / 2``.
    order : int, optional
        Butterworth prototype order (>= 1).

    Returns
    -------
    ndarray of complex

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(4000) / 4000.0
    >>> c = band_analytic(np.cos(2 * np.pi * 1000 * t), 4000.0, (800.0, 1200.0))
    >>> round(float(np.median(np.abs(c))), 3)
    1.0
    """
    fs = _positive_rate(fs, "fs")
    x = _signal_1d(x, "x")
    lo, hi = check_band(band, fs)
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 1:
        raise ValueError(f"order must be an integer >= 1; got {order!r}")
    nyq = fs / 2.0
    if lo > 0.0 and hi < nyq:
        sos = _sig.butter(int(order), (lo, hi), btype="bandpass", fs=fs, output="sos")
    elif lo > 0.0:
        sos = _sig.butter(int(order), lo, btype="highpass", fs=fs, output="sos")
    elif hi < nyq:
        sos = _sig.butter(int(order), hi, btype="lowpass", fs=fs, output="sos")
    else:
        sos = None                      # the whole band: no filter
    if sos is not None:
        padlen = 3 * (2 * len(sos) + 1)
        if x.size <= padlen:
            raise ValueError(
                f"x has {x.size} samples; the order-{order} band-pass needs more than {padlen}"
            )
        xb = _sig.sosfiltfilt(sos, x)
    else:
        xb = x - x.mean()
    return _sig.hilbert(xb)


# --------------------------------------------------------------------------- fault bands


def _count(val, name: str, lo: int) -> int:
    if isinstance(val, bool) or not isinstance(val, (int, np.integer)):
        raise ValueError(f"{name} must be an integer; got {val!r}")
    if val < lo:
        raise ValueError(f"{name} must be >= {lo}; got {val}")
    return int(val)


def _per_family(val, name: str, lo: int, families) -> dict:
    """An int for every family, or a mapping ``{family: int}`` (missing families: ``lo``)."""
    if isinstance(val, dict):
        out = {k: lo for k in families}
        for k, v in val.items():
            key = str(k).upper() if str(k).lower() != "fr" else "fr"
            if key not in out:
                raise ValueError(f"{name}: unknown family {k!r}; choose from {tuple(families)}")
            out[key] = _count(v, f"{name}[{k!r}]", lo)
        return out
    v = _count(val, name, lo)
    return {k: v for k in families}


def fault_bands(fr, ftf, bsf, bpfo, bpfi, n_harmonics=3, n_sidebands=1, width=None,
                include=FAULT_NAMES, fs=None, *, shaft=True, sidebands="matlab"):
    """Labelled bands around fault frequencies, harmonics and sidebands.

    In the style of MATLAB ``bearingFaultBands``: for every included fault
    frequency ``F`` (name ``NAME``) and harmonic ``h = 1 .. n_harmonics`` a band
    centred at ``h F`` labelled ``f"{h}x{NAME}"``, plus sidebands ``h F +- s fr``
    labelled ``f"{h}x{NAME}+{s}xfr"`` / ``f"{h}x{NAME}-{s}xfr"`` for
    ``s = 1 .. n_sidebands``; and (``shaft=True``) the shaft harmonics
    ``"1xfr" .. f"{n_harmonics}xfr"`` (family ``"fr"``).  Every band is
    ``[centre - width / 2, centre + width / 2]``.  Bands whose centre is
    ``<= 0`` (low sidebands of FTF) are dropped, and, when ``fs`` is given, those
    whose centre is above ``fs / 2``.

    Sidebands follow the modulation each fault sees (``sidebands="matlab"``, the
    default, as MATLAB's ``bearingFaultBands``): BPFI +- k fr (the inner-race defect
    turns with the shaft through the load zone), BSF +- k FTF (the ball's spin axis
    turns with the cage), none on BPFO (the outer race is fixed) or FTF.
    ``sidebands="fr"`` puts fr-spaced sidebands on every family instead. The
    MATLAB choice matters: on the paper's bearing 1xBSF + 1xfr = 77.18 Hz would
    otherwise sit on BPFO = 77.28 Hz and take its label.

    Parameters
    ----------
    fr : float
        Shaft (inner-race) rotation frequency, Hz.
    ftf, bsf, bpfo, bpfi : float or None
        Cage, ball-spin, outer-race and inner-race defect frequencies, Hz.  A
        family left out of ``include`` may be ``None``.
    n_harmonics : int or dict, optional
        Harmonics per family (>= 1), or a mapping ``{"BPFO": 6, "fr": 3, ...}``
        (families left out get 1); the ``"fr"`` entry (or the int) is also the
        number of shaft harmonics.
    n_sidebands : int or dict, optional
        Sidebands on each side of each harmonic (>= 0), or a mapping
        ``{"BPFI": 2, "BSF": 1}`` (families left out get 0).
    width : float, optional
        Full band width, Hz; default ``0.1 fr``.
    include : iterable of str, optional
        Families to include, from ``("FTF", "BSF", "BPFO", "BPFI")`` (case-insensitive).
    fs : float, optional
        Sample rate, Hz; bands centred above ``fs / 2`` are dropped.
    shaft : bool, optional, keyword-only
        Add the shaft harmonics.
    sidebands : {"matlab", "fr"}, optional, keyword-only
        Sideband convention (see above).

    Returns
    -------
    list of Band
        Sorted by centre frequency (ties: shaft, then FTF, BSF, BPFO, BPFI).

    Examples
    --------
    >>> bands = fault_bands(30.0, 12.0, 70.0, 107.0, 163.0, n_harmonics=2,
    ...                     include=("BPFI",), width=2.0)
    >>> [(b.label, b.centre) for b in bands]  # doctest: +NORMALIZE_WHITESPACE
    [('1xfr', 30.0), ('2xfr', 60.0), ('1xBPFI-1xfr', 133.0), ('1xBPFI', 163.0),
     ('1xBPFI+1xfr', 193.0), ('2xBPFI-1xfr', 296.0), ('2xBPFI', 326.0),
     ('2xBPFI+1xfr', 356.0)]
    >>> bands[3]
    Band(label='1xBPFI', centre=163.0, lo=162.0, hi=164.0, family='BPFI')
    """
    fr = _positive_freq(fr, "fr")
    all_fams = ("fr",) + FAULT_NAMES
    n_h = _per_family(n_harmonics, "n_harmonics", 1, all_fams)
    n_s = _per_family(n_sidebands, "n_sidebands", 0, all_fams)
    width = 0.1 * fr if width is None else _positive_freq(width, "width")
    nyq = None if fs is None else _positive_rate(fs, "fs") / 2.0
    values = {"FTF": ftf, "BSF": bsf, "BPFO": bpfo, "BPFI": bpfi}
    return _bands(fr, values, _families(include), n_h, n_s, width / 2.0, nyq, shaft, sidebands)


def _families(include):
    """The fault families of ``include``, upper case, each once, in the order given."""
    if isinstance(include, str):
        include = (include,)
    wanted = []
    for name in include:
        key = str(name).upper()
        if key not in FAULT_NAMES:
            raise ValueError(f"include: unknown family {name!r}; choose from {FAULT_NAMES}")
        if key not in wanted:
            wanted.append(key)
    return wanted


def _bands(fr, values, wanted, n_h, n_s, half, nyq, shaft, sidebands):
    """The bands of :func:`fault_bands`, its inputs checked: the shaft harmonics, then each
    family's harmonics and their sidebands (``values``: each family's frequency, Hz)."""
    # (centre, family rank, order of creation) keeps ties deterministic.
    rank = {"fr": 0, **{n: i + 1 for i, n in enumerate(FAULT_NAMES)}}
    out = []

    def add(label, centre, family):
        if centre <= 0.0 or (nyq is not None and centre > nyq):
            return
        out.append(Band(label, centre, centre - half, centre + half, family))

    if shaft:
        for h in range(1, n_h["fr"] + 1):
            add(f"{h}xfr", h * fr, "fr")
    if sidebands == "matlab":
        mod = {"BPFI": "fr", "BSF": "FTF"}
    elif sidebands == "fr":
        mod = {k: "fr" for k in FAULT_NAMES}
    else:
        raise ValueError(f"sidebands = {sidebands!r}; choose 'matlab' or 'fr'")
    for key in wanted:
        F = _positive_freq(values[key], key.lower())
        m_name = mod.get(key)
        if m_name == "FTF":
            m_freq = _positive_freq(values["FTF"], "ftf")
        else:
            m_freq = fr
        for h in range(1, n_h[key] + 1):
            c = h * F
            if nyq is not None and c - n_s[key] * m_freq > nyq:
                break                   # every further band is above fs/2 too
            add(f"{h}x{key}", c, key)
            if m_name is None:
                continue
            for s in range(1, n_s[key] + 1):
                add(f"{h}x{key}-{s}x{m_name}", c - s * m_freq, key)
                add(f"{h}x{key}+{s}x{m_name}", c + s * m_freq, key)
    order = sorted(range(len(out)), key=lambda i: (out[i].centre, rank[out[i].family], i))
    return [out[i] for i in order]


#: Sidebands :func:`spectrum_bands` searches by default, as MATLAB ``bearingFaultBands``:
#: BPFI +- 1, 2 fr (the defect turns through the load zone once a revolution), BSF +- FTF.
DEFAULT_SIDEBANDS = {"BPFI": 2, "BSF": 1}


def spectrum_bands(freqs, fmax, n_harmonics=None, n_sidebands=None, width=None):
    """The fault bands to label a spectrum with, up to ``fmax`` Hz.

    Every family (shaft harmonics, FTF, BSF, BPFO, BPFI) with as many harmonics as
    fit below ``fmax`` (``n_harmonics=None``, the default) and the sidebands of
    :data:`DEFAULT_SIDEBANDS` (BPFI +- 1, 2 fr; BSF +- FTF), searched as far as the band
    allows.  Two limits keep the list meaningful and finite: at most
    :data:`MAX_HARMONICS` harmonics per family (a very slow shaft does not build
    millions of bands), and FTF harmonics below ``N_b FTF = BPFO`` only (the
    ``N_b``-th cage harmonic *is* the ball-pass line).

    Parameters
    ----------
    freqs : dict
        ``fr, ftf, bsf, bpfo, bpfi`` in Hz (e.g. ``Bearing.frequencies(omega_s)``).
    fmax : float
        Highest band centre, Hz.
    n_harmonics : int, optional
        Harmonics per family instead (FTF and the cap still apply).
    n_sidebands : int or dict, optional
        Sidebands instead of :data:`DEFAULT_SIDEBANDS` (an int: the same count on BPFI
        and BSF).
    width : float, optional
        Full band width, Hz (default ``0.1 fr``, as ``bearingFaultBands``).

    Returns
    -------
    list of Band
        Sorted by centre.

    Examples
    --------
    >>> b = spectrum_bands({"fr": 25.0, "ftf": 9.66, "bsf": 52.18, "bpfo": 77.28,
    ...                     "bpfi": 122.72}, 500.0)
    >>> [x.label for x in b if x.family == "BPFO"]
    ['1xBPFO', '2xBPFO', '3xBPFO', '4xBPFO', '5xBPFO', '6xBPFO']
    >>> [x.label for x in b if x.label.startswith("3xBPFI")]
    ['3xBPFI-2xfr', '3xBPFI-1xfr', '3xBPFI', '3xBPFI+1xfr', '3xBPFI+2xfr']
    >>> len(spectrum_bands({"fr": 1e-6, "ftf": 4e-7, "bsf": 2e-6, "bpfo": 3e-6,
    ...                     "bpfi": 5e-6}, 500.0)) <= 5 * 50 * 5
    True
    """
    fmax = _positive_freq(fmax, "fmax")
    fr = _positive_freq(freqs["fr"], "fr")
    F = {"fr": fr}
    for k in FAULT_NAMES:
        F[k] = _positive_freq(freqs[k.lower()], k.lower())
    if n_harmonics is not None:
        n_harmonics = _count(n_harmonics, "n_harmonics", 1)
    n_h = {}
    for k, v in F.items():
        fit = fmax / v
        n = MAX_HARMONICS if not fit < MAX_HARMONICS else max(1, int(math.floor(fit * (1 + 1e-12))))
        if n_harmonics is not None:
            n = min(n_harmonics, MAX_HARMONICS)
        n_h[k] = n
    nb = max(2, int(round(F["BPFO"] / F["FTF"])))
    n_h["FTF"] = max(1, min(n_h["FTF"], nb - 1))
    if n_sidebands is None:
        n_sidebands = DEFAULT_SIDEBANDS
    elif not isinstance(n_sidebands, dict):
        n = _count(n_sidebands, "n_sidebands", 0)
        n_sidebands = {"BPFI": n, "BSF": n}
    bands = fault_bands(fr, F["FTF"], F["BSF"], F["BPFO"], F["BPFI"], n_harmonics=n_h,
                        n_sidebands=n_sidebands, width=width, fs=2.0 * fmax, shaft=True)
    return [b for b in bands if b.centre <= fmax]


# --------------------------------------------------------------------------- peaks

_LABEL_RE = re.compile(r"(\d+)x([A-Za-z]+)(?:([+-])(\d+)x[A-Za-z]+)?")


def _label_order(label: str):
    """(harmonic, signed sideband order) of a fault_bands label; (0, 0) if it is not one."""
    m = _LABEL_RE.fullmatch(label)
    if not m:
        return 0, 0
    s = int(m.group(4) or 0) * (-1 if m.group(3) == "-" else 1)
    return int(m.group(1)), s


@functools.lru_cache(maxsize=16)
def _leakage_envelope(window_key) -> np.ndarray:
    """Non-increasing envelope of a window's normalised amplitude response against the
    distance from the line in bins, sampled every 1/16 bin out to 256 bins."""
    n, pad = 1024, 16
    w = _window_array(window_key if not isinstance(window_key, bytes) else
                      np.frombuffer(window_key, dtype=np.float64), n)
    W = np.abs(np.fft.rfft(w, n * pad))
    W /= W[0]
    W = W[: 256 * pad + 1]
    return np.maximum.accumulate(W[::-1])[::-1]


def _leak(window, dist_bins):
    if isinstance(window, (str, tuple)):
        key = window
    else:
        w = np.asarray(window, dtype=np.float64)
        # resample a custom window to the envelope's length (its shape sets the leakage)
        key = np.interp(np.linspace(0, 1, 1024, endpoint=False),
                        np.linspace(0, 1, w.size, endpoint=False), w).tobytes()
    env = _leakage_envelope(key)
    i = np.clip(np.rint(np.asarray(dist_bins) * 16).astype(int), 0, env.size - 1)
    out = env[i]
    return np.where(np.asarray(dist_bins) > 256, 0.0, out)


def line_floor(A, floor_bins=None):
    """The local floor of a spectrum: its running median over ``floor_bins`` bins.

    A median ignores the lines themselves as long as they fill less than half of the
    window, so it follows the noise (or leakage) level under a comb of lines.

    Parameters
    ----------
    A : array_like
        Amplitude spectrum (1-D).
    floor_bins : int, optional
        Odd window length, bins (default :data:`DEFAULT_FLOOR_BINS` = 41; an even
        number is raised by one).

    Returns
    -------
    ndarray
        The floor, same shape as ``A``.

    Examples
    --------
    >>> import numpy as np
    >>> A = np.ones(100); A[50] = 30.0
    >>> float(line_floor(A)[50])
    1.0
    """
    A = np.asarray(A, dtype=np.float64)
    nb = DEFAULT_FLOOR_BINS if floor_bins is None else _count(floor_bins, "floor_bins", 3)
    nb |= 1
    return _ndi.median_filter(A, size=min(nb, max(3, A.size | 1)), mode="reflect")


def line_amplitude(f, A, lo, hi, floor=None, *, window="hann"):
    """Amplitude of the line in ``[lo, hi]`` Hz of an amplitude spectrum, from the power
    of its main lobe less the noise under it.

    The strongest bin in the band and its two neighbours on each side (the main lobe
    of ``hann``) hold ``a**2 * ENBW`` for a sinusoid of amplitude ``a`` wherever it
    sits between bins (ENBW = 1.5 bins for ``hann``), so there is no scalloping loss;
    the noise puts ``floor**2 / ln 2`` into each bin on average (the median of a
    Rayleigh amplitude is ``sigma sqrt(2 ln 2)``), which is taken off.  A band with
    nothing above the floor reads 0.

    Parameters
    ----------
    f, A : array_like
        Evenly spaced frequencies (Hz) and the amplitude spectrum on them
        (:func:`amplitude_spectrum`, 0-pk).
    lo, hi : float
        The band searched, Hz.
    floor : array_like, optional
        The noise floor on ``f`` (default :func:`line_floor` of ``A``).
    window : str, tuple or array_like, optional, keyword-only
        The window ``A`` was computed with (its ENBW).

    Returns
    -------
    float
        0-pk amplitude, the units of ``A``.

    Examples
    --------
    A unit sinusoid half-way between two bins (where the hann peak reads 0.85):

    >>> import numpy as np
    >>> n, fs = 1000, 1000.0
    >>> t = np.arange(n) / fs
    >>> f, A = amplitude_spectrum(np.sin(2 * np.pi * 100.5 * t), fs)
    >>> round(float(A.max()), 2), round(line_amplitude(f, A, 99.0, 102.0), 3)
    (0.85, 1.0)
    """
    f = np.asarray(f, dtype=np.float64)
    A = np.asarray(A, dtype=np.float64)
    fl = line_floor(A) if floor is None else np.asarray(floor, dtype=np.float64)
    sel = np.flatnonzero((f >= lo) & (f <= hi))
    if sel.size == 0:
        return 0.0
    k = int(sel[np.argmax(A[sel])])
    j = np.arange(max(k - 2, 0), min(k + 3, f.size))
    w = _window_array(window, 64 * 16)
    enbw = w.size * float(np.sum(w * w)) / float(np.sum(w)) ** 2
    p = float(np.sum(A[j] ** 2 - fl[j] ** 2 / math.log(2.0))) / enbw
    return math.sqrt(p) if p > 0.0 else 0.0


def check_prominence(prominence_db) -> float:
    p = DEFAULT_PROMINENCE_DB if prominence_db is None else prominence_db
    try:
        p = float(p)
    except (TypeError, ValueError):
        raise ValueError(f"prominence_db must be a number of dB in [0, 120]; got {prominence_db!r}") from None
    if not (math.isfinite(p) and 0.0 <= p <= 120.0):
        raise ValueError(f"prominence_db must be a number of dB in [0, 120]; got {prominence_db!r}")
    return p


def _significant(f, A, prom, floor_bins=None, window="hann"):
    """Steps 1 and 2 of :func:`peak_table`: the bins of the significant lines (strongest
    first), their interpolated frequencies, and the spectrum and its floor in dB."""
    step = float(np.median(np.diff(f)))
    floor = line_floor(A, floor_bins)
    tiny = max(float(np.max(np.abs(A))), 1e-300) * 1e-15     # a noise-free spectrum's floor
    floor = np.maximum(floor, tiny)
    with np.errstate(divide="ignore"):
        A_db = 20.0 * np.log10(np.maximum(A, tiny * 1e-3))
    floor_db = 20.0 * np.log10(floor)
    idx, _ = _sig.find_peaks(A_db, height=floor_db + prom)
    if idx.size == 0:
        return [], [], A_db, floor_db
    idx = idx[np.argsort(-A[idx], kind="stable")]
    # 2. leakage of stronger lines
    kept = []
    for k in idx:
        if kept:
            q = np.asarray(kept)
            leak = A[q] * _leak(window, np.abs(f[k] - f[q]) / step)
            if np.any(A[k] <= 2.0 * leak):
                continue
        kept.append(int(k))
    # the line's frequency between bins: a parabola through the dB values of the peak bin and
    # its neighbours (a few % of a bin for the hann window), never more than half a bin off
    fint = []
    for k in kept:
        if 0 < k < f.size - 1:
            y0, y1, y2 = A_db[k - 1], A_db[k], A_db[k + 1]
            den = y0 - 2.0 * y1 + y2
            d = 0.5 * (y0 - y2) / den if den < 0 else 0.0
            fint.append(float(f[k] + np.clip(d, -0.5, 0.5) * step))
        else:
            fint.append(float(f[k]))
    return kept, fint, A_db, floor_db


def significant_lines(f, A, prominence_db=None, *, floor_bins=None, window="hann"):
    """The significant lines of a spectrum, unlabelled: the finding and leakage steps of
    :func:`peak_table`.

    Parameters
    ----------
    f, A : array_like
        Evenly spaced frequencies (Hz) and the amplitude spectrum on them.
    prominence_db : float, optional
        Significance over the local median floor (default :data:`DEFAULT_PROMINENCE_DB`).
    floor_bins : int, optional, keyword-only
    window : str, tuple or array_like, optional, keyword-only

    Returns
    -------
    dict of ndarray
        ``bin``, ``freq_hz`` (interpolated), ``amplitude`` (the peak bin's) and ``snr_db``,
        strongest first.

    Examples
    --------
    >>> import numpy as np
    >>> f = np.arange(0.0, 200.0, 1.0)
    >>> A = np.full_like(f, 0.01); A[100] = 3.0
    >>> significant_lines(f, A)["freq_hz"].tolist()
    [100.0]
    """
    f = np.asarray(f, dtype=np.float64)
    A = np.asarray(A, dtype=np.float64)
    prom = check_prominence(prominence_db)
    if f.size < 3:
        kept, fint, A_db, floor_db = [], [], np.zeros(f.size), np.zeros(f.size)
    else:
        kept, fint, A_db, floor_db = _significant(f, A, prom, floor_bins, window)
    k = np.asarray(kept, dtype=np.int64)
    return {"bin": k, "freq_hz": np.asarray(fint, dtype=np.float64),
            "amplitude": A[k] if k.size else np.zeros(0),
            "snr_db": (A_db[k] - floor_db[k]) if k.size else np.zeros(0)}


def peak_table(f, A, bands, prominence_db=None, *, floor_bins=None, window="hann", min_rel=0.0):
    """The significant lines of a spectrum, each labelled with the band it belongs to.

    The one line finder of the project (``analyze``, :meth:`solvers.result.Result.peaks`,
    summary.json, the figures and the Rerun peak table all call it).  The rule:

    1. *Finding*: the local maxima of ``20 log10 A`` (:func:`scipy.signal.find_peaks`)
       that stand at least ``prominence_db`` above the local floor, the running
       median of :func:`line_floor`.  Each reports ``snr_db = 20 log10(A / floor)``.
    2. *Leakage*: a line that is weaker than a stronger significant line's window
       leakage at that distance (times 2, 6 dB of margin) is dropped.  Inside the
       main lobe of a stronger line (+-2 bins for ``hann``) that leakage is the line
       itself, so a bin in the main lobe of a stronger line is never a line of
       another family; further out it removes the side lobes of noise-free spectra.
    3. *Labelling*, strongest line first, at its interpolated frequency (a parabola
       through the dB values of the peak bin and its neighbours): the bands that contain
       it (edges widened by a tenth of a bin) and are still free; the nearest centre wins, but
       centres the spectrum cannot tell apart (within the same half bin of the line)
       go by a carrier before a sideband, then the lower harmonic (``1xBPFO`` before
       ``9xFTF``, ``5xBPFO`` before ``3xBPFI+1xfr`` on a coarse grid).  A band labels
       one line at most.  Significant lines in no band are not listed.
    4. *Sidebands need their carrier*: a line labelled as a sideband (``2xBPFI-1xfr``,
       ``1xBSF+1xFTF``) is dropped when its carrier's band (``2xBPFI``, ``1xBSF``) is
       searched and holds no line: a modulation sideband without the line it modulates is
       some other line that falls there.

    Parameters
    ----------
    f : array_like
        Increasing, evenly spaced frequency axis, Hz.
    A : array_like
        Amplitude spectrum on ``f`` (same length).
    bands : sequence of Band or of (label, centre, lo, hi[, family]) tuples
        E.g. from :func:`spectrum_bands` or :func:`fault_bands`.
    prominence_db : float, optional
        Significance threshold over the local median floor, dB of amplitude; default
        :data:`DEFAULT_PROMINENCE_DB` (14 dB, a factor 5).
    floor_bins : int, optional, keyword-only
        Width of the running median, bins (default :data:`DEFAULT_FLOOR_BINS`).
    window : str, tuple or array_like, optional, keyword-only
        The window the spectrum was computed with (its leakage, step 2).
    min_rel : float, optional, keyword-only
        Also drop lines below ``min_rel`` times the strongest labelled line (0 .. 1).

    Returns
    -------
    list of dict
        ``{"label", "family", "harmonic", "sideband", "freq_hz", "amplitude",
        "snr_db"}``, strongest first; ``freq_hz`` is the interpolated line frequency,
        ``amplitude`` the peak bin's value.  ``harmonic`` and ``sideband`` (signed) are
        parsed from the label (``"2xBPFI-1xfr"``: 2, -1).

    Examples
    --------
    >>> import numpy as np
    >>> f = np.arange(0.0, 200.0, 1.0)
    >>> A = np.full_like(f, 0.01); A[100] = 3.0; A[110] = 0.012   # 110 Hz: at the floor
    >>> bands = [("a", 100.0, 98.0, 102.0), ("b", 110.0, 108.0, 112.0)]
    >>> [(r["label"], r["freq_hz"], round(r["snr_db"], 1)) for r in peak_table(f, A, bands)]
    [('a', 100.0, 49.5)]
    """
    checked = _line_inputs(f, A, prominence_db, min_rel)
    if checked is None:
        return []
    f, A, prom, min_rel, step = checked
    kept, fint_all, A_db, floor_db = _significant(f, A, prom, floor_bins, window)
    if not kept:
        return []
    parsed = _parsed_bands(bands, step)        # 3. labels
    if not parsed:
        return []
    rows = _labelled(dict(zip(kept, fint_all)), kept, parsed, A, A_db, floor_db, step)
    rows = _with_carriers(rows, parsed)         # 4. sidebands need their carrier
    if rows and min_rel > 0.0:
        thr = min_rel * rows[0]["amplitude"]
        rows = [r for r in rows if r["amplitude"] >= thr]
    return rows


def _line_inputs(f, A, prominence_db, min_rel):
    """:func:`peak_table`'s spectrum and settings checked: ``(f, A, prominence, min_rel, bin
    step)``, or None for a spectrum of fewer than 3 bins (no line)."""
    f = np.asarray(f, dtype=np.float64)
    A = np.asarray(A, dtype=np.float64)
    if f.ndim != 1 or A.shape != f.shape:
        raise ValueError(f"f and A must be 1-D of equal length; got shapes {f.shape} and {A.shape}")
    if f.size < 3:
        return None
    df = np.diff(f)
    if np.any(df <= 0):
        raise ValueError("f must be strictly increasing")
    if not np.all(np.isfinite(A)):
        raise ValueError("A contains NaN or infinite values")
    prom = check_prominence(prominence_db)
    min_rel = float(min_rel)
    if not 0.0 <= min_rel <= 1.0:
        raise ValueError(f"min_rel must be in [0, 1]; got {min_rel}")
    return f, A, prom, min_rel, float(np.median(df))


def _parsed_bands(bands, step):
    """``(label, centre, lo, hi, family, harmonic, sideband)`` of each band, widened by a tenth
    of a bin on each side."""
    parsed = []
    for b in bands:
        label, c, lo, hi = str(b[0]), float(b[1]), float(b[2]), float(b[3])
        if not lo <= hi:
            raise ValueError(f"band {label!r}: lo = {lo:g} Hz must not exceed hi = {hi:g} Hz")
        fam = str(b[4]) if len(b) > 4 else None
        h, s = _label_order(label)
        parsed.append((label, c, lo - 0.1 * step, hi + 0.1 * step, fam, h, s))
    return parsed


def _labelled(fint, kept, parsed, A, A_db, floor_db, step):
    """The rows of the significant lines ``kept`` (strongest first, at their interpolated
    frequencies ``fint``) that fall in a band, each band taken by one line."""
    centres = np.array([p[1] for p in parsed])
    los = np.array([p[2] for p in parsed])
    his = np.array([p[3] for p in parsed])
    harm = np.array([p[5] for p in parsed])
    side = np.array([p[6] != 0 for p in parsed])
    taken = np.zeros(len(parsed), bool)
    rows = []
    for k in kept:
        fk = fint[k]
        cand = np.flatnonzero((los <= fk) & (fk <= his) & ~taken)
        if cand.size == 0:
            continue
        dist = np.abs(centres[cand] - fk)
        # nearest centre, but centres within the same half bin are not told apart by the
        # spectrum: then a carrier before a sideband, then the lower harmonic
        key = (dist, harm[cand], side[cand], np.floor(2.0 * dist / step))
        j = cand[np.lexsort(key)[0]]
        taken[j] = True
        label, c, _, _, fam, h, s = parsed[j]
        rows.append({"label": label, "family": fam, "harmonic": h, "sideband": s,
                     "freq_hz": fk, "amplitude": float(A[k]),
                     "snr_db": float(A_db[k] - floor_db[k])})
    return rows


def _with_carriers(rows, parsed):
    """A sideband is a modulation of its carrier: without the carrier line (when its band is
    searched) it is another line that happens to fall there, not that family's evidence."""
    carriers = {(p[4], p[5]) for p in parsed if p[6] == 0}
    present = {(r["family"], r["harmonic"]) for r in rows if r["sideband"] == 0}
    return [r for r in rows if r["sideband"] == 0 or (r["family"], r["harmonic"]) in present
            or (r["family"], r["harmonic"]) not in carriers]

def top_peak(table):
    """The entry of a :func:`peak_table` with the largest amplitude (``None`` if empty).

    Parameters
    ----------
    table : list of dict
        Output of :func:`peak_table`.

    Returns
    -------
    dict or None

    Examples
    --------
    >>> top_peak([{"label": "1xBPFO", "freq_hz": 107.0, "amplitude": 2.0},
    ...           {"label": "1xfr", "freq_hz": 30.0, "amplitude": 5.0}])["label"]
    '1xfr'
    >>> top_peak([]) is None
    True
    """
    if not table:
        return None
    return max(table, key=lambda r: r["amplitude"])


# --------------------------------------------------------------------------- one call


def analyze_signal(x, fs, fr, freqs, band=None, n_harmonics=3, *, n_sidebands=1, width=None, order=4,
                   window="hann", prominence_db=None):
    """Envelope spectrum of ``x`` and its significant lines labelled with the fault bands.

    (The verdict, with the band chosen by the kurtogram, is
    :func:`bearing_cy.signals.diagnosis.diagnose`.)

    Parameters
    ----------
    x : array_like
        Real 1-D signal.
    fs : float
        Sample rate, Hz.
    fr : float
        Shaft rotation frequency, Hz.
    freqs : mapping
        Fault frequencies in Hz under keys ``"ftf"``, ``"bsf"``, ``"bpfo"``,
        ``"bpfi"`` (case-insensitive; families missing from the mapping are left
        out).  An ``"fr"`` entry, if present, must agree with ``fr``.
    band : (float, float), optional
        Envelope band-pass, Hz; default :func:`default_envelope_band`.
    n_harmonics : int, optional
        Harmonics per family in :func:`fault_bands`.
    n_sidebands, width, order, window : optional, keyword-only
        Passed to :func:`fault_bands` (``n_sidebands``, ``width``) and
        :func:`envelope_spectrum` (``order``, ``window``).
    prominence_db : float, optional, keyword-only
        Significance of a line, :func:`peak_table`.

    Returns
    -------
    EnvelopeAnalysis
        Named tuple ``(f, A, table, bands, band)``.

    Examples
    --------
    >>> import numpy as np
    >>> fs, bpfo = 12000.0, 107.36
    >>> t = np.arange(12000) / fs
    >>> # a 3 kHz resonance rung every 1/bpfo seconds
    >>> tau = np.mod(t, 1 / bpfo)
    >>> x = np.exp(-800 * tau) * np.sin(2 * np.pi * 3000 * tau)
    >>> freqs = {"ftf": 11.93, "bsf": 70.6, "bpfo": bpfo, "bpfi": 162.19}
    >>> res = analyze_signal(x, fs, 29.95, freqs)
    >>> res.band
    (1500.0, 4500.0)
    >>> res.table[0]["label"], round(res.table[0]["freq_hz"], 1)   # interpolated between bins
    ('1xBPFO', 107.4)
    """
    fr = _positive_freq(fr, "fr")
    fs = _positive_rate(fs, "fs")
    lower = {str(k).lower(): v for k, v in dict(freqs).items()}
    if "fr" in lower and lower["fr"] is not None:
        fr2 = _positive_freq(lower["fr"], "freqs['fr']")
        if not math.isclose(fr2, fr, rel_tol=1e-6):
            raise ValueError(f"freqs['fr'] = {fr2:g} Hz disagrees with fr = {fr:g} Hz")
    keys = {"FTF": "ftf", "BSF": "bsf", "BPFO": "bpfo", "BPFI": "bpfi"}
    include = tuple(n for n in FAULT_NAMES if lower.get(keys[n]) is not None)
    if not include:
        raise ValueError("freqs must give at least one of 'ftf', 'bsf', 'bpfo', 'bpfi' (Hz)")
    band = default_envelope_band(fs) if band is None else check_band(band, fs)
    f, A = envelope_spectrum(x, fs, band=band, order=order, window=window)
    bands = fault_bands(
        fr,
        lower.get("ftf"),
        lower.get("bsf"),
        lower.get("bpfo"),
        lower.get("bpfi"),
        n_harmonics=n_harmonics,
        n_sidebands=n_sidebands,
        width=width,
        include=include,
        fs=fs,
    )
    return EnvelopeAnalysis(f, A, peak_table(f, A, bands, prominence_db, window=window), bands, band)
