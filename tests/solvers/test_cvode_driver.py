"""Tests of the CVODE driver (solvers._cvode.CvodeIntegrator) on the paper's default case.

References that do not come from the driver itself:
- defect crossing times from the closed-form ball kinematics (theta_i = 2 pi i / nb + omega_c t +
  theta0; an outer defect at angle a with half-angle h is entered when the wrapped angle
  theta_i - a passes -h and left when it passes +h);
- SciPy's Radau integrator run piecewise between those exact crossing times, with the modes set
  from the geometry on each piece (no root finding, no restarts);
- the physics of a crossing (an outer defect leaves the inner contact untouched, entering it
  unloads the ball, leaving it loads the ball again);
- exact SUNDIALS return-flag values (CV_TOO_MUCH_WORK = -1, ...).
"""
import _thread
import doctest
import math
import threading
import time

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from bearing_cy._model import Kernel
from bearing_cy.scenario import Scenario
from bearing_cy.static import equilibrium

import solvers._cvode as cv
from solvers._cvode import CvodeIntegrator

CV_TOO_MUCH_WORK = -1
RHS_FAILURES = {-8: "CV_RHSFUNC_FAIL", -9: "CV_FIRST_RHSFUNC_ERR",
                -10: "CV_REPTD_RHSFUNC_ERR", -11: "CV_UNREC_RHSFUNC_ERR"}
STAT_KEYS = ("steps", "rhs_evals", "jac_evals", "root_evals", "events", "err_test_fails",
             "newton_fails")
EVENT_KEYS = ("t", "ball", "defect", "race", "kind", "f_in_before", "f_in_after",
              "f_out_before", "f_out_after")


@pytest.fixture(scope="module")
def case():
    sc = Scenario()
    k = sc.kernel()
    return sc, k, equilibrium(sc)


def exact_crossings(info, t0, t1):
    """(t, ball, defect, kind) of every outer-defect crossing in (t0, t1], from kinematics."""
    nb = info["nb"]
    wc = info["omega_c"]
    th0 = info.get("theta0", 0.0)
    assert wc > 0
    rows = []
    for k, d in enumerate(info["defects"]):
        assert d["race"] == "outer"          # a fixed defect: the formula below
        a, h = d["angle"], d["half_angle"]
        for i in range(nb):
            base = 2 * math.pi * i / nb + th0
            for kind, edge in ((+1, -h), (-1, +h)):
                # theta_i(t) - a = edge + 2 pi m
                m_lo = math.floor((wc * t0 + base - a - edge) / (2 * math.pi)) - 1
                m_hi = math.ceil((wc * t1 + base - a - edge) / (2 * math.pi)) + 1
                for m in range(m_lo, m_hi + 1):
                    t = (a + edge + 2 * math.pi * m - base) / wc
                    if t0 < t <= t1:
                        rows.append((t, i, k, kind))
    rows.sort()
    return rows


# ----------------------------------------------------------------------------------------------
# (1) events at the exact kinematic crossing times

@pytest.fixture(scope="module")
def run_0p2(case):
    sc, k, y0 = case
    modes_before = k.modes.copy()
    integ = CvodeIntegrator(k, 0.0, y0, rtol=1e-6, atol=1e-9)
    t_out = np.linspace(1e-3, 0.2, 200)
    Y = integ.advance(t_out)
    return integ, t_out, Y, modes_before


def test_event_times_match_kinematics(case, run_0p2):
    sc, k, y0 = case
    integ, t_out, Y, _ = run_0p2
    assert integ.status == 0 and integ.message == "CV_SUCCESS"
    assert Y.shape == (len(t_out), k.n)
    ref = exact_crossings(k.info, 0.0, 0.2)
    ev = integ.events
    assert set(ev) == set(EVENT_KEYS)
    assert len(ref) >= 20                          # ~2 revolutions of the cage, 8 balls
    assert len(ev["t"]) == len(ref)
    assert integ.stats()["events"] == len(ref)
    t_ref = np.array([r[0] for r in ref])
    assert np.max(np.abs(ev["t"] - t_ref)) < 1e-9
    np.testing.assert_array_equal(ev["ball"], [r[1] for r in ref])
    np.testing.assert_array_equal(ev["defect"], [r[2] for r in ref])
    np.testing.assert_array_equal(ev["kind"], [r[3] for r in ref])
    np.testing.assert_array_equal(ev["race"], np.ones(len(ref)))     # 1 = outer


def test_event_forces_physics(run_0p2):
    integ = run_0p2[0]
    ev = integ.events
    # an outer defect does not change the inner contact: same state, same inner force
    np.testing.assert_allclose(ev["f_in_after"], ev["f_in_before"], rtol=1e-12, atol=0)
    entry = ev["kind"] == 1
    exit_ = ev["kind"] == -1
    assert entry.any() and exit_.any()
    # the default defect is centred in the load zone: every crossing ball is loaded before;
    # entering the defect relieves it (psi > static deflection), leaving it loads it again
    assert np.all(ev["f_out_before"] > 10.0)
    assert np.all(ev["f_out_after"][entry] < ev["f_out_before"][entry])
    assert np.all(ev["f_out_after"][exit_] > ev["f_out_before"][exit_])


def test_kernel_of_caller_untouched(case, run_0p2):
    sc, k, _ = case
    integ, _, _, modes_before = run_0p2
    assert integ.stats()["events"] > 0
    np.testing.assert_array_equal(k.modes, modes_before)
    # the integrator's own modes follow the geometry at its current time
    ref = k.copy()
    ref.set_modes_from_geometry(integ.t)
    np.testing.assert_array_equal(integ.modes, ref.modes)


def test_events_are_copies(run_0p2):
    integ = run_0p2[0]
    ev = integ.events
    ev["t"][:] = -1.0
    assert np.all(integ.events["t"] > 0)


def test_trajectory_matches_piecewise_radau(case):
    """Independent reference: SciPy Radau between the exact crossing times (modes from the
    geometry on each piece), compared on shaft and housing positions and velocities."""
    sc, k, y0 = case
    nb = k.nb
    T = 0.0135                                    # three crossings: exit, entry, exit
    t_out = np.linspace(T / 100, T, 100)
    integ = CvodeIntegrator(k, 0.0, y0, rtol=1e-8, atol=1e-12)
    Y = integ.advance(t_out)
    assert integ.status == 0
    cross = [r[0] for r in exact_crossings(k.info, 0.0, T)]
    assert len(cross) == 3
    kk = k.copy()
    edges = [0.0] + cross + [T]
    ys = y0.copy()
    Yr = np.full_like(Y, np.nan)
    for lo, hi in zip(edges[:-1], edges[1:]):
        kk.set_modes_from_geometry(0.5 * (lo + hi))
        sel = (t_out > lo) & (t_out <= hi)
        t_eval = np.append(t_out[sel], hi) if not (sel.any() and t_out[sel][-1] == hi) \
            else t_out[sel]
        sol = solve_ivp(lambda t, y: kk.rhs(t, y), (lo, hi), ys, method="Radau",
                        jac=lambda t, y: kk.jac(t, y), rtol=1e-8, atol=1e-12, t_eval=t_eval)
        assert sol.success
        Yr[sel] = sol.y[:, : sel.sum()].T
        ys = sol.y[:, -1]
    for j in (0, 1, 2 + nb, 3 + nb):              # X_s, X_h, V_s, V_h
        scale = np.max(np.abs(Yr[:, j]))
        assert np.max(np.abs(Y[:, j] - Yr[:, j])) < 1e-4 * scale, j


# ----------------------------------------------------------------------------------------------
# (2) bad options raise before any C call, naming the option

@pytest.mark.parametrize("option, value, exc", [
    ("rtol", 0.0, ValueError), ("rtol", -1e-6, ValueError), ("rtol", 1.5, ValueError),
    ("rtol", float("nan"), ValueError), ("rtol", "1e-6", TypeError),
    ("atol", 0.0, ValueError), ("atol", -1.0, ValueError), ("atol", float("inf"), ValueError),
    ("atol", np.ones(3), ValueError), ("atol", "x", TypeError),
    ("method", "rk45", ValueError), ("method", None, ValueError),
    ("jacobian", "numeric", ValueError),
    ("max_step", -1.0, ValueError), ("max_step", float("nan"), ValueError),
    ("first_step", -1e-6, ValueError),
    ("max_num_steps", 0, ValueError), ("max_num_steps", 1.5, TypeError),
    ("max_num_steps", True, TypeError),
    ("max_order", 6, ValueError), ("max_order", -1, ValueError),
])
def test_bad_option_raises_naming_it(case, option, value, exc):
    sc, k, y0 = case
    with pytest.raises(exc, match=option):
        CvodeIntegrator(k, 0.0, y0, **{option: value})


def test_bad_atol_array_and_order_ranges(case):
    sc, k, y0 = case
    bad = np.full(k.n, 1e-9)
    bad[3] = 0.0
    with pytest.raises(ValueError, match="atol"):
        CvodeIntegrator(k, 0.0, y0, atol=bad)
    # per-state atol of the right length is accepted; Adams allows orders up to 12
    integ = CvodeIntegrator(k, 0.0, y0, atol=np.full(k.n, 1e-9), method="adams", max_order=12)
    integ.advance([1e-5])
    assert integ.status == 0
    with pytest.raises(ValueError, match="max_order"):
        CvodeIntegrator(k, 0.0, y0, method="adams", max_order=13)


def test_bad_state_and_time(case):
    sc, k, y0 = case
    with pytest.raises(ValueError, match="y0"):
        CvodeIntegrator(k, 0.0, y0[:-1])
    with pytest.raises(ValueError, match="y0"):
        CvodeIntegrator(k, 0.0, np.vstack([y0, y0]))
    with pytest.raises(ValueError, match="t0"):
        CvodeIntegrator(k, float("inf"), y0)
    with pytest.raises(TypeError):
        CvodeIntegrator(None, 0.0, y0)


def test_bad_t_out(case):
    sc, k, y0 = case
    integ = CvodeIntegrator(k, 0.0, y0)
    with pytest.raises(ValueError, match="t_out"):
        integ.advance([2e-4, 1e-4])               # decreasing
    with pytest.raises(ValueError, match="t_out"):
        integ.advance([1e-4, 1e-4])               # not strictly increasing
    with pytest.raises(ValueError, match="t_out"):
        integ.advance([0.0, 1e-4])                # not after the current time
    with pytest.raises(ValueError, match="t_out"):
        integ.advance([1e-4, float("nan")])
    with pytest.raises(ValueError, match="t_out"):
        integ.advance(np.ones((2, 2)))
    assert integ.stats()["steps"] == 0            # nothing ran
    assert integ.advance([]).shape == (0, k.n)
    Y = integ.advance([1e-5, 2e-5])
    assert Y.shape == (2, k.n) and integ.t == 2e-5
    with pytest.raises(ValueError, match="t_out"):
        integ.advance([1.5e-5])                   # behind the current time now


# ----------------------------------------------------------------------------------------------
# (3) integration failures are reported, not raised

def test_too_much_work_reports_and_keeps_rows(case):
    sc, k, y0 = case
    integ = CvodeIntegrator(k, 0.0, y0, max_num_steps=10)
    dense = np.linspace(1e-9, 1e-8, 10)           # reachable within 10 steps each
    t_out = np.concatenate([dense, [1e-3, 2e-3]])  # 1e-3 is not
    Y = integ.advance(t_out)
    assert integ.status == CV_TOO_MUCH_WORK == -1
    assert "CV_TOO_MUCH_WORK" in integ.message
    assert "max_num_steps" in integ.message
    assert "\n" not in integ.message
    assert 1 <= Y.shape[0] < len(t_out) and Y.shape[1] == k.n
    assert Y.shape[0] == len(dense)
    assert np.all(np.isfinite(Y))
    assert dense[-1] <= integ.t < 1e-3            # where CVODE stopped
    # still usable: a reachable output succeeds and resets the status
    Y2 = integ.advance([integ.t + 1e-9])
    assert Y2.shape == (1, k.n) and integ.status == 0 and integ.message == "CV_SUCCESS"
    integ._free()


def test_non_finite_derivative_reports_rhs_failure(case):
    """A kernel whose right-hand side is not finite (ball mass 0): the trampoline refuses it,
    CVODE stops with an RHS failure flag instead of integrating NaN."""
    sc, _, y0 = case
    p = sc.kernel_params()
    p["Mb"] = 0.0
    integ = CvodeIntegrator(Kernel(p), 0.0, y0)
    Y = integ.advance([1e-4, 2e-4])
    assert integ.status in RHS_FAILURES
    assert RHS_FAILURES[integ.status] in integ.message
    assert Y.shape == (0, y0.shape[0])


# ----------------------------------------------------------------------------------------------
# (4) a NaN in y0 raises before C runs

@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_non_finite_y0_raises(case, bad):
    sc, k, y0 = case
    y = y0.copy()
    y[5] = bad
    with pytest.raises(ValueError, match=r"y0.*finite.*\[5\]"):
        CvodeIntegrator(k, 0.0, y)


# ----------------------------------------------------------------------------------------------
# (5) analytic and difference-quotient Jacobians agree; counters accumulate over restarts

def test_analytic_and_dq_jacobian_agree(case):
    sc, k, y0 = case
    nb, n = k.nb, k.n
    t_out = np.linspace(5e-5, 0.03, 600)
    res = {}
    for jac in ("analytic", "dq"):
        integ = CvodeIntegrator(k, 0.0, y0, rtol=1e-7, atol=1e-11, jacobian=jac)
        res[jac] = (integ.advance(t_out), integ.stats())
        assert integ.status == 0
    (Ya, sa), (Yd, sd) = res["analytic"], res["dq"]
    vh = 3 + nb
    assert np.max(np.abs(Ya[:, vh] - Yd[:, vh])) < 1e-3 * np.max(np.abs(Ya[:, vh]))
    assert sa["events"] == sd["events"] == 5
    assert sa["jac_evals"] > 0 and sd["jac_evals"] > 0
    # the dq Jacobian costs n right-hand sides per evaluation, and rhs_evals counts them
    assert sd["rhs_evals"] >= sd["newton_iters"] + n * sd["jac_evals"]
    assert sa["rhs_evals"] < sa["newton_iters"] + n * sa["jac_evals"]


def test_counters_accumulate_across_restarts_and_chunks(case):
    sc, k, y0 = case
    t_out = np.linspace(1e-4, 0.03, 300)
    one = CvodeIntegrator(k, 0.0, y0)
    Y1 = one.advance(t_out)
    s1 = one.stats()
    assert s1["events"] == 5 and s1["reinits"] == 5
    chunked = CvodeIntegrator(k, 0.0, y0)
    parts, last = [], None
    for chunk in np.array_split(t_out, 7):
        parts.append(chunked.advance(chunk))
        s = chunked.stats()
        assert set(STAT_KEYS) <= set(s)
        if last is not None:
            for key in STAT_KEYS:
                assert s[key] >= last[key], key
            assert s["steps"] > last["steps"]
        last = s
    # same CVode calls in the same order: identical states and identical totals
    np.testing.assert_array_equal(np.vstack(parts), Y1)
    assert last == s1
    assert s1["root_evals"] >= s1["steps"] >= s1["events"]


def test_steps_survive_a_restart(case):
    """Right before and right after a crossing: CVodeReInit zeroes SUNDIALS' counters, the
    driver's totals must not drop (the post-crossing piece is ~1e-5 s, a few dozen steps)."""
    sc, k, y0 = case
    t_entry = [r[0] for r in exact_crossings(k.info, 0.0, 0.02) if r[3] == 1][0]
    integ = CvodeIntegrator(k, 0.0, y0)
    integ.advance([t_entry - 1e-4])
    before = integ.stats()
    integ.advance([t_entry + 1e-5])
    after = integ.stats()
    assert after["events"] == before["events"] + 1
    assert after["steps"] > before["steps"] > 1000
    assert after["rhs_evals"] > before["rhs_evals"]
    assert after["root_evals"] > before["root_evals"]
    assert after["jac_evals"] >= before["jac_evals"]


# ----------------------------------------------------------------------------------------------
# (6) memory ownership

def test_free_twice_is_safe(case):
    sc, k, y0 = case
    integ = CvodeIntegrator(k, 0.0, y0)
    integ.advance(np.linspace(1e-4, 2e-4, 3))
    st = integ.stats()
    ev = integ.events
    integ._free()
    integ._free()
    assert integ.stats() == st                    # totals survive
    for key in EVENT_KEYS:
        np.testing.assert_array_equal(integ.events[key], ev[key])
    with pytest.raises(RuntimeError, match="freed"):
        integ.advance([1.0])
    integ._free()
    del integ                                     # __dealloc__ after _free: no double free


def test_free_right_after_construction_and_reinit(case):
    sc, k, y0 = case
    integ = CvodeIntegrator(k, 0.0, y0)
    integ._free()
    integ._free()
    integ.__init__(k, 0.0, y0)                    # a second __init__ owns fresh memory
    assert integ.advance([1e-5]).shape == (1, k.n)


# ----------------------------------------------------------------------------------------------
# Ctrl-C

def test_keyboard_interrupt_is_prompt_and_leaves_a_usable_state(case):
    sc, k, y0 = case
    integ = CvodeIntegrator(k, 0.0, y0)
    t_out = np.linspace(1e-5, 5.0, 500_000)     # ~20 s of wall time if not interrupted
    free_error = []

    def free_while_running():
        # runs while advance() integrates without the GIL: must refuse, not free the memory
        try:
            integ._free()
        except RuntimeError as exc:
            free_error.append(str(exc))

    freer = threading.Timer(0.1, free_while_running)
    timer = threading.Timer(0.2, _thread.interrupt_main)
    w = time.perf_counter()
    freer.start()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            integ.advance(t_out)
    finally:
        freer.cancel()
        timer.cancel()
        freer.join()
        timer.join()
    elapsed = time.perf_counter() - w
    assert elapsed < 1.5
    assert len(free_error) == 1 and "advance" in free_error[0]
    assert integ.partial is not None              # raised from inside advance, rows kept
    t_done, Y_done = integ.partial
    assert 0 < len(t_done) < len(t_out) and Y_done.shape == (len(t_done), k.n)
    assert integ.t >= t_done[-1]
    Y = integ.advance(integ.t + np.array([1e-4, 2e-4]))
    assert Y.shape == (2, k.n) and integ.status == 0 and integ.partial is None


# ----------------------------------------------------------------------------------------------
# docstrings

def test_docstring_examples_run():
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    n_examples = 0
    for obj in (CvodeIntegrator, cv.flag_message):
        for test in finder.find(obj, name=obj.__name__, globs={"np": np}):
            n_examples += len(test.examples)
            runner.run(test)
    assert n_examples >= 4
    assert runner.failures == 0
