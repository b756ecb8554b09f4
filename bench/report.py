"""docs/performance.md from the benchmark JSON (nothing hand-typed).

    python bench/report.py [--json bench/results.json] [--out docs/performance.md]
    python bench/report.py --add-history RESULTS.json "label of the change"   # record a run

``bench/history.json`` keeps one summary per recorded run (before/after each optimisation);
the report renders it as the table of what each change bought.
"""
from __future__ import annotations

import argparse
import json
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
HISTORY = os.path.join(HERE, "history.json")


def _f(v, p=3):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    if isinstance(v, int):
        return str(v)
    if abs(v) >= 1000:
        return f"{v:,.0f}"
    return f"{v:.{p}g}"


def _row(tab, startswith):
    for r in tab["rows"]:
        if r["label"].startswith(startswith):
            return r
    return None


def _red(tab, solver="cvode"):
    """The reduced model's row of a solver table."""
    return _row(tab, f"reduced model, {solver}")


def summary(res):
    """The few numbers a history entry keeps."""
    out = {"commit": res["meta"].get("commit"), "date_utc": res["meta"].get("date_utc"),
           "note": res["meta"].get("note", "")}
    for tab in res["cases"]:
        name = "lubricated" if tab["lubricated"] else "dry"
        cv = _row(tab, "cvode")
        rk = tab["rows"][0]
        out[name] = {"rk4_wall_per_sim_s": rk["wall_per_sim_s"],
                     "cvode_wall_per_sim_s": cv["wall_per_sim_s"],
                     "cvode_steps_per_sim_s": cv["steps_per_sim_s"],
                     "cvode_err_max_pct": cv["harmonic_err_max_pct"],
                     "cvode_x_vs_rk4": cv["x_vs_rk4"],
                     "cvode_rtol": cv["options"].get("rtol")}
        st = _row(tab, "rk4 5e-7")
        if st:
            out[name]["cvode_x_vs_rk4_stable_step"] = st["wall_per_sim_s"] / cv["wall_per_sim_s"]
        rd = _red(tab)
        if rd:
            out[name].update({"reduced_wall_per_sim_s": rd["wall_per_sim_s"],
                              "reduced_steps_per_sim_s": rd["steps_per_sim_s"],
                              "reduced_x_vs_rk4": rd["x_vs_rk4"],
                              "reduced_err_max_pct": rd["harmonic_err_max_pct"]})
    g = res.get("paper_grid")
    if g:
        out["paper_grid_wall_s"] = {k: v["wall_s"] for k, v in g.items()}
    for c in res.get("rhs_cost", []):
        if c["nb"] == 8:
            out[f"rhs_ns_{'lubricated' if c['lubricated'] else 'dry'}"] = c["rhs_ns"]
    return out


def slope(xs, ys):
    """Least-squares exponent of y ~ x^k."""
    lx = [math.log(x) for x in xs]
    ly = [math.log(y) for y in ys]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    den = sum((a - mx) ** 2 for a in lx)
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / den if den else float("nan")


def targets(res):
    """(target, measured, met) rows."""
    out = []
    dry, lub = res["cases"][0], res["cases"][1]
    cvd, cvl = _row(dry, "cvode"), _row(lub, "cvode")
    out.append(("CVODE >= 10x RK4 1e-6 s, dry, at <= 1 % on 1x-3x BPFO",
                f"{cvd['x_vs_rk4']:.2f}x, error {_f(cvd['harmonic_err_max_pct'])} %",
                cvd["x_vs_rk4"] >= 10 and (cvd["harmonic_err_max_pct"] or 99) <= 1))
    out.append(("CVODE >= 10x RK4 1e-6 s, lubricated (the film element), at <= 1 %",
                f"{cvl['x_vs_rk4']:.2f}x, error {_f(cvl['harmonic_err_max_pct'])} %",
                cvl["x_vs_rk4"] >= 10 and (cvl["harmonic_err_max_pct"] or 99) <= 1))
    st = _row(lub, "rk4 5e-7")
    if st:
        x = st["wall_per_sim_s"] / cvl["wall_per_sim_s"]
        out.append(("CVODE >= 30x RK4 at its largest stable step (5e-7 s), lubricated, <= 1 %",
                    f"{x:.1f}x (and {cvl['x_vs_rk4']:.1f}x RK4 2.5e-7 s), error "
                    f"{_f(cvl['harmonic_err_max_pct'])} %",
                    x >= 30 and (cvl["harmonic_err_max_pct"] or 99) <= 1))
    # issue 15: the reduced model under CVODE against the full model's RK4 (rows[0], 1e-6 s)
    for tab, need in ((dry, 10), (lub, 30)):
        rd = _red(tab)
        if rd:
            name = "lubricated (RK4 1e-6 s is its stable step)" if tab["lubricated"] else "dry"
            e = rd["harmonic_err_max_pct"]
            out.append((f"reduced model under CVODE >= {need}x the full model's RK4 at 1e-6 s, "
                        f"{name}, <= 1 % on 1x-3x BPFO (against the full model's RK4 1e-7 s)",
                        f"{rd['x_vs_rk4']:.1f}x, error {_f(e)} %",
                        rd["x_vs_rk4"] >= need and (e if e is not None else 99) <= 1))
    eq = res.get("equivalence", {}).get("reduced_vs_full")
    if eq:
        a = eq["stats"]["all"]
        out.append(("reduced model <= 1 % on the 1x-3x fault lines, the paper's grid (against "
                    "the full model, CVODE rtol 1e-6)",
                    f"median {_f(a['1x-3x']['median_pct'])} %, worst "
                    f"{_f(a['1x-3x']['worst_pct'])} % over {a['1x-3x']['n']} lines; velocity "
                    f"RMS median {_f(a['rms']['median_pct'])} %, worst "
                    f"{_f(a['rms']['worst_pct'])} %",
                    (a["1x-3x"]["worst_pct"] or 99) <= 1))
    g = res.get("paper_grid", {})
    if "quasistatic" in g:
        q = g["quasistatic"]
        out.append((f"the paper's grid ({q['cases']} cases, {q['duration_s']:g} s each) in under "
                    f"15 s on {q['workers']} cores, reduced model",
                    f"{q['wall_s']:.1f} s" + (f" (full model: {g['dynamic']['wall_s']:.1f} s)"
                                              if "dynamic" in g else ""),
                    q["wall_s"] < 15 and q["ok"] == q["cases"]))
    rc = [c for c in res.get("rhs_cost", []) if c["nb"] == 8 and not c["lubricated"]
          and c.get("model", "full") == "full"]
    if rc:
        out.append(("one RHS <= 150 ns, 8 balls dry", f"{rc[0]['rhs_ns']:.0f} ns",
                    rc[0]["rhs_ns"] <= 150))
    for tab in (dry, lub):
        c = _row(tab, "cvode")
        if c and c.get("x_vs_numpy"):
            out.append((f"CVODE >= 300x solve_ivp with a NumPy RHS "
                        f"({'lubricated' if tab['lubricated'] else 'dry'})",
                        f"{c['x_vs_numpy']:.0f}x", c["x_vs_numpy"] >= 300))
    sc = res.get("scaling")
    if sc:
        for lub_ in (False, True):
            pts = [p for p in sc["balls"] if p["solver"] == "cvode" and p["lubricated"] == lub_]
            if len(pts) >= 2:
                nbs = [p["nb"] for p in pts]
                k = slope(nbs, [p["wall_per_sim_s"] for p in pts])
                ks = slope(nbs, [p["steps_per_sim_s"] for p in pts])
                kp = slope(nbs, [p["wall_per_sim_s"] / p["steps_per_sim_s"] for p in pts])
                out.append((f"CVODE cost per simulated second at most linear in balls "
                            f"({'lubricated' if lub_ else 'dry'})",
                            f"exponent {k:.2f} over {nbs} balls = steps/s exponent {ks:.2f} "
                            f"x cost per step exponent {kp:.2f}", k <= 1.1))
    return out


def _why_other_models(res, dry, c8):
    """The sentences of :func:`why` on the lubricated case, the reduced model and the NumPy RHS
    (``dry``: the dry case, ``c8``: the 8-ball kernel costs)."""
    out = []
    lub = res["cases"][1] if len(res["cases"]) > 1 else None
    cvl = _row(lub, "cvode") if lub else None
    st = _row(lub, "rk4 1e-6") if lub else None
    if cvl and st:
        bound = st["rhs_per_sim_s"] / cvl["rhs_per_sim_s"]
        x = st["wall_per_sim_s"] / cvl["wall_per_sim_s"]
        r_ns = 1e9 * st["wall_per_sim_s"] / st["rhs_per_sim_s"]
        o_us = (1e6 * cvl["wall_per_sim_s"] - 1e-3 * r_ns * cvl["rhs_per_sim_s"]) \
            / cvl["steps_per_sim_s"]
        out.append(f"- **Lubricated, against RK4 at 1e-6 s.** RK4 makes "
                   f"{_f(st['rhs_per_sim_s'])} RHS calls per simulated second (about "
                   f"{_f(r_ns)} ns each inside RK4: the film law), CVODE "
                   f"{_f(cvl['rhs_per_sim_s'])} in {_f(cvl['steps_per_sim_s'])} steps. Even "
                   f"with no per-step overhead CVODE could be at most {_f(bound)}x faster; it "
                   f"is {_f(x)}x because each step also costs about {_f(o_us)} us of SUNDIALS' "
                   f"own work. The ratio grows with the RHS cost: making the film law cheaper "
                   f"speeds up both solvers, and RK4 more.")
    for tab in res["cases"]:
        rd, full = _red(tab), _row(tab, "cvode")
        rk = tab["rows"][0]
        if not (rd and full):
            continue
        name = "lubricated" if tab["lubricated"] else "dry"
        ps = 1e6 * rd["wall_per_sim_s"] / rd["steps_per_sim_s"]
        out.append(f"- **The reduced model, {name}.** {_f(rd['steps_per_sim_s'])} CVODE steps "
                   f"per simulated second (the full model: {_f(full['steps_per_sim_s'])}), "
                   f"{_f(ps)} us each with the 20 kHz outputs (the full model: "
                   f"{_f(1e6 * full['wall_per_sim_s'] / full['steps_per_sim_s'])} us): "
                   f"{_f(rd['wall_per_sim_s'])} s per simulated second, {_f(rd['x_vs_rk4'])}x "
                   f"the full model's {rk['label']} ({_f(rk['wall_per_sim_s'])} s) and "
                   f"{_f(full['wall_per_sim_s'] / rd['wall_per_sim_s'])}x its CVODE; error "
                   f"{_f(rd['harmonic_err_max_pct'])} % on 1x-3x BPFO against the full model's "
                   f"RK4 1e-7 s (the full model's CVODE: {_f(full['harmonic_err_max_pct'])} %).")
    npy = _row(dry, "solve_ivp LSODA (NumPy")
    if npy and c8:
        out.append(f"- **NumPy RHS.** solve_ivp (LSODA) with the NumPy RHS makes "
                   f"{_f(npy['rhs_per_sim_s'])} RHS calls per simulated second at about "
                   f"{_f(1e6 * npy['wall_per_sim_s'] / npy['rhs_per_sim_s'])} us each (the "
                   f"compiled RHS: {c8['rhs_ns']:.0f} ns); CVODE's wall time is dominated by "
                   f"its per-step overhead, so the ratio is the NumPy call's cost over "
                   f"SUNDIALS' per-step cost, not over the compiled RHS.")
    return out


def why(res):
    """Sentences computed from the measurements: where CVODE's time goes."""
    out = []
    dry = res["cases"][0]
    cv, rk = _row(dry, "cvode"), dry["rows"][0]
    if not cv:
        return out
    per_step = 1e6 * cv["wall_per_sim_s"] / cv["steps_per_sim_s"]
    rc = {(c["lubricated"], c["nb"]): c for c in res.get("rhs_cost", [])}
    c8 = rc.get((False, 8))
    if c8:
        model = 1e-3 * (cv["rhs_per_sim_s"] * c8["rhs_ns"] + cv["jac_per_sim_s"] * c8["jac_ns"]
                        + cv["steps_per_sim_s"] * 1.2 * c8["roots_ns"]) / cv["steps_per_sim_s"]
        out.append(f"- **Where the dry CVODE time goes.** {_f(cv['steps_per_sim_s'])} steps per "
                   f"simulated second (mean step {_f(1e6 / cv['steps_per_sim_s'])} us), "
                   f"{_f(per_step)} us of wall time per step, of which the model (RHS, Jacobian "
                   f"and roots at their measured cost) is about {_f(model)} us: the rest is "
                   f"SUNDIALS' own per-step work (prediction, Newton vectors, error test, root "
                   f"check, interpolation to the outputs). At that cost, 10x RK4 "
                   f"({_f(rk['wall_per_sim_s'] / 10)} s per simulated second) would need at most "
                   f"{_f(rk['wall_per_sim_s'] / 10 / (per_step * 1e-6))} steps per simulated "
                   f"second, a mean step of "
                   f"{_f(1e6 * per_step * 1e-6 * 10 / rk['wall_per_sim_s'])} us.")
    prof = res.get("step_profile", {}).get("dry")
    if prof:
        out.append(f"- **Few steps are spent at the crossings themselves.** In the 1 ms after "
                   f"each of the {prof['events']} crossings CVODE steps at "
                   f"{_f(prof['steps_per_s_within_1ms_after_event'])} per second, elsewhere at "
                   f"{_f(prof['steps_per_s_elsewhere'])} per second; that first millisecond "
                   f"holds {_f(100 * prof['fraction_of_steps_within_1ms_after_event'])} % of "
                   f"the steps, so cheaper events and restarts cannot buy 10x (the restart "
                   f"levers below measure no gain).")
    if prof and "limiting_ball_zone" in prof:
        z = prof["limiting_ball_zone"]
        tz = max(1, sum(z.values()))
        ts = max(1, sum(prof["limiting_state"].values()))
        out.append(f"- **The balls' velocities limit the step** in "
                   f"{_f(100 * prof['limiting_state']['ball velocity'] / ts)} % of the steps; the "
                   f"limiting ball is on the unloaded side (|theta| >= 90 deg, rattling in the "
                   f"clearance) in "
                   f"{_f(100 * z['unloaded side |theta| >= 90 deg'] / tz)} % of them, at the "
                   f"load-zone edge in {_f(100 * z['zone edge 45-90 deg'] / tz)} %, inside the "
                   f"load zone in {_f(100 * z['load zone |theta| < 45 deg'] / tz)} %.")
    dg = {r["label"]: r for r in res.get("diagnostics", [])}
    if dg:
        parts = [f"{k}: {_f(v['steps_per_sim_s'])} steps/s" for k, v in dg.items()]
        out.append("- **What sets the step (diagnostic variants of the physics, not defaults):** "
                   + "; ".join(parts) + ". Without a defect the balls entering and leaving the "
                   "load zone and rattling in the clearance already cost that many steps; each "
                   "defect impact then sets the balls ringing (lightly damped contacts, "
                   "beta = 1e-5 s) for longer than a millisecond. Keeping the unloaded balls on "
                   "the outer race (centrifugal force) or 10x the contact damping removes only "
                   "part of it, and the physics rule keeps both as they are.")
    cur = res.get("rtol_curve", {}).get("dry")
    if cur and cur["points"]:
        lo = min(cur["points"], key=lambda p: p["steps_per_sim_s"])
        out.append(f"- **Looser tolerances do not get there either:** at rtol = {lo['rtol']:g} "
                   f"CVODE still takes {_f(lo['steps_per_sim_s'])} steps/s "
                   f"({_f(lo['wall_per_sim_s'])} s per simulated second) and the 1x-3x error "
                   f"is already {_f(lo['harmonic_err_max_pct'])} %.")
    out.extend(_why_other_models(res, dry, c8))
    out.append("")
    return out


def _curve_table(L, cur):
    L.append("| rtol | wall s per sim s | steps/s | Jac/s | 1-3x % | RMS % | status |")
    L.append("|---|---|---|---|---|---|---|")
    for p in cur["points"]:
        L.append(f"| {p['rtol']:g} | {_f(p['wall_per_sim_s'])} | "
                 f"{_f(p['steps_per_sim_s'])} | {_f(p['jac_per_sim_s'])} | "
                 f"{_f(p['harmonic_err_max_pct'])} | {_f(p['rms_err_pct'])} | "
                 f"{'ok' if p['status'] == 0 else p['message'].split(':')[0]} |")
    b = cur["cheapest_within_1pct"]
    L.append("\nCheapest within 1 %: " + (f"rtol = {b['rtol']:g} "
             f"({_f(b['wall_per_sim_s'])} s per simulated second, "
             f"{_f(b['harmonic_err_max_pct'])} %)." if b else "none.") + "\n")


def _levers_table(L, rows):
    """One table row per CVODE variant (bench/run.py levers)."""
    L.append("| variant | wall s per sim s | steps/s | RHS/s | Jac/s | lin. setups | "
             "1-3x % | status |")
    L.append("|---|---|---|---|---|---|---|---|")
    for r in rows:
        L.append(f"| {r['label']} | {_f(r['wall_per_sim_s'])} | "
                 f"{_f(r['steps_per_sim_s'])} | {_f(r['rhs_per_sim_s'])} | "
                 f"{_f(r['jac_per_sim_s'])} | {_f(r['lin_setups'] / r['span_s'])} | "
                 f"{_f(r['harmonic_err_max_pct'])} | "
                 f"{'ok' if r['status'] == 0 else r['message'].split(':')[0]} |")
    L.append("")


def _stats_table(L, comparisons):
    """Median / worst errors of (label, bench/equivalence.py summary) pairs, per contact."""
    L.append("| model | contacts | 1x median / worst % | 2x | 3x | 1x-3x | velocity RMS |")
    L.append("|---|---|---|---|---|---|---|")
    for lab, summ in comparisons:
        for part, st in summ["stats"].items():
            cells = [f"{_f(st[k]['median_pct'])} / {_f(st[k]['worst_pct'])}"
                     for k in ("1x", "2x", "3x", "1x-3x", "rms")]
            L.append(f"| {lab} | {part} | " + " | ".join(cells) + " |")


def _over_table(L, over):
    """The cases of an equivalence summary beyond 1 %, their errors in %."""
    L.append("| race | width mm | load kg | contacts | 1x | 2x | 3x | RMS |")
    L.append("|---|---|---|---|---|---|---|---|")
    for o in sorted(over, key=lambda o: (o["lubricated"], o["race"], o["width_mm"],
                                         o["load_kg"])):
        L.append(f"| {o['race']} | {_f(o['width_mm'])} | {_f(o['load_kg'])} | "
                 f"{'lubricated' if o['lubricated'] else 'dry'} | "
                 + " | ".join(_f(e) for e in o["err_pct"]) + " |")


def _where_table(eq):
    """Where the reduced model can stand in: the worst |error| (%) over the 1x-3x lines and
    the RMS, both races and both contacts, per load and defect width."""
    def err(r, key, i=None):
        a, b = r["full"], r["reduced"]
        x = a[key] if i is None else a[key][i]
        y = b[key] if i is None else b[key][i]
        return abs(100.0 * (y - x) / x) if x else float("nan")
    cells = {}
    for r in eq["rows"]:
        if r.get("full") is None or r.get("reduced") is None:
            continue
        c = r["case"]
        e = max([err(r, "lines_mm_s", i) for i in range(3)] + [err(r, "rms_mm_s")])
        key = (c["load_kg"], c["width_mm"])
        cells[key] = max(cells.get(key, 0.0), e)
    loads = sorted({k[0] for k in cells})
    widths = sorted({k[1] for k in cells})
    L = ["Worst |error| (%) of the reduced model per load and defect width (over the 1x-3x "
         "lines and the RMS, both races, dry and lubricated; width 0: the healthy bearing):\n",
         "| load kg | " + " | ".join(f"{_f(w)} mm" for w in widths) + " |",
         "|---|" + "---|" * len(widths)]
    for m in loads:
        L.append(f"| {_f(m)} | " + " | ".join(_f(cells.get((m, w))) for w in widths) + " |")
    L.append("")
    return L


def reduced_sections(res):
    """The reduced model (issue 15): its equivalence on the paper's grid, the grid's wall time
    with each model, its rtol curve and its levers."""
    L = []
    eq = res.get("equivalence")
    if eq:
        L.append("## The reduced model against the full model, the paper's grid\n")
        L.append(f"`bench/equivalence.py`: the reproduction's {len(eq['rows'])} grid cases "
                 f"(0/12/22/32 kg x healthy and 0.3/0.5/1/1.5 mm outer and inner x dry and "
                 f"lubricated, 1500 rpm), each run {eq['duration_s']:g} s after "
                 f"{eq['settle_s']:g} s settling and read as the reproduction reads it (the 1 kHz "
                 f"instrument, the last 4096 samples, Hann). Reference: the full model under "
                 f"CVODE at rtol 1e-6 (atol 1e-2 x the default), outputs at its alias-free "
                 f"rate. *reduced*: the reduced model at its defaults; *reduced, tight*: at the "
                 f"reference's tolerance (the difference between the two is the solver's share "
                 f"of the error). Relative errors of the 1x, 2x, 3x fault lines (BPFO, BPFI; "
                 f"BPFO, the ball-pass line, for the healthy bearing) and of the velocity RMS; "
                 f"{_f(eq['wall_s'])} s of wall time on {eq['workers']} workers.\n")
        _stats_table(L, [(lab, eq[key]) for key, lab in (("reduced_vs_full", "reduced"),
                                                          ("reduced_tight_vs_full",
                                                           "reduced, tight")) if key in eq])
        over = eq.get("reduced_vs_full", {}).get("over_1pct", [])
        if over:
            L.append(f"\n**Over 1 % (reduced against full): {len(over)} of {len(eq['rows'])} "
                     f"cases**, errors of 1x, 2x, 3x and RMS in %:\n")
            _over_table(L, over)
        L.append("")
        L.extend(_where_table(eq))
        L.append("Why they differ (docs/model.md §5b): the full model's unloaded balls fly "
                 "across the clearance when their weight changes side at ±90° and bounce on "
                 "the vibrating races; the reduced model has no ball dynamics of its own. The "
                 "difference is largest on the lines near the shaft-and-housing mode "
                 "(406 Hz, ζ = 0.6 %: 5xBPFO, 3xBPFI), where the light damping magnifies it, "
                 "and at the light loads, where more balls are unloaded.\n")
    ec = res.get("equivalence_centrifugal")
    if ec and "reduced_vs_full" in ec:
        sc = ec["reduced_vs_full"]
        L.append("### The same grid with the balls' centrifugal force (a diagnostic)\n")
        L.append(f"`bench/equivalence.py --centrifugal` (bench/equivalence_centrifugal.json): "
                 f"both models with MODEL.md D7's centrifugal force on (off in the paper's "
                 f"model and by default), which holds the unloaded balls on the outer race "
                 f"(about 0.38 N against 0.044 N of weight at 1500 rpm), the rest as above; "
                 f"{_f(ec['wall_s'])} s of wall time.\n")
        _stats_table(L, [("reduced", sc)])
        over = sc.get("over_1pct", [])
        L.append(f"\nOver 1 % on a 1x-3x line or the RMS: {len(over)} of {len(ec['rows'])} "
                 f"cases" + (":\n" if over else ".\n"))
        if over:
            _over_table(L, over)
            L.append("")
    g = res.get("paper_grid")
    if g:
        L.append("## The paper's grid, each model\n")
        L.append("The reproduction's runner (`studies.shah2019.run_cases`: simulate and the "
                 "case summary) on the grid, 2 worker processes, the defaults of each model.\n")
        L.append("| model | cases | ok | simulated s per case | wall s | steps per simulated "
                 "s | load average after |\n|---|---|---|---|---|---|---|")
        for k, v in g.items():
            span = v["duration_s"] + v["settle_s"]
            L.append(f"| {'reduced' if k == 'quasistatic' else 'full'} (balls={k}) | "
                     f"{v['cases']} | {v['ok']} | {_f(span)} | {v['wall_s']:.1f} | "
                     f"{_f(v['steps_sum'] / max(1e-9, span * v['ok']))} | "
                     f"{v['load_avg_after'][0]:.2f} |")
        L.append("")
    if res.get("rtol_curve_reduced"):
        L.append("## The reduced model's accuracy against cost (rtol, atol scaled with it)\n")
        L.append("From the same settled state, against the full model's RK4 1e-7 s.\n")
        for name, cur in res["rtol_curve_reduced"].items():
            L.append(f"### {name}\n")
            _curve_table(L, cur)
    if res.get("levers_reduced"):
        L.append("## The reduced model's CVODE levers, one at a time\n")
        for name, rows in res["levers_reduced"].items():
            L.append(f"### {name}\n")
            _levers_table(L, rows)
    return L


def tolerance_section(res):
    """The default tolerances against a converged reference on every kind of case
    (bench/tolerances.json, issue 19), and what they cost against the former setting."""
    tol = res.get("tolerances")
    if not tol:
        return []
    L = ["## Default tolerances on every kind of case (bench/tolerances.json)\n",
         f"`python bench/tolerances.py`: {len(tol['rows'])} cases (0/12/22/32 kg x healthy, "
         f"0.3 and 1.5 mm outer and inner x dry and lubricated x centrifugal force on and off x "
         f"both ball models), each {tol['duration_s']:g} s after {tol['settle_s']:g} s of "
         f"settling, read at the 1 kHz instrument (Hann). Reference: CVODE at rtol 1e-6 (1e-7 "
         f"for the reduced model) and atol / 100. *default*: the project's defaults since issue "
         f"19 (shaft and housing 1e-12 m and 1e-9 m/s; reduced model 3e-12 m, 3e-8 m/s); "
         f"*former*: the defaults before (1e-10 m and 1e-6 m/s; reduced 1e-11 m, 1e-7 m/s). "
         f"Errors: the 1x-3x fault lines (BPFO, BPFI; the ball-pass BPFO line when healthy) "
         f"and the velocity RMS; steps per simulated second, wall time on a shared 2-core "
         f"machine ({tol['wall_s']:.0f} s in all).\n",
         "| variant | default: lines worst / median % | default: RMS worst / median % | "
         "cases > 1 % | former: lines worst % | former: RMS worst % | former: cases > 1 % | "
         "steps/s default / former (median) | steps x (median, range) | wall x (median) |",
         "|---|---|---|---|---|---|---|---|---|---|"]
    for k, d in tol["summary"].items():
        de, fo = d["default"], d["former"]
        L.append(f"| {k} | {_f(de['lines_worst_pct'])} / {_f(de['lines_median_pct'])} | "
                 f"{_f(de['rms_worst_pct'])} / {_f(de['rms_median_pct'])} | "
                 f"{len(de['over_1pct'])} | {_f(fo['lines_worst_pct'])} | "
                 f"{_f(fo['rms_worst_pct'])} | {len(fo['over_1pct'])} | "
                 f"{d['steps_per_s_default_median']:,.0f} / {d['steps_per_s_former_median']:,.0f} | "
                 f"{_f(d['steps_ratio_median'])} ({_f(d['steps_ratio_range'][0])}-"
                 f"{_f(d['steps_ratio_range'][1])}) | {_f(d['wall_ratio_median'])} |")
    L.append("")
    over = [(k, c) for k, d in tol["summary"].items() for c in d["default"]["over_1pct"]]
    if over:
        L.append("Cases over 1 % at the defaults: " + "; ".join(
            f"{k}, {c['race']} {c.get('width_mm', 0):g} mm, {c['load_kg']:g} kg, "
            f"{'lubricated' if c['lubricated'] else 'dry'}: "
            + ", ".join(f"{x:+.2f}" for x in c["err_pct"]) + " % (1x, 2x, 3x, RMS)"
            for k, c in over) + ".\n")
    L.append("The tables below come from `bench/run.py` (`bench/results.json`) and predate "
             "this change unless its commit says otherwise: their CVODE steps and speed ratios "
             "are those of the former tolerances.\n")
    return L


def _solver_tables(res):
    """The solvers' tables, one per case."""
    m = res["meta"]
    L = []
    L.append("## Solvers side by side\n")
    for tab in res["cases"]:
        name = "lubricated" if tab["lubricated"] else "dry"
        L.append(f"### {name} (BPFO {tab['bpfo_hz']:.2f} Hz; reference 1-3x amplitudes "
                 f"{', '.join(_f(x, 4) for x in tab['reference_harmonics_mm_s'] or [])} mm/s)\n")
        L.append("| solver | span s | wall s per sim s | steps/s | RHS/s | Jac/s | events | "
                 "1-3x % | RMS % | x RK4 | x NumPy | status |")
        L.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
        for r in tab["rows"]:
            st = "ok" if r["status"] == 0 else r["message"].split(":")[0]
            L.append(f"| {r['label']} | {_f(r['span_s'])} | {_f(r['wall_per_sim_s'])} | "
                     f"{_f(r['steps_per_sim_s'])} | {_f(r['rhs_per_sim_s'])} | "
                     f"{_f(r['jac_per_sim_s'])} | {r['events']} | "
                     f"{_f(r['harmonic_err_max_pct'])} | {_f(r['rms_err_pct'])} | "
                     f"{_f(r['x_vs_rk4'])} | {_f(r['x_vs_numpy'])} | {st} |")
        ref = tab["reference"]
        L.append(f"\nReference RK4 {m['reference_dt_s']:g} s: {_f(ref['wall_per_sim_s'])} s per "
                 f"simulated second. *x RK4* is relative to the first row (RK4 at the step its "
                 f"spectrum needs).\n")
    return L


def _rtol_section(res):
    """CVODE's accuracy against its cost, with the run-to-run spread."""
    m = res["meta"]
    L = []
    if res.get("rtol_curve"):
        L.append("## CVODE accuracy against cost (rtol, atol scaled with it)\n")
        L.append("`atol = default_atol(nb) * rtol / DEFAULT_RTOL` "
                 f"(DEFAULT_RTOL = {m['default_rtol']:g} in this run).\n")
        for name, cur in res["rtol_curve"].items():
            L.append(f"### {name}\n")
            _curve_table(L, cur)
        # one setting for both cases: the loosest rtol within 1 % in every case, tighter ones too
        ok = None
        rts = sorted({p["rtol"] for c in res["rtol_curve"].values() for p in c["points"]})
        for rt in rts:
            errs = [p["harmonic_err_max_pct"] for c in res["rtol_curve"].values()
                    for p in c["points"] if p["rtol"] <= rt]
            if errs and all(e is not None and e <= 1.0 for e in errs):
                ok = rt
        L.append(f"**Loosest rtol within 1 % in both cases (and at every tighter rtol): "
                 f"{ok if ok is None else format(ok, 'g')}**; the default is "
                 f"{m['default_rtol']:g}.")
        # the same point in the recorded earlier runs: how much the error moves run to run
        import glob
        seen = []
        for fn in sorted(glob.glob(os.path.join(HERE, "history", "*_results.json"))):
            with open(fn) as fh:
                old = json.load(fh)
            for name, c in old.get("rtol_curve", {}).items():
                for p in c["points"]:
                    if p["rtol"] == 1e-3 and p["harmonic_err_max_pct"] is not None:
                        seen.append(f"{name} {p['harmonic_err_max_pct']:.2f} % in "
                                    f"bench/history/{os.path.basename(fn)}")
        if seen:
            now = [f"{name} {p['harmonic_err_max_pct']:.2f} %"
                   for name, c in res["rtol_curve"].items() for p in c["points"]
                   if p["rtol"] == 1e-3 and p["harmonic_err_max_pct"] is not None]
            L.append(f" At rtol = 1e-3 the error was {', '.join(now)} in this run and "
                     f"{', '.join(seen)} (atol equal up to rounding): near 1 % it moves by "
                     f"tenths of a percent between runs (the rattling balls make the trajectory "
                     f"sensitive; see the RMS column, where even RK4 differs from the "
                     f"reference in the time domain), hence the margin.")
        L.append("\n")
    return L


def _step_sections(res):
    """CVODE's levers and where its steps go."""
    L = []
    if res.get("levers"):
        L.append("## CVODE levers, one at a time (same run, same start)\n")
        for name, rows in res["levers"].items():
            L.append(f"### {name}\n")
            _levers_table(L, rows)
    if res.get("step_profile"):
        L.append("## Where CVODE's steps go\n")
        L.append("| case | events | mean step, us | steps/s within 1 ms after a crossing | "
                 "steps/s elsewhere | share of steps after crossings |")
        L.append("|---|---|---|---|---|---|")
        for name, p in res["step_profile"].items():
            L.append(f"| {name} | {p['events']} | {_f(1e6 * p['mean_step_s'])} | "
                     f"{_f(p['steps_per_s_within_1ms_after_event'])} | "
                     f"{_f(p['steps_per_s_elsewhere'])} | "
                     f"{_f(100 * p['fraction_of_steps_within_1ms_after_event'])} % |")
        L.append("")
    for name, p in res.get("step_profile", {}).items():
        if "limiting_state" not in p:
            continue
        tot = sum(p["limiting_state"].values())
        totz = sum(p["limiting_ball_zone"].values())
        L.append(f"**{name}: which state limits the step** (largest weighted local error "
                 f"estimate, CVODE one step at a time, {tot:,} steps; median step "
                 f"{_f(1e6 * p['median_step_s'])} us): "
                 + ", ".join(f"{k} {100 * v / tot:.0f} %" for k, v in p["limiting_state"].items())
                 + ". Where the limiting ball is: "
                 + ", ".join(f"{k} {100 * v / max(1, totz):.0f} %"
                             for k, v in p["limiting_ball_zone"].items())
                 + ". Step sizes: "
                 + ", ".join(f"{_f(1e6 * a)}-{_f(1e6 * b)} us: {c:,}" for a, b, c in
                             zip(p["step_hist_edges_s"][:-1], p["step_hist_edges_s"][1:],
                                 p["step_hist"]))
                 + ". BDF orders 1-5: " + ", ".join(f"{c:,}" for c in p["order_counts"][1:])
                 + ".\n")
    return L


def _cost_sections(res):
    """The physics variants, the kernel calls' cost and the scaling."""
    L = []
    if res.get("diagnostics"):
        L.append("### What limits the step: CVODE on variants of the physics (diagnostics only)\n")
        L.append("These variants change the model and are never defaults; they show where the "
                 "steps come from.\n")
        L.append("| variant (dry) | wall s per sim s | steps/s | events/s | error-test fails | "
                 "Newton fails |\n|---|---|---|---|---|---|")
        for r in res["diagnostics"]:
            L.append(f"| {r['label']} | {_f(r['wall_per_sim_s'])} | {_f(r['steps_per_sim_s'])}"
                     f" | {_f(r['events_per_sim_s'])} | {_f(r['err_test_fails'])} | "
                     f"{_f(r['newton_fails'])} |")
        L.append("")
    if res.get("rhs_cost"):
        L.append("## Cost of one kernel call (RHS, Jacobian, roots)\n")
        L.append(f"Best of 3 nogil C loops of {res['rhs_cost'][0]['calls']:,} calls each for "
                 f"the 8-ball RHS, best of 2 loops of {res['rhs_cost'][0]['calls'] // 10:,} "
                 "calls for the others (`bearing_cy._model.time_rhs`), at the static "
                 "equilibrium.\n")
        L.append("| model | contacts | balls | RHS ns | Jacobian ns | roots ns |\n"
                 "|---|---|---|---|---|---|")
        for c in res["rhs_cost"]:
            L.append(f"| {c.get('model', 'full')} | {'lubricated' if c['lubricated'] else 'dry'}"
                     f" | {c['nb']} | {c['rhs_ns']:.0f} | {c['jac_ns']:.0f} | "
                     f"{c['roots_ns']:.0f} |")
        L.append("")
    sc = res.get("scaling")
    if sc:
        L.append("## Cost against the number of balls and the span\n")
        L.append(sc["note"] + ".\n")
        L.append("| solver | contacts | balls | span s | wall s per sim s | steps/s | "
                 "us per step | peak RSS MB |\n|---|---|---|---|---|---|---|---|")
        for p in sc["balls"] + sc["duration"]:
            L.append(f"| {p['solver']} | {'lubricated' if p['lubricated'] else 'dry'} | "
                     f"{p['nb']} | {_f(p['duration'])} | {_f(p['wall_per_sim_s'])} | "
                     f"{_f(p['steps_per_sim_s'])} | "
                     f"{_f(1e6 * p['wall_per_sim_s'] / p['steps_per_sim_s'])} | "
                     f"{p['peak_rss_mb']:.0f} |")
        L.append("")
    return L


def _history_sections(res, history):
    """Sweep throughput, the history of changes and the A/B measurements."""
    L = []
    sw = res.get("sweep")
    if sw:
        L.append("## Sweep throughput\n")
        L.append(f"`studies.sweep.run_sweep` (the results table included) on {sw['cases']} "
                 f"cases, {sw['workers']} workers, "
                 f"{sw['duration_s']:g} s + {sw['settle_s']:g} s settling each: "
                 f"{sw['wall_s']:.1f} s wall, **{sw['cases_per_min']:.1f} cases per minute**. "
                 f"Extrapolated (not measured) to the paper's grid of {sw['paper_grid_cases']} "
                 f"cases: {sw['paper_grid_minutes_extrapolated']:.1f} min. "
                 f"{sw['note'][:1].upper() + sw['note'][1:]}.\n")
    if history:
        L.append("## What each change bought (bench/history.json)\n")
        L.append("Each row is a full `bench/run.py` run recorded with "
                 "`bench/report.py --add-history`; ratios within each run.\n")
        L.append("| change | commit | dry: CVODE s/s | dry: x RK4 | dry err % | "
                 "lub: CVODE s/s | lub: x RK4 2.5e-7 | lub: x RK4 5e-7 | lub err % | "
                 "RHS ns dry | RHS ns lub |")
        L.append("|---|---|---|---|---|---|---|---|---|---|---|")
        for h in history:
            d, lb = h.get("dry", {}), h.get("lubricated", {})
            L.append(f"| {h['label']} | `{h.get('commit')}` | "
                     f"{_f(d.get('cvode_wall_per_sim_s'))} | {_f(d.get('cvode_x_vs_rk4'))} | "
                     f"{_f(d.get('cvode_err_max_pct'))} | {_f(lb.get('cvode_wall_per_sim_s'))} | "
                     f"{_f(lb.get('cvode_x_vs_rk4'))} | "
                     f"{_f(lb.get('cvode_x_vs_rk4_stable_step'))} | "
                     f"{_f(lb.get('cvode_err_max_pct'))} | {_f(h.get('rhs_ns_dry'))} | "
                     f"{_f(h.get('rhs_ns_lubricated'))} |")
        L.append("")
    import glob
    abs_ = sorted(glob.glob(os.path.join(HERE, "history", "ab_*.json")))
    if abs_:
        L.append("### A/B measurements of single kernel changes\n")
        L.append("| change | quantity | before | after | method |\n|---|---|---|---|---|")
        for fn in abs_:
            with open(fn) as fh:
                ab = json.load(fh)
            b, a_ = min(ab["before_ns"]), min(ab["after_ns"])
            L.append(f"| {ab['label']} | {ab['what']} | {b:.0f} (best of "
                     f"{len(ab['before_ns'])}) | {a_:.0f} ({100 * (a_ / b - 1):+.0f} %) | "
                     f"{ab['method']} |")
        L.append("")
    return L


def render(res, history, png_rel):
    """The docs/performance.md text of a run: the header, the targets, then each section."""
    m = res["meta"]
    L = []
    L.append("# Performance\n")
    L.append(f"Generated by `python bench/report.py` from `{os.path.relpath(res['_path'], ROOT)}`"
             f" (run `python bench/run.py`, commit `{m.get('commit')}`, {m.get('date_utc')}, "
             f"{m.get('cpus')} CPUs, load average {m['load_avg_start'][0]:.2f} at start, "
             f"{m.get('load_avg_end', [float('nan')])[0]:.2f} at end; the machine is shared, "
             f"so timings are noisy: compare ratios within the run). Nothing here is typed by "
             f"hand.\n")
    L.append(f"Case: the paper's default (outer race, 0.5 mm, 22 kg, 1500 rpm), every solver from "
             f"the same state after {m['settle_s']:g} s of settling, {m['duration_s']:g} s timed, "
             f"outputs at {m['output_rate_hz']:g} Hz. Error: against RK4 at "
             f"{m['reference_dt_s']:g} s from the same state; *1-3x %* is the largest relative "
             f"error of the 1x, 2x, 3x BPFO amplitudes in the {m['sensor_fs_hz']:g} Hz "
             f"instrument's velocity spectrum, *RMS %* the RMS of the difference of the "
             f"decimated 1 kHz housing velocities over the reference's RMS. Python-callback "
             f"solvers run {m['py_span_s']:g} s, the NumPy RHS {m['np_span_s']:g} s (errors on "
             f"those spans; cost per simulated second).\n")
    L.append(f"![benchmark]({png_rel})\n")
    L.extend(tolerance_section(res))
    L.append("## Targets\n")
    L.append("| target | measured | met |\n|---|---|---|")
    for t, v, ok in targets(res):
        L.append(f"| {t} | {v} | {'yes' if ok else '**no**'} |")
    L.append("")
    L.extend(why(res))
    L.extend(_solver_tables(res))
    L.extend(_rtol_section(res))
    L.extend(_step_sections(res))
    L.extend(_cost_sections(res))
    L.extend(reduced_sections(res))
    L.extend(_history_sections(res, history))
    return "\n".join(L)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json", default=os.path.join(HERE, "results.json"))
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "performance.md"))
    ap.add_argument("--png", default=None, help="figure path as linked from the report "
                    "(default: bench.png next to the JSON for other paths, "
                    "docs/figures/bench.png for bench/results.json)")
    ap.add_argument("--history", default=HISTORY, help="history file, or 'none'")
    ap.add_argument("--add-history", nargs=2, metavar=("RESULTS_JSON", "LABEL"))
    a = ap.parse_args(argv)
    if a.add_history:
        with open(a.add_history[0]) as fh:
            res = json.load(fh)
        hist = []
        if os.path.exists(a.history):
            with open(a.history) as fh:
                hist = json.load(fh)
        hist.append({"label": a.add_history[1], **summary(res)})
        with open(a.history, "w") as fh:
            json.dump(hist, fh, indent=1)
        print(f"{a.history}: {len(hist)} entries")
        return
    with open(a.json) as fh:
        res = json.load(fh)
    res["_path"] = os.path.abspath(a.json)
    # the centrifugal-force diagnostic of the equivalence (bench/equivalence.py --centrifugal),
    # when it was run, sits next to the results
    cpath = os.path.join(os.path.dirname(os.path.abspath(a.json)), "equivalence_centrifugal.json")
    if os.path.exists(cpath):
        with open(cpath) as fh:
            res["equivalence_centrifugal"] = json.load(fh)
    tpath = os.path.join(os.path.dirname(os.path.abspath(a.json)), "tolerances.json")
    if os.path.exists(tpath):
        with open(tpath) as fh:
            res["tolerances"] = json.load(fh)
    history = []
    if a.history != "none" and os.path.exists(a.history):
        with open(a.history) as fh:
            history = json.load(fh)
    if a.png is None:
        if os.path.abspath(a.json) == os.path.join(HERE, "results.json"):
            png = os.path.join(ROOT, "docs", "figures", "bench.png")
        else:
            png = os.path.join(os.path.dirname(os.path.abspath(a.json)), "bench.png")
    else:
        png = a.png
    png_rel = os.path.relpath(png, os.path.dirname(os.path.abspath(a.out)))
    text = render(res, history, png_rel)
    # issue 25's section (bench/report_speed.py, from its own JSON) stays in the page
    if os.path.abspath(a.out) == os.path.join(ROOT, "docs", "performance.md") and \
            "## Default tolerances" in text:
        from report_speed import build as issue25
        i = text.index("## Default tolerances")
        text = text[:i] + issue25() + "\n\n" + text[i:]
    with open(a.out, "w") as fh:
        fh.write(text)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
