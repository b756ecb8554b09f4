"""The compiled kernel: Jacobian, contact laws (dry, film element, paper), root
functions, the ball path, per-ball forces."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.integrate import quad, solve_ivp
from scipy.optimize import brentq

from bearing_cy import lubrication
from bearing_cy.defects import Defect
from bearing_cy.scenario import Lubricant, Options, Scenario
from bearing_cy.static import equilibrium
from tests.conftest import hamrock_dowson_central

CASES = {
    "dry_path": Scenario(),
    "dry_step": Scenario(options=Options(defect_profile="step")),
    "dry_hunt_crossley": Scenario(options=Options(dry_damping="hunt_crossley")),
    "dry_inner": Scenario(defects=(Defect("inner", 1.0e-3, angle=0.4),)),
    "lub_series": Scenario(lubricated=True),
    "lub_series_inner_sqrt": Scenario(lubricated=True, defects=(Defect("inner", 1.0e-3),),
                                      options=Options(dry_damping="sqrt")),
    "lub_frozen": Scenario(lubricated=True, options=Options(ehl="frozen")),
    "lub_paper": Scenario(lubricated=True, options=Options(film_coupling="paper")),
    "grounded_centrifugal_unbalance": Scenario(options=Options(housing="grounded",
                                                               centrifugal=True),
                                               unbalance=1e-5),
}


def _approaches(s, kk, t, y):
    """Approaches delta_in, delta_out (m) of every ball, from the kernel's psi at t."""
    nb = kk.nb
    th = s.theta0 + s.omega_c * t + 2 * np.pi * np.arange(nb) / nb
    c = np.cos(th)
    pin, pout, _, _ = kk.psi(t)
    din = y[0] * c - y[2:2 + nb] - 0.5 * s.bearing.clearance * (1 - c) - pin
    dout = y[2:2 + nb] - y[1] * c - pout
    return din, dout


def _random_state(s, k, rng, t):
    """A state near equilibrium, perturbed, with every contact clearly on or clearly off (away
    from the onset kink and the no-pull clamp); film forces perturbed too."""
    y0 = equilibrium(s, t)
    nb, m = k.nb, 2 * (2 + k.nb)
    for _ in range(2000):
        y = y0.copy()
        y[:2 + nb] += rng.normal(0, 0.4e-6, 2 + nb)
        y[2 + nb:m] = rng.normal(0, 0.02, 2 + nb)
        if k.nz:
            # loaded films off their rest value, unloaded ones relaxing (P > 0 by a margin:
            # P = 0 is the kink where the film's tension branch begins)
            y[m:] = np.where(y0[m:] > 1.0, y0[m:] * rng.uniform(0.7, 1.3, 2 * nb),
                             rng.uniform(0.05, 2.0, 2 * nb))
        kk = k.copy()
        kk.set_modes_from_geometry(t)
        din, dout = _approaches(s, kk, t, y)
        if k.nz:
            din = din - kk.film_compression("inner", y[m:m + nb])[0]
            dout = dout - kk.film_compression("outer", y[m + nb:])[0]
        fi, fo = kk.forces(t, y)
        ok = (np.all(np.abs(din) > 5e-9) and np.all(np.abs(dout) > 5e-9)
              and np.all((fi == 0) | (fi > 1e-3)) and np.all((fo == 0) | (fo > 1e-3))
              and np.all((din < 0) | (fi > 1e-3)) and np.all((dout < 0) | (fo > 1e-3)))
        if ok:
            return kk, y
    raise RuntimeError("no admissible random state")


@pytest.mark.parametrize("name", sorted(CASES))
def test_jacobian_matches_central_differences(name):
    s = CASES[name]
    k = s.kernel()
    rng = np.random.default_rng(sum(map(ord, name)))
    n, nb = k.n, k.nb
    h_half = s.defects[0].half_angle(s.bearing) / abs(s.omega_c - (
        s.speed if s.defects[0].race == "inner" else 0.0))
    for trial in range(4):
        # two states inside the path window of ball 0 (at the centre at t = 0), two anywhere
        t = rng.uniform(0.15, 0.85) * h_half if trial < 2 else rng.uniform(0, 0.05)
        kk, y = _random_state(s, k, rng, t)
        if trial < 2 and s.defects[0].race == "outer" and s.defects[0].angle == 0.0:
            assert kk.modes[0, 0] == 1 and abs(kk.psi(t)[3][0]) > 0 or \
                s.options.defect_profile == "step"
        J = kk.jac(t, y)
        Jfd = np.empty_like(J)
        for j in range(n):
            h = 1e-13 if j < 2 + nb else (1e-8 if j < 4 + 2 * nb else 1e-6 * max(1, y[j]))
            e = np.zeros(n)
            e[j] = h
            Jfd[:, j] = (kk.rhs(t, y + e) - kk.rhs(t, y - e)) / (2 * h)
        # relative to each row's largest entry (a free ball's row is all zeros: absolute)
        scale = np.maximum(np.max(np.abs(J), axis=1, keepdims=True), 1.0)
        err = np.abs(J - Jfd) / scale
        assert err.max() < 1e-6, (name, trial, np.unravel_index(err.argmax(), err.shape))


# ---- the film element (MODEL.md §6, D5) -------------------------------------------------------
LUB = Scenario(lubricated=True, defects=())


def _z_of_P(s, race, P):
    """The film's compression at rest z(P) (m), independent of the kernel's table: minus
    Hamrock-Dowson's central film at P + q_reg (computed by hand, MODEL.md §6), or with
    ``film_stiffness="regression"`` int_0^P dF / k_EHL(F + q_reg) by quadrature, anchored on
    the hand central film at the dry static Q_max."""
    q = s.lubricant.q_reg
    if s.options.film_stiffness == "central_film":
        return -float(hamrock_dowson_central(s, race, P + q))
    from bearing_cy.static import load_distribution
    fc = s.films()[0 if race == "inner" else 1]
    qa = max(load_distribution(s)["q_max"], 1.0)
    return -float(hamrock_dowson_central(s, race, qa + q)) + quad(
        lambda F: 1.0 / float(lubrication.k_ehl(fc, F + q)), qa, P,
        epsabs=0.0, epsrel=1e-13, limit=200)[0]


@pytest.mark.parametrize("law", ["central_film", "regression"])
@pytest.mark.parametrize("race", ["inner", "outer"])
def test_film_quasi_static_law_against_an_independent_solve(race, law):
    s = LUB.with_(options=Options(film_stiffness=law))
    k = s.kernel()
    r = 0 if race == "inner" else 1
    fc = s.films()[r]
    K = s.contacts()[r].K
    q = s.lubricant.q_reg
    for F_ref in (0.01, 1.0, 30.0, 160.0, 2000.0):
        # the approach at which the film at rest carries F_ref: Hertz minus the film's
        # thickness (the film separates the surfaces: MODEL.md §6, "the film's zero")
        zr = _z_of_P(s, race, F_ref)
        delta = (F_ref / K) ** (2 / 3) + zr
        F, kt, _ = k.contact_force(race, delta, 0.0)
        assert F == pytest.approx(F_ref, rel=2e-6)
        z, kf = k.film_compression(race, F_ref)
        assert z == pytest.approx(zr, rel=2e-6)
        # the tangent, consistent with the zero: -dP/dh_c = Q / (0.067 h_c), Q = F + q_reg
        Q = F_ref + q
        kref = (Q / (0.067 * float(hamrock_dowson_central(s, race, Q)))
                if law == "central_film" else float(lubrication.k_ehl(fc, Q)))
        assert kf == pytest.approx(kref, rel=2e-5)
        kh = 1.5 * K ** (2 / 3) * F_ref ** (1 / 3)
        assert kt == pytest.approx(kh * kf / (kh + kf), rel=1e-6)      # series tangent
    # the film takes clearance: a contact carries load before its surfaces would touch, and
    # more than the dry contact at the same approach
    F, _, _ = k.contact_force(race, 3e-6)
    assert F > K * 3e-6 ** 1.5
    h0 = -_z_of_P(s, race, 0.0)                                     # the unloaded film
    assert 0.5e-6 < h0 < 3e-6
    assert k.contact_force(race, -0.99 * h0)[0] > 0.0
    assert k.contact_force(race, -1.01 * h0)[0] == 0.0


def test_film_coefficients_regularised_at_vanishing_load():
    """An unloaded film relaxes to its unloaded thickness h_c(q_reg) with the bounded time
    constant c(q_reg) (-dh_c/dP)(q_reg); at a loaded contact the regularisation moves the
    film's tangent by about 1.067 q_reg / Q only."""
    k = LUB.kernel()
    fc = LUB.films()[1]
    q = LUB.lubricant.q_reg
    h0 = float(hamrock_dowson_central(LUB, "outer", q))
    tau = float(lubrication.c_ehl(fc, q)) * 0.067 * h0 / q
    assert 2e-7 < tau < 1e-5
    P0 = 1e-5           # a small residual film force on a contact that has opened
    d_open = -3 * h0
    F, Pd, *_ = k.film_contact("outer", d_open, 0.0, P0)
    assert F == 0.0 and Pd == pytest.approx(-P0 / tau, rel=1e-3)
    # integrated: P(t) decays to 1e-6 of P0 within 14 time constants
    sol = solve_ivp(lambda t, P: [k.film_contact("outer", d_open, 0.0, P[0])[1]],
                    (0, 14 * tau), [P0], method="Radau", rtol=1e-9, atol=1e-17)
    assert 0 <= sol.y[0, -1] < 1e-6 * P0
    assert k.film_compression("outer", 0.0)[0] == pytest.approx(-h0, rel=1e-9)
    kf_160 = k.film_compression("outer", 160.0)[1]
    k_hd = 160.0 / (0.067 * float(hamrock_dowson_central(LUB, "outer", 160.0)))
    assert kf_160 / k_hd - 1 == pytest.approx(1.067 * q / 160, rel=0.01)


@pytest.mark.parametrize("race", ["inner", "outer"])
def test_slow_sinusoidal_approach_gives_the_series_stiffness_and_c_eff(race):
    """delta = delta0 + a sin(w t) on one film-element contact (D4 damper off): the in-phase
    force is the series stiffness K_H' k / (K_H' + k), the quadrature one c_eff w with
    c_eff = c_EHL (K_H' / (K_H' + k))^2 (MODEL.md §6), k and c at the operating load."""
    s = LUB.with_(options=Options(dry_damping="none"))
    k = s.kernel()
    r = 0 if race == "inner" else 1
    fc = s.films()[r]
    K = s.contacts()[r].K
    q = s.lubricant.q_reg
    F0 = 160.0
    z0, kf = k.film_compression(race, F0)
    d0 = (F0 / K) ** (2 / 3) + z0
    kh = 1.5 * K * ((F0 / K) ** (2 / 3)) ** 0.5
    c = float(lubrication.c_ehl(fc, F0 + q))
    w = 2 * np.pi * 1000.0
    a = 1e-10
    T = 2 * np.pi / w

    def rhs(t, P):
        d = d0 + a * np.sin(w * t)
        return [k.film_contact(race, d, a * w * np.cos(w * t), P[0])[1]]

    def jac(t, P):
        d = d0 + a * np.sin(w * t)
        return [[k.film_contact(race, d, a * w * np.cos(w * t), P[0])[6]]]

    sol = solve_ivp(rhs, (0, 3 * T), [F0], method="Radau", jac=jac, rtol=1e-12, atol=1e-13,
                    dense_output=True)
    tt = 2 * T + np.arange(4000) * T / 4000              # the third period, steady
    F = np.array([k.film_contact(race, d0 + a * np.sin(w * x), a * w * np.cos(w * x),
                                 sol.sol(x)[0])[0] for x in tt])
    in_phase = 2 * np.mean((F - F0) * np.sin(w * tt)) / a
    quad_ = 2 * np.mean((F - F0) * np.cos(w * tt)) / (a * w)
    assert in_phase == pytest.approx(kh * kf / (kh + kf), rel=1e-4)
    c_eff = c * (kh / (kh + kf)) ** 2
    assert c_eff < 1e-2 * c                               # N s/m: ~1000x below c_EHL
    assert quad_ == pytest.approx(c_eff, rel=0.01)


def test_film_element_dissipates_and_never_injects_energy():
    """A closed cycle of large approach (contact lost and re-made, D4 damper off): the work
    done on the contact over a period equals the film's dissipation int c z'^2 dt > 0, i.e.
    its spring stores and returns energy exactly (k_EHL is the tangent of the film's law)."""
    s = LUB.with_(options=Options(dry_damping="none"))
    k = s.kernel()
    fc = s.films()[1]
    q = s.lubricant.q_reg
    w = 2 * np.pi * 3000.0
    T = 2 * np.pi / w

    def delta(t):
        # the film takes ~1 um of clearance: the contact opens below delta = -h_c(q_reg)
        return 0.5e-6 + 2.0e-6 * np.sin(w * t) + 0.4e-6 * np.sin(3 * w * t + 0.7)

    def ddelta(t):
        return 2.0e-6 * w * np.cos(w * t) + 1.2e-6 * w * np.cos(3 * w * t + 0.7)

    def rhs(t, P):
        return [k.film_contact("outer", delta(t), ddelta(t), P[0])[1]]

    sol = solve_ivp(rhs, (0, 3 * T), [0.0], method="Radau", rtol=1e-11, atol=1e-10,
                    dense_output=True, jac=lambda t, P: [[k.film_contact(
                        "outer", delta(t), ddelta(t), P[0])[6]]])
    tt = 2 * T + np.linspace(0, T, 40001)
    P = sol.sol(tt)[0]
    F = np.array([k.film_contact("outer", delta(x), ddelta(x), p)[0] for x, p in zip(tt, P)])
    assert F.min() == 0.0 and F.max() > 100.0           # the contact opens and closes
    work = np.trapezoid(F * ddelta(tt), tt)
    Pd = np.gradient(P, tt)
    Q = np.maximum(P, 0.0) + q
    zd = Pd * 0.067 * hamrock_dowson_central(s, "outer", Q) / Q      # z' = P' (-dh_c/dP)
    c = np.array([float(lubrication.c_ehl(fc, max(p, 0.0) + q)) for p in P])
    diss = np.trapezoid(c * zd ** 2, tt)
    assert work > 0 and diss > 0
    assert work == pytest.approx(diss, rel=2e-3)


def test_dry_tangent_damping_law():
    s = Scenario(defects=(), options=Options(dry_damping="tangent", dry_damping_value=2e-5))
    k = s.kernel()
    K = s.stiffness()["k_out"]
    d, v = 2e-6, 0.01
    F, dFd, dFv = k.contact_force("outer", d, v)
    assert F == pytest.approx(K * d ** 1.5 + 2e-5 * 1.5 * K * d ** 0.5 * v, rel=1e-12)
    assert dFv == pytest.approx(2e-5 * 1.5 * K * d ** 0.5, rel=1e-12)
    # continuous at contact onset, and never pulling
    f_small = [k.contact_force("outer", d0, 1.0)[0] for d0 in (1e-12, 1e-16, 1e-20)]
    assert f_small[0] > f_small[1] > f_small[2] and f_small[2] < 1e-3
    assert k.contact_force("outer", d, -10.0)[0] == 0.0
    assert k.contact_force("outer", -1e-9, 1.0)[0] == 0.0


def test_film_contact_damping_is_beta_times_the_series_tangent():
    """D4 on a film-element contact: beta dF/d(delta) with the quasi-static series tangent."""
    s = Scenario(lubricated=True, defects=(), options=Options(dry_damping_value=2e-5))
    k = s.kernel()
    F0, kt, D = k.contact_force("outer", 3e-6, 0.0)
    assert D == pytest.approx(2e-5 * kt, rel=1e-12)
    z, kf = k.film_compression("outer", F0)
    K = s.stiffness()["k_out"]
    kh = 1.5 * K * (3e-6 - z) ** 0.5
    assert kt == pytest.approx(kh * kf / (kh + kf), rel=1e-9)
    F1, _, _ = k.contact_force("outer", 3e-6, 0.01)
    assert F1 == pytest.approx(F0 + D * 0.01, rel=1e-12)


def test_paper_coupling_mixes_units_as_printed():
    # (K_H + k_EHL) delta^1.5 with K_H in N/mm^1.5, k_EHL in N/mm and delta in mm
    s = Scenario(lubricated=True, defects=(), options=Options(film_coupling="paper",
                                                              ehl="frozen"))
    k = s.kernel()
    p = k.spec.film_in
    d_mm = 2e-3
    F_mm = (s.stiffness()["k_in"] / 1e3 ** 1.5 + p.k_const / 1e3) * d_mm ** 1.5
    assert k.contact_force("inner", d_mm * 1e-3, 0.0)[0] == pytest.approx(F_mm, rel=1e-12)


def test_the_film_element_needs_a_damper_and_a_spring():
    with pytest.raises(ValueError, match="lubricant.c_ehl_scale"):
        Scenario(lubricated=True, lubricant=Lubricant(c_ehl_scale=0.0))
    with pytest.raises(ValueError, match=r"lubricant.k_ehl \(N/m\)"):
        Scenario(lubricated=True, lubricant=Lubricant(k_ehl=0.0, c_ehl=1e3))
    # the paper's law (no film element) accepts them
    Scenario(lubricated=True, lubricant=Lubricant(c_ehl_scale=0.0),
             options=Options(film_coupling="paper"))


# ---- roots and the ball path ------------------------------------------------------------------
@settings(max_examples=40, deadline=None)
@given(t=st.floats(0, 1.0), race=st.sampled_from(["inner", "outer"]),
       angle=st.floats(-3.0, 3.0), width=st.floats(0.2e-3, 2.0e-3))
def test_roots_change_sign_exactly_at_the_edges_and_the_centre(t, race, angle, width):
    # the closed-form angles (slip 0); with slip: tests/solvers/test_slip.py (brentq)
    s = Scenario(defects=(Defect(race, width, angle=angle),), options=Options(slip=0.0))
    k = s.kernel()
    g = k.roots(t)
    assert g.shape == (16,)
    h = s.defects[0].half_angle(s.bearing)
    th = s.theta0 + s.omega_c * t + 2 * np.pi * np.arange(8) / 8 - angle
    if race == "inner":
        th = th - s.speed * t
    rel = (th + np.pi) % (2 * np.pi) - np.pi
    inside = np.abs(rel) < h
    margin = np.abs(np.abs(rel) - h) > 1e-9
    assert np.all((g[:8][margin] > 0) == inside[margin])
    # centre roots: zero only at the centre (Delta = 0), of opposite sign just either side,
    # never zero opposite the defect
    assert np.all(np.abs(g[8:]) >= np.abs(np.sin(0.5 * rel)) - 1e-12)
    w = s.omega_c - (s.speed if race == "inner" else 0.0)
    for i in range(8):
        tc = t - rel[i] / w                       # this ball's nearest pass of the centre
        if tc > 1e-6:
            a, b = k.roots(tc - 1e-7)[8 + i], k.roots(tc + 1e-7)[8 + i]
            assert a * b < 0


def test_kernel_psi_follows_the_path_and_its_rate():
    s = Scenario(defects=(Defect("outer", 1.0e-3),), options=Options(slip=0.0))
    k = s.kernel()
    d = s.defects[0]
    h = d.half_angle(s.bearing)
    for frac in (-0.9, -0.5, -0.1, 0.1, 0.5, 0.9):
        t = (frac * h - s.theta0) / s.omega_c + 1.0 / s.frequencies()["ftf"]   # ball 0
        k.set_modes_from_geometry(t)
        pin, pout, dpin, dpout = k.psi(t)
        assert pin[0] == 0.0 and pout[0] == pytest.approx(float(d.psi_path(s.bearing, frac * h)),
                                                          rel=1e-9)
        e = 1e-7
        rate = (float(d.psi_path(s.bearing, frac * h + s.omega_c * e))
                - float(d.psi_path(s.bearing, frac * h - s.omega_c * e))) / (2 * e)
        assert dpout[0] == pytest.approx(rate, rel=1e-5)
    # the rectangle: the full drop, no rate
    ks = Scenario(defects=(d,), options=Options(defect_profile="step", slip=0.0)).kernel()
    ks.set_modes_from_geometry(0.0)
    pin, pout, _, dpout = ks.psi(0.0)
    assert pout[0] == d.psi(s.bearing) and dpout[0] == 0.0


def test_forces_drop_inside_an_outer_defect():
    for prof in ("step", "path"):
        s = Scenario(defects=(Defect("outer", 0.5e-3, angle=0.0),),
                     options=Options(defect_profile=prof, slip=0.0))   # ball 0 at theta = 0
        k = s.kernel()
        y0 = equilibrium(s.with_(defects=()))      # healthy equilibrium
        k.modes = np.zeros((8, 1))
        f_out_healthy = k.forces(0.0, y0)[1][0]
        k.modes = np.array([[1]] + [[0]] * 7)
        f_out_inside = k.forces(0.0, y0)[1][0]
        K = s.stiffness()["k_out"]
        dout = (f_out_healthy / K) ** (2 / 3)
        psi = s.defects[0].psi(s.bearing)          # at t = 0 ball 0 sits at the centre
        if prof == "step":
            assert f_out_inside == pytest.approx(K * max(dout - psi, 0) ** 1.5, rel=1e-9,
                                                 abs=1e-12)
        else:
            # the path's rate at the centre (the trailing edge rises under the ball) makes the
            # damper push; the elastic part is the same
            _, _, _, dpsi = k.psi(0.0)
            assert dpsi[0] < 0
            assert f_out_inside == pytest.approx(max(0.0, K * max(dout - psi, 0) ** 1.5
                                                     - 1.5e-5 * K * max(dout - psi, 0) ** 0.5
                                                     * dpsi[0]), rel=1e-9, abs=1e-12)
