"""Tests of the CVODE driver (solvers._cvode.CvodeIntegrator) on the paper's default case.

References that do not come from the driver itself:
- defect crossing times from the closed-form ball kinematics (theta_i = 2 pi i / nb + omega_c t +
  theta0; an outer defect at angle a with half-angle h is entered when the wrapped angle
  theta_i - a passes -h and left when it passes +h);
- SciPy's Radau integrator run piecewise between those exact crossing times, with the modes set
  from the geometry on each piece (no root finding, no restarts);
- the physics of a crossing (an outer defect leaves the inner contact untouched, entering it
  unloads the ball, leaving it loads the ball again);
- exact SUNDIALS return-flag values (CV_TOO_MUCH_WORK = -1, ...);
- for the arrowhead linear solver: numpy.linalg.solve, exact rational Gaussian elimination
  (fractions.Fraction) and SUNDIALS' own dense LU run as a shadow on every Newton system.
"""
from dataclasses import replace
import _thread
import doctest
import math
from fractions import Fraction
import threading
import time

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from bearing_cy._model import Kernel
from bearing_cy.defects import Defect
from bearing_cy.scenario import Options, Scenario
from bearing_cy.static import equilibrium

import solvers._cvode as cv
from solvers._cvode import CvodeIntegrator
from solvers.options import default_atol

CV_TOO_MUCH_WORK = -1
SUNLS_LUFACT_FAIL = 808          # positive: CVODE treats it as recoverable (smaller step)
RHS_FAILURES = {-8: "CV_RHSFUNC_FAIL", -9: "CV_FIRST_RHSFUNC_ERR",
                -10: "CV_REPTD_RHSFUNC_ERR", -11: "CV_UNREC_RHSFUNC_ERR"}
STAT_KEYS = ("steps", "rhs_evals", "jac_evals", "root_evals", "events", "err_test_fails",
             "newton_fails")
EVENT_KEYS = ("t", "ball", "defect", "race", "kind", "f_in_before", "f_in_after",
              "f_out_before", "f_out_after")


@pytest.fixture(scope="module")
def case():
    # the paper's rectangle: entries and exits only (the ball path's centre events and its
    # film element are checked in section 8)
    # the paper's kinematics (slip 0): exact_crossings is their closed form
    sc = Scenario(options=Options(defect_profile="step", slip=0.0))
    k = sc.kernel()
    return sc, k, equilibrium(sc)


def exact_crossings(spec, t0, t1):
    """(t, ball, defect, kind) of every outer-defect crossing in (t0, t1], from kinematics."""
    nb = spec.nb
    wc = spec.omega_c
    th0 = spec.theta0
    assert wc > 0
    rows = []
    for k, d in enumerate(spec.defects):
        assert d.race == "outer"          # a fixed defect: the formula below
        a, h = d.angle, d.half_angle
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
    ref = exact_crossings(k.spec, 0.0, 0.2)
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


def _piecewise_radau(k, y0, t_out, cross, T, rtol, atol):
    """The independent reference: SciPy Radau from 0 to T, restarted at each exact crossing
    time, the modes (and sides) set from the geometry on each piece; the states at t_out."""
    kk = k.copy()
    edges = [0.0] + list(cross) + [T]
    ys = np.array(y0, dtype=float)
    Yr = np.full((len(t_out), k.n), np.nan)
    for lo, hi in zip(edges[:-1], edges[1:]):
        kk.set_modes_from_geometry(0.5 * (lo + hi))
        sel = (t_out > lo) & (t_out <= hi)
        t_eval = np.append(t_out[sel], hi) if not (sel.any() and t_out[sel][-1] == hi) \
            else t_out[sel]
        sol = solve_ivp(lambda t, y: kk.rhs(t, y), (lo, hi), ys, method="Radau",
                        jac=lambda t, y: kk.jac(t, y), rtol=rtol, atol=atol, t_eval=t_eval)
        assert sol.success
        Yr[sel] = sol.y[:, : sel.sum()].T
        ys = sol.y[:, -1]
    return Yr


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
    cross = [r[0] for r in exact_crossings(k.spec, 0.0, T)]
    assert len(cross) == 3
    Yr = _piecewise_radau(k, y0, t_out, cross, T, rtol=1e-8, atol=1e-12)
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
    ("linear_solver", "lu", ValueError), ("linear_solver", None, ValueError),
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
    p = replace(sc.kernel_params(), Mb=0.0)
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
    t_entry = [r[0] for r in exact_crossings(k.spec, 0.0, 0.02) if r[3] == 1][0]
    # rtol 1e-6: over a thousand steps before the entry (the default 1e-4 takes ~990)
    integ = CvodeIntegrator(k, 0.0, y0, rtol=1e-6)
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
# (7) the arrowhead linear solver (linear_solver="arrowhead", the default)

ARROW_CASES = {
    "dry": dict(),
    # slip 0 here: the x-block bound below measures the dense LU's own loss of digits on the
    # run's worst-conditioned matrix, which depends on the trajectory (0.30 on the default
    # slip's run, < 0.1 on this one); the arrowhead's accuracy is held by the exact test above
    "lubricated": dict(lubricated=True, options=Options(slip=0.0)),
    # slip 0: the grounded housing barely moves (v_h peak to peak 8e-7 m/s), and on the default
    # slip's run arrowhead and dense differ by 0.57 of it, within twice the dense solver's own
    # spread (the test's first bound) but not within its 0.1 x peak-to-peak
    "2 defects, grounded housing": dict(
        defects=(Defect("outer", 0.5e-3, angle=0.3), Defect("inner", 0.3e-3, angle=2.0)),
        options=Options(housing="grounded", slip=0.0)),
}


@pytest.fixture(scope="module", params=list(ARROW_CASES))
def arrow_case(request):
    sc = Scenario(**ARROW_CASES[request.param])
    return request.param, sc, sc.kernel(), equilibrium(sc)


def random_newton_matrix(rng, nb, g, dq=False):
    """[[I, -g I], [-g Kx, I - g Kv]] with random arrowhead Kx, Kv (dq: A12 = -g diag(1 + eps))."""
    m = 2 + nb

    def arrow():
        K = np.zeros((m, m))
        K[:2, :] = rng.normal(size=(2, m))
        K[:, :2] = rng.normal(size=(m, 2))
        K[np.arange(2, m), np.arange(2, m)] = rng.normal(size=nb) - 3.0
        return K

    d = -g * (1.0 + (rng.uniform(-1e-8, 1e-8, m) if dq else np.zeros(m)))
    return np.block([[np.eye(m), np.diag(d)], [-g * arrow(), np.eye(m) - g * arrow()]])


def exact_solve(M, r):
    """M z = r in exact rational arithmetic (Gaussian elimination on Fractions), rounded."""
    n = len(r)
    A = [[Fraction(float(M[i, j])) for j in range(n)] + [Fraction(float(r[i]))] for i in range(n)]
    for c in range(n):
        p = next(i for i in range(c, n) if A[i][c] != 0)
        A[c], A[p] = A[p], A[c]
        pc = A[c]
        for i in range(c + 1, n):
            if A[i][c]:
                f = A[i][c] / pc[c]
                row = A[i]
                for j in range(c, n + 1):
                    if pc[j]:
                        row[j] -= f * pc[j]
    z = [Fraction(0)] * n
    for i in range(n - 1, -1, -1):
        z[i] = (A[i][n] - sum(A[i][j] * z[j] for j in range(i + 1, n) if A[i][j])) / A[i][i]
    return np.array([float(v) for v in z])


def block_errors(z, ref, nb=None):
    """max |z - ref| / max |ref| over the position, the velocity and (with film states, nb
    given) the film block."""
    m = len(ref) // 2 if nb is None else 2 + nb
    blocks = (slice(0, m), slice(m, 2 * m)) + ((slice(2 * m, None),) if len(ref) > 2 * m else ())
    return tuple(np.max(np.abs(z[b] - ref[b])) / np.max(np.abs(ref[b])) for b in blocks)


@pytest.mark.parametrize("nb", [1, 2, 8, 64])
@pytest.mark.parametrize("dq", [False, True])
def test_arrowhead_solve_matches_numpy_on_random_matrices(nb, dq):
    rng = np.random.default_rng(nb + 100 * dq)
    for g in (1e-6, 1e-3, 0.1, 0.7):
        M = random_newton_matrix(rng, nb, g, dq)
        r = rng.normal(size=M.shape[0])
        fs, fv, z, st = cv._arrowhead_solve(M, r)
        assert (fs, fv) == (0, 0)
        assert st["bad_setups"] == 0 and st["setups"] == st["solves"] == 1
        ref = np.linalg.solve(M, r)
        assert np.max(np.abs(z - ref)) <= 1e-12 * np.max(np.abs(ref))
        assert np.max(np.abs(M @ z - r)) <= 1e-12 * (np.abs(M) @ np.abs(z) + np.abs(r)).max()


def random_film_newton_matrix(rng, nb, g):
    """random_newton_matrix with 2 nb film states: film k of ball i couples to X_s, X_h, q_i
    (its row) and to the shaft, housing and ball-i acceleration rows (its column)."""
    m = 2 + nb
    M0 = random_newton_matrix(rng, nb, g)
    n = 2 * m + 2 * nb
    M = np.zeros((n, n))
    M[:2 * m, :2 * m] = M0
    for k in range(2 * nb):
        i, zk = k % nb, 2 * m + k
        M[zk, [0, 1, 2 + i]] = -g * rng.normal(size=3) * 1e3
        M[[m, m + 1, m + 2 + i], zk] = -g * rng.normal(size=3) * 1e-3
        M[zk, zk] = 1.0 + g * rng.uniform(1e3, 1e6)
    return M


@pytest.mark.parametrize("nb", [1, 2, 8])
def test_arrowhead_solve_with_film_states_matches_numpy(nb):
    rng = np.random.default_rng(nb + 7)
    for g in (1e-6, 1e-3, 0.1):
        M = random_film_newton_matrix(rng, nb, g)
        r = rng.normal(size=M.shape[0])
        fs, fv, z, st = cv._arrowhead_solve(M, r, nb=nb)
        assert (fs, fv) == (0, 0) and st["bad_setups"] == 0
        ref = np.linalg.solve(M, r)
        assert np.max(np.abs(z - ref)) <= 1e-11 * np.max(np.abs(ref))
    # an entry outside the pattern: ball 0's inner film coupled to ball 1's position
    O = M.copy()
    O[2 * (2 + nb), 3] = 1e-3
    if nb > 1:
        assert cv._arrowhead_solve(O, r, nb=nb)[3]["bad_setups"] == 1
    # a zero film pivot
    Z = M.copy()
    Z[2 * (2 + nb), 2 * (2 + nb)] = 0.0
    assert cv._arrowhead_solve(Z, r, nb=nb)[0] == SUNLS_LUFACT_FAIL
    with pytest.raises(ValueError, match="nb = "):
        cv._arrowhead_solve(M, r, nb=2 * nb + 5)


def test_arrowhead_solve_is_exact_on_model_newton_matrices(arrow_case):
    """I - gamma J from the kernel's Jacobian along a trajectory, with right-hand sides scaled
    like CVODE's (position residuals far below the velocity ones): the arrowhead solution is
    exact to 1e-12 in each block against rational arithmetic, for every gamma CVODE uses."""
    name, sc, k, y0 = arrow_case
    n, m = k.n, 2 + k.nb
    integ = CvodeIntegrator(k, 0.0, y0, rtol=1e-6, atol=1e-9)
    t_out = np.linspace(2e-3, 0.02, 4)
    Y = integ.advance(t_out)
    assert integ.status == 0
    rng = np.random.default_rng(7)
    worst = 0.0
    for t, y in zip(t_out, Y):
        J = k.jac(t, y)
        for g in (1e-10, 1e-7, 1e-5, 1e-3):
            M = np.eye(n) - g * J
            for scale_x in (1e-16, 1e-9):
                r = rng.normal(size=n) * np.r_[np.full(m, scale_x), np.full(m, 1e-6),
                                               np.full(n - 2 * m, 1e-3)]
                fs, fv, z, st = cv._arrowhead_solve(M, r, nb=k.nb)
                assert (fs, fv) == (0, 0) and st["bad_setups"] == 0
                worst = max(worst, *block_errors(z, exact_solve(M, r), k.nb))
    assert worst < 1e-12, (name, worst)


def test_arrowhead_flags_zero_pivots_and_off_pattern_entries():
    rng = np.random.default_rng(3)
    nb = 4
    m, n = 2 + nb, 2 * (2 + nb)
    r = rng.normal(size=n)
    M = random_newton_matrix(rng, nb, 0.1)
    # a zero ball pivot: B(2, 2) = A22(2, 2) - A21(2, 2) d_2 = 0
    Z = M.copy()
    Z[m + 2, m + 2] = Z[m + 2, 2] * Z[2, m + 2]
    fs, fv, z, st = cv._arrowhead_solve(Z, r)
    assert fs == SUNLS_LUFACT_FAIL and z is None and st["solves"] == 0
    # a singular 2x2 Schur complement (the balls decoupled, the shaft/housing corner singular)
    S = M.copy()
    S[m:, :] = 0.0
    S[m:, m:] = np.eye(m)
    S[m, m] = S[m, m + 1] = S[m + 1, m] = S[m + 1, m + 1] = 1.0
    assert cv._arrowhead_solve(S, r)[0] == SUNLS_LUFACT_FAIL
    # a NaN pivot
    N = M.copy()
    N[m + 3, m + 3] = np.nan
    assert cv._arrowhead_solve(N, r)[0] == SUNLS_LUFACT_FAIL
    # the debug check sees an entry outside the pattern (ball 0 coupled to ball 1)
    O = M.copy()
    O[m + 2, 3] = 2.5e-3
    fs, fv, z, st = cv._arrowhead_solve(O, r)
    assert (fs, fv) == (0, 0) and st["bad_setups"] == 1 and st["max_off_pattern"] == 2.5e-3
    assert cv._arrowhead_solve(O, r, check=False)[3]["bad_setups"] == 0
    with pytest.raises(ValueError, match="n x n"):
        cv._arrowhead_solve(np.eye(5), np.ones(5))


@pytest.mark.parametrize("jacobian", ["analytic", "dq"])
def test_arrowhead_in_cvode_every_newton_system_matches_dense_lu(arrow_case, jacobian):
    """Inside real runs: every matrix CVODE forms has the arrowhead pattern exactly (also with
    difference quotients), and every Newton solve agrees with SUNDIALS' dense LU run as a
    shadow on the same matrix and right-hand side. The velocity block agrees to 1e-10; in the
    position block the corrections are tiny differences (r1 - d b) where the dense LU itself is
    up to ~1e-5 off (the exact-arithmetic test above holds the arrowhead one to 1e-12)."""
    name, sc, k, y0 = arrow_case
    integ = CvodeIntegrator(k, 0.0, y0, rtol=1e-6, atol=1e-9, jacobian=jacobian)
    assert integ.linear_solver == "arrowhead"
    integ._linsol_debug(check=True, shadow=True)
    integ.advance(np.linspace(1e-4, 0.02, 200))
    assert integ.status == 0
    st = integ._linsol_debug()
    assert st["setups"] > 100 and st["solves"] > st["setups"]
    assert st["setups"] == integ.stats()["lin_setups"]
    assert st["bad_setups"] == 0 and st["max_off_pattern"] == 0.0
    assert st["shadow_disagree"] == 0 and st["shadow_solves"] == st["solves"]
    if sc.film_element:
        # with the film states A's condition number reaches 1e16-1e17 and the dense LU loses
        # digits (measured against rational arithmetic: 1e-11 in x, 5e-14 in v on one matrix;
        # the arrowhead 1e-16), so the two agree only as far as the dense LU is right: its
        # error in the states' own scales (the default atol, D) is bounded by eps cond(A D),
        # A = I - gamma J at the equilibrium over the step sizes CVODE takes here
        J = np.asarray(k.jac(0.0, y0))
        J = J.reshape(k.n, k.n, order="F") if J.ndim == 1 else J
        D = np.diag(default_atol(k.nb, k.nz))
        kappa = max(np.linalg.cond((np.eye(k.n) - g * J) @ D) for g in (1e-7, 1e-6, 1e-5, 1e-4))
        bound = 10 * np.finfo(float).eps * kappa
        assert st["shadow_rel_diff_v"] < bound and st["shadow_rel_diff_z"] < bound
        assert st["shadow_rel_diff_x"] < 0.1
    else:
        assert st["shadow_rel_diff_v"] < 1e-10
        assert st["shadow_rel_diff_x"] < 1e-3
    assert integ._linsol_debug(shadow=False)["shadow_solves"] == st["shadow_solves"]


def test_arrowhead_trajectory_matches_dense(arrow_case):
    """0.05 s from the static equilibrium: the same events to 1e-12 s, and housing velocities as
    close as the dense solver is to itself. A pointwise 1e-6-of-peak-to-peak match is not a
    property of CVODE on this model: its step selection turns rounding-level differences into
    1e-3..5e-2 of peak-to-peak within 0.05 s (dense against dense with y0 moved by one ulp), so
    the bound is twice the largest such self-spread (measured ratio 0.6-0.9)."""
    name, sc, k, y0 = arrow_case
    nb = k.nb
    vh = 3 + nb
    t_out = np.linspace(1e-4, 0.05, 500)

    def run(linear_solver, y=y0):
        integ = CvodeIntegrator(k, 0.0, y, rtol=1e-6, atol=1e-9, linear_solver=linear_solver)
        Y = integ.advance(t_out)
        assert integ.status == 0, integ.message
        return Y, integ.events, integ.stats()

    Yd, ed, sd = run("dense")
    Ya, ea, sa = run("arrowhead")
    assert len(ed["t"]) == len(ea["t"]) > 0
    np.testing.assert_allclose(ea["t"], ed["t"], rtol=0, atol=1e-12)
    for key in ("ball", "defect", "race", "kind"):
        np.testing.assert_array_equal(ea[key], ed[key])
    assert abs(sa["steps"] - sd["steps"]) < 0.1 * sd["steps"]
    ptp = np.ptp(Yd[:, vh])
    diff = np.max(np.abs(Ya[:, vh] - Yd[:, vh]))
    spread = 0.0
    y1 = y0.copy()
    for _ in range(3):
        y1[0] = np.nextafter(y1[0], np.inf)
        spread = max(spread, np.max(np.abs(run("dense", y1)[0][:, vh] - Yd[:, vh])))
    assert diff <= 2.0 * spread, (name, diff / ptp, spread / ptp)
    assert diff < 0.1 * ptp


def test_linear_solver_option(case):
    sc, k, y0 = case
    integ = CvodeIntegrator(k, 0.0, y0)
    assert integ.linear_solver == "arrowhead" and "linear_solver='arrowhead'" in repr(integ)
    assert integ._linsol_debug()["setups"] == 0
    dense = CvodeIntegrator(k, 0.0, y0, linear_solver="dense")
    assert dense.linear_solver == "dense" and dense._linsol_debug() is None
    for it in (integ, dense):
        assert it.advance([1e-4]).shape == (1, k.n) and it.status == 0
    integ._linsol_debug(check=True, shadow=True)
    integ._free()                                 # the shadow is freed with the solver
    integ._free()
    assert integ._linsol_debug() is None
    integ.__init__(k, 0.0, y0, linear_solver="dense")
    assert integ.linear_solver == "dense" and integ.advance([1e-4]).shape == (1, k.n)
    # choices are case-insensitive, as in the other backends
    assert CvodeIntegrator(k, 0.0, y0, linear_solver="Dense").linear_solver == "dense"
    with pytest.raises(ValueError, match="linear_solver"):
        CvodeIntegrator(k, 0.0, y0, linear_solver="lu")


# ----------------------------------------------------------------------------------------------
# Ctrl-C

def test_keyboard_interrupt_is_prompt_and_leaves_a_usable_state(case, sigint_raises):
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


# ----------------------------------------------------------------------------------------------
# (8) the ball path (centre events) and the film element (2 nb more states)

PATH_CASES = {
    "path dry": dict(),
    "path lubricated": dict(lubricated=True),
    "path lubricated inner": dict(lubricated=True, defects=(Defect("inner", 1.0e-3, angle=0.3),)),
}


@pytest.mark.parametrize("name", list(PATH_CASES))
def test_path_events_entry_centre_exit_exact(name):
    from bearing_cy.kinematics import crossings
    sc = Scenario(**PATH_CASES[name])
    k = sc.kernel()
    integ = CvodeIntegrator(k, 0.0, equilibrium(sc), rtol=1e-6, atol=1e-9)
    integ.advance(np.linspace(1e-3, 0.05, 50))
    assert integ.status == 0, integ.message
    ev = integ.events
    ref = crossings(sc, 0.0, 0.05)
    assert len(ev["t"]) == len(ref["t"]) and set(ref["kind"]) == {-1, 0, 1}
    assert np.max(np.abs(ev["t"] - ref["t"])) < 1e-9
    np.testing.assert_array_equal(ev["kind"], ref["kind"])
    np.testing.assert_array_equal(ev["ball"], ref["ball"])
    # the path is continuous at entry and exit: no force jumps there
    edge = ev["kind"] != 0
    for a, b in (("f_in_before", "f_in_after"), ("f_out_before", "f_out_after")):
        np.testing.assert_allclose(ev[b][edge], ev[a][edge], rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("name", list(PATH_CASES))
def test_path_and_film_trajectory_matches_piecewise_radau(name):
    """SciPy Radau between the exact entry, centre and exit times (modes and sides from the
    geometry on each piece), on the whole state, film forces included."""
    from bearing_cy.kinematics import crossings
    sc = Scenario(**PATH_CASES[name])
    k = sc.kernel()
    y0 = equilibrium(sc)
    T = 0.0135                        # exit, entry, strike, exit (the inner case: more)
    t_out = np.linspace(T / 60, T, 60)
    integ = CvodeIntegrator(k, 0.0, y0, rtol=1e-9, atol=1e-13)
    Y = integ.advance(t_out)
    assert integ.status == 0
    cross = list(crossings(sc, 0.0, T)["t"])
    assert len(cross) >= 4
    Yr = _piecewise_radau(k, y0, t_out, cross, T, rtol=1e-9, atol=1e-13)
    nb = k.nb
    m = 2 * (2 + nb)
    # the film forces on the scale of the load the bearing carries (its static Q_max): the
    # contacts share that load through the rings, and both solvers control the error of the
    # coupled state, so a lightly loaded contact's force is as uncertain in newtons as a loaded
    # one's (its own ~0.4 N peak would make the bound one machine's rounding: 9.6e-5 N against
    # 6.6e-5 N on an AMD EPYC, issue 19)
    fi, fo = k.forces(0.0, y0)
    q_load = max(fi.max(), fo.max())
    for j in [0, 1, 2 + nb, 3 + nb] + list(range(m, k.n)):   # X_s, X_h, V_s, V_h, films
        scale = q_load if j >= m else np.max(np.abs(Yr[:, j]))
        assert np.max(np.abs(Y[:, j] - Yr[:, j])) < 1e-4 * scale, j
    if k.nz:
        # and each film's impulse over the run (the integral the spectra see), to 1e-5 of it
        # or of the bearing's load over the run
        for j in range(m, k.n):
            I, Ir = np.trapezoid(Y[:, j], t_out), np.trapezoid(Yr[:, j], t_out)
            assert abs(I - Ir) < 1e-5 * max(abs(Ir), q_load * T), j
