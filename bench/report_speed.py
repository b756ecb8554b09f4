"""Issue 25's section of docs/performance.md, generated from its JSON (nothing typed by hand).

    python bench/report_speed.py     # rewrites the block between the issue-25 markers

Sources: bench/levers.json (bench/levers.py), bench/steps.json (bench/steps.py),
bench/validity.json (bench/validity.py --map), bench/grid_time.json (bench/grid_time.py),
bench/history/levers_with_restart_step.json (the restart lever's run, before it was dropped).
"""
from __future__ import annotations

import json
import os

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
DOC = os.path.join(ROOT, "docs", "performance.md")
BEGIN, END = "<!-- issue-25:begin -->", "<!-- issue-25:end -->"


def _load(name):
    p = os.path.join(HERE, name)
    if not os.path.exists(p):
        return None
    with open(p) as fh:
        return json.load(fh)


def g(x, d=3):
    if x is None:
        return "-"
    if isinstance(x, int) or (isinstance(x, float) and abs(x) >= 1000):
        return f"{x:,.0f}"
    return f"{x:.{d}g}"


def _row(rows, label_start):
    for r in rows:
        if r["label"].startswith(label_start):
            return r
    return None


def targets(L, V, T):
    out = ["| target | measured | met |", "|---|---|---|"]
    for case in ("dry", "lubricated"):
        rows = L["cases"][case]["rows"]
        r = _row(rows, "reduced, CVODE (defaults")
        ok = r["x_rk4"] >= 10 and r["err_max_pct"] <= 1
        out.append(f"| reduced CVODE >= 10x the full RK4 1e-6 s, {case}, <= 1 % on 1x-3x BPFO "
                   f"| {r['x_rk4']:.1f}x (CPU; wall {r['x_rk4_wall']:.1f}x), error "
                   f"{r['err_max_pct']:.2g} % | {'yes' if ok else '**no**'} |")
    if V:
        ok = V["within_pct"] >= 90
        out.append(f"| reduced within 1 % of the full model on >= 90 % of the paper's grid "
                   f"| {V['within_pct']:.0f} % ({round(V['within_pct'] * V['n_cases'] / 100)} "
                   f"of {V['n_cases']}); lines median {V['lines_median_pct']:.2g} %, worst "
                   f"{V['lines_worst_pct']:.2g} %; RMS median {V['rms_median_pct']:.2g} %, "
                   f"worst {V['rms_worst_pct']:.2g} % | {'yes' if ok else '**no**'} |")
    if T:
        w = min(r["wall_s"] for r in T["runs"])
        ok = w < 15
        la = T["runs"][0]["load_avg_before"][0]
        out.append(f"| the paper's grid (72 x 4.2 s) under 15 s on 2 cores, reduced model "
                   f"| {w:.1f} s wall (load average {la:.1f} before; the cases' own "
                   f"{min(r['case_wall_s_sum'] for r in T['runs']):.1f} s summed) "
                   f"| {'yes' if ok else '**no**'} |")
    if V:
        over = [c for c in V["cases"] if c["worst_pct"] > V["threshold_pct"]]
        light = sum(c["load_kg"] == 0 for c in over)
        wide = sum(c["load_kg"] > 0 and c["race"] == "outer" and c["width_mm"] >= 1.0
                   for c in over)
        tight = next((v for v in V.get("variants", []) if v["model"] == "reduced_tight"), None)
        out.append(f"| (why not) | of the {len(over)} cases over 1 %, {light} are at no load "
                   f"(every ball nearly free) and {wide} more are the loaded outer 1-1.5 mm "
                   f"defects (the ball's fall into the gap and its strike, whose inertia the "
                   f"reduced model drops)"
                   + (f"; at the reference's tolerance the reduced model is within 1 % on "
                      f"{tight['within_pct']:.0f} % of the cases: the error is the model's, "
                      f"not its solver's" if tight else "") + " | |")
    if T:
        rr = {c: _row(L["cases"][c]["rows"], "reduced, CVODE (defaults") for c in
              ("dry", "lubricated")}
        lb = 36 * 4.4 * (rr["dry"]["cpu_per_sim_s"] + rr["lubricated"]["cpu_per_sim_s"]) / 2
        out.append(f"| (why not) | the reduced model's integration alone costs "
                   f"{rr['dry']['cpu_per_sim_s']:.3g} (dry) and "
                   f"{rr['lubricated']['cpu_per_sim_s']:.3g} (lubricated) CPU s per simulated "
                   f"second in this run: 72 cases x 4.4 s need {lb:.0f} s on 2 cores for the "
                   f"integration alone, before simulate's outputs in the full model's layout "
                   f"at 20 kHz (the balls' algebraic positions, forces and accelerations at "
                   f"every output) and the machine's other load | |")
    for case in ("dry", "lubricated"):
        r = _row(L["cases"][case]["rows"], "full, CVODE (defaults)")
        out.append(f"| full CVODE at its converged defaults (rtol 1e-4, atol 1e-12 m / 1e-9 "
                   f"m/s), {case}: its ratio to RK4 | {r['x_rk4']:.1f}x, error "
                   f"{r['err_max_pct']:.2g} %, {g(r['steps'] / L['span_s'])} steps/s "
                   f"| (reported) |")
    return out


def lever_table(L, case):
    rows = L["cases"][case]["rows"]
    out = ["| run | CPU s per sim s | x full RK4 (CPU) | x (wall) | steps/s | root evals/s "
           "| error-test fails/s | us per step | 1x / 2x / 3x BPFO error % |",
           "|---|---|---|---|---|---|---|---|---|"]
    span = L["span_s"]
    for r in rows:
        e = " / ".join(f"{x:.2g}" for x in (r["err_1_3x_pct"] or []))
        out.append(f"| {r['label']} | {r['cpu_per_sim_s']:.3g} | {r['x_rk4']:.1f} | "
                   f"{r['x_rk4_wall']:.1f} | {g(r['steps'] / span)} | "
                   f"{g(r['root_evals'] / span)} | {g(r['err_test_fails'] / span)} | "
                   f"{r['us_per_step']:.2f} | {e} |")
    return out


def steps_section(S):
    out = []
    for c in S["cases"]:
        case = "lubricated" if c["lubricated"] else "dry"
        n = c["steps"]
        w = c["windows"]["0.001"]
        w1 = c["windows"]["0.0001"]
        ls = c["limiting_state"]
        co = c["cost"]
        out.append(f"**{case}** ({g(c['steps_per_s'])} steps/s, {g(c['events_per_s'])} events/s, "
                   f"{g(c['err_test_fails'] / c['span_s'])} error-test failures/s, "
                   f"{g(c['newton_fails'])} Newton failures; median step "
                   f"{1e6 * c['median_step_s']:.3g} us, mean {1e6 * c['mean_step_s']:.3g} us):")
        out.append("")
        out.append("| steps ending within ... after | 0.1 ms: share of steps | of time | "
                   "error-test fails | 1 ms: share of steps | of time | steps/s inside | "
                   "steps/s outside | error-test fails |")
        out.append("|---|---|---|---|---|---|---|---|---|")
        for k in ("any event", "entry", "strike", "exit", "contact onset", "contact loss"):
            a, b = w1[k], w[k]
            out.append(f"| {k} | {a['share_pct']:.1f} % | {a['time_share_pct']:.1f} % | "
                       f"{a['err_test_fails']} | {b['share_pct']:.1f} % | "
                       f"{b['time_share_pct']:.1f} % | {g(b['steps_per_s_inside'])} | "
                       f"{g(b['steps_per_s_outside'])} | {b['err_test_fails']} |")
        out.append("")
        tot = max(sum(ls.values()), 1)
        r = c["steps_to_half_median_after_restart"]
        out.append(
            f"- Limiting state (largest |ele_i| ewt_i): "
            + ", ".join(f"{k} {100 * v / tot:.0f} %" for k, v in ls.items())
            + f". After each restart CVODE takes a median {r['median']:.0f} steps before its "
            f"step is back to half the median step ({r['sum_share_pct']:.0f} % of all steps): "
            f"the order climbs from 1 (orders 1-12: "
            + ", ".join(str(x) for x in c["order_counts"][1:9]) + ").")
        out.append(
            f"- Contact onsets and losses ({g(c['contact_onsets_per_s'])} and "
            f"{g(c['contact_losses_per_s'])} per simulated second) cost nothing visible: the "
            f"step rate in the 1 ms after them is the rate elsewhere. Making them events "
            f"would add a restart each: at the {r['median']:.0f} steps a restart costs, about "
            f"{g(r['median'] * (c['contact_onsets_per_s'] + c['contact_losses_per_s']))} more "
            f"steps per simulated second, for nothing to gain (not built).")
        ex = co["root_evals"] - co["steps"]
        out.append(
            f"- The strike (and the entry and exit) planned from their closed-form times "
            f"instead of found as roots: the root functions cost "
            f"{100 * 1e-9 * co['kernel_ns']['roots'] * co['root_evals'] / co['wall_s']:.1f} % "
            f"of the run (one per step with output='steps', {g(max(ex, 0))} more for the root "
            f"search in {co['steps']:,} steps); the restart after each event, which a planned "
            f"event needs too, is what costs steps (not built).")
        out.append(
            f"- Cost per step with 20 kHz outputs: {co['us_per_step']:.2f} us of CPU, of which "
            f"the model (RHS {g(co['kernel_ns']['rhs'])} ns x {g(co['rhs_evals'])}, Jacobian "
            f"{g(co['kernel_ns']['jac'])} ns x {g(co['jac_evals'])}, roots "
            f"{g(co['kernel_ns']['roots'])} ns x {g(co['root_evals'])}) "
            f"{co['model_us_per_step']:.2f} us and SUNDIALS (and the driver) "
            f"{co['sundials_us_per_step']:.2f} us. The same run with 1 kHz outputs: "
            f"{co['wall_1khz_outputs_s']:.3g} s against {co['wall_s']:.3g} s.")
        out.append("")
    return out


def validity_section(V):
    out = []
    loads = [0.0, 12.0, 22.0, 32.0]
    cols = [("none", 0.0)] + [(r, w) for r in ("outer", "inner") for w in (0.3, 0.5, 1.0, 1.5)]
    by = {(c["race"], float(c["width_mm"]), float(c["load_kg"]), bool(c["lubricated"])): c
          for c in V["cases"]}
    for lub in (False, True):
        out.append(f"**{'lubricated' if lub else 'dry'}**: worst |error| % of the reduced model "
                   f"(1x-3x fault lines and velocity RMS), bold over 1 %")
        out.append("")
        out.append("| load | healthy | " + " | ".join(f"{r} {w:g} mm" for r, w in cols[1:])
                   + " |")
        out.append("|---" * (len(cols) + 1) + "|")
        for m in loads:
            cells = []
            for r, w in cols:
                c = by.get((r, w, m, lub))
                if c is None:
                    cells.append("-")
                else:
                    v = f"{c['worst_pct']:.2g}"
                    cells.append(f"**{v}**" if c["worst_pct"] > V["threshold_pct"] else v)
            out.append(f"| {m:g} kg | " + " | ".join(cells) + " |")
        out.append("")
    return out


def _intro(L):
    """The section's title and where its numbers come from (a step of :func:`build`)."""
    out = [BEGIN, "", "## Issue 25: the reduced model's speed, where its steps go, and where it "
           "holds", ""]
    out.append(f"Generated by `python bench/report_speed.py` from bench/levers.json (commit "
               f"`{L['commit']}`, {L['date']}, {L['cpus']} CPUs, load average "
               f"{L['load_avg_start'][0]:.1f} at start, {L['load_avg_end'][0]:.1f} at end: the "
               f"machine is shared, so the ratios are of each run's CPU time in one process, "
               f"best of {L['repeat']}), bench/steps.json, bench/validity.json and "
               f"bench/grid_time.json. The current defaults: centrifugal force on, slip 0.01. "
               f"The sections after this one come from bench/run.py's bench/results.json, a "
               f"separate run with the same defaults (its commit and load at the top of this "
               f"page): its ratios are of wall time, in a more loaded run, so where the two "
               f"differ these CPU-time ratios are the better measure.")
    return out


def _full_cvode(F):
    """What limits the full CVODE, per case of bench/steps_full.json (a step of :func:`build`)."""
    out = []
    out.append("")
    for case, d in F.items():
        tot = max(sum(d["limiting"].values()), 1)
        z = d["ball_zone"]
        zt = max(sum(z.values()), 1)
        out.append(
            f"- **What limits the full CVODE, {case}** (bench/steps_full.py): "
            f"{g(d['steps_per_s'])} steps/s, median step {d['median_step_us']:.3g} us, "
            f"{g(d['etf_per_s'])} error-test failures/s; the step's limiting state: "
            + ", ".join(f"{k} {100 * v / tot:.0f} %" for k, v in
                        sorted(d["limiting"].items(), key=lambda x: -x[1]))
            + f"; where a limiting ball is: load zone |theta| < 45 deg "
            f"{100 * z['|theta|<45'] / zt:.0f} %, zone edge 45-90 deg "
            f"{100 * z['45-90'] / zt:.0f} %, unloaded side {100 * z['>=90'] / zt:.0f} %; "
            f"{d['share_within_1ms_after_event_pct']:.0f} % of the steps in the 1 ms after "
            f"a defect event. With the centrifugal force on, the unloaded balls no longer "
            f"rattle: the balls' contact modes at the load-zone edges (the Hertz law's "
            f"onset), the films' states and the shaft-and-housing velocities set the step.")
    return out


def _side_by_side(L, H):
    """The levers' tables, and the step after a restart (a step of :func:`build`)."""
    out = []
    out.append(f"### Side by side: the default case, {L['span_s']:g} s after {L['settle_s']:g} s "
               f"of settling (bench/levers.py)")
    out.append("")
    out.append("Every run from the same state (the full model's RK4 after the settling; the "
               "reduced model takes its shaft and housing part), outputs at 20 kHz. Error: the "
               "1x-3x BPFO amplitudes of the 1 kHz instrument's velocity spectrum against the "
               "full model's RK4 1e-6 s (the first row). Each lever is one row, alone.")
    out.append("")
    for case in ("dry", "lubricated"):
        out.append(f"**{case}** (BPFO {L['cases'][case]['bpfo_hz']:.2f} Hz)")
        out.append("")
        out += lever_table(L, case)
        out.append("")
    if H:
        out.append("The step after a restart (a separate run, bench/history/"
                   "levers_with_restart_step.json, wall-time ratios): ")
        out.append("")
        out.append("| case | run | steps | error-test fails | 1x-3x error % |")
        out.append("|---|---|---|---|---|")
        for case in ("dry", "lubricated"):
            for r in H["cases"][case]["rows"]:
                if "restart" in r["label"] or r["label"].startswith("reduced, CVODE"):
                    out.append(f"| {case} | {r['label']} | {g(r['steps'])} | "
                               f"{g(r['err_test_fails'])} | {r['err_max_pct']:.2g} |")
        out.append("")
    return out


def _validity(V):
    """The validity map: reduced against full on the paper's grid, and the reduced model's
    variants (a step of :func:`build`)."""
    out = []
    out.append("### The validity map: reduced against full on the paper's grid "
               "(bench/validity.py)")
    out.append("")
    out.append(f"72 cases, {V['span_s']} s after {V['settle_s']} s of settling, each read "
               f"as the reproduction reads it (1 kHz instrument, 4096 samples, Hann). "
               f"Reference: {V['reference']}; {V['reduced']}. "
               f"The console warns when `--balls quasistatic` is asked for a case whose "
               f"map entry (or a neighbour's, between grid points) is over "
               f"{V['threshold_pct']:g} % (studies/validity.py, studies/validity_map.json).")
    out.append("")
    out.append("![validity map](figures/validity.png)")
    out.append("")
    out += validity_section(V)
    if V.get("variants"):
        out.append("The reduced model's variants on the same grid, against the same "
                   "reference:")
        out.append("")
        out.append("| variant | within 1 % | lines median / worst % | RMS median / worst % "
                   "| steps (sum) |")
        out.append("|---|---|---|---|---|")
        names = {"reduced": "defaults", "reduced_outnormal": "output='normal' (the former "
                 "default)", "reduced_vs10": "shaft velocity atol x10",
                 "reduced_v10": "both velocities' atol x10",
                 "reduced_tight": "rtol 1e-5, atol / 10 (the reference's tolerance)"}
        for v in V["variants"]:
            if not v.get("n_cases"):
                continue
            out.append(f"| {names.get(v['model'], v['model'])} | {v['within_pct']:.0f} % | "
                       f"{v['lines_median_pct']:.2g} / {v['lines_worst_pct']:.2g} | "
                       f"{v['rms_median_pct']:.2g} / {v['rms_worst_pct']:.2g} | "
                       f"{g(v['steps'])} |")
        out.append("")
    return out


def build():
    L, S, V, T = (_load("levers.json"), _load("steps.json"), _load("validity.json"),
                  _load("grid_time.json"))
    H = _load(os.path.join("history", "levers_with_restart_step.json"))
    out = _intro(L)
    out.append("")
    out.append("### Targets")
    out.append("")
    out += targets(L, V, T)
    F = _load("steps_full.json")
    if F:
        out += _full_cvode(F)
    out.append("")
    out += _side_by_side(L, H)
    if S:
        out.append(f"### Where the reduced model's steps go (bench/steps.py, {S['span_s']:g} s "
                   f"after {S['settle_s']:g} s)")
        out.append("")
        out += steps_section(S)
    if V:
        out += _validity(V)
    out.append(END)
    return "\n".join(out)

def main():
    with open(DOC) as fh:
        doc = fh.read()
    block = build()
    if BEGIN in doc:
        a, b = doc.index(BEGIN), doc.index(END) + len(END)
        doc = doc[:a] + block + doc[b:]
    else:
        # after the introduction, before the former tables
        i = doc.index("## Default tolerances")
        doc = doc[:i] + block + "\n\n" + doc[i:]
    with open(DOC, "w") as fh:
        fh.write(doc)
    print(f"wrote {DOC}")


if __name__ == "__main__":
    main()
