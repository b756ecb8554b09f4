"""The study of Shah & Patel (2019), Measurement 137, 535-555: the paper's numbers and claims
(data, cited), the cases, how one case is read, and running them.

:func:`studies.shah2019.reproduce` runs the paper's grid (4 loads x 4 defect widths x 2 races x dry/lubricated,
with the healthy bearing, at 1500 rpm), a sensitivity study of the results to the reconstructed
film regressions, the structural loss factor and the model's decisions (the defect profile, the
hanger, modal rig damping, the contact damping law), and an
amplitude-against-speed sweep; :func:`studies.shah2019.write_report` turns the run into ``README.md``, figures (PNG) and ``results.json``
(every case's numbers) plus ``spectra.npz`` (every case's velocity spectrum). The command line is
``bearing-cy reproduce shah2019``.

Nothing in the report is typed by hand: every number of ours comes from the run (the JSON
document), every number of the paper's from :data:`PAPER` below, which cites where each is printed.
The claims are decided by the rules stated in :data:`RULES`, computed from the data
(:mod:`studies.shah2019.claims`, one judge per claim).

What is compared is what the paper plots: the housing velocity (mm/s) seen by a 1 kHz instrument
(anti-aliased, MODEL.md D8), a 4096-sample record when the run is long enough (the paper's
record), a Hann window, and the amplitude at a line read as the largest bin within one bin of the
kinematic frequency (:func:`studies.metrics.line_bin`).
"""
from __future__ import annotations

import numpy as np

from solvers import SolverError, simulate

from .. import cases as C
from ..jobs import map_jobs
from ..metrics import fault_frequency, line_bin, velocity_record, velocity_rms_mm_s
from bearing_cy.signals.spectra import amplitude_spectrum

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

# sensitivity variants: name -> case fields (the film variants applied to lubricated cases;
# the loss factor and the model variants of issue 11 to dry and lubricated ones)
EHL_VARIANTS = (("k_EHL x 0.5", {"k_scale": 0.5}), ("k_EHL x 2", {"k_scale": 2.0}),
                ("c_EHL x 0.5", {"c_scale": 0.5}), ("c_EHL x 2", {"c_scale": 2.0}),
                ("EHL frozen at Q_max", {"ehl": "frozen"}),
                ("the regressions' k_EHL as the film's tangent",
                 {"film_stiffness": "regression"}),
                ("paper's coupling (eq. 17)", {"coupling": "paper"}))
LOSS_FACTORS = (2e-4, 1e-3)                               # MODEL.md §7: range of steel
MODEL_VARIANTS = (("defect profile: the paper's rectangle (step)", {"profile": "step"}),
                  ("hanger rigidly fixed to the housing", {"hanger": "rigid"}),
                  ("modal rig damping, zeta 1 %", {"rig_damping": "modal", "zeta": 0.01}),
                  ("modal rig damping, zeta 3 %", {"rig_damping": "modal", "zeta": 0.03}),
                  ("Hunt-Crossley contact damping", {"dry_damping": "hunt_crossley"}),
                  ("centrifugal force off (the paper's choice)", {"centrifugal": False}),
                  ("contact damping beta = 5e-6 s (Mitsuya's measured damping)",
                   {"beta": 5e-6}),
                  ("slip off (the paper's kinematics)", {"slip": 0.0}))


#: a study case's names that are not an Options field's (the study's short names) -> the
#: Scenario.from_units name
CASE_NAMES = {"coupling": "film_coupling", "profile": "defect_profile",
              "beta": "dry_damping_value", "k_scale": "lubricant.k_ehl_scale",
              "c_scale": "lubricant.c_ehl_scale", "loss_factor": "rig.loss_factor"}


# ----------------------------------------------------------------------------------------------
def case(group, race="outer", width_mm=0.3, load_kg=22.0, lubricated=False, rpm=1500.0,
         variant="baseline", k_scale=1.0, c_scale=1.0, ehl="instantaneous", coupling="series",
         loss_factor=None, profile="path", hanger="force", rig_damping="paper", zeta=0.02,
         dry_damping="tangent", balls="dynamic", centrifugal=True, film_stiffness="central_film",
         beta=None, slip=None):
    """One case of the study as plain data (CLI units: mm, kg, rpm). ``race`` "none": healthy.
    ``balls``: the ball model (``Options.balls``); ``centrifugal``, ``film_stiffness``: the
    options of those names; ``beta``: the D4 law's coefficient (``dry_damping_value``, s for
    the tangent law; None its default); ``slip``: the slip option (MODEL.md D13)
    (None: its default)."""
    return {"group": group, "race": race, "width_mm": float(width_mm) if race != "none" else 0.0,
            "load_kg": float(load_kg), "lubricated": bool(lubricated), "rpm": float(rpm),
            "variant": variant, "k_scale": k_scale, "c_scale": c_scale, "ehl": ehl,
            "coupling": coupling, "loss_factor": loss_factor, "profile": profile,
            "hanger": hanger, "rig_damping": rig_damping, "zeta": zeta,
            "dry_damping": dry_damping, "balls": balls, "centrifugal": bool(centrifugal),
            "film_stiffness": film_stiffness, "beta": beta, "slip": slip}


def takes_reduced(c):
    """Whether a case may run on the reduced model (``balls="quasistatic"``, docs/model.md
    §5b): not with a contact law it does not take (Hunt-Crossley, the paper's film
    coupling), nor with the paper's rectangular defect, whose impacts at the edges are ball
    inertia (the reduced model has none of its own)."""
    return (c.get("dry_damping", "tangent") in ("tangent", "none")
            and (not c["lubricated"] or c.get("coupling", "series") == "series")
            and c.get("profile", "path") == "path")


def scenario_of(c):
    """The :class:`~bearing_cy.scenario.Scenario` (SI) of a :func:`case`, built from the case
    vocabulary of :mod:`studies.cases`."""
    p = {"race": c["race"], "load_kg": c["load_kg"], "lubricated": c["lubricated"],
         "rpm": c["rpm"]}
    # the case's names: an Options field by its own name, the others by CASE_NAMES; absent or
    # None, the Scenario's default (stated once, in Options)
    for k, v in c.items():
        name = CASE_NAMES.get(k, k)
        if v is not None and (name in C.OPTION_FIELDS or k in CASE_NAMES):
            p[name] = v
    if c["race"] != "none":
        p.update(width_mm=c["width_mm"], depth_mm=PAPER["depth_mm"])
    return C.scenario_of(p)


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
    return velocity_record(result, fs, n, margin_s=0.025)


def read_spectrum(f, A, freqs):
    """Amplitude (mm/s), presence and interpolated peak frequency of each named line."""
    df = f[1] - f[0]
    band = (f >= FLOOR_BAND[0]) & (f <= FLOOR_BAND[1])
    floor = float(np.median(A[band])) if band.any() else float(np.median(A))
    lines = {}
    for name, f0 in freqs.items():
        if f0 > f[-1]:
            continue
        i = line_bin(f, A, f0)
        if i is None:
            continue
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
    v = record(result, fs, n)
    f, A = amplitude_spectrum(v * 1e3, fs, window="hann")
    freqs = line_frequencies(result.scenario)
    floor, lines = read_spectrum(f, A, freqs)
    # each line's complex amplitude (mm/s) at the bin nearest its frequency, on the record's
    # own time axis: cases of the same duration share the phase reference (claim 4 subtracts
    # the healthy bearing's line from a defect's)
    from scipy.signal import get_window
    x = v * 1e3 - np.mean(v * 1e3)
    w = get_window("hann", len(x))
    X = 2.0 * np.fft.rfft(w * x) / np.sum(w)
    for name, ln in lines.items():
        k = int(round(freqs[name] / (f[1] - f[0])))
        if 0 <= k < len(X):
            ln["re"], ln["im"] = float(X[k].real), float(X[k].imag)
    name, f0 = fault_frequency(result.scenario)
    key = {"BPFO": "1xBPFO", "BPFI": "1xBPFI"}.get(name)
    return {"fault": name, "fault_hz": f0,
            "fault_mm_s": lines[key]["mm_s"] if key else lines["1xfr"]["mm_s"],
            "floor_mm_s": floor, "lines": lines, "top_peaks": top_peaks(f, A),
            "velocity_rms_mm_s": velocity_rms_mm_s(v), "samples": int(len(v)),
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

    (:func:`studies.sweep.run_sweep` keeps a fixed set of columns per case; the report needs
    every named line and the spectrum, so the jobs here return :func:`case_summary`.)
    """
    kw = dict(solver=solver, duration=duration, settle=settle)
    return map_jobs(_work, [(c, kw) for c in cases], workers=workers, scheduler=scheduler,
                    progress=progress, label=label)


# ----------------------------------------------------------------------------------------------
def study_cases(reduced=False, balls="dynamic", slip=None, seed=None):
    """(grid, sensitivity, speed) case lists of the study (``reduced``: the CI-sized one).
    ``balls="quasistatic"`` runs every case the reduced model takes on it
    (:func:`takes_reduced`), the others on the full model. ``slip``, ``seed``: set on every
    case that does not set its own (None: the Options defaults, MODEL.md D13)."""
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
                for name, ch in MODEL_VARIANTS:
                    for lub in (False, True):
                        sens.append(case("sensitivity", race, w, m, lub, variant=name, **ch))
    speed = [case("speed", race, SPEED_CASE["width_mm"], SPEED_CASE["load_kg"], lub, rpm)
             for race in ("outer", "inner") for lub in (False, True) for rpm in p["speeds_rpm"]]
    if balls != "dynamic":
        for c in grid + sens + speed:
            if takes_reduced(c):
                c["balls"] = balls
    for k, v in (("slip", slip), ("seed", seed)):
        if v is not None:
            for c in grid + sens + speed:
                c.setdefault(k, v)
    return grid, sens, speed


# ----------------------------------------------------------------------------------------------
def case_ok(r):
    return r.get("status", -1) >= 0 and "lines" in r


def select_cases(doc, **kw):
    return [r for r in doc["cases"] if all(r.get(k) == v for k, v in kw.items()) and case_ok(r)]


def share_of(flags):
    flags = list(flags)
    return (sum(flags) / len(flags)) if flags else float("nan"), sum(flags), len(flags)


def trend_steps(rows, axis, value, group_keys):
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


def pct(x):
    return "n/a" if x != x else f"{100 * x:.0f} %"


def verdict_of_share(x):
    if x != x:
        return "undecided"
    return "agrees" if x >= TREND_SHARE else "disagrees"
