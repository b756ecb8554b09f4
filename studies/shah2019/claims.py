"""The paper's eight claims, one judge each: from the run document, our number, the verdict by
the rule of :data:`~studies.shah2019.study.RULES`, and where we disagree, why (the model's
physics, with the numbers it quotes computed from the model)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .study import (CLAIMS, PEAK_WINDOW, RULES, TREND_SHARE, pct, select_cases, share_of, trend_steps,
                    verdict_of_share)


@dataclass
class _Grid:
    """The grid cases a judge reads, and how it reads a line of a case."""

    ph: dict          # doc["physics"]
    healthy: list
    outer: list
    inner: list

    @staticmethod
    def P(r, n):
        """Line ``n`` present in case ``r``."""
        return r["lines"][n]["present"] if n in r["lines"] else False

    @staticmethod
    def A(r, n):
        """Amplitude of line ``n`` in case ``r``, mm/s (NaN when not read)."""
        return r["lines"][n]["mm_s"] if n in r["lines"] else float("nan")


def _healthy_shows_shaft_lines(doc, g):
    """Claim 1 healthy: f_s and harmonics."""
    healthy, P, A = g.healthy, g.P, g.A
    s1, k1, n1 = share_of(P(r, "1xfr") for r in healthy)
    s1h, k1h, _ = share_of(P(r, "2xfr") or P(r, "3xfr") for r in healthy)
    ratio = float(np.median([A(r, "1xfr") / r["floor_mm_s"] for r in healthy])) if healthy \
        else float("nan")
    tops = sorted({round(r["top_peaks"][0][0], 2) for r in healthy if r["top_peaks"]})
    v = "agrees" if min(s1, s1h) >= TREND_SHARE else ("undecided" if s1 != s1 else "disagrees")
    why = ""
    if v == "disagrees":
        why = (f"A healthy bearing in the paper's equations (MODEL.md §9) changes in time only "
               f"through the ball angles θ_i(t) = 2πi/N_b + ω_c t (with the slip's wander): its "
               f"stiffness varies at the ball pass N_b·FTF = {doc['kinematics']['bpfo']:.2f} Hz and harmonics. Nothing "
               f"in it turns at f_s: the shaft's rotation enters only through an inner-race "
               f"defect's position, or through an unbalance, which the paper leaves out and this "
               f"run keeps at zero. Our healthy spectra read {ratio:.3g} × the floor at f_s "
               f"(median); the strongest line of each healthy case lies at "
               f"{', '.join(f'{x:.2f}' for x in tops)} Hz (N_b·FTF harmonics, and the lines "
               f"near the shaft-housing mode). A reading above the floor at f_s is not the "
               f"rotation: with slip on (MODEL.md D13) each ball's pocket wander is a sum of "
               f"seeded sinusoids at 0.5-2 ω_c, and their combinations with the ball pass are "
               f"lines of their own, at frequencies that move with the seed; one may fall within "
               f"±{100 * PEAK_WINDOW:g} % of f_s (with slip 0 the healthy bearing has no line "
               f"there). The paper's f_s lines need a source its equations do not contain "
               f"(unbalance, misalignment, runout; it names the first two in §5.2.1.1).")
    return {"number": f"1×f_s present in {k1}/{n1} healthy cases, 2× or 3× f_s in "
                      f"{k1h}/{n1}; A(f_s) = {ratio:.3g} × floor (median)",
            "values": {"share_fs": s1, "share_harmonics": s1h, "fs_over_floor": ratio,
                       "top_lines_hz": tops},
            "rule": "1×f_s and (2× or 3× f_s) present; " + RULES["share"], "verdict": v,
            "why": why}


def _outer_shows_bpfo(doc, g):
    """Claim 2 outer: BPFO and harmonics."""
    outer, P = g.outer, g.P
    s2, k2, n2 = share_of(all(P(r, f"{h}xBPFO") for h in (1, 2, 3)) for r in outer)
    miss = {h: sum(not P(r, f"{h}xBPFO") for r in outer) for h in (1, 2, 3)}
    v = verdict_of_share(s2)
    why = "" if v != "disagrees" else (
        "Missing lines, cases: " + ", ".join(f"{h}×BPFO {n}" for h, n in miss.items() if n)
        + ". An outer-race defect is fixed, so every ball pass loses the same contact force "
          "and the excitation is periodic at BPFO; a harmonic is missing where the impulse's "
          "own spectrum is small there (a long impulse, a wide defect) or where it drowns in "
          "the lines around the shaft-housing mode.")
    return {"number": f"1×, 2× and 3×BPFO present in {k2}/{n2} outer-race cases",
            "values": {"share": s2, "missing": miss},
            "rule": "1×, 2× and 3×BPFO present; " + RULES["share"], "verdict": v,
            "why": why}


def _inner_shows_bpfi_and_sidebands(doc, g):
    """Claim 3 inner: BPFI, harmonics and BPFI -+ f_s."""
    inner, P = g.inner, g.P
    names3 = ("1xBPFI", "2xBPFI", "1xBPFI-1xfr", "1xBPFI+1xfr")
    s3, k3, n3 = share_of(all(P(r, n) for n in names3) for r in inner)
    miss3 = {n: sum(not P(r, n) for r in inner) for n in names3}
    v = verdict_of_share(s3)
    why = "" if v != "disagrees" else (
        "Missing lines, cases: " + ", ".join(f"{n} {k}" for n, k in miss3.items() if k)
        + ". The inner-race defect turns with the shaft through the load zone once per "
          "revolution, so its impacts are modulated at f_s (sidebands BPFI ± f_s); where the "
          "ball loads outside the zone are small the modulation is weak.")
    return {"number": f"BPFI, 2×BPFI and BPFI ± f_s present in {k3}/{n3} inner-race cases",
            "values": {"share": s3, "missing": miss3},
            "rule": "1×, 2×BPFI and both BPFI ± f_s present; " + RULES["share"],
            "verdict": v, "why": why}


def defect_share(r, healthy, name="1xBPFO"):
    """The defect's own share of line ``name`` in case ``r`` (mm/s): the complex line minus
    the healthy bearing's at the same load and contact, on the same phase reference (the same
    record window); NaN without that healthy case or the complex values."""
    h = healthy.get((r["load_kg"], r["lubricated"]))
    a = r["lines"].get(name, {})
    b = h["lines"].get(name, {}) if h else {}
    if "re" not in a or "re" not in b:
        return float("nan")
    return float(abs(complex(a["re"] - b["re"], a["im"] - b["im"])))


def _bpfo_falls_with_load(doc, g):
    """Claim 4 BPFO falls with load; f_s rises. Judged on the defect's own share of the
    1xBPFO line (the complex line minus the healthy case's at the same load), beside the
    total line."""
    healthy, outer, P, A = g.healthy, g.outer, g.P, g.A
    hmap = {(r["load_kg"], r["lubricated"]): r for r in healthy}
    st = trend_steps(outer, "load_kg", lambda r: A(r, "1xBPFO"), ("width_mm", "lubricated"))
    s_tot, k_tot, n_tot = share_of(b < a for _, _, _, a, b in st)
    st_d = [x for x in trend_steps(outer, "load_kg", lambda r: defect_share(r, hmap),
                              ("width_mm", "lubricated")) if x[3] == x[3] and x[4] == x[4]]
    s4, k4, n4 = share_of(b < a for _, _, _, a, b in st_d)
    # the share per load step (0 -> 12 kg, ...), of the defect's share and of the total
    loads = sorted({r["load_kg"] for r in outer})
    by_step = {}
    for lo, hi in zip(loads, loads[1:]):
        fd = share_of(b < a for _, x0, x1, a, b in st_d if (x0, x1) == (lo, hi))
        ft = share_of(b < a for _, x0, x1, a, b in st if (x0, x1) == (lo, hi))
        by_step[f"{lo:g}-{hi:g} kg"] = {"defect_share_falls": fd[0], "total_falls": ft[0],
                                       "n": fd[2]}
    # f_s "rises" only where there is an f_s line to rise (present at the higher load)
    st_f = trend_steps(outer, "load_kg", lambda r: (A(r, "1xfr"), P(r, "1xfr")),
                  ("width_mm", "lubricated"))
    s4f, k4f, n4f = share_of(b[0] > a[0] and b[1] for _, _, _, a, b in st_f)
    fs_floor = float(np.median([A(r, "1xfr") / r["floor_mm_s"] for r in outer])) if outer \
        else float("nan")
    v = "undecided" if s4 != s4 else ("agrees" if min(s4, s4f) >= TREND_SHARE else "disagrees")
    # the numbers the explanation is written from: the healthy bearing's ball-pass line and
    # the smallest defect's share and total, dry, at each load
    w_min = min((r["width_mm"] for r in outer), default=float("nan"))
    hv = {m: A(hmap[(m, False)], "1xBPFO") for m in loads if (m, False) in hmap}
    small = {r["load_kg"]: r for r in outer if not r["lubricated"] and r["width_mm"] == w_min}
    dv = {m: defect_share(small[m], hmap) for m in loads if m in small}
    tv = {m: A(small[m], "1xBPFO") for m in loads if m in small}
    parts = []
    if hv and dv:
        parts.append(
            f"A healthy bearing has a 1×BPFO line of its own, the ball pass (the varying "
            f"compliance): dry, {', '.join(f'{hv[m]:.3g}' for m in hv)} mm/s at "
            f"{', '.join(f'{m:g}' for m in hv)} kg. The {w_min:g} mm defect's own share (its "
            f"complex line minus that one) is {', '.join(f'{dv[m]:.3g}' for m in dv)} mm/s, "
            f"its total line {', '.join(f'{tv[m]:.3g}' for m in tv)} mm/s: for small defects "
            f"the total follows the healthy line, so the claim is judged on the share.")
    parts.append(
        f"The defect's share falls in {k4}/{n4} load steps ({pct(s4)}), the total line in "
        f"{k_tot}/{n_tot} ({pct(s_tot)}); by step, the share falls in "
        + ", ".join(f"{pct(d['defect_share_falls'])} of the {k} steps" for k, d in
                    by_step.items())
        + " (the total: " + ", ".join(f"{pct(d['total_falls'])}" for d in by_step.values())
        + ").")
    if s4f < TREND_SHARE:
        parts.append(
            f"f_s: an outer-race defect does not turn, and nothing else in the outer-race "
            f"cases turns at f_s (no unbalance): A(f_s) = {fs_floor:.3g} × the floor "
            f"(median), so its steps follow the floor, not the load.")
    why = " ".join(parts) if v == "disagrees" else ""
    return {"number": f"the defect's share of 1×BPFO falls in {k4}/{n4} load steps "
                      f"({pct(s4)}; the total line in {k_tot}/{n_tot}, {pct(s_tot)}); 1×f_s "
                      f"rises in {k4f}/{n4f} ({pct(s4f)})",
            "values": {"share_bpfo_falls": s4, "share_bpfo_total_falls": s_tot,
                       "share_fs_rises": s4f, "fs_over_floor": fs_floor, "by_step": by_step,
                       "healthy_bpfo_dry_mm_s": hv, "defect_share_dry_mm_s": dv,
                       "total_dry_mm_s": tv, "width_mm": w_min},
            "rule": "the defect's share (the complex 1×BPFO line minus the healthy case's at "
                    "the same load and contact) and f_s both ≥ " + pct(TREND_SHARE)
                    + " of the steps (an f_s step counts as rising only if the line is present "
                    "at the higher load); " + RULES["trend"],
            "verdict": v, "why": why, "explanation": " ".join(parts)}


def _no_clear_bpfi_trend_with_load(doc, g):
    """Claim 5 no clear BPFI trend with load."""
    ph, inner, A = g.ph, g.inner, g.A
    st5 = trend_steps(inner, "load_kg", lambda r: A(r, "1xBPFI"), ("width_mm", "lubricated"))
    s5, k5, n5 = share_of(b > a for _, _, _, a, b in st5)
    v = "undecided" if s5 != s5 else (
        "agrees" if (1 - TREND_SHARE) < s5 < TREND_SHARE else "disagrees")
    why = ""
    if v == "disagrees":
        lo, hi = ph["loads"][0], ph["loads"][-1]
        w0 = min(lo["force_lost_N"], key=float)
        why = (f"The 1×BPFI line {'rises' if s5 >= TREND_SHARE else 'falls'} with the load in "
               f"{pct(s5 if s5 >= TREND_SHARE else 1 - s5)} of the steps. The inner-race "
               f"defect meets the balls at every angle, but its impacts count where the load "
               f"zone is, and there the force lost in the defect grows with the load as for the "
               f"outer race ({lo['force_lost_N'][w0]:.1f} N to {hi['force_lost_N'][w0]:.1f} N "
               f"at the most loaded ball, {w0} mm): the model has a systematic load effect where "
               f"the measurements (and the paper's simulations) scattered.")
    return {"number": f"1×BPFI rises in {k5}/{n5} load steps ({pct(s5)})",
            "values": {"share_rises": s5},
            "rule": RULES["trend"], "verdict": v, "why": why}


def _amplitude_rises_with_size(doc, g):
    """Claim 6 amplitude rises with size, each race and contact."""
    ph, outer, inner = g.ph, g.outer, g.inner
    groups = {}
    for race, rows_ in (("outer", outer), ("inner", inner)):
        for lub in (False, True):
            rs = [r for r in rows_ if r["lubricated"] == lub]
            st6 = trend_steps(rs, "width_mm", lambda r: r["fault_mm_s"], ("load_kg",))
            groups[f"{race}, {'lubricated' if lub else 'dry'}"] = share_of(b > a for *_, a, b in st6)
    shares = [x[0] for x in groups.values()]
    allst = [x for x in groups.values()]
    tot = share_of([True] * sum(x[1] for x in allst) + [False] * sum(x[2] - x[1] for x in allst))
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
    return {"number": f"rises in {tot[1]}/{tot[2]} size steps ({pct(tot[0])}); "
                      + "; ".join(f"{k} {pct(x[0])}" for k, x in groups.items()),
            "values": {"share": tot[0], "groups": {k: x[0] for k, x in groups.items()}},
            "rule": "each race and contact ≥ " + pct(TREND_SHARE) + "; " + RULES["trend"],
            "verdict": v, "why": why}


def _lubricated_below_dry(doc, g):
    """Claim 7 lubricated below dry."""
    ph, outer, inner = g.ph, g.outer, g.inner
    dry = {(r["race"], r["load_kg"], r["width_mm"]): r for r in outer + inner
           if not r["lubricated"]}
    pairs = [(dry[k], r) for r in outer + inner if r["lubricated"]
             for k in [(r["race"], r["load_kg"], r["width_mm"])] if k in dry]
    s7, k7, n7 = share_of(l_["fault_mm_s"] < d["fault_mm_s"] for d, l_ in pairs)
    rat7 = float(np.median([l_["fault_mm_s"] / d["fault_mm_s"] for d, l_ in pairs])) if pairs \
        else float("nan")
    v = verdict_of_share(s7)
    why = ""
    if v == "disagrees":
        fl = ph["film_22kg"]
        why = (f"The film element (MODEL.md §6) puts c_EHL on the film's compression, in series "
               f"with the Hertz spring that carries almost all the motion: at the most loaded "
               f"ball of 22 kg ({fl['q_max_N']:.1f} N) it adds c_eff = "
               f"{fl['c_eff_in']:.3g} / {fl['c_eff_out']:.3g} N s/m (inner/outer) to a contact "
               f"whose D4 damping, the measured bearing damping it stands for and which grease "
               f"hardly changes (Mitsuya), is {fl['c_dry_in'] / 1e3:.3g} / "
               f"{fl['c_dry_out'] / 1e3:.3g} N s/mm: the bearing's radial damping goes from "
               f"{fl['c_radial_dry'] / 1e3:.3g} N s/mm dry to "
               f"{fl['c_radial_lubricated'] / 1e3:.3g} N s/mm lubricated (the film's compliance "
               f"lowers the stiffness the D4 damping follows by more than c_eff adds). "
               f"What lubrication changes is compliance: the film adds "
               f"{100 * fl['tangent_share_out']:.2g} % to the outer contact's tangent compliance "
               f"and, at rest, {fl['film_compression_um']:.2g} µm of compression, which acts "
               f"like extra clearance (the most loaded ball carries "
               f"{fl['q_max_lubricated_N']:.1f} N lubricated against {fl['q_max_dry_N']:.1f} N "
               f"dry). That moves the lines by some per cent either way, not down: the paper's "
               f"lower lubricated amplitudes need damping this film does not have."
               + _c_note(doc))
    return {"number": f"lubricated below dry in {k7}/{n7} cases ({pct(s7)}); median "
                      f"lubricated/dry {rat7:.3g}",
            "values": {"share": s7, "median_ratio": rat7},
            "rule": "share ≥ " + pct(TREND_SHARE) + " (same race, load, size)",
            "verdict": v, "why": why}


def _outer_above_inner(doc, g):
    """Claim 8 outer above inner."""
    outer, inner = g.outer, g.inner
    inn = {(r["load_kg"], r["width_mm"], r["lubricated"]): r for r in inner}
    pairs8 = [(r, inn[k]) for r in outer for k in [(r["load_kg"], r["width_mm"],
                                                    r["lubricated"])] if k in inn]
    s8, k8, n8 = share_of(o["fault_mm_s"] > i_["fault_mm_s"] for o, i_ in pairs8)
    rat8 = float(np.median([o["fault_mm_s"] / i_["fault_mm_s"] for o, i_ in pairs8])) \
        if pairs8 else float("nan")
    v = verdict_of_share(s8)
    why = "" if v != "disagrees" else (
        "The inner-race defect carries load only while it passes the load zone (once per "
        "revolution), the outer-race one at every ball pass; where the inner line is larger "
        "the inner contact's higher curvature and stiffness make each impact sharper.")
    angles = sorted({round(r.get("angle_deg", 0.0), 6) for r in outer})
    where = ", ".join(f"{x:g}°" for x in angles) or "0°"
    return {"number": f"1×BPFO(outer) > 1×BPFI(inner) in {k8}/{n8} cases ({pct(s8)}); "
                      f"median ratio {rat8:.3g}, the outer defect at θ = {where} from the "
                      f"load-zone centre (its most favourable angle: every ball pass there is "
                      f"the most loaded ball's); the inner defect turns with the shaft",
            "defect_angle_deg": angles,
            "values": {"share": s8, "median_ratio": rat8},
            "rule": "share ≥ " + pct(TREND_SHARE) + " (same load, size, contact)",
            "verdict": v, "why": why}


JUDGES = (_healthy_shows_shaft_lines, _outer_shows_bpfo, _inner_shows_bpfi_and_sidebands,
          _bpfo_falls_with_load, _no_clear_bpfi_trend_with_load, _amplitude_rises_with_size,
          _lubricated_below_dry, _outer_above_inner)          # in the order of CLAIMS


def claims(doc):
    """The paper's eight claims, each with our number, a verdict and, where we disagree, why."""
    grid = select_cases(doc, group="grid")
    g = _Grid(ph=doc["physics"], healthy=[r for r in grid if r["race"] == "none"],
              outer=[r for r in grid if r["race"] == "outer"],
              inner=[r for r in grid if r["race"] == "inner"])
    out = []
    for i, (judge, (text, src)) in enumerate(zip(JUDGES, CLAIMS)):
        out.append({**judge(doc, g), "n": i + 1, "claim": text, "source": src})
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
    txt += (" The first implementation put c_EHL across the whole approach (on the Hertz "
            "spring, not on the film's compression): its damper was about 1000× over-damped.")
    pc = rows.get("paper's coupling (eq. 17)")
    if pc:
        txt += (f" With the paper's own eq. 17 (K_H + k_EHL in N-mm units: a much stiffer "
                f"contact, not more damping) lubricated/dry is {pc['lub_over_dry_outer']:.3g} / "
                f"{pc['lub_over_dry_inner']:.3g}, claim 7 {pc['claim7']} on that subset"
                + (": the paper's lower lubricated amplitudes follow from its coupling."
                   if pc["claim7"] == "agrees" else "."))
    return txt
