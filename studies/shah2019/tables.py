"""The tables of the report, computed from the run document: the numbers the explanations
quote (:func:`physics`), the frequency table, the sensitivity and the speed tables, the cases of
the paper's figures, and the claims (:mod:`~studies.shah2019.claims`): :func:`analyse`.
"""
from __future__ import annotations

import math

import numpy as np

from .claims import claims
from .study import PAPER, select_cases, share_of, verdict_of_share
from bearing_cy import Defect, G, Scenario
from bearing_cy.static import load_distribution, equilibrium


def physics(doc):
    """Numbers the explanations quote, computed from the model (static and film), per load."""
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
    kh_in = 1.5 * ci.K ** (2 / 3) * q22 ** (1 / 3)
    kh_out = 1.5 * co.K ** (2 / 3) * q22 ** (1 / 3)
    # the film element's static compression at Q_max, and the most loaded ball dry / lubricated
    kl = sl.with_(defects=()).kernel()
    q_lub = float(kl.forces(0.0, equilibrium(sl.with_(defects=()), 0.0, kl))[1].max())
    kd = s0.with_(defects=()).kernel()
    q_dry = float(kd.forces(0.0, equilibrium(s0.with_(defects=()), 0.0, kd))[1].max())
    damp = {"dry": s0.bearing_damping(), "lubricated": sl.bearing_damping()}
    out["film_22kg"] = {**film, "q_max_N": q22,
                        "c_dry_in": beta * kh_in, "c_dry_out": beta * kh_out,
                        "tangent_share_out": kh_out / film["k_ehl_out"],
                        "film_compression_um": kl.film_compression("outer", q22)[0] * 1e6,
                        "q_max_dry_N": q_dry, "q_max_lubricated_N": q_lub,
                        "c_radial_dry": damp["dry"]["c_radial"],
                        "c_radial_lubricated": damp["lubricated"]["c_radial"]}
    rig = s0.rig
    out["mode_hz"] = math.sqrt(rig.K_s / (rig.M_s + rig.M_h)) / (2 * math.pi)
    return out


def analyse(doc):
    """Add the frequency table, the claims, the sensitivity and the speed tables to ``doc``."""
    s = Scenario()
    fr = s.bearing.frequencies(s.speed)         # the kinematic values (no slip)
    doc["kinematics"] = {**fr, "fr_minus_ftf": fr["fr"] - fr["ftf"]}
    doc["physics"] = physics(doc)
    doc["frequency_table"] = frequency_table(doc)
    doc["sensitivity"] = sensitivity(doc)
    doc["claims"] = claims(doc)
    mode = doc["physics"]["mode_hz"]
    doc["speed"] = []
    for r in select_cases(doc, group="speed"):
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
            rs = select_cases(doc, group="grid", race=race, width_mm=w, load_kg=m, lubricated=lub)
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


def sensitivity(doc):
    """How the results move with the film coefficients, the loss factor and the model's
    decisions (each variant's lubricated line against the default's, its dry line against the
    default's when it reran the dry cases, and its lubricated/dry)."""
    base = {(r["race"], r["load_kg"], r["width_mm"], r["lubricated"]): r
            for r in select_cases(doc, group="grid")}
    sens = select_cases(doc, group="sensitivity")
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
        row = {"variant": var, **_sens_row(triples)}
        for race in ("outer", "inner"):
            d = [vr[k + (False,)]["fault_mm_s"] / base[k + (False,)]["fault_mm_s"] for k in keys
                 if k[0] == race and k + (False,) in vr and k + (False,) in base]
            row[f"dry_ratio_to_baseline_{race}"] = float(np.median(d)) if d else float("nan")
        rows.append(row)
    rows[0]["dry_ratio_to_baseline_outer"] = rows[0]["dry_ratio_to_baseline_inner"] = 1.0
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
    out["share_lub_below_dry"] = share_of(x[0]["fault_mm_s"] < x[2]["fault_mm_s"] for x in t)[0]
    out["claim7"] = verdict_of_share(out["share_lub_below_dry"])
    return out
