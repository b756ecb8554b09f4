"""The paper's study reproduced: Shah & Patel (2019), Measurement 137, 535-555.

:func:`reproduce` runs the paper's grid (4 loads x 4 defect widths x 2 races x dry/lubricated,
with the healthy bearing, at 1500 rpm), a sensitivity study of the lubricated results to the
reconstructed film regressions and to the structural loss factor, and an amplitude-against-speed
sweep; :func:`write_report` turns the run into ``README.md``, figures (PNG) and ``results.json``
(every case's numbers) plus ``spectra.npz`` (every case's velocity spectrum). The command line is
``bearing-cy reproduce shah2019``.

Nothing in the report is typed by hand: every number of ours comes from the run (the JSON
document), every number of the paper's from :data:`PAPER` below, which cites where each is printed.
The claims are decided by the rules stated in :data:`RULES`, computed from the data.

What is compared is what the paper plots: the housing velocity (mm/s) seen by a 1 kHz instrument
(anti-aliased, MODEL.md D8), a 4096-sample record when the run is long enough (the paper's
record), a Hann window, and the amplitude at a line read as the largest bin within one bin of the
kinematic frequency (:func:`solvers.sweep.summarize`'s rule).
"""
from __future__ import annotations

import math
import os
import platform
import time

import numpy as np

from .api import SolverError, simulate

# ----------------------------------------------------------------------------------------------
# The paper's published numbers (data, cited). Section numbers are those of the paper.
PAPER = {
    "citation": "D. S. Shah, V. N. Patel, A dynamic model for vibration studies of dry and "
                "lubricated deep groove ball bearings considering local defects on races, "
                "Measurement 137 (2019) 535-555",
    "speed_rpm": 1500.0,                                    # §5, Table 1
    "loads_kg": [0.0, 12.0, 22.0, 32.0],                    # §5.2, Table 1
    "widths_mm": [0.3, 0.5, 1.0, 1.5],                      # §4: EDM defects, depth 0.1 mm
    "depth_mm": 0.1,
    "instrument": {"fs_hz": 1000.0, "samples": 4096},       # §4
    # Fig. 21 / §5.2.2: BPFO computed 77.28 Hz, measured 78.89 Hz (0.3 mm outer race, 22 kg)
    "bpfo_computed_hz": 77.28, "bpfo_measured_hz": 78.89,
    # Fig. 9 / §5.2.1: BPFI computed 122.72 Hz; sidebands BPFI -+ f_s "99 Hz and 147 Hz"; a
    # peak at f_s - f_c = 15.37 Hz in Fig. 9(c) (0.3 mm inner race, 12 kg)
    "bpfi_computed_hz": 122.72, "bpfi_minus_fs_hz": 99.0, "bpfi_plus_fs_hz": 147.0,
    "fs_minus_fc_hz": 15.37,
    # §5.1: f_s in the healthy spectra (Fig. 8), simulated against measured: 0.08 % dry,
    # 3.76 % lubricated
    "fs_error_pct": {"dry": 0.08, "lubricated": 3.76},
    # Table A.1, §5.2.2 and §6: largest difference between simulated and measured defect
    # frequencies
    "max_frequency_error_pct": {"dry": 5.24, "lubricated": 3.51},
    "sources": {
        "bpfo": "§5.2.2, Fig. 21", "bpfi": "§5.2.1, Fig. 9", "sidebands": "§5.2.1, Fig. 9",
        "fs_minus_fc": "§5.2.1, Fig. 9(c)", "fs": "§5.1, Fig. 8",
        "max_error": "§5.2.2, Table A.1, §6",
    },
}

CLAIMS = (
    ("A healthy bearing shows f_s and its harmonics.", "§5.1, Fig. 8; §6"),
    ("An outer-race defect shows BPFO and its harmonics.", "§5.2.2, Figs. 21-24"),
    ("An inner-race defect shows BPFI, its harmonics and BPFI ± f_s.",
     "§5.2.1, Figs. 9, 11-13; §6"),
    ("The BPFO amplitude falls as the load rises, and the f_s amplitude rises.",
     "§5.2.2.1, Figs. 25-28; §6"),
    ("There is no clear trend of the BPFI amplitude with load.", "§5.2.1.1, Figs. 10, 14-16; §6"),
    ("The amplitude rises with defect size on both races, dry and lubricated.",
     "§5.2.1.2, §5.2.2.2, Figs. 17-20, 29-31; §6"),
    ("Lubricated amplitudes are lower than dry ones.", "§5.2.1.2, §5.2.2.2; §6"),
    ("An outer-race defect gives more amplitude than an inner-race defect of the same size.",
     "§6"),
)

PRESENT_FACTOR = 10.0     # a line is present when >= this x the spectrum's floor ...
LOCAL_BINS = 3            # ... and above the spectrum LOCAL_BINS bins either side (not leakage)
FLOOR_BAND = (5.0, 400.0)  # Hz: the floor is the median amplitude here (the usable band at 1 kHz)
TREND_SHARE = 0.75        # a trend holds when >= this share of the comparisons go its way
PEAK_WINDOW = 0.04        # peak frequencies are searched within +-4 % of the kinematic value

RULES = {
    "present": (f"a line is *present* when its amplitude (the largest bin within one bin of the "
                f"kinematic frequency) is at least {PRESENT_FACTOR:g} x the spectrum's floor (the "
                f"median amplitude over {FLOOR_BAND[0]:g}-{FLOOR_BAND[1]:g} Hz) and exceeds the "
                f"spectrum {LOCAL_BINS} bins on either side (a line, not another line's leakage)"),
    "share": (f"a presence claim agrees when it holds in at least {100 * TREND_SHARE:.0f} % of "
              f"the cases it is about"),
    "trend": (f"a trend claim agrees when at least {100 * TREND_SHARE:.0f} % of the comparisons "
              f"(each step to the next load or size, all else equal) go its way; \"no clear "
              f"trend\" agrees when the rising share lies strictly between "
              f"{100 * (1 - TREND_SHARE):.0f} % and {100 * TREND_SHARE:.0f} %"),
}

REDUCED = {"loads_kg": [12.0, 22.0], "widths_mm": [0.3, 1.0], "speeds_rpm": [1000.0, 2000.0],
           "sens_loads_kg": [22.0], "sens_widths_mm": [0.3]}
FULL = {"loads_kg": PAPER["loads_kg"], "widths_mm": PAPER["widths_mm"],
        "speeds_rpm": [500.0 + 250.0 * i for i in range(11)],
        "sens_loads_kg": [12.0, 22.0], "sens_widths_mm": PAPER["widths_mm"]}
SPEED_CASE = {"load_kg": 22.0, "width_mm": 0.5}          # the speed sweep's defect and load

# sensitivity variants: name -> case fields (applied to lubricated cases; the loss factor to
# dry and lubricated ones)
EHL_VARIANTS = (("k_EHL x 0.5", {"k_scale": 0.5}), ("k_EHL x 2", {"k_scale": 2.0}),
                ("c_EHL x 0.5", {"c_scale": 0.5}), ("c_EHL x 2", {"c_scale": 2.0}),
                ("EHL frozen at Q_max", {"ehl": "frozen"}),
                ("paper's coupling (eq. 17)", {"coupling": "paper"}))
LOSS_FACTORS = (2e-4, 1e-3)                               # MODEL.md §7: range of steel


# ----------------------------------------------------------------------------------------------
def case(group, race="outer", width_mm=0.3, load_kg=22.0, lubricated=False, rpm=1500.0,
         variant="baseline", k_scale=1.0, c_scale=1.0, ehl="instantaneous", coupling="series",
         loss_factor=None):
    """One case of the study as plain data (CLI units: mm, kg, rpm). ``race`` "none": healthy."""
    return {"group": group, "race": race, "width_mm": float(width_mm) if race != "none" else 0.0,
            "load_kg": float(load_kg), "lubricated": bool(lubricated), "rpm": float(rpm),
            "variant": variant, "k_scale": k_scale, "c_scale": c_scale, "ehl": ehl,
            "coupling": coupling, "loss_factor": loss_factor}


def scenario_of(c):
    """The :class:`~bearing_cy.scenario.Scenario` (SI) of a :func:`case`."""
    from bearing_cy import Defect, G, Lubricant, Options, Rig, Scenario
    defects = () if c["race"] == "none" else (
        Defect(c["race"], c["width_mm"] * 1e-3, PAPER["depth_mm"] * 1e-3),)
    rig = Rig() if c["loss_factor"] is None else Rig(loss_factor=c["loss_factor"])
    return Scenario(speed=c["rpm"] * 2 * math.pi / 60, load=c["load_kg"] * G,
                    lubricated=c["lubricated"], defects=defects, rig=rig,
                    lubricant=Lubricant(k_ehl_scale=c["k_scale"], c_ehl_scale=c["c_scale"]),
                    options=Options(ehl=c["ehl"], film_coupling=c["coupling"]))


def line_frequencies(scenario):
    """Named lines (Hz) every case is read at: shaft harmonics, cage, BPFO and BPFI with three
    harmonics, BPFI -+ f_s and f_s - FTF."""
    fr = scenario.frequencies()
    fs, ftf, bo, bi = fr["fr"], fr["ftf"], fr["bpfo"], fr["bpfi"]
    out = {f"{k}xfr": k * fs for k in (1, 2, 3)}
    out["FTF"] = ftf
    out["fr-FTF"] = fs - ftf
    for k in (1, 2, 3):
        out[f"{k}xBPFO"] = k * bo
        out[f"{k}xBPFI"] = k * bi
    out["1xBPFI-1xfr"] = bi - fs
    out["1xBPFI+1xfr"] = bi + fs
    return out


def record(result, fs=1000.0, n=4096):
    """The instrument's velocity record (m/s at ``fs``): the last ``n`` samples before a 25 ms
    margin at the end (the anti-alias filter's edge), or every sample a short run has."""
    _, v = result.sensor("velocity", fs)
    margin = int(round(0.025 * fs))
    if len(v) >= n + margin:
        return v[len(v) - margin - n:len(v) - margin]
    return v[-n:] if len(v) > n else v


def read_spectrum(f, A, freqs):
    """Amplitude (mm/s), presence and interpolated peak frequency of each named line."""
    df = f[1] - f[0]
    band = (f >= FLOOR_BAND[0]) & (f <= FLOOR_BAND[1])
    floor = float(np.median(A[band])) if band.any() else float(np.median(A))
    lines = {}
    for name, f0 in freqs.items():
        if f0 > f[-1]:
            continue
        near = np.flatnonzero(np.abs(f - f0) <= 1.01 * df)
        if near.size == 0:
            continue
        i = int(near[np.argmax(A[near])])
        a = float(A[i])
        lo, hi = max(i - LOCAL_BINS, 0), min(i + LOCAL_BINS, len(A) - 1)
        present = bool(a >= PRESENT_FACTOR * floor and a > A[lo] and a > A[hi])
        # the spectrum's largest local maximum within +-PEAK_WINDOW, Gaussian-interpolated
        win = np.flatnonzero(np.abs(f - f0) <= max(PEAK_WINDOW * f0, 1.01 * df))
        j = int(win[np.argmax(A[win])])
        fp = float(f[j])
        # interpolate only at an interior local maximum: the offset then stays within half a bin
        if (0 < j < len(A) - 1 and min(A[j - 1], A[j], A[j + 1]) > 0
                and A[j] >= A[j - 1] and A[j] >= A[j + 1]):
            la, lb, lc = np.log(A[j - 1]), np.log(A[j]), np.log(A[j + 1])
            den = la - 2 * lb + lc
            if den < 0:
                fp += float(np.clip(0.5 * (la - lc) / den, -0.5, 0.5)) * df
        lines[name] = {"hz": f0, "mm_s": a, "present": present, "peak_hz": fp,
                       "peak_mm_s": float(A[j])}
    return floor, lines


def top_peaks(f, A, k=5, fmin=2.0, fmax=FLOOR_BAND[1]):
    """The k largest local maxima (Hz, mm/s) in [fmin, fmax], strongest first."""
    sel = np.flatnonzero((f >= fmin) & (f <= fmax))
    sel = sel[(sel > 0) & (sel < len(A) - 1)]
    loc = sel[(A[sel] >= A[sel - 1]) & (A[sel] >= A[sel + 1])]
    loc = loc[np.argsort(A[loc])[::-1][:k]]
    return [[float(f[i]), float(A[i])] for i in loc]


def case_summary(result, fs=1000.0, n=4096):
    """What the report needs from one simulation (small; no Result crosses processes): the line
    amplitudes, the floor, the top peaks, the RMS and the spectrum up to fs/2 (float32)."""
    from bearing_cy.analysis import amplitude_spectrum
    from .sweep import fault_frequency
    v = record(result, fs, n)
    f, A = amplitude_spectrum(v * 1e3, fs, window="hann")
    floor, lines = read_spectrum(f, A, line_frequencies(result.scenario))
    name, f0 = fault_frequency(result.scenario)
    key = {"BPFO": "1xBPFO", "BPFI": "1xBPFI"}.get(name)
    return {"fault": name, "fault_hz": f0,
            "fault_mm_s": lines[key]["mm_s"] if key else lines["1xfr"]["mm_s"],
            "floor_mm_s": floor, "lines": lines, "top_peaks": top_peaks(f, A),
            "velocity_rms_mm_s": float(np.std(v) * 1e3), "samples": int(len(v)),
            "df_hz": float(f[1] - f[0]), "steps": result.stats.get("steps"),
            "events": result.stats.get("events"), "wall_s": result.stats.get("wall_s"),
            "status": result.status, "message": result.message,
            "_spectrum": A.astype(np.float32), "_f": f}


def _work(job):
    c, kw = job
    try:
        r = simulate(scenario_of(c), progress=False, **kw)
        return case_summary(r)
    except SolverError as e:
        return {"status": e.status, "message": str(e)}


def run_cases(cases, *, duration, settle, workers=None, scheduler=None, progress=None,
              label="cases", solver="cvode"):
    """Simulate :func:`case` dicts on the sweep engine's executors (local processes, or a Dask
    cluster when ``scheduler`` is given) with a progress bar; returns one summary per case, in
    order.

    (:func:`solvers.campaign.run_sweep` keeps a fixed set of columns per case; the report needs
    every named line and the spectrum, so the jobs here return :func:`case_summary`.)
    """
    from .campaign import map_jobs
    kw = dict(solver=solver, duration=duration, settle=settle)
    return map_jobs(_work, [(c, kw) for c in cases], workers=workers, scheduler=scheduler,
                    progress=progress, label=label)


# ----------------------------------------------------------------------------------------------
def study_cases(reduced=False):
    """(grid, sensitivity, speed) case lists of the study (``reduced``: the CI-sized one)."""
    p = REDUCED if reduced else FULL
    grid = []
    for lub in (False, True):
        for m in p["loads_kg"]:
            grid.append(case("grid", "none", 0.0, m, lub))
            for race in ("outer", "inner"):
                for w in p["widths_mm"]:
                    grid.append(case("grid", race, w, m, lub))
    sens = []
    for race in ("outer", "inner"):
        for m in p["sens_loads_kg"]:
            for w in p["sens_widths_mm"]:
                for name, ch in EHL_VARIANTS:
                    sens.append(case("sensitivity", race, w, m, True, variant=name, **ch))
                for eta in LOSS_FACTORS:
                    for lub in (False, True):
                        sens.append(case("sensitivity", race, w, m, lub,
                                         variant=f"loss factor {eta:g}", loss_factor=eta))
    speed = [case("speed", race, SPEED_CASE["width_mm"], SPEED_CASE["load_kg"], lub, rpm)
             for race in ("outer", "inner") for lub in (False, True) for rpm in p["speeds_rpm"]]
    return grid, sens, speed


def reproduce(reduced=False, duration=None, settle=None, workers=None, progress=None,
              speed_sweep=True, sensitivity=True, scheduler=None):
    """Run the study and return ``(doc, spectra)``: the JSON document of :func:`write_report`
    and the per-case spectra ``{"f": ..., "A_<i>": ...}`` (i indexes ``doc["cases"]``).

    Parameters
    ----------
    reduced : bool
        The CI-sized study: 2 loads x 2 widths x 2 races x 2 contacts + healthy, a smaller
        sensitivity set and 2 speeds; default duration 0.1 s after 0.05 s settling.
    duration, settle : float or None
        Simulated s kept per case and s discarded first (full default: 4.2 s, so that 4096
        instrument samples fit before the filter margin; settling 0.2 s, MODEL.md D6).
    workers : int or None
        Processes (default: the CPU count).
    speed_sweep, sensitivity : bool
        Run those parts.
    scheduler : str or distributed.Client, optional
        Run the cases on this Dask cluster instead of local processes.

    Examples
    --------
    >>> from solvers.reproduce import study_cases
    >>> grid, sens, speed = study_cases(reduced=True)
    >>> len(grid), sorted({c["race"] for c in grid})
    (20, ['inner', 'none', 'outer'])
    """
    from bearing_cy._validate import check_real
    duration = check_real("duration", (0.1 if reduced else 4.2) if duration is None
                          else duration, "s", 0.0, 1e3, lo_open=True)
    settle = check_real("settle", (0.05 if reduced else 0.2) if settle is None else settle,
                        "s", 0.0, 1e3)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise ValueError(f"workers = {workers!r}: give a positive integer")
    grid, sens, speed = study_cases(reduced)
    if not sensitivity:
        sens = []
    if not speed_sweep:
        speed = []
    cases = grid + sens + speed
    load0 = os.getloadavg() if hasattr(os, "getloadavg") else None
    wall = {}
    rows = []
    for part, cs in (("grid", grid), ("sensitivity", sens), ("speed", speed)):
        if not cs:
            continue
        t0 = time.perf_counter()
        rows += run_cases(cs, duration=duration, settle=settle, workers=workers,
                          scheduler=scheduler, progress=progress, label=part)
        wall[part] = time.perf_counter() - t0
    spectra = {}
    out = []
    for i, (c, r) in enumerate(zip(cases, rows)):
        r = dict(r)
        A, f = r.pop("_spectrum", None), r.pop("_f", None)
        if A is not None:
            spectra[f"A_{i}"] = A
            spectra.setdefault(f"f_{len(A)}", f.astype(np.float64))
        out.append({"id": i, **c, **r})
    load1 = os.getloadavg() if hasattr(os, "getloadavg") else None
    doc = {
        "command": "bearing-cy reproduce shah2019" + (" --reduced" if reduced else ""),
        "settings": {"reduced": reduced, "duration_s": duration, "settle_s": settle,
                     "solver": "cvode", "instrument_fs_hz": 1000.0, "record_samples": 4096,
                     "window": "hann", "workers": workers or os.cpu_count()},
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform(),
                    "python": platform.python_version(), "loadavg_before": load0,
                    "loadavg_after": load1},
        "wall_s": {**wall, "total": sum(wall.values())},
        "started_utc": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "paper": PAPER,
        "rules": RULES,
        "cases": out,
    }
    analyse(doc)
    return doc, spectra


# ----------------------------------------------------------------------------------------------
def _ok(r):
    return r.get("status", -1) >= 0 and "lines" in r


def _select(doc, **kw):
    return [r for r in doc["cases"] if all(r.get(k) == v for k, v in kw.items()) and _ok(r)]


def _share(flags):
    flags = list(flags)
    return (sum(flags) / len(flags)) if flags else float("nan"), sum(flags), len(flags)


def _steps(rows, axis, value, group_keys):
    """Consecutive-step comparisons of ``value(row)`` along ``axis`` within groups: list of
    (group, from, to, v_from, v_to)."""
    groups = {}
    for r in rows:
        groups.setdefault(tuple(r[k] for k in group_keys), []).append(r)
    out = []
    for g, rs in sorted(groups.items()):
        rs = sorted(rs, key=lambda r: r[axis])
        for a, b in zip(rs, rs[1:]):
            out.append((g, a[axis], b[axis], value(a), value(b)))
    return out


def _pct(x):
    return "n/a" if x != x else f"{100 * x:.0f} %"


def _verdict_share(x):
    if x != x:
        return "undecided"
    return "agrees" if x >= TREND_SHARE else "disagrees"


def physics(doc):
    """Numbers the explanations quote, computed from the model (static and film), per load."""
    from bearing_cy import Defect, G, Scenario
    from bearing_cy.static import load_distribution
    widths = sorted({r["width_mm"] for r in doc["cases"] if r["race"] != "none"
                     and r["group"] == "grid"})
    loads = sorted({r["load_kg"] for r in doc["cases"] if r["group"] == "grid"})
    s0 = Scenario()
    K = s0.stiffness()["k_combined"]
    out = {"K_combined": K, "loads": [], "psi_um": {}}
    for w in widths:
        out["psi_um"][f"{w:g}"] = Defect("outer", w * 1e-3).psi(s0.bearing) * 1e6
    for m in loads:
        s = Scenario(load=m * G)
        q = load_distribution(s)["q_max"]
        delta = (q / K) ** (2 / 3)
        lost = {}
        for w in widths:
            psi = min(Defect("outer", w * 1e-3).psi(s.bearing), PAPER["depth_mm"] * 1e-3)
            lost[f"{w:g}"] = q - K * max(delta - psi, 0.0) ** 1.5
        out["loads"].append({"load_kg": m, "q_max_N": q, "delta_um": delta * 1e6,
                             "force_lost_N": lost})
    sl = Scenario(lubricated=True)
    film = sl.film_summary()
    q22 = load_distribution(sl)["q_max"]
    ci, co = sl.contacts()
    beta = 1e-5           # the default dry law (Options.dry_damping "tangent")
    out["film_22kg"] = {**film, "q_max_N": q22,
                        "c_dry_in": 1.5 * beta * ci.K * (q22 / ci.K) ** (1 / 3),
                        "c_dry_out": 1.5 * beta * co.K * (q22 / co.K) ** (1 / 3),
                        "film_compliance_um": q22 / film["k_ehl_out"] * 1e6}
    rig = s0.rig
    out["mode_hz"] = math.sqrt(rig.K_s / (rig.M_s + rig.M_h)) / (2 * math.pi)
    return out


def analyse(doc):
    """Add the frequency table, the claims, the sensitivity and the speed tables to ``doc``."""
    from bearing_cy import Scenario
    fr = Scenario().frequencies()
    doc["kinematics"] = {**fr, "fr_minus_ftf": fr["fr"] - fr["ftf"]}
    doc["physics"] = physics(doc)
    doc["frequency_table"] = frequency_table(doc)
    doc["sensitivity"] = sensitivity(doc)
    doc["claims"] = claims(doc)
    mode = doc["physics"]["mode_hz"]
    doc["speed"] = []
    for r in _select(doc, group="speed"):
        n = max(1, int(round(mode / r["fault_hz"])))
        doc["speed"].append({**{k: r[k] for k in ("race", "lubricated", "rpm", "fault",
                                                 "fault_hz", "fault_mm_s",
                                                 "velocity_rms_mm_s")},
                             "near_mode_n": n, "near_mode_hz": n * r["fault_hz"]})
    return doc


def figure_cases(doc):
    """The cases of the paper's Figs. 8, 9 and 21: {fig: {"dry": row, "lubricated": row}}."""
    spec = {"8": ("none", 0.0, 12.0), "9": ("inner", 0.3, 12.0), "21": ("outer", 0.3, 22.0)}
    out = {}
    for fig, (race, w, m) in spec.items():
        d = {}
        for lub in (False, True):
            rs = _select(doc, group="grid", race=race, width_mm=w, load_kg=m, lubricated=lub)
            if rs:
                d["lubricated" if lub else "dry"] = rs[0]
        out[fig] = d
    return out


def frequency_table(doc):
    """Our peak frequencies against the paper's: one row per line and contact."""
    P, kin, figs = PAPER, doc["kinematics"], figure_cases(doc)
    spec = (  # (line, figure, our line name, kinematic Hz, paper computed, paper measured)
        ("f_s (healthy)", "8", "1xfr", kin["fr"], P["speed_rpm"] / 60, None),
        ("BPFO", "21", "1xBPFO", kin["bpfo"], P["bpfo_computed_hz"], P["bpfo_measured_hz"]),
        ("2 x BPFO", "21", "2xBPFO", 2 * kin["bpfo"], None, None),
        ("BPFI", "9", "1xBPFI", kin["bpfi"], P["bpfi_computed_hz"], None),
        ("BPFI - f_s", "9", "1xBPFI-1xfr", kin["bpfi"] - kin["fr"], None, P["bpfi_minus_fs_hz"]),
        ("BPFI + f_s", "9", "1xBPFI+1xfr", kin["bpfi"] + kin["fr"], None, P["bpfi_plus_fs_hz"]),
        ("f_s - f_c", "9", "fr-FTF", kin["fr_minus_ftf"], None, P["fs_minus_fc_hz"]),
    )
    rows = []
    for line, fig, name, f_kin, p_comp, p_meas in spec:
        row = {"line": line, "figure": fig, "name": name, "kinematic_hz": f_kin,
               "paper_computed_hz": p_comp, "paper_measured_hz": p_meas}
        for contact, r in figs.get(fig, {}).items():
            ln = r["lines"].get(name)
            if ln is None:
                continue
            ref = p_meas if p_meas is not None else f_kin
            row[contact] = {"peak_hz": ln["peak_hz"], "peak_mm_s": ln["peak_mm_s"],
                            "present": ln["present"],
                            "error_pct": abs(ln["peak_hz"] - ref) / ref * 100.0,
                            "against": "paper measured" if p_meas is not None else "kinematic"}
        rows.append(row)
    return rows


def claims(doc):
    """The paper's eight claims, each with our number, a verdict and, where we disagree, why."""
    ph = doc["physics"]
    g = [r for r in _select(doc, group="grid")]
    healthy = [r for r in g if r["race"] == "none"]
    outer = [r for r in g if r["race"] == "outer"]
    inner = [r for r in g if r["race"] == "inner"]
    P = lambda r, n: r["lines"][n]["present"] if n in r["lines"] else False   # noqa: E731
    A = lambda r, n: r["lines"][n]["mm_s"] if n in r["lines"] else float("nan")  # noqa: E731
    out = []

    # 1 healthy: f_s and harmonics
    s1, k1, n1 = _share(P(r, "1xfr") for r in healthy)
    s1h, k1h, _ = _share(P(r, "2xfr") or P(r, "3xfr") for r in healthy)
    ratio = float(np.median([A(r, "1xfr") / r["floor_mm_s"] for r in healthy])) if healthy \
        else float("nan")
    tops = sorted({round(r["top_peaks"][0][0], 2) for r in healthy if r["top_peaks"]})
    v = "agrees" if min(s1, s1h) >= TREND_SHARE else ("undecided" if s1 != s1 else "disagrees")
    why = ""
    if v == "disagrees":
        why = (f"A healthy bearing in the paper's equations (MODEL.md §9) changes in time only "
               f"through the ball angles θ_i(t) = 2πi/N_b + ω_c t: its stiffness varies at the "
               f"ball pass N_b·FTF = {doc['kinematics']['bpfo']:.2f} Hz and harmonics. Nothing "
               f"in it turns at f_s: the shaft's rotation enters only through an inner-race "
               f"defect's position, or through an unbalance, which the paper leaves out and this "
               f"run keeps at zero. Our healthy spectra read {ratio:.3g} × the floor at f_s "
               f"(median); the strongest line of each healthy case lies at "
               f"{', '.join(f'{x:.2f}' for x in tops)} Hz (N_b·FTF harmonics, and the lines "
               f"near the shaft-housing mode). The paper's f_s lines need a source its equations "
               f"do not contain (unbalance, misalignment, runout; it names the first two in "
               f"§5.2.1.1).")
    out.append({"number": f"1×f_s present in {k1}/{n1} healthy cases, 2× or 3× f_s in "
                          f"{k1h}/{n1}; A(f_s) = {ratio:.3g} × floor (median)",
                "values": {"share_fs": s1, "share_harmonics": s1h, "fs_over_floor": ratio,
                           "top_lines_hz": tops},
                "rule": "1×f_s and (2× or 3× f_s) present; " + RULES["share"], "verdict": v,
                "why": why})

    # 2 outer: BPFO and harmonics
    s2, k2, n2 = _share(all(P(r, f"{h}xBPFO") for h in (1, 2, 3)) for r in outer)
    miss = {h: sum(not P(r, f"{h}xBPFO") for r in outer) for h in (1, 2, 3)}
    v = _verdict_share(s2)
    why = "" if v != "disagrees" else (
        "Missing lines, cases: " + ", ".join(f"{h}×BPFO {n}" for h, n in miss.items() if n)
        + ". An outer-race defect is fixed, so every ball pass loses the same contact force "
          "and the excitation is periodic at BPFO; a harmonic is missing where the impulse's "
          "own spectrum is small there (a long impulse, a wide defect) or where it drowns in "
          "the lines around the shaft-housing mode.")
    out.append({"number": f"1×, 2× and 3×BPFO present in {k2}/{n2} outer-race cases",
                "values": {"share": s2, "missing": miss},
                "rule": "1×, 2× and 3×BPFO present; " + RULES["share"], "verdict": v,
                "why": why})

    # 3 inner: BPFI, harmonics and BPFI -+ f_s
    names3 = ("1xBPFI", "2xBPFI", "1xBPFI-1xfr", "1xBPFI+1xfr")
    s3, k3, n3 = _share(all(P(r, n) for n in names3) for r in inner)
    miss3 = {n: sum(not P(r, n) for r in inner) for n in names3}
    v = _verdict_share(s3)
    why = "" if v != "disagrees" else (
        "Missing lines, cases: " + ", ".join(f"{n} {k}" for n, k in miss3.items() if k)
        + ". The inner-race defect turns with the shaft through the load zone once per "
          "revolution, so its impacts are modulated at f_s (sidebands BPFI ± f_s); where the "
          "ball loads outside the zone are small the modulation is weak.")
    out.append({"number": f"BPFI, 2×BPFI and BPFI ± f_s present in {k3}/{n3} inner-race cases",
                "values": {"share": s3, "missing": miss3},
                "rule": "1×, 2×BPFI and both BPFI ± f_s present; " + RULES["share"],
                "verdict": v, "why": why})

    # 4 BPFO falls with load; f_s rises
    st = _steps(outer, "load_kg", lambda r: A(r, "1xBPFO"), ("width_mm", "lubricated"))
    s4, k4, n4 = _share(b < a for _, _, _, a, b in st)
    # f_s "rises" only where there is an f_s line to rise (present at the higher load)
    st_f = _steps(outer, "load_kg", lambda r: (A(r, "1xfr"), P(r, "1xfr")),
                  ("width_mm", "lubricated"))
    s4f, k4f, n4f = _share(b[0] > a[0] and b[1] for _, _, _, a, b in st_f)
    fs_floor = float(np.median([A(r, "1xfr") / r["floor_mm_s"] for r in outer])) if outer \
        else float("nan")
    v = "undecided" if s4 != s4 else ("agrees" if min(s4, s4f) >= TREND_SHARE else "disagrees")
    why = ""
    if v == "disagrees":
        lo, hi = ph["loads"][0], ph["loads"][-1]
        w0 = min(lo["force_lost_N"], key=float)
        parts = []
        if s4 < TREND_SHARE:
            # the BPFO line also carries the ball-pass (varying compliance) excitation
            hv = sorted((r["load_kg"], A(r, "1xBPFO")) for r in healthy if not r["lubricated"])
            w_min = min(r["width_mm"] for r in outer)
            dv = sorted((r["load_kg"], r["fault_mm_s"]) for r in outer
                        if not r["lubricated"] and r["width_mm"] == w_min)
            vc = (" At 1×BPFO the defect adds to the ball-pass (varying-compliance) line "
                  "that a healthy bearing has too: healthy, dry "
                  + ", ".join(f"{a:.3g}" for _, a in hv) + " mm/s at "
                  + ", ".join(f"{m:g}" for m, _ in hv) + " kg, against "
                  + ", ".join(f"{a:.3g}" for _, a in dv) + f" mm/s with the {w_min:g} mm "
                  f"defect. The two add with their phases, so the small-defect line need not "
                  f"follow either.") if hv and dv else ""
            parts.append(
                f"BPFO: the defect takes ψ = {ph['psi_um'][w0]:.2f} µm ({w0} mm) out of a ball's "
                f"contact, whose Hertz approach grows with the load (most loaded ball "
                f"{lo['q_max_N']:.1f} N, {lo['delta_um']:.2f} µm at {lo['load_kg']:g} kg; "
                f"{hi['q_max_N']:.1f} N, {hi['delta_um']:.2f} µm at {hi['load_kg']:g} kg). The "
                f"force a ball loses in the defect, Q − K⟨δ − ψ⟩^3/2, grows with it "
                f"({lo['force_lost_N'][w0]:.1f} N to {hi['force_lost_N'][w0]:.1f} N), so the "
                f"excitation does not fall with the load. The paper's reasons (less ball-speed "
                f"fluctuation, a closing clearance) need ball slip and speed variation; the "
                f"equations prescribe θ_i(t). The line rises in {_pct(1 - s4)} of the "
                f"steps." + vc)
        if s4f < TREND_SHARE:
            parts.append(
                f"f_s: an outer-race defect does not turn, and nothing else in the outer-race "
                f"cases turns at f_s (no unbalance): A(f_s) = {fs_floor:.3g} × the floor "
                f"(median), so its steps follow the floor, not the load.")
        why = " ".join(parts)
    out.append({"number": f"1×BPFO falls in {k4}/{n4} load steps ({_pct(s4)}); 1×f_s rises in "
                          f"{k4f}/{n4f} ({_pct(s4f)})",
                "values": {"share_bpfo_falls": s4, "share_fs_rises": s4f,
                           "fs_over_floor": fs_floor},
                "rule": "both shares ≥ " + _pct(TREND_SHARE) + " (an f_s step counts as rising "
                        "only if the line is present at the higher load); " + RULES["trend"],
                "verdict": v, "why": why})

    # 5 no clear BPFI trend with load
    st5 = _steps(inner, "load_kg", lambda r: A(r, "1xBPFI"), ("width_mm", "lubricated"))
    s5, k5, n5 = _share(b > a for _, _, _, a, b in st5)
    v = "undecided" if s5 != s5 else (
        "agrees" if (1 - TREND_SHARE) < s5 < TREND_SHARE else "disagrees")
    why = ""
    if v == "disagrees":
        lo, hi = ph["loads"][0], ph["loads"][-1]
        w0 = min(lo["force_lost_N"], key=float)
        why = (f"The 1×BPFI line {'rises' if s5 >= TREND_SHARE else 'falls'} with the load in "
               f"{_pct(s5 if s5 >= TREND_SHARE else 1 - s5)} of the steps. The inner-race "
               f"defect meets the balls at every angle, but its impacts count where the load "
               f"zone is, and there the force lost in the defect grows with the load as for the "
               f"outer race ({lo['force_lost_N'][w0]:.1f} N to {hi['force_lost_N'][w0]:.1f} N "
               f"at the most loaded ball, {w0} mm): the model has a systematic load effect where "
               f"the measurements (and the paper's simulations) scattered.")
    out.append({"number": f"1×BPFI rises in {k5}/{n5} load steps ({_pct(s5)})",
                "values": {"share_rises": s5},
                "rule": RULES["trend"], "verdict": v, "why": why})

    # 6 amplitude rises with size, each race and contact
    groups = {}
    for race, rows_ in (("outer", outer), ("inner", inner)):
        for lub in (False, True):
            rs = [r for r in rows_ if r["lubricated"] == lub]
            st6 = _steps(rs, "width_mm", lambda r: r["fault_mm_s"], ("load_kg",))
            groups[f"{race}, {'lubricated' if lub else 'dry'}"] = _share(b > a for *_, a, b in st6)
    shares = [x[0] for x in groups.values()]
    allst = [x for x in groups.values()]
    tot = _share([True] * sum(x[1] for x in allst) + [False] * sum(x[2] - x[1] for x in allst))
    v = "undecided" if any(s != s for s in shares) or not shares else (
        "agrees" if min(shares) >= TREND_SHARE else "disagrees")
    why = ""
    if v == "disagrees":
        bad = [k for k, x in groups.items() if x[0] < TREND_SHARE]
        why = (f"Below the rule in: {', '.join(bad)}. ψ grows with the width ("
               + ", ".join(f"{w} mm: {p:.2f} µm" for w, p in ph["psi_um"].items())
               + ", capped at the 0.1 mm depth), but the line at the fault frequency is one "
                 "line of an impulse train: as ψ exceeds the ball's deflection the ball leaves "
                 "contact and the impulse's length, not its height, grows, moving energy between "
                 "harmonics.")
    out.append({"number": f"rises in {tot[1]}/{tot[2]} size steps ({_pct(tot[0])}); "
                          + "; ".join(f"{k} {_pct(x[0])}" for k, x in groups.items()),
                "values": {"share": tot[0], "groups": {k: x[0] for k, x in groups.items()}},
                "rule": "each race and contact ≥ " + _pct(TREND_SHARE) + "; " + RULES["trend"],
                "verdict": v, "why": why})

    # 7 lubricated below dry
    dry = {(r["race"], r["load_kg"], r["width_mm"]): r for r in outer + inner
           if not r["lubricated"]}
    pairs = [(dry[k], r) for r in outer + inner if r["lubricated"]
             for k in [(r["race"], r["load_kg"], r["width_mm"])] if k in dry]
    s7, k7, n7 = _share(l_["fault_mm_s"] < d["fault_mm_s"] for d, l_ in pairs)
    rat7 = float(np.median([l_["fault_mm_s"] / d["fault_mm_s"] for d, l_ in pairs])) if pairs \
        else float("nan")
    v = _verdict_share(s7)
    why = ""
    if v == "disagrees":
        fl = ph["film_22kg"]
        why = (f"The reconstructed film (MODEL.md §6, confidence [L]) is stiff and strongly "
               f"damping: at the most loaded ball of 22 kg ({fl['q_max_N']:.1f} N), "
               f"c_EHL = {fl['c_ehl_in'] / 1e3:.3g} / {fl['c_ehl_out'] / 1e3:.3g} N s/mm "
               f"(inner/outer) against the dry law's {fl['c_dry_in'] / 1e3:.3g} / "
               f"{fl['c_dry_out'] / 1e3:.3g} N s/mm, and its compliance in series "
               f"({fl['film_compliance_um']:.3g} µm at the outer contact) is small beside the "
               f"defect's ψ ({min(ph['psi_um'].values()):.2f} µm and more), so the film does "
               f"not soften the step into the defect. A defect is "
               f"a displacement imposed on the contact: more contact damping transmits a larger "
               f"force c·δ̇ at the step instead of removing energy before it." + _c_note(doc))
    out.append({"number": f"lubricated below dry in {k7}/{n7} cases ({_pct(s7)}); median "
                          f"lubricated/dry {rat7:.3g}",
                "values": {"share": s7, "median_ratio": rat7},
                "rule": "share ≥ " + _pct(TREND_SHARE) + " (same race, load, size)",
                "verdict": v, "why": why})

    # 8 outer above inner
    inn = {(r["load_kg"], r["width_mm"], r["lubricated"]): r for r in inner}
    pairs8 = [(r, inn[k]) for r in outer for k in [(r["load_kg"], r["width_mm"],
                                                    r["lubricated"])] if k in inn]
    s8, k8, n8 = _share(o["fault_mm_s"] > i_["fault_mm_s"] for o, i_ in pairs8)
    rat8 = float(np.median([o["fault_mm_s"] / i_["fault_mm_s"] for o, i_ in pairs8])) \
        if pairs8 else float("nan")
    v = _verdict_share(s8)
    why = "" if v != "disagrees" else (
        "The inner-race defect carries load only while it passes the load zone (once per "
        "revolution), the outer-race one at every ball pass; where the inner line is larger "
        "the inner contact's higher curvature and stiffness make each impact sharper.")
    out.append({"number": f"1×BPFO(outer) > 1×BPFI(inner) in {k8}/{n8} cases ({_pct(s8)}); "
                          f"median ratio {rat8:.3g}",
                "values": {"share": s8, "median_ratio": rat8},
                "rule": "share ≥ " + _pct(TREND_SHARE) + " (same load, size, contact)",
                "verdict": v, "why": why})
    for i, (c, (text, src)) in enumerate(zip(out, CLAIMS)):
        c.update({"n": i + 1, "claim": text, "source": src})
    return out


def _c_note(doc):
    """What the sensitivity runs say about the film damping (claim 7's explanation)."""
    rows = {r["variant"]: r for r in doc.get("sensitivity", [])}
    lo, hi = rows.get("c_EHL x 0.5"), rows.get("c_EHL x 2")
    if not lo or not hi:
        return ""
    rl = (lo["ratio_to_baseline_outer"], lo["ratio_to_baseline_inner"])
    rh = (hi["ratio_to_baseline_outer"], hi["ratio_to_baseline_inner"])
    if max(rl) < 1 < min(rh):
        verb = "the line follows the film damping, as in a contact driven by a displacement"
    elif min(rl) > 1 > max(rh):
        verb = "the line falls as the film damping grows, so damping is not the cause"
    else:
        verb = "the line does not follow the film damping one way"
    txt = (f" In the sensitivity runs, c_EHL × 0.5 gives {rl[0]:.3g} / {rl[1]:.3g} × the default "
           f"lubricated line (outer/inner) and c_EHL × 2 gives {rh[0]:.3g} / {rh[1]:.3g}: {verb}.")
    fz = rows.get("EHL frozen at Q_max")
    if fz:
        txt += (f" Frozen at Q_max (no load-following film), lubricated/dry becomes "
                f"{fz['lub_over_dry_outer']:.3g} / {fz['lub_over_dry_inner']:.3g}; claim 7 "
                f"{fz['claim7']} on that subset.")
    return txt


def sensitivity(doc):
    """How the lubricated results move with the film coefficients and the loss factor."""
    base = {(r["race"], r["load_kg"], r["width_mm"], r["lubricated"]): r
            for r in _select(doc, group="grid")}
    sens = _select(doc, group="sensitivity")
    if not sens:
        return []
    variants = []
    for r in sens:
        if r["variant"] not in variants:
            variants.append(r["variant"])
    keys = sorted({(r["race"], r["load_kg"], r["width_mm"]) for r in sens})
    rows = [{"variant": "baseline (default model)", **_sens_row(
        [(base.get(k + (True,)), base.get(k + (True,)), base.get(k + (False,))) for k in keys])}]
    for var in variants:
        vr = {(r["race"], r["load_kg"], r["width_mm"], r["lubricated"]): r
              for r in sens if r["variant"] == var}
        triples = []
        for k in keys:
            lub = vr.get(k + (True,))
            dry = vr.get(k + (False,), base.get(k + (False,)))   # EHL variants: baseline dry
            triples.append((lub, base.get(k + (True,)), dry))
        rows.append({"variant": var, **_sens_row(triples)})
    return rows


def _sens_row(triples):
    """(variant lubricated, baseline lubricated, dry) -> ratios and the claim-7 share."""
    t = [x for x in triples if all(y is not None for y in x)]
    out = {"cases": len(t)}
    for race in ("outer", "inner"):
        tr = [x for x in t if x[0]["race"] == race]
        out[f"ratio_to_baseline_{race}"] = float(np.median(
            [x[0]["fault_mm_s"] / x[1]["fault_mm_s"] for x in tr])) if tr else float("nan")
        out[f"lub_over_dry_{race}"] = float(np.median(
            [x[0]["fault_mm_s"] / x[2]["fault_mm_s"] for x in tr])) if tr else float("nan")
        out[f"rms_ratio_{race}"] = float(np.median(
            [x[0]["velocity_rms_mm_s"] / x[1]["velocity_rms_mm_s"] for x in tr])) if tr \
            else float("nan")
    out["share_lub_below_dry"] = _share(x[0]["fault_mm_s"] < x[2]["fault_mm_s"] for x in t)[0]
    out["claim7"] = _verdict_share(out["share_lub_below_dry"])
    return out


# ----------------------------------------------------------------------------------------------
def _f(x, nd=3):
    """Numbers in the report: ``nd`` significant digits."""
    if x is None:
        return "–"
    if isinstance(x, float) and x != x:
        return "n/a"
    return f"{x:.{nd}g}"


def _hz(x):
    return "–" if x is None else f"{x:.2f}"


def render(doc):
    """The report (Markdown) of a run document: every number comes from ``doc``."""
    P, S, kin = doc["paper"], doc["settings"], doc["kinematics"]
    grid = _select(doc, group="grid")
    loads = sorted({r["load_kg"] for r in grid})
    widths = sorted({r["width_mm"] for r in grid if r["race"] != "none"})
    nfail = sum(1 for r in doc["cases"] if not _ok(r))
    L = []
    w = L.append
    w("# Reproduction of Shah & Patel (2019)\n")
    w(f"Generated by `{doc['command']}` on {doc['started_utc']}; every number below comes from "
      f"that run ([results.json](results.json), spectra in `spectra.npz`). The paper's numbers "
      f"are data in `solvers/reproduce.py` (`PAPER`), each with the section it is printed in. "
      f"Paper: {P['citation']}.\n")
    w("## The run\n")
    w(f"- Grid: loads {', '.join(_f(m) for m in loads)} kg (applied; the housing and hanger "
      f"weights are added, MODEL.md D3), defect widths {', '.join(_f(x) for x in widths)} mm "
      f"(depth {P['depth_mm']:g} mm, at the load-zone centre), outer and inner race, dry and "
      f"lubricated, and the healthy bearing, at {P['speed_rpm']:g} rpm: {len(grid)} cases.")
    w(f"- Each case: CVODE (the project's default), {S['settle_s']:g} s settling discarded, "
      f"{S['duration_s']:g} s kept; the housing velocity through the 1 kHz instrument "
      f"(anti-aliased); a record of {_select(doc, group='grid')[0]['samples'] if grid else 0} "
      f"samples (the paper's: {P['instrument']['samples']}), Hann window, resolution "
      f"{_f(grid[0]['df_hz'] if grid else float('nan'))} Hz. Model defaults of docs/model.md "
      f"(reconstructed EHL film, instantaneous coefficients, series coupling; dry tangent "
      f"damping; loss factor 6e-4).")
    wl = doc["wall_s"]
    w(f"- Wall time: grid {_f(wl.get('grid', float('nan')))} s, sensitivity "
      f"{_f(wl.get('sensitivity', float('nan')))} s, speed sweep "
      f"{_f(wl.get('speed', float('nan')))} s, total {_f(wl['total'])} s with "
      f"{S['workers']} worker processes on {doc['machine']['cpus']} CPUs "
      f"(load average before/after: {_load(doc['machine']['loadavg_before'])} / "
      f"{_load(doc['machine']['loadavg_after'])}; the machine was shared with other jobs).")
    w(f"- Failed cases: {nfail}.\n")

    w("## Spectra of the paper's Figs. 8, 9 and 21\n")
    titles = {"8": "Fig. 8: healthy bearing, 12 kg", "9": "Fig. 9: inner race 0.3 mm, 12 kg",
              "21": "Fig. 21: outer race 0.3 mm, 22 kg"}
    for fig, d in figure_cases(doc).items():
        w(f"### {titles[fig]}\n")
        w(f"![{titles[fig]}](fig{fig}_spectra.png)\n")
        w("| contact | strongest lines in 2-400 Hz (bin frequency, Hz: mm/s) | velocity RMS, "
          "mm/s |")
        w("|---|---|---|")
        for contact, r in d.items():
            w(f"| {contact} | " + ", ".join(f"{_hz(a)}: {_f(b)}" for a, b in r["top_peaks"])
              + f" | {_f(r['velocity_rms_mm_s'])} |")
        w("")
    ph = doc["physics"]
    w(f"The shaft and housing together on the cantilever have their mode at "
      f"√(K_s/(M_s + M_h))/2π = {ph['mode_hz']:.1f} Hz; the harmonics of the defect frequency "
      f"near it are amplified. The instrument band is exact to 400 Hz; 400-500 Hz is partly "
      f"attenuated by the anti-alias filter, as in a real 1 kHz instrument.\n")

    w("## Frequency table\n")
    w(f"Kinematic frequencies at {P['speed_rpm']:g} rpm (`Scenario.frequencies()`): f_s = "
      f"{_hz(kin['fr'])} Hz, FTF = {_hz(kin['ftf'])} Hz, BPFO = {_hz(kin['bpfo'])} Hz, BPFI = "
      f"{_hz(kin['bpfi'])} Hz, f_s − FTF = {_hz(kin['fr_minus_ftf'])} Hz. Our peak: the "
      f"largest bin within ±{100 * PEAK_WINDOW:g} % of the kinematic frequency, interpolated "
      f"(Gaussian); \"(floor)\" marks a peak that is not a present line. Error: against the "
      f"paper's measured value where it gives one, else against the kinematic value.\n")
    w("| line | paper's figure | kinematic, Hz | paper computed, Hz | paper measured, Hz | "
      "ours dry, Hz | error dry | ours lubricated, Hz | error lubricated |")
    w("|---|---|---|---|---|---|---|---|---|")
    for r in doc["frequency_table"]:
        cells = []
        for contact in ("dry", "lubricated"):
            c = r.get(contact)
            if c is None:
                cells += ["–", "–"]
            else:
                cells += [f"{_hz(c['peak_hz'])}{'' if c['present'] else ' (floor)'}",
                          f"{c['error_pct']:.2f} %"]
        w(f"| {r['line']} | {r['figure']} | {_hz(r['kinematic_hz'])} | "
          f"{_hz(r['paper_computed_hz'])} | {_hz(r['paper_measured_hz'])} | " + " | ".join(cells)
          + " |")
    me = P["max_frequency_error_pct"]
    w(f"\nThe paper's largest simulated-against-measured defect-frequency differences "
      f"({P['sources']['max_error']}): {me['dry']:g} % dry, {me['lubricated']:g} % lubricated; "
      f"for f_s in the healthy spectra ({P['sources']['fs']}): {P['fs_error_pct']['dry']:g} % "
      f"dry, {P['fs_error_pct']['lubricated']:g} % lubricated. Our simulated lines sit at the "
      f"kinematic frequencies (the balls roll without slip in the model), so our differences "
      f"from the paper's measured values are those of the kinematics.\n")

    w("## Amplitude at the defect frequency against load and defect size\n")
    w("As the paper's Figs. 10, 14-16 (inner race, against load), 25-28 (outer race, against "
      "load), 17-20 and 29-31 (against size); dry beside lubricated.\n")
    w("![against load](amplitude_vs_load.png)\n")
    w("![against size](amplitude_vs_size.png)\n")
    for race, name in (("outer", "BPFO"), ("inner", "BPFI")):
        w(f"1×{name} amplitude, mm/s, {race} race (rows: load; columns: width, dry | "
          f"lubricated):\n")
        w("| load, kg | " + " | ".join(f"{_f(x)} mm dry" for x in widths) + " | "
          + " | ".join(f"{_f(x)} mm lub." for x in widths) + " |")
        w("|---" * (1 + 2 * len(widths)) + "|")
        for m in loads:
            cells = []
            for lub in (False, True):
                for x in widths:
                    rs = _select(doc, group="grid", race=race, load_kg=m, width_mm=x,
                                 lubricated=lub)
                    cells.append(_f(rs[0]["fault_mm_s"]) if rs else "–")
            w(f"| {_f(m)} | " + " | ".join(cells) + " |")
        w("")

    w("## The paper's claims\n")
    w("Rules: " + "; ".join(f"{v}" for v in doc["rules"].values()) + ".\n")
    w("| # | the paper says | source | our number | verdict |")
    w("|---|---|---|---|---|")
    for c in doc["claims"]:
        w(f"| {c['n']} | {c['claim']} | {c['source']} | {c['number']} | **{c['verdict']}** |")
    w("")
    dis = [c for c in doc["claims"] if c["why"]]
    if dis:
        w("### Where we disagree, and why (the model's physics)\n")
        for c in dis:
            w(f"- **Claim {c['n']}.** {c['why']}")
        w("")

    w("## Sensitivity: the reconstructed film and the loss factor\n")
    if doc["sensitivity"]:
        sk = sorted({(r["race"], r["load_kg"], r["width_mm"]) for r in
                     _select(doc, group="sensitivity")})
        sl = sorted({k[1] for k in sk})
        sw = sorted({k[2] for k in sk})
        w(f"The film regressions (MODEL.md §6) are our reconstruction (confidence [L]); the loss "
          f"factor (MODEL.md §7, η in C = ηK/ω) is not given by the paper (steel: 2e-4 to "
          f"1e-3; default 6e-4). The lubricated cases at {', '.join(_f(m) for m in sl)} kg, "
          f"widths {', '.join(_f(x) for x in sw)} mm, both races, rerun with each change "
          f"(`Lubricant(k_ehl_scale=…, c_ehl_scale=…)`, `Options(ehl=\"frozen\")`, "
          f"`Options(film_coupling=\"paper\")`, `Rig(loss_factor=…)`; the loss-factor rows "
          f"rerun the dry cases too). Ratios are medians over the cases; the last columns decide "
          f"claim 7 on this subset with the rule above. This is the model's uncertainty.\n")
        w("| variant | cases | lubricated 1× line / default, outer | … inner | lubricated/dry, "
          "outer | lubricated/dry, inner | RMS / default, outer | RMS / default, inner | "
          "lubricated below dry | claim 7 |")
        w("|---|---|---|---|---|---|---|---|---|---|")
        for r in doc["sensitivity"]:
            w(f"| {r['variant']} | {r['cases']} | {_f(r['ratio_to_baseline_outer'])} | "
              f"{_f(r['ratio_to_baseline_inner'])} | {_f(r['lub_over_dry_outer'])} | "
              f"{_f(r['lub_over_dry_inner'])} | {_f(r['rms_ratio_outer'])} | "
              f"{_f(r['rms_ratio_inner'])} | {_pct(r['share_lub_below_dry'])} | "
              f"{r['claim7']} |")
        w("\n![sensitivity](sensitivity.png)\n")
    else:
        w("Not run.\n")

    w("## Beyond the paper: amplitude against speed\n")
    if doc["speed"]:
        rp = sorted({r["rpm"] for r in doc["speed"]})
        w(f"Defect {SPEED_CASE['width_mm']:g} mm, {SPEED_CASE['load_kg']:g} kg, "
          f"{rp[0]:g}-{rp[-1]:g} rpm. The structural damping C = ηK/ω falls as the speed "
          f"rises (Genta's law, MODEL.md §7), and a harmonic of the defect frequency crossing "
          f"the {ph['mode_hz']:.0f} Hz mode raises the RMS.\n")
        st = _steps(doc["speed"], "rpm", lambda r: r["fault_mm_s"], ("race", "lubricated"))
        sh = _share(b > a for *_, a, b in st)
        w(f"The 1× line rises with the speed in {sh[1]}/{sh[2]} speed steps ({_pct(sh[0])}). "
          f"The RMS follows the harmonic of the defect frequency nearest the mode (the last "
          f"columns) and how much of it the 1 kHz instrument passes (its anti-alias filter "
          f"cuts above 400 Hz). For the inner race the sidebands n·BPFI ± m·f_s fill the "
          f"band as well, so its column explains less.\n")
        w("![speed](amplitude_vs_speed.png)\n")
        w("| rpm | " + " | ".join(f"{race} {'lub.' if lub else 'dry'}, 1× mm/s"
                                   for race in ("outer", "inner") for lub in (False, True))
          + " | " + " | ".join(f"{race} {'lub.' if lub else 'dry'}, RMS mm/s"
                               for race in ("outer", "inner") for lub in (False, True))
          + " | harmonic nearest the mode, outer | … inner |")
        w("|---" * 11 + "|")
        for n in rp:
            cells = []
            for key in ("fault_mm_s", "velocity_rms_mm_s"):
                for race in ("outer", "inner"):
                    for lub in (False, True):
                        rs = [r for r in doc["speed"] if r["rpm"] == n and r["race"] == race
                              and r["lubricated"] == lub]
                        cells.append(_f(rs[0][key]) if rs else "–")
            for race in ("outer", "inner"):
                rs = [r for r in doc["speed"] if r["rpm"] == n and r["race"] == race]
                cells.append(f"{rs[0]['near_mode_n']}× = {rs[0]['near_mode_hz']:.1f} Hz"
                             if rs else "–")
            w(f"| {_f(n, 4)} | " + " | ".join(cells) + " |")
        w("")
    else:
        w("Not run.\n")
    return "\n".join(L) + "\n"


def _load(x):
    return "n/a" if not x else " ".join(f"{v:.2f}" for v in x)


def write_report(doc, spectra, out):
    """Write ``README.md``, ``results.json``, ``spectra.npz`` and the figures into ``out``;
    returns the paths written."""
    import json
    os.makedirs(out, exist_ok=True)
    paths = []
    p = os.path.join(out, "results.json")
    with open(p, "w") as fh:
        json.dump(doc, fh, indent=1, default=_json_default, allow_nan=True)
    paths.append(p)
    p = os.path.join(out, "spectra.npz")
    np.savez_compressed(p, **spectra)
    paths.append(p)
    from viz.reproduction import report_figures
    paths += [str(x) for x in report_figures(doc, spectra, out)]
    p = os.path.join(out, "README.md")
    with open(os.path.join(out, "results.json")) as fh:
        stored = json.load(fh)            # render what was stored: the report is the JSON's
    with open(p, "w") as fh:
        fh.write(render(stored))
    paths.append(p)
    return paths


def report_from(out):
    """Re-analyse a stored run (``results.json`` and ``spectra.npz`` in ``out``) and rewrite
    its report and figures: the cases are not simulated again; the claims, tables and
    explanations are recomputed from them with this module's rules."""
    import json
    with open(os.path.join(out, "results.json")) as fh:
        doc = json.load(fh)
    doc["paper"], doc["rules"] = PAPER, RULES
    analyse(doc)
    with np.load(os.path.join(out, "spectra.npz")) as z:
        spectra = {k: z[k] for k in z.files}
    return doc, write_report(doc, spectra, out)


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o).__name__)
