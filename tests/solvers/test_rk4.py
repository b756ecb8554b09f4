"""The fixed-step RK4 reference (the paper's method)."""
from dataclasses import asdict, replace
import numpy as np
import pytest
from scipy.integrate import cumulative_simpson

from bearing_cy._model import Kernel
from bearing_cy.scenario import Options, Rig, Scenario
from bearing_cy.static import equilibrium
from solvers import simulate
from solvers._rk4 import Rk4Integrator
from tests.conftest import energy
from tests.solvers.base import SolverChecks


class TestRk4(SolverChecks):
    solver = "rk4"
    options = {"dt": 1e-6}


def _undamped(omega_c=None, weights=True, slip=0.0):
    s = Scenario(defects=(), rig=Rig(loss_factor=0.0),
                 options=Options(dry_damping="none", weights=weights, slip=slip))
    p = s.kernel_params()
    if omega_c is not None:
        p = replace(p, omega_c=omega_c)
    # released from the static equilibrium of a 30 % larger load: the housing rings, the balls
    # follow it (exciting the balls' own 29 kHz modes directly would show RK4's h^5 numerical
    # dissipation of them instead, ~6e-4 over 0.1 s at 1e-6 s)
    s2 = s.with_(load=1.3 * s.load)
    p2 = replace(s2.kernel_params(), omega_c=p.omega_c)
    y0 = equilibrium(s2, kernel=Kernel(p2))
    return Kernel(p), asdict(p), y0


def test_energy_is_conserved_at_zero_cage_speed():
    k, p, y0 = _undamped(omega_c=0.0)
    t = np.linspace(1e-4, 0.1, 1000)
    Y = np.vstack([y0, Rk4Integrator(k, 0.0, y0, dt=1e-6).advance(t)])
    E, scale = energy(Y, p, np.concatenate([[0.0], t]))
    assert np.ptp(Y[:, 1]) > 5e-6          # the housing really moves (6.8 um peak to peak)
    assert np.max(np.abs(E - E[0])) / scale[0] < 1e-6


@pytest.mark.parametrize("slip", [0.0, 0.01])
def test_energy_balance_with_the_driven_ball_angles(slip):
    # with the cage turning, the energy changes by the work of the driven geometry,
    # int sum_i (dV/dtheta_i) theta_i' dt (MODEL.md §9); the balance closes as RK4 converges.
    # With slip each ball's own rate theta_i'(t) (MODEL.md D13) does the work
    k, p, y0 = _undamped(weights=False, slip=slip)
    resid = []
    for dt in (1e-6, 5e-7):
        n = int(round(0.05 / dt))
        t = np.arange(n + 1) * dt
        Y = np.vstack([y0, Rk4Integrator(k, 0.0, y0, dt=dt).advance(t[1:])])
        th, w = k.ball_angles(t)
        E, scale = energy(Y, p, t, th)
        fi, fo, _ = k.on_grid(t, Y)
        if slip == 0.0:
            np.testing.assert_array_equal(
                th, p["theta0"] + p["omega_c"] * t[:, None] + 2 * np.pi * np.arange(8) / 8)
        sn = np.sin(th)
        P = np.sum(w * (-fi * (Y[:, :1] + 0.5 * p["Pd"]) * sn + fo * Y[:, 1:2] * sn), 1)
        W = cumulative_simpson(P, x=t, initial=0.0)
        assert np.max(np.abs(E - E[0])) / scale[0] > 1e-2     # the driven work is not small
        resid.append(np.max(np.abs(E - E[0] - W)) / scale[0])
    assert resid[1] < 1e-4
    assert resid[0] / resid[1] > 16          # at least fourth order (measured ~29, h^5)


def test_fourth_order_convergence():
    k, p, y0 = _undamped(omega_c=0.0, weights=False)
    # the undamped balls ring at ~29 kHz: omega dt = 0.18 at 1e-6 s, in the asymptotic range
    T = np.array([2e-3])
    ref = Rk4Integrator(k, 0.0, y0, dt=3.125e-8).advance(T)[0]
    err = [np.linalg.norm(Rk4Integrator(k, 0.0, y0, dt=dt).advance(T)[0][:12] - ref[:12])
           for dt in (1e-6, 5e-7, 2.5e-7)]
    ratios = np.array(err[:-1]) / np.array(err[1:])
    assert np.all(np.abs(ratios - 16) < 2), ratios


def test_film_element_is_stable_at_1e_6_s():
    """The film element's fastest time constant c/(k + K_H') stays above 0.8 us (film
    coefficients at P + q_reg), so RK4 at the paper's 1e-6 s is stable and accurate on it."""
    from bearing_cy.scenario import Options
    # slip 0: the stability of the law, whatever the kinematics
    s = Scenario(lubricated=True, defects=(), options=Options(slip=0.0))
    v = {dt: simulate(s, solver="rk4", duration=0.05, settle=0.05, output_rate=1e4,
                      dt=dt).v_h for dt in (1e-6, 2.5e-7)}
    conv = np.ptp(v[2.5e-7])
    assert np.max(np.abs(v[1e-6] - v[2.5e-7])) < 0.01 * conv


def test_outputs_interpolate_inside_steps():
    s = Scenario(defects=())
    k = s.kernel()
    y0 = equilibrium(s)
    a = Rk4Integrator(k, 0.0, y0, dt=1e-6).advance(np.array([1e-3, 1.0005e-3, 1.001e-3]))
    b = Rk4Integrator(k, 0.0, y0, dt=5e-7).advance(np.array([1e-3, 1.0005e-3, 1.001e-3]))
    # cubic Hermite inside a step: positions to 1e-4 of their size, velocities to 1e-3
    np.testing.assert_allclose(a[:, :10], b[:, :10], rtol=0, atol=1e-4 * np.max(np.abs(b[:, :10])))
    np.testing.assert_allclose(a[:, 10:], b[:, 10:], rtol=0, atol=1e-3 * np.max(np.abs(b[:, 10:])))


def test_bad_input():
    s = Scenario()
    k = s.kernel()
    y0 = equilibrium(s)
    with pytest.raises(ValueError, match=r"dt \(s\)"):
        Rk4Integrator(k, 0.0, y0, dt=0.0)
    bad = y0.copy()
    bad[3] = np.nan
    with pytest.raises(ValueError, match="finite"):
        Rk4Integrator(k, 0.0, bad)
    with pytest.raises(ValueError, match="length 20"):
        Rk4Integrator(k, 0.0, y0[:5])
