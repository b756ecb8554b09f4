"""The numbers of a run, defined once: the instrument record, the amplitude at a line, the
signal statistics, and the documents built from them (the CLI's ``summary.json``, the sweep
table's metric columns; the reproduction reads its lines with :func:`line_bin` too).

What is measured is what a housing sensor sees: the housing velocity through the instrument
(``Result.sensor``, anti-aliased, mm/s), a Hann window, and the amplitude at a line read as the
largest bin within one bin of its kinematic frequency.
"""
from __future__ import annotations

import math

import numpy as np

INSTRUMENT_FS = 1000.0       # Hz: the paper's instrument
RECORD_SAMPLES = 4096        # the paper's record


def fault_frequency(scenario):
    """(name, Hz) of the line a scenario's first defect excites: BPFO, BPFI, or for a ball
    defect 2 x BSF (``2xBSF``: the pit meets both races once per spin, MODEL.md D14); for a
    healthy bearing the varying-compliance line N_b x FTF (``VC``).

    Examples
    --------
    >>> from bearing_cy import Scenario
    >>> name, f = fault_frequency(Scenario())
    >>> name, round(f, 2)          # 77.28 Hz less the cage's mean slip, 0.3 % (MODEL.md D13)
    ('BPFO', 77.05)
    """
    fr = scenario.frequencies()
    if not scenario.defects:
        return "VC", scenario.bearing.n_balls * fr["ftf"]
    race = scenario.defects[0].race
    if race == "ball":
        return "2xBSF", 2.0 * fr["bsf"]
    return ("BPFO", fr["bpfo"]) if race == "outer" else ("BPFI", fr["bpfi"])


def velocity_record(result, fs=INSTRUMENT_FS, n=None, margin_s=0.0):
    """The instrument's housing velocity record, m/s at ``fs``: the last ``n`` samples (None:
    every sample) before a margin of ``margin_s`` at the end (the anti-alias filter's edge),
    or every sample a run too short for both has."""
    _, v = result.sensor("velocity", fs)
    if n is None:
        return v
    margin = int(round(margin_s * fs))
    if len(v) >= n + margin:
        return v[len(v) - margin - n:len(v) - margin]
    return v[-n:] if len(v) > n else v


def line_bin(f, A, f0, tol_bins=1.0):
    """Index of the largest bin within ``tol_bins`` bins of ``f0`` (None: no bin there)."""
    df = f[1] - f[0]
    near = np.flatnonzero(np.abs(f - f0) <= (tol_bins + 0.01) * df)
    return int(near[np.argmax(A[near])]) if near.size else None


def amplitude_at(f, A, f0, tol_bins=1.0):
    """Largest amplitude within ``tol_bins`` bins of ``f0`` (NaN when no bin is there).

    Examples
    --------
    >>> import numpy as np
    >>> from bearing_cy.signals.spectra import amplitude_spectrum
    >>> t = np.arange(1000) / 1000.0
    >>> f, A = amplitude_spectrum(2.5 * np.sin(2 * np.pi * 50 * t), 1000.0)
    >>> round(amplitude_at(f, A, 50.4), 6)
    2.5
    """
    i = line_bin(f, A, f0, tol_bins)
    return float("nan") if i is None else float(A[i])


def signal_stats(x):
    """RMS, peak |x|, kurtosis m4/m2^2 and crest factor peak/RMS of ``x`` with its mean removed.

    The kurtosis is :func:`scipy.stats.kurtosis` with ``fisher=False`` (Pearson's m4/m2^2: 3 for
    Gaussian noise, 1.5 for a sine) and ``bias=True`` (the moments of the record itself).

    Examples
    --------
    >>> import numpy as np
    >>> s = signal_stats(np.sin(2 * np.pi * np.arange(400) / 40))
    >>> round(s["rms"], 6), round(s["kurtosis"], 6), round(s["crest"], 6)
    (0.707107, 1.5, 1.414214)
    """
    from scipy.stats import kurtosis
    x = np.asarray(x, dtype=float)
    if x.size == 0:
        nan = float("nan")
        return {"rms": nan, "peak": nan, "kurtosis": nan, "crest": nan}
    x = x - x.mean()
    m2 = float(np.mean(x * x))
    rms = math.sqrt(m2)
    peak = float(np.max(np.abs(x)))
    kurt = float(kurtosis(x, fisher=False, bias=True)) if m2 > 0 else float("nan")
    return {"rms": rms, "peak": peak, "kurtosis": kurt,
            "crest": peak / rms if rms > 0 else float("nan")}


def velocity_rms_mm_s(v):
    """RMS of a velocity record (m/s), mean removed, in mm/s."""
    return signal_stats(v)["rms"] * 1e3


STAT_KEYS = ("steps", "rhs_evals", "jac_evals", "root_evals", "events", "err_test_fails",
             "newton_fails", "wall_s")


#: Rate of the accelerometer the diagnosis in summary.json reads, Hz (CWRU's drive-end rate).
DIAGNOSIS_FS = 12000.0


#: the summary diagnoses at most the last 2^16 samples of the accelerometer (5.46 s at 12 kHz,
#: a resolution of 0.18 Hz): its memory is then bounded however long the run (a streamed run's
#: stays flat); the diagnosis figure reads the same samples
from solvers.result import DIAGNOSIS_MAX_SAMPLES  # noqa: E402
from bearing_cy.signals.spectra import peak_table
from solvers.impacts import strike_jitter


def diagnosis_of(result, fs=DIAGNOSIS_FS, n=DIAGNOSIS_MAX_SAMPLES, **kw):
    """The verdict (:func:`bearing_cy.signals.diagnosis.diagnose`) on the housing acceleration as an
    accelerometer at ``fs`` Hz records it (the output rate when that is lower), over its last
    ``n`` samples (None: all), or ``None`` with the reason when the record cannot be diagnosed
    (too short, a failed run)."""
    try:
        rate = fs if result.fs >= fs * (1 - 1e-9) else None
        return result.diagnose(fs=rate, n=n, **kw), None
    except (ValueError, ZeroDivisionError) as e:
        return None, str(e)


def summary(result, fs=INSTRUMENT_FS, n=RECORD_SAMPLES, n_peaks=20, diagnosis=True):
    """``summary.json`` of a simulation: solver, counters, frequencies, the significant
    labelled velocity lines (mm/s 0-pk at the instrument, over the last ``n`` samples: the
    paper's record; :func:`bearing_cy.signals.spectra.peak_table`, each with its ``snr_db``), the
    velocity RMS of that record, the ``impacts`` (:func:`impacts_of`: the peak contact force
    after settling and its Hertz pressure, and the impact-spacing ``jitter``, std / mean of
    the intervals between strikes, :func:`solvers.impacts.strike_jitter`) and (``diagnosis``) the verdict on the housing
    acceleration at 12 kHz (:func:`diagnosis_of`)."""
    v = velocity_record(result, fs)          # at the instrument's rate: small
    n = min(n, len(v))
    f, A = result.spectrum(fs=fs, n=n)
    table = peak_table(f, A, result.spectrum_bands(fs / 2))
    st = result.stats
    doc_diag = None
    if diagnosis:
        d, why = diagnosis_of(result)
        doc_diag = d.to_dict() if d is not None else {"fault": None, "error": why}
        if d is not None:
            doc_diag["fs_hz"] = DIAGNOSIS_FS if result.fs >= DIAGNOSIS_FS * (1 - 1e-9) \
                else float(result.fs)
            doc_diag["quantity"] = "housing acceleration, m/s^2"
    return {
        "diagnosis": doc_diag,
        "solver": result.solver,
        "status": result.status, "message": result.message,
        "stats": {k: st.get(k) for k in STAT_KEYS},
        "frequencies": result.scenario.frequencies(),
        "peaks": [{"label": p["label"], "freq_hz": p["freq_hz"], "amplitude_mm_s": p["amplitude"],
                   "snr_db": p["snr_db"]} for p in table[:n_peaks]],
        "velocity_rms_mm_s": velocity_rms_mm_s(v[-n:]),
        "impacts": impacts_of(result),
        "instrument": {"fs_hz": fs, "samples": n},
        "simulated": result.options,
    }


def impacts_of(result):
    """``peak_force_n`` (N), the largest contact force after settling, and ``peak_stress_pa``
    (Pa), its Hertz maximum pressure (:attr:`solvers.Result.impacts`), with where: ``t`` (s),
    ``ball``, ``race``."""
    im = result.impacts
    return {"peak_force_n": im["peak_force_n"], "peak_stress_pa": im["peak_stress_pa"],
            "t": im["t"], "ball": im["ball"], "race": im["race"], "jitter": im["jitter"],
            "jitter_by_defect": im["jitter_by_defect"], "strikes": im["strikes"]}


def case_metrics(result, fs=INSTRUMENT_FS, n_harmonics=3):
    """The sweep table's amplitude and signal-statistic columns of one Result (schema:
    :mod:`studies.sweep`): the amplitudes at 1..n x the fault frequency and at the shaft
    frequency (whole instrument record), the velocity statistics at the instrument and the
    acceleration statistics at the output rate."""
    s = result.scenario
    name, f0 = fault_frequency(s)
    f, A = result.spectrum(fs=fs)
    fr = s.frequencies()["fr"]
    out = {"fault": name, "fault_hz": float(f0)}
    for h in range(1, n_harmonics + 1):
        out[f"amp_{h}x_mm_s"] = amplitude_at(f, A, h * f0)
    out["shaft_hz"] = float(fr)
    out["amp_shaft_mm_s"] = amplitude_at(f, A, fr)
    vs = signal_stats(velocity_record(result, fs))
    out.update({"velocity_rms_mm_s": vs["rms"] * 1e3, "velocity_peak_mm_s": vs["peak"] * 1e3,
                "velocity_kurtosis": vs["kurtosis"], "velocity_crest": vs["crest"]})
    a = signal_stats(result.a_h)
    out.update({"accel_rms_m_s2": a["rms"], "accel_peak_m_s2": a["peak"],
                "accel_kurtosis": a["kurtosis"], "accel_crest": a["crest"]})
    settle = result.options.get("settle", 0.0) if result.options else 0.0
    jit = strike_jitter(result.events, settle, len(s.defects))["jitter"]
    out["jitter"] = float("nan") if jit is None else float(jit)
    return out


def nan_metrics(n_harmonics):
    """The metric columns of a case that has none (failed): NaN, fault None."""
    keys = (["fault_hz"] + [f"amp_{h}x_mm_s" for h in range(1, n_harmonics + 1)]
            + ["shaft_hz", "amp_shaft_mm_s", "velocity_rms_mm_s", "velocity_peak_mm_s",
               "velocity_kurtosis", "velocity_crest", "accel_rms_m_s2", "accel_peak_m_s2",
               "accel_kurtosis", "accel_crest", "jitter"])
    return {"fault": None, **{k: float("nan") for k in keys}}
