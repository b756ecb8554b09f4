"""The layer after the integration (issue 19, item 7): a mutation trial on 5db7bce caught every
physics term but let through wrong readings of a run. Each test here fails on one of them:

- the sweep's metrics read an inner-race case at BPFO's frequency;
- the housing acceleration's sign inverted in the outputs (pandas, CSV, --record; the .rrd
  in tests/viz/test_rrd_acceleration_sign.py);
- claims 2-6 judged the wrong way round (recounted here from the cases);
- the RK4 midpoint stage keeping the previous step's contact modes;
- the impact fine grid's tail (the strike's response peaks after the exit).
"""
import copy
import json
import math
import os

import numpy as np
import pytest

from bearing_cy import Defect, Options, Scenario
from bearing_cy.defects import crossing_times
from bearing_cy.static import equilibrium
from solvers import simulate

QS = Options(balls="quasistatic")


def _bpfi_bpfo_by_hand(s):
    """(BPFI, BPFO) Hz from the bearing's geometry (MODEL.md §2, contact angle 0), with the
    cage's mean slip: the cage turns at f_c (1 - 0.3 slip) (MODEL.md D13 as built)."""
    b = s.bearing
    fr = s.speed / (2 * math.pi)
    g = b.d / b.D
    fc = 0.5 * fr * (1 - g) * (1 - 0.3 * s.options.slip)
    return b.n_balls * (fr - fc), b.n_balls * fc


# ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("race", ["inner", "outer"])
def test_sweep_metrics_read_the_race_s_own_fault_line(race):
    """An inner-race row is read at BPFI, an outer-race one at BPFO (a sweep row reading an
    inner case at BPFO was 35 % off at 1x and 77 % at 2x, and nothing failed)."""
    from bearing_cy.signals.spectra import amplitude_spectrum
    from studies.metrics import case_metrics, velocity_record
    s = Scenario(defects=(Defect(race, 1.0e-3),), options=QS)
    r = simulate(s, duration=0.5, settle=0.1, progress=False)
    m = case_metrics(r)
    bpfi, bpfo = _bpfi_bpfo_by_hand(s)
    f0 = bpfi if race == "inner" else bpfo
    assert m["fault"] == ("BPFI" if race == "inner" else "BPFO")
    assert m["fault_hz"] == pytest.approx(f0, rel=1e-12)
    # the amplitudes are the record's spectrum at 1x, 2x, 3x of that line (within one bin)
    f, A = amplitude_spectrum(velocity_record(r) * 1e3, 1000.0, window="hann")
    df = f[1] - f[0]
    for h in (1, 2, 3):
        ref = A[np.abs(f - h * f0) <= 1.01 * df].max()
        assert m[f"amp_{h}x_mm_s"] == pytest.approx(ref, rel=1e-9)
    # and the other race's line is another number (the two families do not coincide)
    other = bpfo if race == "inner" else bpfi
    assert A[np.abs(f - other) <= 1.01 * df].max() != pytest.approx(m["amp_1x_mm_s"], rel=0.05)


# ----------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def run_out(tmp_path_factory):
    """One CLI run with every output: --out (signal.csv), --record (acceleration and
    velocity), the Result."""
    from studies.cli import main as cli_main
    d = tmp_path_factory.mktemp("signs")
    argv = ["simulate", "--duration", "0.1", "--settle", "0.05", "--balls", "quasistatic",
            "--no-progress", "--no-figures"]
    assert cli_main(argv + ["--out", str(d / "run"), "--record", str(d / "acc.npz"),
                            "--record-fs", "12000"]) == 0
    assert cli_main(argv + ["--record", str(d / "vel.npz"), "--record-fs", "12000",
                            "--record-quantity", "velocity"]) == 0
    return d


def _agrees(a, dvdt, size=0.05):
    """a ~ dv/dt: correlated (a wrong sign gives -1) and of the same size."""
    a, dvdt = np.asarray(a) - np.mean(a), np.asarray(dvdt) - np.mean(dvdt)
    corr = float(np.dot(a, dvdt) / np.sqrt(np.dot(a, a) * np.dot(dvdt, dvdt)))
    return corr > 0.98 and abs(np.std(a) / np.std(dvdt) - 1) < size


def test_housing_acceleration_is_dv_dt_in_every_output(run_out):
    s = Scenario(options=QS)
    r = simulate(s, duration=0.05, settle=0.02, progress=False)
    dv = np.gradient(r.v_h, r.t)
    assert _agrees(r.a_h, dv)
    df = r.to_pandas(["v_h", "a_h"])
    assert _agrees(df["a_h"].to_numpy(), np.gradient(df["v_h"].to_numpy(), df.index.to_numpy()))
    import pandas as pd
    csv = pd.read_csv(run_out / "run" / "signal.csv")
    t, v, a = csv["t_s"].to_numpy(), csv["v_h_m_s"].to_numpy(), csv["a_h_m_s2"].to_numpy()
    assert _agrees(a, np.gradient(v, t))
    # --record: the acceleration record against the derivative of the velocity record (the
    # same anti-alias filter, which commutes with d/dt)
    acc, vel = np.load(run_out / "acc.npz"), np.load(run_out / "vel.npz")
    fs = float(acc["fs"])
    va = vel["velocity"].ravel()
    aa = acc["acceleration"].ravel()
    cut = slice(200, -200)                           # the filter's edges
    # (a central difference at 12 kHz reads the kHz content ~10 % low: the size to 20 %)
    assert _agrees(aa[cut], np.gradient(va, 1.0 / fs)[cut], size=0.2)


# ----------------------------------------------------------------------------------------------
def _committed_doc():
    here = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    path = os.path.join(here, "docs", "reproduction", "results.json")
    if not os.path.exists(path):
        pytest.skip("no committed docs/reproduction/results.json")
    with open(path) as fh:
        return json.load(fh)


def test_claims_2_to_6_recounted_from_the_cases():
    """Each claim's count, recounted here from the grid's cases by the rules as written."""
    from studies.shah2019.claims import claims
    doc = copy.deepcopy(_committed_doc())
    grid = [r for r in doc["cases"] if r.get("group") == "grid" and "lines" in r
            and r.get("status", -1) >= 0]
    for r in grid:
        for ln in r["lines"].values():           # a run before the complex lines: real ones
            if "re" not in ln:
                ln["re"], ln["im"] = ln["mm_s"], 0.0
    out = {c["n"]: c for c in claims(doc)}
    outer = [r for r in grid if r["race"] == "outer"]
    inner = [r for r in grid if r["race"] == "inner"]
    healthy = {(r["load_kg"], r["lubricated"]): r for r in grid if r["race"] == "none"}

    def pres(r, n):
        return r["lines"].get(n, {}).get("present", False)
    # claim 2: 1x-3x BPFO all present
    k = sum(all(pres(r, f"{h}xBPFO") for h in (1, 2, 3)) for r in outer)
    assert out[2]["values"]["share"] == pytest.approx(k / len(outer))
    # claim 3: 1x, 2x BPFI and BPFI -+ f_s all present
    names = ("1xBPFI", "2xBPFI", "1xBPFI-1xfr", "1xBPFI+1xfr")
    k = sum(all(pres(r, n) for n in names) for r in inner)
    assert out[3]["values"]["share"] == pytest.approx(k / len(inner))

    def steps(rows, axis, keys, val):
        """(v_from, v_to) of consecutive steps along axis within groups of keys."""
        res = []
        for g in sorted({tuple(r[x] for x in keys) for r in rows}):
            rs = sorted((r for r in rows if tuple(r[x] for x in keys) == g),
                        key=lambda r: r[axis])
            res += [(val(a), val(b)) for a, b in zip(rs, rs[1:])]
        return res
    # claim 4: the defect's share (complex line minus the healthy one) falls with load
    def share(r):
        a, b = r["lines"]["1xBPFO"], healthy[(r["load_kg"], r["lubricated"])]["lines"]["1xBPFO"]
        return abs(complex(a["re"] - b["re"], a["im"] - b["im"]))
    st = steps(outer, "load_kg", ("width_mm", "lubricated"), share)
    falls = sum(b < a for a, b in st) / len(st)
    assert out[4]["values"]["share_bpfo_falls"] == pytest.approx(falls)
    st = steps(outer, "load_kg", ("width_mm", "lubricated"), lambda r: r["lines"]["1xBPFO"]["mm_s"])
    assert out[4]["values"]["share_bpfo_total_falls"] == pytest.approx(
        sum(b < a for a, b in st) / len(st))
    assert (out[4]["verdict"] == "agrees") == (
        falls >= 0.75 and out[4]["values"]["share_fs_rises"] >= 0.75)
    # claim 5: 1xBPFI rises with load in a share strictly between 25 % and 75 %: no trend
    st = steps(inner, "load_kg", ("width_mm", "lubricated"), lambda r: r["lines"]["1xBPFI"]["mm_s"])
    rises = sum(b > a for a, b in st) / len(st)
    assert out[5]["values"]["share_rises"] == pytest.approx(rises)
    assert (out[5]["verdict"] == "agrees") == (0.25 < rises < 0.75)
    # claim 6: the fault line rises with size in >= 75 % of the steps of each race and contact
    shares = {}
    for race, rows in (("outer", outer), ("inner", inner)):
        for lub in (False, True):
            rs = [r for r in rows if r["lubricated"] == lub]
            st = steps(rs, "width_mm", ("load_kg",), lambda r: r["fault_mm_s"])
            shares[f"{race}, {'lubricated' if lub else 'dry'}"] = sum(b > a for a, b in st) / len(st)
    assert out[6]["values"]["groups"] == pytest.approx(shares)
    assert (out[6]["verdict"] == "agrees") == (min(shares.values()) >= 0.75)


def test_claim_4_defect_share_is_the_complex_difference():
    """The defect's own share of a line: |Z_defect - Z_healthy| on the same phase reference,
    not the difference of the amplitudes."""
    from studies.shah2019.claims import defect_share
    h = {(22.0, False): {"lines": {"1xBPFO": {"re": 0.0, "im": 0.02, "mm_s": 0.02}}}}
    r = {"load_kg": 22.0, "lubricated": False,
         "lines": {"1xBPFO": {"re": 0.015, "im": 0.0, "mm_s": 0.015}}}
    assert defect_share(r, h) == pytest.approx(0.025)          # |0.015 - 0.02 i|
    assert math.isnan(defect_share({**r, "load_kg": 12.0}, h))  # no healthy case there


# ----------------------------------------------------------------------------------------------
def test_rk4_takes_fresh_contact_modes_at_the_midpoint_stage():
    """One RK4 step across a defect entry of the paper's rectangle (psi jumps there): every
    stage takes the modes of its own time (the midpoint's after the entry), as a Python RK4
    on the kernel's right-hand side does."""
    from solvers._rk4 import Rk4Integrator
    # slip 0: the Python step below places the balls by the paper's closed-form angles
    s = Scenario(options=Options(defect_profile="step", slip=0.0))
    k = s.kernel()
    y0 = equilibrium(s)
    ct = crossing_times(s.defects, s.bearing, s.speed, s.omega_c, 1e-4, 0.02, s.theta0,
                        profile="step")
    t_entry = float(ct["t"][np.flatnonzero(ct["kind"] > 0)[0]])
    h = 4e-6
    t0 = t_entry - 0.25 * h               # the entry between t0 and the midpoint
    # the state at t0: a short run first (the same integrator, its modes from the geometry)
    rk = Rk4Integrator(k, 0.0, y0, dt=h / 64)
    y = rk.advance(np.array([t0]))[0]
    ref_k = k.copy()

    def f(t, x):
        ref_k.set_modes_from_geometry(t)
        return np.asarray(ref_k.rhs(t, x))
    k1 = f(t0, y)
    k2 = f(t0 + h / 2, y + h / 2 * k1)
    k3 = f(t0 + h / 2, y + h / 2 * k2)
    k4 = f(t0 + h, y + h * k3)
    ref = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    # the stale-mode step (the midpoint with t0's modes) differs by far more than rounding
    ref_k.set_modes_from_geometry(t0)
    s2 = np.asarray(ref_k.rhs(t0 + h / 2, y + h / 2 * k1))
    assert np.max(np.abs(s2 - k2)) > 1.0            # the ball's acceleration jumps
    one = Rk4Integrator(k, t0, y, dt=h).advance(np.array([t0 + h]))[0]
    scale = np.maximum(np.abs(ref), 1e-12)
    assert np.max(np.abs(one - ref) / scale) < 1e-9


# ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("width_mm", [0.3, 1.0])
def test_the_fine_grid_tail_holds_the_impact_peak(width_mm):
    """On the ball path the largest force builds after the strike and peaks after the ball has
    left the defect (65 us after the exit at 0.3 mm, 0.6 ms at 1 mm, 22 kg): the fine grid
    (every 2 us from each entry to TAIL after its exit) must hold the time of the peak, which
    a run whose every output is 2 us apart finds; and the tracked peak is that run's."""
    from solvers.impacts import fine_times
    # slip 0: the exits are the closed-form crossings (crossing_times) of the paper's angles
    s = Scenario(defects=(Defect("outer", width_mm * 1e-3),), options=Options(slip=0.0))
    kw = dict(duration=0.03, settle=0.02, progress=False)
    r = simulate(s, **kw)
    dense = simulate(s, output_rate=500e3, **kw)
    keep = dense.t > 0.02
    F = np.maximum(dense.f_in[keep].max(axis=1), dense.f_out[keep].max(axis=1))
    i = int(np.argmax(F))
    t_pk = float(dense.t[keep][i])
    assert r.impacts["peak_force_n"] == pytest.approx(F[i], rel=1e-3)
    # the peak lies after an exit, and the fine grid reaches it
    ct = crossing_times(s.defects, s.bearing, s.speed, s.omega_c, 0.0, 0.06, s.theta0,
                        profile="step")
    exits = ct["t"][ct["kind"] < 0]
    assert np.any((exits < t_pk) & (exits > t_pk - 1e-3))
    ft = fine_times(s, 0.02, 0.05)
    assert np.min(np.abs(ft - t_pk)) <= 2e-6 + 1e-12


def test_claim_4_is_judged_on_the_defect_share_not_the_total():
    """A ball-pass line that falls with the load under a defect share that rises: the total
    falls in every step, the share in none, and the verdict follows the share."""
    from studies.shah2019.claims import _bpfo_falls_with_load, _Grid
    loads = (12.0, 22.0, 32.0)

    def row(race, m, re, fs):
        return {"race": race, "load_kg": m, "lubricated": False, "width_mm": 0.3 if race != "none"
                else 0.0, "floor_mm_s": 1e-4, "fault_mm_s": re,
                "lines": {"1xBPFO": {"re": re, "im": 0.0, "mm_s": re, "present": True},
                          "1xfr": {"re": fs, "im": 0.0, "mm_s": fs, "present": True}}}
    healthy = [row("none", m, h, 1e-3 * (i + 1)) for i, (m, h) in enumerate(zip(loads, (0.05, 0.03, 0.01)))]
    outer = [row("outer", m, h + d, 1e-3 * (i + 1)) for i, (m, h, d) in
             enumerate(zip(loads, (0.05, 0.03, 0.01), (0.001, 0.002, 0.003)))]
    ph = {"loads": [], "psi_um": {}}
    out = _bpfo_falls_with_load({"physics": ph}, _Grid(ph=ph, healthy=healthy, outer=outer,
                                                       inner=[]))
    assert out["values"]["share_bpfo_total_falls"] == 1.0
    assert out["values"]["share_bpfo_falls"] == 0.0
    assert out["values"]["share_fs_rises"] == 1.0
    assert out["verdict"] == "disagrees"


def test_case_summary_complex_lines_are_the_spectrum_s_bins():
    """Each line's complex amplitude is the spectrum's bin nearest its frequency: its modulus
    is the amplitude spectrum there (a bin off would read the neighbour)."""
    from bearing_cy.signals.spectra import amplitude_spectrum
    from studies.shah2019.study import case_summary, line_frequencies, record
    r = simulate(Scenario(options=QS), duration=0.5, settle=0.1, progress=False)
    cs = case_summary(r, n=500)
    f, A = amplitude_spectrum(record(r, 1000.0, 500) * 1e3, 1000.0, window="hann")
    df = f[1] - f[0]
    for name, f0 in line_frequencies(r.scenario).items():
        ln = cs["lines"][name]
        k = int(round(f0 / df))
        assert abs(complex(ln["re"], ln["im"])) == pytest.approx(A[k], rel=1e-9, abs=1e-12)
        assert A[k] != pytest.approx(A[k + 1], rel=1e-3)
