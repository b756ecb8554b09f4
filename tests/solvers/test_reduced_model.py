"""The reduced model (``Options(balls="quasistatic")``, docs/model.md §5b): each ball placed by
the static balance of its two contacts, its mass condensed onto the rings.

Checked against hand calculations (the combined Hertz law of two contacts in series, a ball's
balance solved here by Brent's method), finite differences (the Jacobian), the kinematic
crossing times (events), the full model (its linearised modes; the spectra of short runs) and
the energy balance at zero cage speed. The NumPy model's reduced variant is checked against the
kernel in tests/bench/test_numpy_model.py.
"""
import math

import numpy as np
import pytest
from dataclasses import asdict, replace
from scipy.optimize import brentq

from bearing_cy import hertz
from bearing_cy._model import Kernel
from bearing_cy.signals.spectra import amplitude_spectrum
from bearing_cy.defects import Defect
from bearing_cy.kinematics import crossings
from bearing_cy.scenario import Options, Rig, Scenario
from bearing_cy.static import equilibrium
from solvers import simulate
from solvers._cvode import CvodeIntegrator
from solvers.options import default_atol

Q = Options(balls="quasistatic")


def test_dry_chain_is_the_combined_hertz_law():
    # two Hertz contacts in series through a massless ball, no force of its own (f = 0):
    # S = K_c delta^1.5 with K_c = (K_in^-2/3 + K_out^-2/3)^-3/2 (MODEL.md §3), and the D4
    # dampers beta dF/d delta of both contacts in series: D = beta dS/d delta
    s = Scenario(options=Q)
    k = s.kernel()
    ci, co = s.contacts()
    Kc = hertz.combined_stiffness(ci.K, co.K)
    assert Kc == pytest.approx((ci.K ** (-2 / 3) + co.K ** (-2 / 3)) ** -1.5, rel=1e-14)
    beta = 1e-5
    for d in (1e-8, 1e-6, 3e-6, 1e-5):
        c = k.ball_chain(d, 0.02)
        assert c["S_in"] == pytest.approx(Kc * d ** 1.5, rel=1e-12)
        assert c["S_out"] == c["S_in"]
        assert c["k"] == pytest.approx(1.5 * Kc * d ** 0.5, rel=1e-12)
        assert c["D"] == pytest.approx(beta * 1.5 * Kc * d ** 0.5, rel=1e-12)
        assert c["F_in"] == pytest.approx(Kc * d ** 1.5 + c["D"] * 0.02, rel=1e-12)
        # each contact's share: x_in / x_out = (K_out / K_in)^(2/3) (the same force)
        assert c["x_in"] + c["x_out"] == pytest.approx(d, rel=1e-12)
        assert ci.K * c["x_in"] ** 1.5 == pytest.approx(c["S_in"], rel=1e-12)
    # open: nothing; a fast separation: the damper cannot pull (the force stays >= 0)
    assert k.ball_chain(-1e-6, 0.0)["F_in"] == 0.0
    d = 3e-6
    pull = -2.0 * Kc * d ** 1.5 / (beta * 1.5 * Kc * d ** 0.5)
    c = k.ball_chain(d, pull)
    assert c["F_in"] == 0.0 and c["F_out"] == 0.0


@pytest.mark.parametrize("f", [0.044, -0.044, 0.4, -3.0])
def test_ball_balance_with_its_own_force(f):
    # a ball with its own radial force f (weight, centrifugal): K_in x_in^1.5 + f =
    # K_out x_out^1.5 with x_in + x_out = delta, solved here by Brent's method on x_in
    s = Scenario(options=Q)
    k = s.kernel()
    ci, co = s.contacts()
    for d in (1e-8, 1e-7, 1e-6, 4e-6):
        def h(x):
            return ci.K * max(x, 0.0) ** 1.5 + f - co.K * max(d - x, 0.0) ** 1.5
        c = k.ball_chain(d, 0.0, f)
        assert c["F_out"] == pytest.approx(c["F_in"] + f, abs=1e-12)
        if h(0.0) < 0 < h(d):
            x = brentq(h, 0.0, d, xtol=1e-24, rtol=1e-15)
            assert c["closed"]
            assert c["S_in"] == pytest.approx(ci.K * x ** 1.5, rel=1e-9)
            assert c["x_in"] == pytest.approx(x, rel=1e-9)
        else:
            # one contact open: the ball rests on the race its force presses it to
            assert not c["closed"]
            assert (c["F_in"], c["F_out"]) == pytest.approx((max(-f, 0.0), max(f, 0.0)))
            assert c["r"] == (1.0 if f > 0 else 0.0)


def _fd_jacobian(k, t, y):
    J = np.zeros((k.n, k.n))
    for j in range(k.n):
        h = 1e-6 * max(abs(y[j]), 1e-8 if j < 2 else 1e-4)
        yp, ym = y.copy(), y.copy()
        yp[j] += h
        ym[j] -= h
        J[:, j] = (k.rhs(t, yp) - k.rhs(t, ym)) / (2 * h)
    return J


@pytest.mark.parametrize("s", [
    Scenario(options=Q),
    Scenario(lubricated=True, defects=(Defect("inner", 1e-3, angle=0.3),), options=Q),
    Scenario(options=Options(balls="quasistatic", weights=False)),
    Scenario(speed=2 * math.pi * 60, options=Options(balls="quasistatic", centrifugal=True)),
], ids=["dry", "lub_inner", "no_weights", "centrifugal"])
def test_jacobian_matches_finite_differences(s):
    k = s.kernel()
    assert k.quasistatic and k.n == 4 and k.n_full == s.n_states
    y0 = equilibrium(s, 0.0, k)
    rng = np.random.default_rng(4)
    for _ in range(8):
        t = rng.uniform(0.0, 0.1)
        k.set_modes_from_geometry(t)
        y = y0 + np.concatenate([rng.normal(0, 1e-6, 2), rng.normal(0, 3e-3, 2)])
        J, Jfd = k.jac(t, y), _fd_jacobian(k, t, y)
        np.testing.assert_allclose(J, Jfd, rtol=2e-5, atol=2e-5 * np.abs(Jfd).max())


def _ring_modes(s):
    k = s.kernel()
    k.set_modes_from_geometry(0.0)
    lam = np.linalg.eigvals(k.jac(0.0, equilibrium(s, 0.0, k)))
    lam = lam[(lam.imag > 2 * np.pi * 100) & (lam.imag < 2 * np.pi * 3000)]
    return sorted((abs(x) / (2 * np.pi), -x.real / abs(x)) for x in lam)


@pytest.mark.parametrize("lub", [False, True])
def test_ring_modes_are_the_full_models(lub):
    # the shaft-and-housing mode (~406 Hz) and the housing on the bearing (~1.4 kHz): the
    # condensed ball mass keeps their frequencies (a massless ball moved the first by +0.27 %,
    # 10 % on the 5x BPFO line beside it), the chain's damping their damping ratios
    full = _ring_modes(Scenario(lubricated=lub, defects=(), options=Options(slip=0.0)))
    red = _ring_modes(Scenario(lubricated=lub, defects=(), options=replace(Q, slip=0.0)))
    assert len(full) == len(red) == 2
    for (f1, z1), (f2, z2) in zip(full, red):
        assert f2 == pytest.approx(f1, rel=3e-4)
        assert z2 == pytest.approx(z1, rel=1e-2)


def test_state_layout_and_rest():
    # 4 states; the static equilibrium of the full model is the reduced model's rest state;
    # a Result keeps the full layout, the balls where their contacts' balance puts them
    s = Scenario(lubricated=True, options=Q)
    k = s.kernel()
    y0 = equilibrium(s, 1e-3, k)
    k.set_modes_from_geometry(1e-3)
    yf = equilibrium(s.with_(options=replace(Q, balls="dynamic")), 1e-3)
    np.testing.assert_allclose(y0, yf[[0, 1, 10, 11]], rtol=0, atol=1e-20)
    a = k.rhs(1e-3, y0)[2:]                         # no ball at the strike point at 1 ms
    assert np.all(np.abs(a) < 1e-6)
    r = simulate(s, duration=0.002, settle=0.0, output_rate=2e4)
    assert r.y.shape == (40, s.n_states) and r.film_in is not None
    fo = r.f_out[-1]
    loaded = fo > 1.0
    assert loaded.sum() >= 3
    # the films carry their contacts' elastic forces; the ball sits between the rings at the
    # approaches those forces need (the full model's contact law, films at rest)
    kf = s.with_(options=replace(Q, balls="dynamic")).kernel()
    nb, m = s.bearing.n_balls, 2 + s.bearing.n_balls
    y = r.y[-1]
    th = s.kinematics().ball_angles(r.t[-1])      # with slip (MODEL.md D13)
    c = np.cos(th)
    d_in = y[0] * c - y[2:m] - 0.5 * s.bearing.clearance * (1 - c)
    d_out = y[2:m] - y[1] * c
    for i in np.flatnonzero(loaded):
        P_in, P_out = y[2 * m + i], y[2 * m + nb + i]
        assert kf.contact_force("inner", d_in[i])[0] == pytest.approx(P_in, rel=1e-6)
        assert kf.contact_force("outer", d_out[i])[0] == pytest.approx(P_out, rel=1e-6)
        f_own = (s.bearing.m_ball * s.omega_c ** 2 * s.bearing.D / 2      # centrifugal, D7
                 - s.bearing.m_ball * 9.80665 * c[i])                       # weight
        assert P_out - P_in == pytest.approx(f_own, abs=1e-9)


@pytest.mark.parametrize("solver", ["cvode", "rk4"])
@pytest.mark.parametrize("race", ["outer", "inner"])
def test_event_times_are_the_kinematic_crossings(solver, race):
    s = Scenario(defects=(Defect(race, 0.5e-3, angle=0.2),), options=Q)
    r = simulate(s, solver=solver, duration=0.05, settle=0.0, output_rate=1e4)
    ref = crossings(s, 0.0, r.t[-1])
    ev = r.events
    assert len(ev) == len(ref["t"]) > 0
    np.testing.assert_allclose(ev.t, ref["t"], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(ev.ball, ref["ball"])
    np.testing.assert_array_equal(ev.kind, ref["kind"])
    # on the ball path the force is continuous at the entry and the exit
    edge = ev.select(ev.kind != 0)
    np.testing.assert_allclose(edge.f_out_after, edge.f_out_before, rtol=1e-9, atol=1e-9)


def _energy_run(law, lub):
    s = Scenario(lubricated=lub, defects=(), rig=Rig(loss_factor=0.0),
                 options=Options(balls="quasistatic", dry_damping=law, weights=False, slip=0.0))
    # the balls at rest (slip 0: no wander either): no cage speed, no centrifugal force
    p = replace(s.kernel_params(), omega_c=0.0, f_centrifugal=0.0)
    k = Kernel(p)
    s2 = s.with_(load=1.3 * s.load)
    p2 = replace(s2.kernel_params(), omega_c=0.0, f_centrifugal=0.0)
    y0 = equilibrium(s2, kernel=Kernel(p2))        # released from a 30 % larger load
    t = np.arange(1, 3001) * 4e-6
    integ = CvodeIntegrator(k, 0.0, y0, rtol=1e-10, atol=np.array([1e-15, 1e-15, 1e-11, 1e-11]),
                            method="adams")
    Y = np.vstack([y0, integ.advance(t)])
    assert integ.status == 0
    return s, asdict(p), k, np.concatenate([[0.0], t]), Y


@pytest.mark.parametrize("law,lub", [("none", False), ("tangent", False), ("tangent", True)])
def test_energy_is_dissipated_never_injected(law, lub):
    # zero cage speed, no weights: the balls' share of the rings' motion is a constant, the
    # mass matrix too, and E = T + the shaft's spring + the load's potential + each ball's
    # chain energy U(delta) = int_0^delta S d delta' (Hertz and films at rest) is conserved
    # without dampers and only falls with them
    s, p, k, t, Y = _energy_run(law, lub)
    nb = k.nb
    c = np.cos(p["theta0"] + 2 * np.pi * np.arange(nb) / nb)
    d = (Y[:, :1] - Y[:, 1:2]) * c - 0.5 * p["Pd"] * (1 - c)
    # each ball moves with the rings in its share r (dry: a_in / (a_in + a_out) whatever the
    # load; with films it varies a little with the load, and the energy is then not exact)
    a_in, a_out = p["K_in"] ** (-2 / 3), p["K_out"] ** (-2 / 3)
    r = np.array([[k.ball_chain(x)["r"] for x in row] for row in d])
    if not lub:
        np.testing.assert_allclose(r, a_in / (a_in + a_out), rtol=1e-12)
    w = p["Mb"] * c ** 2
    M = np.empty((len(t), 2, 2))
    M[:, 0, 0] = p["Ms"] + np.sum(w * (1 - r) ** 2, 1)
    M[:, 0, 1] = M[:, 1, 0] = np.sum(w * r * (1 - r), 1)
    M[:, 1, 1] = p["Mh"] + np.sum(w * r ** 2, 1)
    V = Y[:, 2:4]
    E = 0.5 * np.einsum("ti,tij,tj->t", V, M, V) + 0.5 * p["Ks"] * Y[:, 0] ** 2 + p["Fr"] * Y[:, 1]
    grid = np.linspace(0.0, d.max() * 1.001, 2001)
    S = np.array([k.ball_chain(x)["S_in"] for x in grid])
    U = np.concatenate([[0.0], np.cumsum(0.5 * (S[1:] + S[:-1]) * np.diff(grid))])
    E += np.sum(np.interp(np.maximum(d, 0.0), grid, U), axis=1)
    # the energy that moves between the springs and the masses as the housing rings
    scale = np.max(0.5 * np.einsum("ti,tij,tj->t", V, M, V))
    assert np.ptp(Y[:, 1]) > 1e-6 and scale > 0
    if law == "none" and not lub:
        np.testing.assert_allclose(E, E[0], rtol=0, atol=1e-6 * scale)
    else:
        assert np.all(np.diff(E) <= 1e-6 * scale)
        assert E[-1] < E[0] - 0.1 * scale


def _lines(r, f0):
    _, v = r.sensor("velocity", fs=1000.0)
    f, A = amplitude_spectrum(v * 1e3, 1000.0)
    df = f[1] - f[0]
    return np.array([A[np.abs(f - k * f0) <= 1.01 * df].max() for k in (1, 2, 3)]
                    + [np.sqrt(np.mean(v ** 2)) * 1e3])


@pytest.mark.parametrize("params,tol", [
    # unloaded balls held on the outer race (centrifugal force): the two models agree closely
    ({"race": "outer", "centrifugal": True}, 0.01),
    ({"race": "inner", "lubricated": True, "centrifugal": True}, 0.01),
    # the default physics: the full model's unloaded balls fly across the clearance under
    # their weight and bounce (docs/performance.md), which the reduced model has not
    ({"race": "outer", "lubricated": True}, 0.03),
    ({"race": "inner", "width_mm": 1.0}, 0.03),
])
def test_spectra_match_the_full_model_on_short_runs(params, tol):
    out = {}
    for balls in ("dynamic", "quasistatic"):
        s = Scenario.from_units(balls=balls, **params)
        f0 = s.frequencies()["bpfo" if params["race"] == "outer" else "bpfi"]
        k = s.kernel()
        r = simulate(s, duration=0.5, settle=0.1, rtol=1e-6,
                     atol=default_atol(k.nb, k.nz, balls) * 1e-2)
        out[balls] = _lines(r, f0)
    np.testing.assert_allclose(out["quasistatic"], out["dynamic"], rtol=tol)


def test_refused_where_it_does_not_apply():
    with pytest.raises(ValueError, match="options.dry_damping"):
        Options(balls="quasistatic", dry_damping="hunt_crossley")
    with pytest.raises(ValueError, match="film_coupling"):
        Scenario(lubricated=True, options=Options(balls="quasistatic", film_coupling="paper"))
    with pytest.raises(ValueError, match="options.balls"):
        Options(balls="massless")
