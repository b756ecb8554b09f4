"""The reduced model against the full one on the paper's grid (issue 15), measured.

    python bench/equivalence.py                   # bench/equivalence.json (the whole grid)
    python bench/equivalence.py --smoke --json d  # CI: 4 cases, 0.3 s spans
    python bench/equivalence.py --centrifugal     # bench/equivalence_centrifugal.json: the same
                                                  # grid with the balls' centrifugal force (D7)

Every case of the reproduction's grid (studies.shah2019: 0/12/22/32 kg x healthy and 0.3/0.5/
1/1.5 mm outer and inner x dry and lubricated, 1500 rpm: 72 cases) runs three times, each
from its own static equilibrium through the reproduction's own reading of a case
(:func:`studies.shah2019.study.case_summary`: the 1 kHz instrument, the paper's 4096-sample
record, Hann window, the amplitude at a line the largest bin within one bin of it):

- ``full``: the full model (``balls="dynamic"``) under CVODE at a tight tolerance (rtol 1e-6,
  atol 1e-2 x the default), the reference;

each with outputs at its alias-free rate (:func:`bearing_cy.rates.output_rate_floor`, rounded
up to 20 kHz steps: 20 kHz for most cases, up to 140 kHz for the full model's inner 1-1.5 mm
ones, whose free ball in the defect rings up to ~60 kHz);
- ``reduced``: the reduced model (``balls="quasistatic"``) at the project's defaults;
- ``reduced_tight``: the reduced model at the reference's tolerance (its difference from
  ``reduced`` is the solver's share of the error, the rest is the model's).

What is compared: the amplitudes of the 1x, 2x and 3x fault lines (BPFO or BPFI; BPFO, the
ball-pass line, for the healthy bearing) and the velocity RMS of the record. The summary gives
the median and the worst relative error of each, dry and lubricated, and every case over 1 %.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)

import numpy as np  # noqa: E402

MODELS = {
    "full": {"balls": "dynamic", "options": {"rtol": 1e-6, "atol_scale": 1e-2}},
    "reduced": {"balls": "quasistatic", "options": {}},
    "reduced_tight": {"balls": "quasistatic", "options": {"rtol": 1e-6, "atol_scale": 1e-2}},
}
LINES = ("1x", "2x", "3x")


def _line_names(summary):
    """The 1x-3x names of a case's fault lines in case_summary's ``lines``."""
    fault = summary["fault"]
    fam = "BPFI" if fault == "BPFI" else "BPFO"       # healthy: VC = N_b FTF = BPFO
    return [f"{k}{fam}" for k in LINES]


def run_case(job):
    """One case, one model: the reproduction's summary of it (numbers only) and its cost."""
    from solvers import simulate
    from solvers.options import default_atol
    from studies.shah2019.study import case_summary, scenario_of
    c, model, duration, settle, centrifugal = job
    spec = MODELS[model]
    s = scenario_of({**c, "balls": spec["balls"], "centrifugal": centrifugal})
    opts = dict(spec["options"])
    scale = opts.pop("atol_scale", None)
    if scale is not None:
        k = s.kernel()
        opts["atol"] = default_atol(k.nb, k.nz, spec["balls"]) * scale
    # outputs at the model's alias-free rate (bearing_cy.rates; at least 20 kHz, the default):
    # the full model's floor reaches 124 kHz for the inner 1.5 mm cases
    from bearing_cy.rates import output_rate_floor
    rate = 20000.0 * math.ceil(output_rate_floor(s).floor / 20000.0)
    t0 = time.perf_counter()
    r = simulate(s, duration=duration, settle=settle, progress=False, output_rate=rate, **opts)
    wall = time.perf_counter() - t0
    summ = case_summary(r)
    names = _line_names(summ)
    return {"lines_mm_s": [summ["lines"][n]["mm_s"] for n in names], "line_names": names,
            "rms_mm_s": summ["velocity_rms_mm_s"], "steps": int(r.stats["steps"]),
            "wall_s": wall, "status": int(r.status), "output_rate_hz": rate}


def _stats(errs):
    a = np.abs(np.asarray(errs, dtype=float))
    a = a[np.isfinite(a)]
    if not a.size:
        return {"median_pct": None, "worst_pct": None, "n": 0}
    return {"median_pct": float(np.median(a)), "worst_pct": float(a.max()), "n": int(a.size)}


def summarise(rows, against="full", model="reduced"):
    """Median and worst relative errors (%) of ``model`` against ``against``, per line and
    for the RMS, dry and lubricated and together; and the cases over 1 %."""
    def err(r, key, i=None):
        a, b = r[against], r[model]
        if a is None or b is None:
            return np.nan
        x = a[key] if i is None else a[key][i]
        y = b[key] if i is None else b[key][i]
        return 100.0 * (y - x) / x if x else np.nan
    out = {}
    for part, sel in (("dry", lambda r: not r["case"]["lubricated"]),
                      ("lubricated", lambda r: r["case"]["lubricated"]),
                      ("all", lambda r: True)):
        rs = [r for r in rows if sel(r)]
        d = {ln: _stats([err(r, "lines_mm_s", i) for r in rs]) for i, ln in enumerate(LINES)}
        d["1x-3x"] = _stats([err(r, "lines_mm_s", i) for r in rs for i in range(3)])
        d["rms"] = _stats([err(r, "rms_mm_s") for r in rs])
        out[part] = d
    over = []
    for r in rows:
        e = [err(r, "lines_mm_s", i) for i in range(3)] + [err(r, "rms_mm_s")]
        if np.nanmax(np.abs(e)) > 1.0:
            c = r["case"]
            over.append({"race": c["race"], "width_mm": c["width_mm"], "load_kg": c["load_kg"],
                         "lubricated": c["lubricated"],
                         "err_pct": [None if x != x else float(x) for x in e]})
    return {"against": against, "model": model, "stats": out, "over_1pct": over}


def run(duration=4.2, settle=0.2, workers=2, smoke=False, models=tuple(MODELS), log=print,
        centrifugal=False):
    """The grid, every model; returns the JSON document. ``centrifugal``: every case with the
    balls' centrifugal force (MODEL.md D7; off in the paper's model), which holds the unloaded
    balls on the outer race (0.38 N against 0.044 N of weight at 1500 rpm): a diagnostic of
    where the two models differ."""
    from studies.jobs import map_jobs
    from studies.shah2019.study import study_cases
    grid = study_cases()[0]
    if smoke:
        grid = [c for c in grid if c["load_kg"] == 22.0 and c["width_mm"] in (0.0, 0.5)][:4]
    jobs = [(c, m, duration, settle, centrifugal) for c in grid for m in models]
    log(f"  {len(grid)} cases x {len(models)} models, {duration:g} s + {settle:g} s each, "
        f"{workers} workers")
    t0 = time.perf_counter()
    res = map_jobs(run_case, jobs, workers=workers, progress=False, label="equivalence")
    wall = time.perf_counter() - t0
    rows = []
    for i, c in enumerate(grid):
        row = {"case": {k: c[k] for k in ("race", "width_mm", "load_kg", "lubricated")}}
        for j, m in enumerate(models):
            row[m] = res[i * len(models) + j]
        rows.append(row)
    doc = {"duration_s": duration, "settle_s": settle, "workers": workers, "wall_s": wall,
           "centrifugal": centrifugal,
           "models": {m: MODELS[m] for m in models}, "rows": rows}
    if "full" in models and "reduced" in models:
        doc["reduced_vs_full"] = summarise(rows, "full", "reduced")
    if "full" in models and "reduced_tight" in models:
        doc["reduced_tight_vs_full"] = summarise(rows, "full", "reduced_tight")
    return doc


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--smoke", action="store_true", help="4 cases, 0.3 s spans")
    ap.add_argument("--json", default=None, help="output JSON (default bench/equivalence.json)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--duration", type=float, default=4.2)
    ap.add_argument("--settle", type=float, default=0.2)
    ap.add_argument("--centrifugal", action="store_true",
                    help="every case with the balls' centrifugal force (MODEL.md D7)")
    ap.add_argument("--models", nargs="+", choices=tuple(MODELS), default=list(MODELS))
    a = ap.parse_args(argv)
    if a.smoke:
        a.duration, a.settle = 0.3, 0.05
    path = a.json or os.path.join(HERE, "equivalence_centrifugal.json" if a.centrifugal
                                  else "equivalence.json")
    if os.path.isdir(path) or not path.endswith(".json"):
        os.makedirs(path, exist_ok=True)
        path = os.path.join(path, "equivalence.json")
    doc = run(a.duration, a.settle, a.workers, a.smoke, models=tuple(a.models),
              centrifugal=a.centrifugal)
    with open(path, "w") as fh:
        json.dump(doc, fh, indent=1)
    s = doc.get("reduced_vs_full", {}).get("stats", {})
    for part, d in s.items():
        print(part, {k: (round(v["median_pct"], 3), round(v["worst_pct"], 3))
                     for k, v in d.items() if v["n"]})
    print(f"wrote {path} ({doc['wall_s']:.0f} s)")
    return doc


if __name__ == "__main__":
    main()
