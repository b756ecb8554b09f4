"""The compiled kernel: Jacobian, contact laws, root functions, per-ball forces."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.optimize import brentq

from bearing_cy import lubrication
from bearing_cy.defects import Defect
from bearing_cy.scenario import Options, Scenario
from bearing_cy.static import equilibrium

CASES = {
    "dry": Scenario(),
    "dry_hunt_crossley": Scenario(options=Options(dry_damping="hunt_crossley")),
    "dry_inner": Scenario(defects=(Defect("inner", 1.0e-3, angle=0.4),)),
    "lub_series": Scenario(lubricated=True),
    "lub_paper": Scenario(lubricated=True, options=Options(film_coupling="paper")),
    "lub_frozen": Scenario(lubricated=True, options=Options(ehl="frozen")),
    "grounded_centrifugal_unbalance": Scenario(options=Options(housing="grounded",
                                                               centrifugal=True),
                                               unbalance=1e-5),
}


def _random_state(s, k, rng, t):
    """A state near equilibrium, perturbed, with every contact clearly on or clearly off."""
    y0 = equilibrium(s, t)
    nb = k.nb
    for _ in range(1000):
        y = y0.copy()
        y[:2 + nb] += rng.normal(0, 0.4e-6, 2 + nb)
        y[2 + nb:] = rng.normal(0, 0.02, 2 + nb)
        th = s.theta0 + s.omega_c * t + 2 * np.pi * np.arange(nb) / nb
        c = np.cos(th)
        kk = k.copy()
        kk.set_modes_from_geometry(t)
        psi = kk.modes @ np.array([d.psi(s.bearing) for d in s.defects]) if s.defects else 0 * c
        inner = np.array([d.race == "inner" for d in s.defects])
        pin = kk.modes @ (inner * [d.psi(s.bearing) for d in s.defects]) if s.defects else 0 * c
        pout = psi - pin
        din = y[0] * c - y[2:2 + nb] - 0.5 * s.bearing.clearance * (1 - c) - pin
        dout = y[2:2 + nb] - y[1] * c - pout
        fi, fo = kk.forces(t, y)
        # away from the kinks: contact onset (delta = 0) and the no-pull clamp (F = 0)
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
    # a fixed seed per case (hash(name) would change with PYTHONHASHSEED)
    rng = np.random.default_rng(20190000 + sorted(CASES).index(name))
    n = k.n
    nb = k.nb
    for trial in range(4):
        t = rng.uniform(0, 0.05)
        kk, y = _random_state(s, k, rng, t)
        J = kk.jac(t, y)
        Jfd = np.empty_like(J)
        for j in range(n):
            h = 1e-13 if j < 2 + nb else 1e-8
            e = np.zeros(n)
            e[j] = h
            Jfd[:, j] = (kk.rhs(t, y + e) - kk.rhs(t, y - e)) / (2 * h)
        # relative to each row's largest entry (a free ball's row is all zeros: absolute)
        scale = np.maximum(np.max(np.abs(J), axis=1, keepdims=True), 1.0)
        err = np.abs(J - Jfd) / scale
        assert err.max() < 1e-6, (name, trial, np.unravel_index(err.argmax(), err.shape))


def test_series_film_law_against_independent_solve():
    s = Scenario(lubricated=True, defects=())
    k = s.kernel()
    fc_in = s.films()[0]
    K = s.stiffness()["k_in"]
    for delta in (1e-8, 1e-7, 1e-6, 3e-6):
        F, _, _ = k.contact_force("inner", delta, 0.0)
        kf = float(lubrication.k_ehl(fc_in, K * delta ** 1.5))   # film at the dry Hertz load
        ref = brentq(lambda f: (f / K) ** (2 / 3) + f / kf - delta, 0.0, K * delta ** 1.5,
                     xtol=1e-300, rtol=1e-14)
        assert F == pytest.approx(ref, rel=1e-10)
        assert F < K * delta ** 1.5          # the film only adds compliance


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


def test_paper_coupling_mixes_units_as_printed():
    # (K_H + k_EHL) delta^1.5 with K_H in N/mm^1.5, k_EHL in N/mm and delta in mm
    s = Scenario(lubricated=True, defects=(), options=Options(film_coupling="paper",
                                                              ehl="frozen"))
    k = s.kernel()
    p = k.info["film_in"]
    d_mm = 2e-3
    F_mm = (s.stiffness()["k_in"] / 1e3 ** 1.5 + p["k_const"] / 1e3) * d_mm ** 1.5
    assert k.contact_force("inner", d_mm * 1e-3, 0.0)[0] == pytest.approx(F_mm, rel=1e-12)


@settings(max_examples=40, deadline=None)
@given(t=st.floats(0, 1.0), race=st.sampled_from(["inner", "outer"]),
       angle=st.floats(-3.0, 3.0), width=st.floats(0.2e-3, 2.0e-3))
def test_roots_are_positive_exactly_inside_the_window(t, race, angle, width):
    s = Scenario(defects=(Defect(race, width, angle=angle),))
    k = s.kernel()
    g = k.roots(t)
    h = s.defects[0].half_angle(s.bearing)
    th = s.theta0 + s.omega_c * t + 2 * np.pi * np.arange(8) / 8 - angle
    if race == "inner":
        th = th - s.speed * t
    rel = (th + np.pi) % (2 * np.pi) - np.pi
    inside = np.abs(rel) < h
    margin = np.abs(np.abs(rel) - h) > 1e-9
    assert np.all((g[margin] > 0) == inside[margin])


def test_forces_drop_inside_an_outer_defect():
    s = Scenario(defects=(Defect("outer", 0.5e-3, angle=0.0),))
    k = s.kernel()
    y0 = equilibrium(Scenario(defects=()))     # healthy equilibrium
    k.modes = np.zeros((8, 1))
    f_out_healthy = k.forces(0.0, y0)[1][0]
    k.modes = np.array([[1]] + [[0]] * 7)
    f_out_inside = k.forces(0.0, y0)[1][0]
    K = s.stiffness()["k_out"]
    dout = (f_out_healthy / K) ** (2 / 3)
    psi = s.defects[0].psi(s.bearing)
    assert f_out_inside == pytest.approx(K * max(dout - psi, 0) ** 1.5, rel=1e-9, abs=1e-12)
