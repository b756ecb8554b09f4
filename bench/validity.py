"""The validity map of the reduced model (issue 25): full against reduced on the paper's grid,
with the current defaults (centrifugal force on, slip 0.01 on), measured.

    nice python bench/validity.py --model full      # the reference, cached case by case in
                                                    # bench/validity_full.jsonl (long: run once)
    python bench/validity.py --model reduced        # bench/validity_reduced.jsonl (~1 min)
    python bench/validity.py --map                  # bench/validity.json, the committed map
                                                    # (studies/validity.py reads it), and
                                                    # docs/figures/validity.png

Every case of the reproduction's grid (studies.shah2019: 0/12/22/32 kg x healthy and 0.3/0.5/
1/1.5 mm outer and inner x dry and lubricated, 1500 rpm: 72 cases, each with the case's own
defaults) runs 4.2 s after 0.2 s settling and is read as the reproduction reads it
(:func:`studies.shah2019.study.case_summary`: 1 kHz instrument, 4096 samples, Hann). The
reference is the full model (``balls="dynamic"``) under CVODE ten times tighter than its
defaults (rtol 1e-5, atol / 10: its own solver error is then a few hundredths of a percent,
bench/tolerances.json), with outputs at its alias-free rate; the reduced model runs at its
defaults. The map's entry for a case is the largest |relative error| of the 1x-3x fault lines
(BPFO or BPFI; the ball-pass BPFO line when healthy) and of the velocity RMS.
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
    "full": {"balls": "dynamic", "options": {"rtol": 1e-5, "atol_scale": 1e-1}},
    "reduced": {"balls": "quasistatic", "options": {}},
    # a lever measured on the whole grid before it may become a default (issue 25): the shaft
    # velocity's atol x10 (the step's limiting state in 60 % of the steps, bench/steps.py)
    "reduced_vs10": {"balls": "quasistatic", "options": {"atol_factors": [1, 1, 10, 1]}},
    # both velocities' atol x10 (-20 % steps on the default case, bench/levers.py)
    "reduced_v10": {"balls": "quasistatic", "options": {"atol_factors": [1, 1, 10, 10]}},
    # the former output mode (one CVode call per output): the output lever's effect on the grid
    "reduced_outnormal": {"balls": "quasistatic", "options": {"output": "normal"}},
    # the reduced model at the reference's tolerance: its difference from "reduced" is the
    # solver's share of the error, the rest is the model's
    "reduced_tight": {"balls": "quasistatic", "options": {"rtol": 1e-5, "atol_scale": 1e-1}},
}
KEYS = ("race", "width_mm", "load_kg", "lubricated")
THRESHOLD_PCT = 1.0


def case_key(c):
    lub = int(bool(c["lubricated"]))
    return f"{c['race']}|{float(c['width_mm']):g}|{float(c['load_kg']):g}|{lub}"


def grid():
    from studies.shah2019.study import study_cases
    return study_cases()[0]


def run_case(job):
    """One case, one model: its 1x-3x lines and RMS (mm/s) and its cost."""
    import warnings
    warnings.simplefilter("ignore")
    from bearing_cy.rates import output_rate_floor
    from solvers import simulate
    from solvers.options import default_atol
    from studies.shah2019.study import case_summary, scenario_of
    c, model, duration, settle = job
    spec = MODELS[model]
    s = scenario_of({**c, "balls": spec["balls"]})
    opts = dict(spec["options"])
    scale = opts.pop("atol_scale", None)
    fac = opts.pop("atol_factors", None)
    if scale is not None or fac is not None:
        k = s.kernel()
        opts["atol"] = default_atol(k.nb, k.nz, spec["balls"]) * (scale or 1.0) * \
            np.asarray(fac if fac is not None else 1.0, dtype=float)
    rate = 20000.0 * math.ceil(output_rate_floor(s).floor / 20000.0)
    t0 = time.perf_counter()
    r = simulate(s, duration=duration, settle=settle, progress=False, output_rate=rate, **opts)
    wall = time.perf_counter() - t0
    summ = case_summary(r)
    fam = "BPFI" if summ["fault"] == "BPFI" else "BPFO"
    names = [f"{k}{fam}" for k in ("1x", "2x", "3x")]
    return {"case": {k: c[k] for k in KEYS}, "key": case_key(c), "model": model,
            "lines_mm_s": [summ["lines"][n]["mm_s"] for n in names], "line_names": names,
            "rms_mm_s": summ["velocity_rms_mm_s"], "steps": int(r.stats["steps"]),
            "wall_s": wall, "status": int(r.status), "output_rate_hz": rate,
            "duration_s": duration, "settle_s": settle}


def cost_order(c):
    """Most expensive first (lubricated, wide inner defects, light loads), so two workers end
    together."""
    return (not c["lubricated"], c["race"] != "inner", -c["width_mm"], c["load_kg"])


def run_model(model, duration=4.2, settle=0.2, workers=2, log=print):
    """Run the grid's cases not yet in bench/validity_<model>.jsonl, appending each as it ends."""
    from multiprocessing import get_context
    path = os.path.join(HERE, f"validity_{model}.jsonl")
    done = {r["key"] for r in read_jsonl(path)
            if r["duration_s"] == duration and r["settle_s"] == settle}
    todo = sorted([c for c in grid() if case_key(c) not in done], key=cost_order)
    log(f"{model}: {len(todo)} cases to run ({len(done)} cached), {workers} workers")
    t0 = time.perf_counter()
    with get_context("spawn").Pool(workers) as pool, open(path, "a") as fh:
        for r in pool.imap_unordered(run_case, [(c, model, duration, settle) for c in todo]):
            fh.write(json.dumps(r) + "\n")
            fh.flush()
            log(f"  {r['key']}: {r['wall_s']:.1f} s, {r['steps']} steps "
                f"({time.perf_counter() - t0:.0f} s)")
    return time.perf_counter() - t0


def read_jsonl(path):
    if not os.path.exists(path):
        return []
    with open(path) as fh:
        return [json.loads(x) for x in fh if x.strip()]


def errors(full, red):
    """Relative errors (%) of the reduced model's 1x, 2x, 3x lines and RMS."""
    e = [100.0 * (b - a) / a if a else float("nan")
         for a, b in zip(full["lines_mm_s"], red["lines_mm_s"])]
    e.append(100.0 * (red["rms_mm_s"] - full["rms_mm_s"]) / full["rms_mm_s"])
    return e


def compare(model):
    """Summary of ``model``'s errors against the full model over the cached grid."""
    full = {r["key"]: r for r in read_jsonl(os.path.join(HERE, "validity_full.jsonl"))}
    red = {r["key"]: r for r in read_jsonl(os.path.join(HERE, f"validity_{model}.jsonl"))}
    keys = [k for k in full if k in red]
    E = np.array([errors(full[k], red[k]) for k in keys])
    if not len(keys):
        return {"model": model, "n_cases": 0}
    w = np.nanmax(np.abs(E), axis=1)
    return {"model": model, "n_cases": len(keys),
            "within_pct": float(100.0 * np.mean(w <= THRESHOLD_PCT)),
            "lines_median_pct": float(np.nanmedian(np.abs(E[:, :3]))),
            "lines_worst_pct": float(np.nanmax(np.abs(E[:, :3]))),
            "rms_median_pct": float(np.nanmedian(np.abs(E[:, 3]))),
            "rms_worst_pct": float(np.nanmax(np.abs(E[:, 3]))),
            "steps": int(sum(red[k]["steps"] for k in keys)),
            "wall_s": float(sum(red[k]["wall_s"] for k in keys))}


def build_map():
    """bench/validity.json: per case, the reduced model's errors and the worst of them."""
    full = {r["key"]: r for r in read_jsonl(os.path.join(HERE, "validity_full.jsonl"))}
    red = {r["key"]: r for r in read_jsonl(os.path.join(HERE, "validity_reduced.jsonl"))}
    cases = []
    for c in grid():
        k = case_key(c)
        if k not in full or k not in red:
            continue
        e = errors(full[k], red[k])
        cases.append({**{q: c[q] for q in KEYS}, "key": k, "err_pct": e,
                      "worst_pct": float(np.nanmax(np.abs(e))),
                      "full_lines_mm_s": full[k]["lines_mm_s"],
                      "reduced_lines_mm_s": red[k]["lines_mm_s"],
                      "full_rms_mm_s": full[k]["rms_mm_s"], "reduced_rms_mm_s": red[k]["rms_mm_s"],
                      "full_wall_s": full[k]["wall_s"], "reduced_wall_s": red[k]["wall_s"],
                      "full_steps": full[k]["steps"], "reduced_steps": red[k]["steps"]})
    w = np.array([c["worst_pct"] for c in cases])
    lines = np.abs(np.array([c["err_pct"][:3] for c in cases])).ravel()
    rms = np.abs(np.array([c["err_pct"][3] for c in cases]))
    doc = {"threshold_pct": THRESHOLD_PCT, "n_cases": len(cases),
           "within_pct": float(100.0 * np.mean(w <= THRESHOLD_PCT)) if len(w) else None,
           "lines_median_pct": float(np.median(lines)) if len(w) else None,
           "lines_worst_pct": float(lines.max()) if len(w) else None,
           "rms_median_pct": float(np.median(rms)) if len(w) else None,
           "rms_worst_pct": float(rms.max()) if len(w) else None,
           "reference": "full model, CVODE rtol 1e-5, atol = default / 10, alias-free outputs",
           "reduced": "reduced model (balls='quasistatic') at its defaults",
           "span_s": 4.2, "settle_s": 0.2, "defaults": "centrifugal on, slip 0.01",
           "variants": [compare(m) for m in MODELS if m != "full"
                        and os.path.exists(os.path.join(HERE, f"validity_{m}.jsonl"))],
           "cases": cases}
    with open(os.path.join(HERE, "validity.json"), "w") as fh:
        json.dump(doc, fh, indent=1)
    # the compact map the console reads (studies/validity.py)
    small = {"threshold_pct": THRESHOLD_PCT, "bearing": "shah2019", "rpm": 1500.0,
             "source": "bench/validity.py --map (bench/validity.json)",
             "cases": [{q: c[q] for q in KEYS} | {"worst_pct": round(c["worst_pct"], 4)}
                       for c in cases]}
    with open(os.path.join(ROOT, "studies", "validity_map.json"), "w") as fh:
        json.dump(small, fh, indent=0)
    figure(doc)
    return doc


def figure(doc, path=None):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    path = path or os.path.join(ROOT, "docs", "figures", "validity.png")
    loads = [0.0, 12.0, 22.0, 32.0]
    cols = [("none", 0.0)] + [(r, w) for r in ("outer", "inner") for w in (0.3, 0.5, 1.0, 1.5)]
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.6), sharey=True)
    by = {(c["race"], float(c["width_mm"]), float(c["load_kg"]), bool(c["lubricated"])): c
          for c in doc["cases"]}
    for ax, lub in zip(axes, (False, True)):
        M = np.full((len(loads), len(cols)), np.nan)
        for i, m in enumerate(loads):
            for j, (r, w) in enumerate(cols):
                c = by.get((r, w, m, lub))
                if c:
                    M[i, j] = c["worst_pct"]
        im = ax.imshow(np.log10(np.maximum(M, 1e-3)), cmap="RdYlGn_r", vmin=-2, vmax=1.3,
                       aspect="auto", origin="lower")
        for i in range(len(loads)):
            for j in range(len(cols)):
                if np.isfinite(M[i, j]):
                    ax.text(j, i, f"{M[i, j]:.2g}", ha="center", va="center", fontsize=7,
                            fontweight="bold" if M[i, j] > THRESHOLD_PCT else "normal")
        ax.set_xticks(range(len(cols)))
        ax.set_xticklabels(["healthy"] + [f"{r[0].upper()}{w:g}" for r, w in cols[1:]],
                           fontsize=8)
        ax.set_yticks(range(len(loads)))
        ax.set_yticklabels([f"{m:g} kg" for m in loads])
        ax.set_title(("lubricated" if lub else "dry") + ": worst |error| % (1x-3x, RMS)",
                     fontsize=9)
        ax.set_xlabel("defect (O/I: outer/inner race, width mm)", fontsize=8)
    fig.colorbar(im, ax=axes, label="log10 worst |error| %", shrink=0.9)
    fig.suptitle(f"reduced model against the full one, the paper's grid: "
                 f"{doc['within_pct']:.0f} % of {doc['n_cases']} cases within 1 %", fontsize=10)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", choices=tuple(MODELS))
    ap.add_argument("--map", action="store_true", help="build bench/validity.json + figure")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--duration", type=float, default=4.2)
    ap.add_argument("--settle", type=float, default=0.2)
    a = ap.parse_args(argv)
    if a.model:
        wall = run_model(a.model, a.duration, a.settle, a.workers)
        print(f"{a.model}: {wall:.0f} s wall")
    if a.map:
        d = build_map()
        print(f"{d['n_cases']} cases, {d['within_pct']} % within 1 %; lines median "
              f"{d['lines_median_pct']}, worst {d['lines_worst_pct']}")


if __name__ == "__main__":
    main()
