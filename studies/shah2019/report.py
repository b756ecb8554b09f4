"""Run the study and write its report: :func:`reproduce` (the cases, then :func:`analyse`),
:func:`render` (Markdown, one function per section, every number from the run document),
:func:`write_report` and :func:`report_from` (re-analyse a stored run).

The report is written whole or not at all: the README is rendered from the JSON before any file
is written, and every file goes through a temporary name renamed onto it when complete
(``bearing_cy.plumbing.output``).
"""
from __future__ import annotations

import json
import os
import platform
import time
from dataclasses import dataclass

import numpy as np

from bearing_cy.plumbing.output import atomic_path, atomic_write
from bearing_cy.plumbing.validate import check_choice, check_real
from bearing_cy.scenario import BALLS, Options

from .figures import report_figures
from .study import (PAPER, PEAK_WINDOW, RULES, SPEED_CASE, case_ok, pct, run_cases, select_cases,
                    share_of, study_cases, trend_steps)
from .tables import analyse, figure_cases


# simulated s kept per case and s of settling, full and reduced study: 4.2 s holds the paper's
# record of 4.096 s (4096 samples at 1 kHz) and the anti-alias filter's margin after it
DURATION_S = {"full": 4.2, "reduced": 0.1}
SETTLE_S = {"full": 0.2, "reduced": 0.05}


def reproduce(reduced=False, duration=None, settle=None, workers=None, progress=None,
              speed_sweep=True, sensitivity=True, scheduler=None, balls="dynamic", slip=None,
              seed=None):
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
    balls : {"dynamic", "quasistatic"}
        The ball model (``Options.balls``): the full model (default), or the reduced one for
        every case it takes (:func:`studies.shah2019.study.takes_reduced`; the others run on
        the full model).
    slip, seed : float or None, int or None
        The slip fraction and its seed on every case (``Options.slip``, ``Options.seed``,
        MODEL.md D13); None: the Options defaults.

    Examples
    --------
    >>> from studies.shah2019 import study_cases
    >>> grid, sens, speed = study_cases(reduced=True)
    >>> len(grid), sorted({c["race"] for c in grid})
    (20, ['inner', 'none', 'outer'])
    """
    size = "reduced" if reduced else "full"
    duration = check_real("duration", DURATION_S[size] if duration is None else duration, "s",
                          0.0, 1e3, lo_open=True)
    settle = check_real("settle", SETTLE_S[size] if settle is None else settle, "s", 0.0, 1e3)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise ValueError(f"workers = {workers!r}: give a positive integer")
    balls = check_choice("balls", balls, BALLS)
    Options(slip=0.0 if slip is None else slip, seed=0 if seed is None else seed)   # checks
    grid, sens, speed = study_cases(reduced, balls, slip, seed)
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
    out, spectra = _case_rows(cases, rows)
    load1 = os.getloadavg() if hasattr(os, "getloadavg") else None
    doc = {
        "command": _command(reduced, balls, slip, seed),
        "settings": {"reduced": reduced, "duration_s": duration, "settle_s": settle,
                     "balls": balls, "slip": slip, "seed": seed,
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


def _case_rows(cases, rows):
    """``(rows, spectra)``: each case's row (its id, its fields, its results) and the
    spectra taken out of them, ``A_<id>`` and one ``f_<n>`` per length."""
    spectra = {}
    out = []
    for i, (c, r) in enumerate(zip(cases, rows)):
        r = dict(r)
        A, f = r.pop("_spectrum", None), r.pop("_f", None)
        if A is not None:
            spectra[f"A_{i}"] = A
            spectra.setdefault(f"f_{len(A)}", f.astype(np.float64))
        out.append({"id": i, **c, **r})
    return out, spectra


def _command(reduced, balls, slip, seed):
    """The command line that runs this study."""
    return ("bearing-cy reproduce shah2019" + (" --reduced" if reduced else "")
            + (f" --balls {balls}" if balls != "dynamic" else "")
            + (f" --slip {slip:g}" if slip is not None else "")
            + (f" --seed {seed}" if seed is not None else ""))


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


def _title(doc, c, w):
    P = c.P
    w("# Reproduction of Shah & Patel (2019)\n")
    w(f"Generated by `{doc['command']}` on {doc['started_utc']}; every number below comes from "
      f"that run ([results.json](results.json), spectra in `spectra.npz`). The paper's numbers "
      f"are data in `studies/shah2019/study.py` (`PAPER`), each with the section it is printed in. "
      f"Paper: {P['citation']}.\n")


def _run(doc, c, w):
    P, S, grid, loads, widths, nfail = c.P, c.S, c.grid, c.loads, c.widths, c.nfail
    w("## The run\n")
    w(f"- Grid: loads {', '.join(_f(m) for m in loads)} kg (applied; the housing and hanger "
      f"weights are added, MODEL.md D3), defect widths {', '.join(_f(x) for x in widths)} mm "
      f"(depth {P['depth_mm']:g} mm, at the load-zone centre), outer and inner race, dry and "
      f"lubricated, and the healthy bearing, at {P['speed_rpm']:g} rpm: {len(grid)} cases.")
    w(f"- Each case: CVODE (the project's default), {S['settle_s']:g} s settling discarded, "
      f"{S['duration_s']:g} s kept; the housing velocity through the 1 kHz instrument "
      f"(anti-aliased); a record of {select_cases(doc, group='grid')[0]['samples'] if grid else 0} "
      f"samples (the paper's: {P['instrument']['samples']}), Hann window, resolution "
      f"{_f(grid[0]['df_hz'] if grid else float('nan'))} Hz. Model defaults of docs/model.md "
      f"(reconstructed EHL film as a film element in series with the Hertz spring, "
      f"instantaneous coefficients; the ball's path over the defect, curved-race ψ; tangent "
      f"contact damping β = 1e-5 s, dry and lubricated; the hanger as a pure force; loss factor "
      f"6e-4).")
    if S.get("balls", "dynamic") != "dynamic":
        n_red = sum(1 for r in doc["cases"] if r.get("balls") == S["balls"])
        w(f"- Ball model: `{S['balls']}` (the reduced model of docs/model.md §5b, its error "
          f"against the full model in docs/performance.md) for {n_red} of the "
          f"{len(doc['cases'])} cases; the others (variants it does not take: Hunt-Crossley, "
          f"the paper's film coupling, the rectangular defect) on the full model.")
    wl = doc["wall_s"]
    w(f"- Wall time: grid {_f(wl.get('grid', float('nan')))} s, sensitivity "
      f"{_f(wl.get('sensitivity', float('nan')))} s, speed sweep "
      f"{_f(wl.get('speed', float('nan')))} s, total {_f(wl['total'])} s with "
      f"{S['workers']} worker processes on {doc['machine']['cpus']} CPUs "
      f"(load average before/after: {_load(doc['machine']['loadavg_before'])} / "
      f"{_load(doc['machine']['loadavg_after'])}; the machine was shared with other jobs).")
    w(f"- Failed cases: {nfail}.\n")


def _spectra(doc, c, w):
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
    ph = c.ph
    w(f"The shaft and housing together on the cantilever have their mode at "
      f"√(K_s/(M_s + M_h))/2π = {ph['mode_hz']:.1f} Hz; the harmonics of the defect frequency "
      f"near it are amplified. The instrument band is exact to 400 Hz; 400-500 Hz is partly "
      f"attenuated by the anti-alias filter, as in a real 1 kHz instrument.\n")


def _frequencies(doc, c, w):
    P, kin = c.P, c.kin
    w("## Frequency table\n")
    w(f"Kinematic frequencies at {P['speed_rpm']:g} rpm (`Bearing.frequencies()`): f_s = "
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
            cell = r.get(contact)
            if cell is None:
                cells += ["–", "–"]
            else:
                cells += [f"{_hz(cell['peak_hz'])}{'' if cell['present'] else ' (floor)'}",
                          f"{cell['error_pct']:.2f} %"]
        w(f"| {r['line']} | {r['figure']} | {_hz(r['kinematic_hz'])} | "
          f"{_hz(r['paper_computed_hz'])} | {_hz(r['paper_measured_hz'])} | " + " | ".join(cells)
          + " |")
    me = P["max_frequency_error_pct"]
    w(f"\nThe paper's largest simulated-against-measured defect-frequency differences "
      f"({P['sources']['max_error']}): {me['dry']:g} % dry, {me['lubricated']:g} % lubricated; "
      f"for f_s in the healthy spectra ({P['sources']['fs']}): {P['fs_error_pct']['dry']:g} % "
      f"dry, {P['fs_error_pct']['lubricated']:g} % lubricated. Our simulated lines sit at the "
      f"model's frequencies (`Scenario.frequencies()`): the kinematic ones with the cage's mean "
      f"slip, 0.3 of the slip option (MODEL.md D13), so our differences from the paper's "
      f"measured values are those of the kinematics and that slip.\n")


def _amplitudes(doc, c, w):
    loads, widths = c.loads, c.widths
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
                    rs = select_cases(doc, group="grid", race=race, load_kg=m, width_mm=x,
                                 lubricated=lub)
                    cells.append(_f(rs[0]["fault_mm_s"]) if rs else "–")
            w(f"| {_f(m)} | " + " | ".join(cells) + " |")
        w("")


def _claims(doc, c, w):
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
    ex = [c for c in doc["claims"] if c.get("explanation") and not c["why"]]
    if ex:
        w("### What the numbers say where we agree\n")
        for c in ex:
            w(f"- **Claim {c['n']}.** {c['explanation']}")
        w("")


def _sensitivity(doc, c, w):
    w("## Sensitivity: the reconstructed film, the loss factor and the model's decisions\n")
    if doc["sensitivity"]:
        sk = sorted({(r["race"], r["load_kg"], r["width_mm"]) for r in
                     select_cases(doc, group="sensitivity")})
        sl = sorted({k[1] for k in sk})
        sw = sorted({k[2] for k in sk})
        w(f"The film regressions (MODEL.md §6) are our reconstruction (confidence [L]); the loss "
          f"factor (MODEL.md §7, η in C = ηK/ω) is not given by the paper (steel: 2e-4 to "
          f"1e-3; default 6e-4). The lubricated cases at {', '.join(_f(m) for m in sl)} kg, "
          f"widths {', '.join(_f(x) for x in sw)} mm, both races, rerun with each change "
          f"(`Lubricant(k_ehl_scale=…, c_ehl_scale=…)`, `Options(ehl=\"frozen\")`, "
          f"`Options(film_stiffness=\"regression\")`, "
          f"`Options(film_coupling=\"paper\")`, "
          f"`Rig(loss_factor=…)`); the loss-factor rows and the model's decisions "
          f"(`Options(defect_profile=\"step\")`, `Options(hanger=\"rigid\")`, "
          f"`Options(rig_damping=\"modal\", zeta=…)`, "
          f"`Options(dry_damping=\"hunt_crossley\")`, `Options(centrifugal=False)`, "
          f"`Options(dry_damping_value=5e-6)` (β = 5e-6 s, which matches Mitsuya's measured "
          f"0.15–0.35 N s/mm where the default 1e-5 s gives about twice that), and slip off "
          f"where the model has slip) rerun the dry cases too. Ratios are "
          f"medians over the cases; the last columns decide claim 7 on this subset with the "
          f"rule above. This is the model's uncertainty.\n")
        w("| variant | cases | lubricated 1× line / default, outer | … inner | dry 1× line / "
          "default, outer | … inner | lubricated/dry, outer | lubricated/dry, inner | "
          "RMS / default, outer | RMS / default, inner | lubricated below dry | claim 7 |")
        w("|---|---|---|---|---|---|---|---|---|---|---|---|")
        for r in doc["sensitivity"]:
            w(f"| {r['variant']} | {r['cases']} | {_f(r['ratio_to_baseline_outer'])} | "
              f"{_f(r['ratio_to_baseline_inner'])} | "
              f"{_f(r.get('dry_ratio_to_baseline_outer', float('nan')))} | "
              f"{_f(r.get('dry_ratio_to_baseline_inner', float('nan')))} | "
              f"{_f(r['lub_over_dry_outer'])} | "
              f"{_f(r['lub_over_dry_inner'])} | {_f(r['rms_ratio_outer'])} | "
              f"{_f(r['rms_ratio_inner'])} | {pct(r['share_lub_below_dry'])} | "
              f"{r['claim7']} |")
        w("\n![sensitivity](sensitivity.png)\n")
    else:
        w("Not run.\n")


def _speed(doc, c, w):
    ph = c.ph
    w("## Beyond the paper: amplitude against speed\n")
    if doc["speed"]:
        rp = sorted({r["rpm"] for r in doc["speed"]})
        w(f"Defect {SPEED_CASE['width_mm']:g} mm, {SPEED_CASE['load_kg']:g} kg, "
          f"{rp[0]:g}-{rp[-1]:g} rpm. The structural damping C = ηK/ω falls as the speed "
          f"rises (Genta's law, MODEL.md §7), and a harmonic of the defect frequency crossing "
          f"the {ph['mode_hz']:.0f} Hz mode raises the RMS.\n")
        st = trend_steps(doc["speed"], "rpm", lambda r: r["fault_mm_s"], ("race", "lubricated"))
        sh = share_of(b > a for *_, a, b in st)
        w(f"The 1× line rises with the speed in {sh[1]}/{sh[2]} speed steps ({pct(sh[0])}). "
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


@dataclass
class _Context:
    """What several sections of the report read."""

    P: dict           # the paper's numbers
    S: dict           # the run's settings
    kin: dict         # kinematic frequencies
    ph: dict          # the numbers the explanations quote
    grid: list        # the grid cases that ran
    loads: list
    widths: list
    nfail: int

    @classmethod
    def of(cls, doc):
        grid = select_cases(doc, group="grid")
        return cls(P=doc["paper"], S=doc["settings"], kin=doc["kinematics"], ph=doc["physics"],
                   grid=grid, loads=sorted({r["load_kg"] for r in grid}),
                   widths=sorted({r["width_mm"] for r in grid if r["race"] != "none"}),
                   nfail=sum(1 for r in doc["cases"] if not case_ok(r)))


SECTIONS = (_title, _run, _spectra, _frequencies, _amplitudes, _claims, _sensitivity, _speed)


def render(doc):
    """The report (Markdown) of a run document: every number comes from ``doc``; one function
    per section (:data:`SECTIONS`)."""
    c = _Context.of(doc)
    L = []
    for section in SECTIONS:
        section(doc, c, L.append)
    return "\n".join(L) + "\n"


def _load(x):
    return "n/a" if not x else " ".join(f"{v:.2f}" for v in x)


REPORT_FILES = 10      # results.json, spectra.npz, at most 7 figures, README.md: a bar's total


def write_report(doc, spectra, out, progress=None):
    """Write ``results.json``, ``spectra.npz``, the figures and ``README.md`` into ``out``;
    returns the paths written. The README is rendered from the JSON as stored, before anything
    is written (a failing render leaves the old report), and each file appears whole.
    ``progress``: a :class:`solvers.progress.Progress` stepped once per file."""
    step = progress.step if progress is not None else (lambda label=None, n=1: None)
    text = json.dumps(doc, indent=1, default=_json_default, allow_nan=True)
    readme = render(json.loads(text))      # render what is stored: the report is the JSON's
    os.makedirs(out, exist_ok=True)
    paths = [os.path.join(out, "results.json"), os.path.join(out, "spectra.npz")]
    with atomic_write(paths[0]) as fh:
        fh.write(text)
    step("wrote results.json")
    with atomic_path(paths[1]) as tmp:
        np.savez_compressed(tmp, **spectra)
    step("wrote spectra.npz")
    paths += [str(x) for x in report_figures(doc, spectra, out, progress=progress)]
    paths.append(os.path.join(out, "README.md"))
    with atomic_write(paths[-1]) as fh:
        fh.write(readme)
    step("wrote README.md")
    return paths


DEFAULT_OUT = os.path.join("out", "reproduction")
"""Where ``bearing-cy reproduce`` writes when not told (relative to the working folder; ``out/``
is git-ignored): never over the committed report unless asked (``--out docs/reproduction``)."""


def has_run(folder):
    """Whether ``folder`` holds a stored run (``results.json`` and ``spectra.npz``)."""
    return folder is not None and all(os.path.isfile(os.path.join(folder, f))
                                      for f in ("results.json", "spectra.npz"))


def committed_report_dir():
    """The report committed with this checkout, ``docs/reproduction`` next to the packages
    (found from this file, whatever the working folder), or None when this installation has
    none (an installed wheel)."""
    here = os.path.dirname(os.path.abspath(__file__))
    folder = os.path.join(os.path.dirname(os.path.dirname(here)), "docs", "reproduction")
    return folder if has_run(folder) else None


def report_from(out, source=None, progress=None):
    """Re-analyse a stored run (``results.json`` and ``spectra.npz`` in ``source``, default
    ``out``) and write its report and figures into ``out``: the cases are not simulated again;
    the claims, tables and explanations are recomputed from them with this package's rules."""
    import zipfile
    source = out if source is None else source
    path = os.path.join(source, "results.json")
    try:
        with open(path) as fh:
            doc = json.load(fh)
    except (json.JSONDecodeError, RecursionError, UnicodeDecodeError) as e:
        raise ValueError(f"{path} is not valid JSON ({type(e).__name__}: {str(e)[:120]}); "
                         f"re-run the study without --report-only") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("cases"), list):
        raise ValueError(f"{path} does not hold a reproduction run (no list of cases)")
    need = [k for k in ("settings", "kinematics", "physics") if not isinstance(doc.get(k), dict)]
    if not doc["cases"] or need:
        why = "no cases" if not doc["cases"] else f"no {', '.join(need)}"
        raise ValueError(f"{path} does not hold a complete reproduction run ({why}); re-run the "
                         f"study without --report-only")
    doc["paper"], doc["rules"] = PAPER, RULES
    try:
        analyse(doc)
    except (KeyError, TypeError, IndexError) as e:
        raise ValueError(f"{path} does not hold a complete reproduction run "
                         f"({type(e).__name__}: {e})") from None
    npz = os.path.join(source, "spectra.npz")
    try:
        with np.load(npz, allow_pickle=False) as z:
            spectra = {k: z[k] for k in z.files}
    except (zipfile.BadZipFile, EOFError, ValueError) as e:
        raise ValueError(f"{npz} is not the run's spectra ({e})") from None
    return doc, write_report(doc, spectra, out, progress=progress)


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o).__name__)
