"""CVODE's default tolerances against a converged reference on every kind of case (issue 19).

    python bench/tolerances.py                    # bench/tolerances.json (the grid below)
    python bench/tolerances.py --smoke --json d   # 4 cases, short spans

The grid: 0 / 12 / 22 / 32 kg x healthy, 0.3 mm and 1.5 mm outer and inner x dry and
lubricated x centrifugal force on and off x both ball models (``balls="dynamic"`` and
``"quasistatic"``): 160 cases, 1500 rpm, each from its own static equilibrium, read as the
reproduction reads a case (:func:`studies.shah2019.study.case_summary`: the 1 kHz instrument,
Hann window, a line the largest bin within one bin of it). Each case runs three times:

- ``reference``: CVODE at rtol 1e-6 (1e-7 for the reduced model) and a hundredth of the
  default atol, which is converged (RK4 at 1e-6 s and CVODE at atol / 100 agree within 0.5 %);
- ``default``: CVODE at the project's defaults (:func:`solvers.options.default_atol`,
  :func:`solvers.options.default_rtol`);
- ``former``: the defaults before issue 19 (shaft and housing 1e-10 m, 1e-6 m/s; reduced
  model 1e-11 m, 1e-7 m/s), for the cost and the error that the change buys.

Compared: the velocity RMS of the record and the 1x-3x fault lines (BPFO or BPFI; the
ball-pass line BPFO for the healthy bearing). The criterion: within 1 % of the reference.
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
sys.path.insert(0, HERE)

import numpy as np  # noqa: E402

RUNS = ("reference", "default", "former")
LOADS = (0.0, 12.0, 22.0, 32.0)
DEFECTS = (("none", 0.0), ("outer", 0.3), ("inner", 0.3), ("outer", 1.5), ("inner", 1.5))
VARIANTS = ((True, "dynamic"), (False, "dynamic"), (True, "quasistatic"),
            (False, "quasistatic"))


def former_atol(nb, nz, balls):
    """The default atol before issue 19."""
    if balls == "quasistatic":
        return np.array([1e-11] * 2 + [1e-7] * 2)
    return np.array([1e-10] * 2 + [1e-9] * nb + [1e-6] * 2 + [1e-5] * nb + [3e-3] * nz)


def grid():
    """The cases: dicts of the case vocabulary (studies.cases)."""
    out = []
    for cf, balls in VARIANTS:
        for lub in (False, True):
            for kg in LOADS:
                for race, w in DEFECTS:
                    c = {"load_kg": kg, "lubricated": lub, "centrifugal": cf, "balls": balls,
                         "rpm": 1500.0, "race": race}
                    if race != "none":
                        c.update(width_mm=w, depth_mm=0.1, angle_deg=0.0)
                    out.append(c)
    return out


def run_case(job):
    """One case, one run: its lines, RMS and cost."""
    from bearing_cy.rates import output_rate_floor
    from solvers import simulate
    from solvers.options import default_atol
    from studies.cases import scenario_of
    from studies.shah2019.study import case_summary
    c, which, duration, settle = job
    s = scenario_of(c)
    k = s.kernel()
    opts = {}
    if which == "reference":
        opts["rtol"] = 1e-7 if c["balls"] == "quasistatic" else 1e-6
        opts["atol"] = default_atol(k.nb, k.nz, c["balls"]) * 1e-2
    elif which == "former":
        opts["atol"] = former_atol(k.nb, k.nz, c["balls"])
    rate = 20000.0 * math.ceil(output_rate_floor(s, kernel=k).floor / 20000.0)
    n = int(round(duration * 1000.0))
    t0 = time.perf_counter()
    r = simulate(s, duration=duration, settle=settle, progress=False, output_rate=rate, **opts)
    wall = time.perf_counter() - t0
    summ = case_summary(r, n=n)
    fam = "BPFI" if summ["fault"] == "BPFI" else "BPFO"
    names = [f"{i}x{fam}" for i in (1, 2, 3)]
    return {"lines_mm_s": [summ["lines"][nm]["mm_s"] for nm in names], "line_names": names,
            "rms_mm_s": summ["velocity_rms_mm_s"], "steps": int(r.stats["steps"]),
            "steps_per_s": r.stats["steps"] / (duration + settle), "wall_s": wall,
            "status": int(r.status), "output_rate_hz": rate}


def _err(ref, x):
    a = np.array(ref["lines_mm_s"] + [ref["rms_mm_s"]])
    b = np.array(x["lines_mm_s"] + [x["rms_mm_s"]])
    return (100.0 * (b - a) / a).tolist()


def summarise(rows):
    """Per variant: the worst and median |error| (%) of the defaults and of the former
    setting against the reference, the cases over 1 %, and the steps ratio default / former."""
    out = {}
    for cf, balls in VARIANTS:
        rs = [r for r in rows if r["case"]["centrifugal"] == cf and r["case"]["balls"] == balls]
        if not rs:
            continue
        d = {}
        for which in ("default", "former"):
            e = np.array([r[f"err_{which}_pct"] for r in rs])
            d[which] = {"lines_worst_pct": float(np.nanmax(np.abs(e[:, :3]))),
                        "lines_median_pct": float(np.nanmedian(np.abs(e[:, :3]))),
                        "rms_worst_pct": float(np.nanmax(np.abs(e[:, 3]))),
                        "rms_median_pct": float(np.nanmedian(np.abs(e[:, 3]))),
                        "over_1pct": [dict(r["case"], err_pct=r[f"err_{which}_pct"]) for r in rs
                                      if np.nanmax(np.abs(r[f"err_{which}_pct"])) > 1.0]}
        ratio = [r["default"]["steps"] / r["former"]["steps"] for r in rs]
        wall = [r["default"]["wall_s"] / r["former"]["wall_s"] for r in rs]
        d["steps_ratio_median"] = float(np.median(ratio))
        d["steps_ratio_range"] = [float(np.min(ratio)), float(np.max(ratio))]
        d["wall_ratio_median"] = float(np.median(wall))
        d["steps_per_s_default_median"] = float(np.median([r["default"]["steps_per_s"]
                                                           for r in rs]))
        d["steps_per_s_former_median"] = float(np.median([r["former"]["steps_per_s"]
                                                          for r in rs]))
        out[f"{'centrifugal' if cf else 'no centrifugal'}, {balls}"] = d
    return out


def run(duration=0.5, settle=0.2, workers=1, smoke=False, log=print, partial=None):
    """The grid; returns the JSON document. ``partial``: a JSON-lines file each finished case
    is appended to (and read back from: a rerun resumes where it stopped)."""
    from studies.jobs import map_jobs
    cases = grid()
    if smoke:
        cases = [c for c in cases if c["load_kg"] == 22.0 and c["race"] in ("none", "outer")
                 and (c["centrifugal"], c["balls"]) == (True, "dynamic")
                 and c.get("width_mm", 0.3) == 0.3]
    done = {}
    if partial and os.path.exists(partial):
        with open(partial) as fh:
            for line in fh:
                row = json.loads(line)
                done[json.dumps(row["case"], sort_keys=True)] = row
    log(f"  {len(cases)} cases x {len(RUNS)} runs, {duration:g} s + {settle:g} s each, "
        f"{workers} workers, {len(done)} done before")
    t0 = time.perf_counter()
    rows = []
    for c in cases:
        key = json.dumps(c, sort_keys=True)
        if key in done:
            rows.append(done[key])
            continue
        res = map_jobs(run_case, [(c, w, duration, settle) for w in RUNS], workers=workers,
                       progress=False, label="tolerances")
        row = {"case": c, **dict(zip(RUNS, res))}
        row["err_default_pct"] = _err(row["reference"], row["default"])
        row["err_former_pct"] = _err(row["reference"], row["former"])
        rows.append(row)
        if partial:
            with open(partial, "a") as fh:
                fh.write(json.dumps(row) + "\n")
    return {"duration_s": duration, "settle_s": settle, "workers": workers,
            "wall_s": time.perf_counter() - t0, "rows": rows, "summary": summarise(rows)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--smoke", action="store_true", help="a few cases, short spans")
    ap.add_argument("--json", default=None, help="output JSON (default bench/tolerances.json)")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--duration", type=float, default=0.5)
    ap.add_argument("--settle", type=float, default=0.2)
    ap.add_argument("--partial", default=None,
                    help="JSON-lines file of the finished cases (appended; a rerun resumes)")
    a = ap.parse_args(argv)
    if a.smoke:
        a.duration, a.settle = 0.25, 0.05
    path = a.json or os.path.join(HERE, "tolerances.json")
    if os.path.isdir(path) or not path.endswith(".json"):
        os.makedirs(path, exist_ok=True)
        path = os.path.join(path, "tolerances.json")
    doc = run(a.duration, a.settle, a.workers, a.smoke, partial=a.partial)
    with open(path, "w") as fh:
        json.dump(doc, fh, indent=1)
    for k, d in doc["summary"].items():
        print(k, {w: (round(d[w]["lines_worst_pct"], 2), round(d[w]["rms_worst_pct"], 2),
                      len(d[w]["over_1pct"])) for w in ("default", "former")},
              "steps x", round(d["steps_ratio_median"], 2))
    print(f"wrote {path} ({doc['wall_s']:.0f} s)")
    return doc


if __name__ == "__main__":
    main()
