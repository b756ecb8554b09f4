"""Signal analysis for bearing vibration: decimation, spectra, envelope, fault bands, peaks.

Plain numpy in, numpy out; SI units (s, Hz, m/s) unless a name says otherwise
(``velocity_spectrum_mm_s``).  Nothing here imports the compiled model, so the
module can analyse measured signals (see :mod:`bearing_cy.signals`) on its own.

The chain follows MODEL.md D8/D9:

1. :func:`decimate_to` brings a finely integrated signal to the instrument rate
   through an anti-alias FIR filter (never by picking samples);
2. :func:`amplitude_spectrum` / :func:`velocity_spectrum_mm_s` give the
   single-sided peak amplitude spectrum, corrected for the window's coherent gain;
3. :func:`envelope_spectrum` band-passes, demodulates (Hilbert) and transforms
   the envelope;
4. :func:`fault_bands` and :func:`peak_table` label the peaks with fault
   frequencies, harmonics and sidebands in the style of MATLAB
   ``bearingFaultBands``; :func:`analyze_signal` does 3 and 4 in one call.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import NamedTuple

import numpy as np
from scipy import signal as _sig

from ._validate import positive_freq as _positive_freq
from ._validate import positive_rate as _positive_rate
from ._validate import signal_1d as _signal_1d

__all__ = [
    "Band",
    "EnvelopeAnalysis",
    "FAULT_NAMES",
    "ENVELOPE_LO_CAP_HZ",
    "decimate_to",
    "decimation_factors",
    "amplitude_spectrum",
    "velocity_spectrum_mm_s",
    "default_envelope_band",
    "envelope_spectrum",
    "fault_bands",
    "peak_table",
    "top_peak",
    "analyze_signal",
]

#: Fault-frequency families known to :func:`fault_bands`, in output order for ties.
FAULT_NAMES = ("FTF", "BSF", "BPFO", "BPFI")

#: Upper limit (Hz) of the default envelope band's lower edge, see :func:`default_envelope_band`.
ENVELOPE_LO_CAP_HZ = 2000.0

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
        :func:`peak_table` of ``A`` over ``bands``, sorted by amplitude descending.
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


def _check_band(band, fs: float) -> tuple:
    try:
        lo, hi = (float(b) for b in band)
    except (TypeError, ValueError):
        raise ValueError(f"band must be a pair (lo, hi) in Hz; got {band!r}") from None
    nyq = fs / 2.0
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo < hi < nyq):
        raise ValueError(
            f"band = ({lo:g}, {hi:g}) Hz must satisfy 0 < lo < hi < fs/2 = {nyq:g} Hz"
        )
    return (lo, hi)


def envelope_spectrum(x, fs, band=None, order=4, window="hann"):
    """Envelope spectrum: band-pass, Hilbert envelope, amplitude spectrum of the envelope.

    Steps: zero-phase Butterworth band-pass (second-order sections,
    :func:`scipy.signal.sosfiltfilt`, so the effective order is ``2 * 2 * order``
    and impacts are not shifted), envelope ``|hilbert(x_bp)|``, mean removed,
    then :func:`amplitude_spectrum`.  Periodic impacts that excite a resonance
    inside the band show up at their repetition rate (BPFO, BPFI, ...) and its
    harmonics, with sidebands from any amplitude modulation.

    Parameters
    ----------
    x : array_like
        Real 1-D signal (acceleration is the usual choice).
    fs : float
        Sample rate, Hz.
    band : (float, float), optional
        Band-pass edges ``(lo, hi)`` in Hz with ``0 < lo < hi < fs / 2``.
        Default :func:`default_envelope_band`: ``(min(fs / 8, 2 kHz), 3 fs / 8)``.
    order : int, optional
        Butterworth prototype order (>= 1).
    window : str, tuple or array_like, optional
        Window of the final spectrum, see :func:`amplitude_spectrum`.

    Returns
    -------
    f : ndarray
        Frequency, Hz.
    A : ndarray
        Peak amplitude of the envelope's components, units of ``x``.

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
    band = default_envelope_band(fs) if band is None else _check_band(band, fs)
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 1:
        raise ValueError(f"order must be an integer >= 1; got {order!r}")
    sos = _sig.butter(int(order), band, btype="bandpass", fs=fs, output="sos")
    padlen = 3 * (2 * len(sos) + 1)
    if x.size <= padlen:
        raise ValueError(
            f"x has {x.size} samples; the order-{order} band-pass needs more than {padlen}"
        )
    xb = _sig.sosfiltfilt(sos, x)
    env = np.abs(_sig.hilbert(xb))
    # The envelope's mean is the carrier's average level, not a modulation.
    env -= env.mean()
    return amplitude_spectrum(env, fs, window=window, detrend=False)


# --------------------------------------------------------------------------- fault bands


def fault_bands(
    fr,
    ftf,
    bsf,
    bpfo,
    bpfi,
    n_harmonics=3,
    n_sidebands=1,
    width=None,
    include=FAULT_NAMES,
    fs=None,
    *,
    shaft=True,
    sidebands="matlab",
):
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
    n_harmonics : int, optional
        Harmonics per family (>= 1); also the number of shaft harmonics.
    n_sidebands : int, optional
        Sidebands on each side of each harmonic (>= 0).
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
    for name, val in (("n_harmonics", n_harmonics), ("n_sidebands", n_sidebands)):
        if isinstance(val, bool) or not isinstance(val, (int, np.integer)):
            raise ValueError(f"{name} must be an integer; got {val!r}")
    if n_harmonics < 1:
        raise ValueError(f"n_harmonics must be >= 1; got {n_harmonics}")
    if n_sidebands < 0:
        raise ValueError(f"n_sidebands must be >= 0; got {n_sidebands}")
    width = 0.1 * fr if width is None else _positive_freq(width, "width")
    nyq = None if fs is None else _positive_rate(fs, "fs") / 2.0
    if isinstance(include, str):
        include = (include,)
    wanted = []
    for name in include:
        key = str(name).upper()
        if key not in FAULT_NAMES:
            raise ValueError(f"include: unknown family {name!r}; choose from {FAULT_NAMES}")
        if key not in wanted:
            wanted.append(key)
    values = {"FTF": ftf, "BSF": bsf, "BPFO": bpfo, "BPFI": bpfi}
    half = width / 2.0

    # (centre, family rank, order of creation) keeps ties deterministic.
    rank = {"fr": 0, **{n: i + 1 for i, n in enumerate(FAULT_NAMES)}}
    out = []

    def add(label, centre, family):
        if centre <= 0.0 or (nyq is not None and centre > nyq):
            return
        out.append(Band(label, centre, centre - half, centre + half, family))

    if shaft:
        for h in range(1, int(n_harmonics) + 1):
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
            m_freq = _positive_freq(ftf, "ftf")
        else:
            m_freq = fr
        for h in range(1, int(n_harmonics) + 1):
            c = h * F
            add(f"{h}x{key}", c, key)
            if m_name is None:
                continue
            for s in range(1, int(n_sidebands) + 1):
                add(f"{h}x{key}-{s}x{m_name}", c - s * m_freq, key)
                add(f"{h}x{key}+{s}x{m_name}", c + s * m_freq, key)
    order = sorted(range(len(out)), key=lambda i: (out[i].centre, rank[out[i].family], i))
    return [out[i] for i in order]


def spectrum_bands(freqs, fmax, n_harmonics=3, n_sidebands=1):
    """The fault bands to label a spectrum with, up to ``fmax`` Hz: shaft harmonics, FTF and BSF
    with ``n_harmonics`` harmonics, BPFO and BPFI with as many harmonics as fit below ``fmax``
    (at most :data:`bearing_cy.limits.HARMONIC_CAP`)
    (at least ``n_harmonics``: an outer-race defect rings at 4-6 x BPFO within 0-500 Hz), with
    the sidebands of :func:`fault_bands`.

    Parameters
    ----------
    freqs : dict
        ``fr, ftf, bsf, bpfo, bpfi`` in Hz (e.g. ``Bearing.frequencies(omega_s)``).
    fmax : float
        Highest band centre, Hz.

    Examples
    --------
    >>> b = spectrum_bands({"fr": 25.0, "ftf": 9.66, "bsf": 52.18, "bpfo": 77.28,
    ...                     "bpfi": 122.72}, 500.0)
    >>> [x.label for x in b if x.family == "BPFO"]
    ['1xBPFO', '2xBPFO', '3xBPFO', '4xBPFO', '5xBPFO', '6xBPFO']
    """
    fr = freqs["fr"]
    from .limits import harmonic_count
    # as many as fit, but never more than HARMONIC_CAP: a slow shaft (1e-6 rpm) would put 1e10
    # harmonics below fmax
    n_def = harmonic_count(min(freqs["bpfo"], freqs["bpfi"]), fmax, n_harmonics)
    bands = fault_bands(fr, freqs["ftf"], freqs["bsf"], freqs["bpfo"], freqs["bpfi"],
                        n_harmonics=n_harmonics, n_sidebands=n_sidebands,
                        include=("FTF", "BSF"), shaft=True)
    bands += fault_bands(fr, freqs["ftf"], freqs["bsf"], freqs["bpfo"], freqs["bpfi"],
                         n_harmonics=n_def, n_sidebands=n_sidebands,
                         include=("BPFO", "BPFI"), shaft=False)
    return sorted((b for b in bands if b.centre <= fmax), key=lambda b: b.centre)


# --------------------------------------------------------------------------- peaks


def peak_table(f, A, bands, min_rel=0.0):
    """Largest spectral value inside each band, each bin attributed to one band only.

    A bin inside several (overlapping) bands belongs to the band whose centre is
    nearest (ties: the band listed first), so one spectral line is never listed
    under two labels.  A band then reports the maximum of ``A`` over its own
    bins.  A band narrower than the bin spacing that contains no bin claims the
    bin nearest its centre (if the centre lies within ``[f[0], f[-1]]``).  Bands
    left without bins are omitted.

    Parameters
    ----------
    f : array_like
        Increasing frequency axis, Hz.
    A : array_like
        Spectrum on ``f`` (same length).
    bands : sequence of Band or of (label, centre, lo, hi, ...) tuples
        E.g. from :func:`fault_bands`.
    min_rel : float, optional
        Keep only entries with amplitude >= ``min_rel`` times the largest entry
        (``0 <= min_rel <= 1``).

    Returns
    -------
    list of dict
        ``{"label": str, "freq_hz": float, "amplitude": float}``, sorted by
        amplitude descending.

    Examples
    --------
    >>> import numpy as np
    >>> f = np.arange(0.0, 200.0, 1.0)
    >>> A = np.zeros_like(f); A[100] = 3.0; A[110] = 1.0
    >>> bands = [("a", 100.0, 90.0, 115.0), ("b", 112.0, 105.0, 120.0)]
    >>> peak_table(f, A, bands)  # 110 Hz is nearer to b's centre
    [{'label': 'a', 'freq_hz': 100.0, 'amplitude': 3.0}, {'label': 'b', 'freq_hz': 110.0, 'amplitude': 1.0}]
    """
    f = np.asarray(f, dtype=np.float64)
    A = np.asarray(A, dtype=np.float64)
    if f.ndim != 1 or A.shape != f.shape:
        raise ValueError(f"f and A must be 1-D of equal length; got shapes {f.shape} and {A.shape}")
    if f.size == 0:
        return []
    if f.size > 1 and np.any(np.diff(f) <= 0):
        raise ValueError("f must be strictly increasing")
    min_rel = float(min_rel)
    if not 0.0 <= min_rel <= 1.0:
        raise ValueError(f"min_rel must be in [0, 1]; got {min_rel}")

    owner = np.full(f.size, -1, dtype=np.intp)
    best = np.full(f.size, np.inf)
    parsed = []
    for j, b in enumerate(bands):
        label, c, lo, hi = str(b[0]), float(b[1]), float(b[2]), float(b[3])
        if not lo <= hi:
            raise ValueError(f"band {label!r}: lo = {lo:g} Hz must not exceed hi = {hi:g} Hz")
        i0, i1 = np.searchsorted(f, lo, "left"), np.searchsorted(f, hi, "right")
        if i0 == i1:
            if not f[0] <= c <= f[-1]:
                parsed.append(label)
                continue
            k = int(np.clip(np.searchsorted(f, c), 1, f.size - 1))
            k = k - 1 if abs(f[k - 1] - c) <= abs(f[k] - c) else k
            i0, i1 = k, k + 1
        d = np.abs(f[i0:i1] - c)
        take = d < best[i0:i1]  # strict: an earlier band keeps a tie
        best[i0:i1][take] = d[take]
        owner[i0:i1][take] = j
        parsed.append(label)

    # Bins of one band are contiguous only without overlaps, so gather by owner.
    rows = []
    idx = np.flatnonzero(owner >= 0)
    if idx.size:
        own = owner[idx]
        srt = np.argsort(own, kind="stable")
        idx, own = idx[srt], own[srt]
        starts = np.flatnonzero(np.r_[True, own[1:] != own[:-1]])
        for s0, s1 in zip(starts, np.r_[starts[1:], own.size]):
            seg = idx[s0:s1]
            k = seg[np.argmax(A[seg])]
            rows.append({"label": parsed[own[s0]], "freq_hz": float(f[k]), "amplitude": float(A[k])})
    rows.sort(key=lambda r: -r["amplitude"])
    if rows and min_rel > 0.0:
        thr = min_rel * rows[0]["amplitude"]
        rows = [r for r in rows if r["amplitude"] >= thr]
    return rows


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
                   window="hann"):
    """Envelope spectrum of ``x`` and its peak table labelled with the fault bands.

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
    >>> res.table[0]["label"], res.table[0]["freq_hz"]
    ('1xBPFO', 107.0)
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
    band = default_envelope_band(fs) if band is None else _check_band(band, fs)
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
    return EnvelopeAnalysis(f, A, peak_table(f, A, bands), bands, band)
