"""Slip (MODEL.md D13): seeded smooth ball angles, exact events on them, the jitter they give,
and both solvers integrating the same theta_i(t)."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.optimize import brentq

from bearing_cy.defects import Defect
from bearing_cy.kinematics import (CAGE_SHARE, MEAN_SHARE, POCKET_CLEARANCE, Kinematics,
                                   crossings)
from bearing_cy.scenario import Options, Scenario
from solvers import simulate
from solvers.impacts import strike_jitter

S0 = Scenario(options=Options(slip=0.0))


def test_slip_zero_is_the_papers_kinematics_exactly():
    # the kernel's angles are theta0 + omega_c t + 2 pi i / N_b to the last bit
    t = np.linspace(0.0, 2.0, 101)
    for sc in (S0, S0.with_(theta0=0.4)):
        th, w = sc.kernel().ball_angles(t)
        nb = sc.bearing.n_balls
        np.testing.assert_array_equal(
            th, (sc.theta0 + sc.omega_c * t)[:, None] + 2 * np.pi * np.arange(nb) / nb)
        np.testing.assert_array_equal(w, sc.omega_c)
        assert sc.frequencies() == sc.bearing.frequencies(sc.speed)


def test_slip_zero_trajectory_equals_the_general_path_with_no_wander():
    # the slip branch of the kernel with every wander amplitude 0 and s = 0 integrates the same
    # trajectory, sample for sample (it evaluates the same numbers), and the same events
    from bearing_cy._model import Kernel
    from bearing_cy.static import equilibrium
    from solvers._cvode import CvodeIntegrator
    from dataclasses import replace
    from bearing_cy.kernel_spec import SlipSpec
    p = S0.kernel_params()
    nb = p.nb
    q = replace(p, slip=SlipSpec(on=True, omega=p.omega_c, cage=[[0.0] * 2] * 3,
                                 pocket_w=[50.0, 70.0, 90.0], pocket_A=[0.0] * (3 * nb),
                                 pocket_B=[0.0] * (3 * nb)))
    t = np.linspace(1e-4, 0.03, 300)
    out = []
    for params in (p, q):
        k = Kernel(params)
        y0 = equilibrium(S0, 0.0, k)
        integ = CvodeIntegrator(k, 0.0, y0)
        out.append((integ.advance(t), integ.events["t"]))
    np.testing.assert_array_equal(out[0][0], out[1][0])
    np.testing.assert_array_equal(out[0][1], out[1][1])
    assert len(out[0][1]) > 5


def test_kernel_and_numpy_angles_agree():
    # the nogil kernel and bearing_cy.kinematics evaluate the same sums
    t = np.linspace(0.0, 3.0, 301)
    for seed in (0, 7):
        sc = Scenario(options=Options(slip=0.02, seed=seed))
        th, w = sc.kernel().ball_angles(t)
        kin = sc.kinematics()
        np.testing.assert_allclose(th, kin.ball_angles(t), rtol=0, atol=1e-12)
        np.testing.assert_allclose(w, kin.ball_rates(t), rtol=0, atol=1e-10)
        # the rates are the angles' derivatives (central differences, O(h^2))
        h = 1e-5
        fd = (kin.ball_angles(t + h) - kin.ball_angles(t - h)) / (2 * h)
        np.testing.assert_allclose(w, fd, rtol=0, atol=1e-6)


def test_slip_statistics_follow_their_definition():
    sc = Scenario(options=Options(slip=0.01))
    kin = sc.kinematics()
    b = sc.bearing
    s = 0.01
    T = 400.0
    t = np.linspace(0.0, T, 400001)
    # the cage's mean speed is omega_c (1 - 0.3 s): the wander is bounded, so over T the mean
    # speed is within 2 sum |A| / T of it
    assert MEAN_SHARE == 0.3
    A = kin.cage[0]
    th_c = kin.cage_angle(t)
    mean = (th_c[-1] - th_c[0]) / T
    assert abs(mean - sc.omega_c * (1 - 0.3 * s)) <= 2 * np.sum(np.abs(A)) / T
    # the cage speed's rms fluctuation is CAGE_SHARE s of its mean speed
    wc = np.gradient(th_c, t)
    eps = np.std(wc) / np.mean(wc)
    assert eps == pytest.approx(CAGE_SHARE * s, rel=0.03)
    # each pocket wander stays inside the pocket's half-play seen from the pitch circle
    phi = kin.pocket_angle(t)
    bound = 0.5 * POCKET_CLEARANCE * b.d / (0.5 * b.D)
    assert np.max(np.abs(phi)) <= bound
    assert np.max(np.abs(phi)) > 0.5 * bound        # and uses it
    # the pockets' rms is the budget's: sqrt(2) sigma / (2 pi / N_b) = s sqrt(1 - share^2)
    sigma = s * math.sqrt(1 - CAGE_SHARE ** 2) * (2 * math.pi / b.n_balls) / math.sqrt(2)
    np.testing.assert_allclose(np.std(phi, axis=0), sigma, rtol=0.05)
    # the balls' phases are independent draws: over the pairs their correlation averages out
    # (a sum of 3 sinusoids per ball can still correlate one pair strongly)
    C = np.corrcoef(phi.T)
    assert abs(np.mean(C[np.triu_indices(b.n_balls, 1)])) < 0.1
    # the spacing between successive balls passing a fixed point (an outer-race defect at 0)
    # jitters by s: brentq on theta_i(t) = 2 pi m, independent of the event machinery
    crossings_ = []
    for i in range(b.n_balls):
        th = kin.ball_angles(t[t < 60.0])[:, i]
        for m in range(int(math.ceil(th[0] / (2 * math.pi))), int(th[-1] // (2 * math.pi)) + 1):
            j = np.searchsorted(th, 2 * math.pi * m)
            if 0 < j < len(th):
                crossings_.append(brentq(lambda x: kin.ball_angles(np.array([x]))[0, i]
                                         - 2 * math.pi * m, t[j - 1], t[j], xtol=1e-14))
    d = np.diff(np.sort(crossings_))
    assert np.std(d) / np.mean(d) == pytest.approx(s, rel=0.15)
    # and the design number says the same
    assert kin.summary()["design_jitter"] == pytest.approx(s, rel=1e-12)


def test_seed_reproduces_and_changes_the_wander():
    t = np.linspace(0.0, 1.0, 11)
    a = Scenario(options=Options(seed=3)).kinematics().ball_angles(t)
    b = Scenario(options=Options(seed=3)).kinematics().ball_angles(t)
    c = Scenario(options=Options(seed=4)).kinematics().ball_angles(t)
    np.testing.assert_array_equal(a, b)
    assert np.max(np.abs(a - c)) > 1e-3


@pytest.mark.parametrize("race", ["outer", "inner"])
def test_event_times_match_an_independent_root_solve(race):
    # CVODE and RK4 locate the crossings of the slipping balls; scipy's brentq on the NumPy
    # theta_i(t) gives them independently
    sc = Scenario(defects=(Defect(race, 0.5e-3, angle=0.2),), options=Options(slip=0.01))
    ref = crossings(sc, 0.0, 0.12, method="brentq")
    assert len(ref["t"]) > 20
    for solver, kw in (("cvode", {}), ("rk4", {"dt": 1e-6})):
        r = simulate(sc, solver, duration=0.12, settle=0.0, output_rate=2e4, **kw)
        ev = r.events
        assert len(ev) == len(ref["t"])
        err = np.abs(ev.t - ref["t"])
        assert err.max() < 1e-9, (solver, err.max())
        np.testing.assert_array_equal(ev.ball, ref["ball"])
        np.testing.assert_array_equal(ev.kind, ref["kind"])
        np.testing.assert_array_equal(ev.race, ref["race"])


def test_rk4_and_cvode_integrate_the_same_slipping_balls():
    # the cross-check keeps working with slip on: converged CVODE against RK4 at 1e-6 s
    sc = Scenario(options=Options(slip=0.01, seed=2))
    a = simulate(sc, "cvode", duration=0.1, settle=0.05, rtol=1e-7)
    b = simulate(sc, "rk4", duration=0.1, settle=0.05, dt=1e-6)
    np.testing.assert_allclose(a.events.t, b.events.t, rtol=0, atol=1e-9)
    ptp = np.ptp(b.v_h)
    assert np.sqrt(np.mean((a.v_h - b.v_h) ** 2)) < 2e-3 * ptp
    # and slip changes the trajectory (the test can fail)
    c = simulate(sc.with_(options=Options(slip=0.0)), "rk4", duration=0.1, settle=0.05,
                 dt=1e-6)
    assert np.sqrt(np.mean((c.v_h - b.v_h) ** 2)) > 2e-2 * ptp


def test_strike_jitter_is_std_over_mean_of_the_intervals():
    from solvers.events import EventLog
    t = np.array([0.0, 1.0, 2.1, 2.9, 4.0, 5.0])
    rows = [(x, i % 3, 0, 1, 0, 0.0, 0.0, 0.0, 0.0) for i, x in enumerate(t)]
    rows += [(x + 0.5, 0, 0, 1, 1, 0.0, 0.0, 0.0, 0.0) for x in t]    # entries: not strikes
    ev = EventLog.from_rows(sorted(rows))
    d = np.diff(t)
    out = strike_jitter(ev, 0.0, 1)
    assert out["jitter"] == pytest.approx(np.std(d) / np.mean(d), abs=1e-9)
    assert out["strikes"] == 6 and out["strike_interval_s"][0] == pytest.approx(1.0)
    assert strike_jitter(ev, 4.5, 1)["jitter"] is None          # too few strikes left


def _cli_json(*args):
    p = subprocess.run([sys.executable, "-m", "studies.cli", "simulate", "--duration", "1",
                        "--json", *args], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


def test_cli_jitter_is_zero_without_slip_and_the_measured_level_by_default():
    d0 = _cli_json("--slip", "0")
    assert d0["impacts"]["jitter"] == 0.0 and d0["impacts"]["strikes"] > 60
    d = _cli_json()
    assert 0.005 <= d["impacts"]["jitter"] <= 0.02


def test_slip_and_seed_are_validated():
    for bad in (-0.01, 0.06, float("nan")):
        with pytest.raises(ValueError, match=r"options\.slip.*accepted range \[0, 0\.05\]"):
            Options(slip=bad)
    for bad in (-1, 2 ** 32, 1.5, True):
        with pytest.raises(ValueError, match=r"options\.seed.*\[0, 4294967295\]"):
            Options(seed=bad)
    p = subprocess.run([sys.executable, "-m", "studies.cli", "simulate", "--slip", "0.2",
                        "--duration", "0.1"], capture_output=True, text=True, timeout=120)
    assert p.returncode != 0 and "options.slip" in p.stderr and "0.05" in p.stderr
    assert Kinematics.from_scenario(S0).on is False
