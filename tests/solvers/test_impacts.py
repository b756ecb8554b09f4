"""Peak contact forces of defect impacts (issue 11): resolved by the fine grid around each
passage, converged across solvers and tolerances, and lower on the ball path than on the
paper's rectangle."""
import numpy as np
import pytest

from bearing_cy import hertz
from bearing_cy.defects import Defect
from bearing_cy.scenario import Options, Scenario
from solvers import Result, simulate
from solvers.impacts import FINE_DT, TAIL, fine_times, merge

KW = dict(duration=0.03, settle=0.05)        # two passages of ball 3 and 4 after settling


@pytest.fixture(scope="module")
def runs():
    s = Scenario(defects=(Defect("outer", 1.5e-3),))
    return {"cvode": simulate(s, "cvode", **KW),
            "cvode 1e-6": simulate(s, "cvode", rtol=1e-6, **KW),
            "rk4 1e-7": simulate(s, "rk4", dt=1e-7, **KW),
            "step": simulate(s.with_(options=Options(defect_profile="step")), "cvode", **KW)}


def test_peak_impact_force_is_converged(runs):
    p = {k: r.impacts["peak_force_n"] for k, r in runs.items()}
    ref = p["rk4 1e-7"]
    assert p["cvode"] == pytest.approx(ref, rel=0.05)
    assert p["cvode 1e-6"] == pytest.approx(ref, rel=0.05)
    assert p["cvode"] == pytest.approx(p["cvode 1e-6"], rel=0.05)
    # an impact, above the static Q_max (162.6 N)
    assert ref > 1.5 * 162.6


def test_path_peak_is_below_the_rectangles(runs):
    path, step = runs["cvode"].impacts, runs["step"].impacts
    assert path["peak_force_n"] < 0.6 * step["peak_force_n"]
    # the rectangle's peak is the force jump at an exit, which the event log holds exactly
    ev = runs["step"].events
    ev = ev.select(ev.t > KW["settle"])
    jump = max(ev.f_out_after.max(), ev.f_in_after.max())
    assert step["peak_force_n"] == pytest.approx(jump, rel=1e-12)


def test_peak_stress_is_the_hertz_pressure_of_the_peak(runs):
    r = runs["cvode"]
    im = r.impacts
    b = r.scenario.bearing
    c = hertz.contact(b, im["race"])
    a, bb = hertz.contact_ellipse(c, im["peak_force_n"], b.e_prime)
    assert im["peak_stress_pa"] == pytest.approx(3 * im["peak_force_n"] / (2 * np.pi * a * bb),
                                                 rel=1e-12)
    # independent check of the ellipse: a sphere on a flat gives a = (3 Q R / (4 E*))^(1/3)
    from dataclasses import replace
    sphere = replace(c, kappa=1.0 + 1e-12, ell_E=np.pi / 2, sum_rho=2 / 0.01)
    a1, b1 = hertz.contact_ellipse(sphere, 100.0, b.e_prime)
    ref = (3 * 100.0 * 0.01 / (4 * b.e_prime / 2)) ** (1 / 3)
    assert a1 == pytest.approx(ref, rel=1e-6) and b1 == pytest.approx(ref, rel=1e-6)


def test_the_fine_grid_resolves_what_the_outputs_miss(runs):
    r = runs["cvode"]
    on_grid = max(r.f_in.max(), r.f_out.max())
    assert r.peak["f"] >= on_grid
    # the fine grid covers every passage after settling, from entry to TAIL after the exit
    s = r.scenario
    ft = fine_times(s, 0.05, 0.08)
    assert np.all(np.diff(ft) > 0) and np.allclose(np.diff(ft).min(), FINE_DT)
    from bearing_cy.kinematics import crossings
    ct = crossings(s, 0.05, 0.08, profile="step")
    for t in ct["t"][ct["kind"] == -1]:
        near = ft[(ft >= t - 1e-5) & (ft <= t + TAIL)]
        assert len(near) > 0.9 * (TAIL + 1e-5) / FINE_DT
    tt, is_out = merge(np.array([0.1, 0.2, 0.3]), np.array([0.15, 0.2 + 1e-13, 0.25]))
    np.testing.assert_array_equal(tt, [0.1, 0.15, 0.2, 0.25, 0.3])
    np.testing.assert_array_equal(is_out, [True, False, True, False, True])


def test_impacts_survive_save_and_load(runs, tmp_path):
    r = runs["cvode"]
    r.save(tmp_path / "r.npz")
    q = Result.load(tmp_path / "r.npz")
    assert q.impacts == r.impacts
    # a streamed lubricated run: the longer state (film forces) and its peak come back
    d = tmp_path / "run"
    lub = r.scenario.with_(lubricated=True)
    s = simulate(lub, "cvode", duration=0.01, settle=0.0, stream_to=d, keep="none")
    q = Result.load(d)
    assert q.y.shape == (200, lub.n_states) == (200, 36) and q.film_out.shape == (200, 8)
    assert q.impacts == s.impacts
    z = q.film_compression("outer")
    # the films' compressions, < 1.5 um; an unloading film (time constant ~2-4 us against
    # ~10 us steps) may undershoot zero by a few tens of nm in the interpolated outputs (no
    # tension: the Hertz compression ignores it, docs/model.md §5)
    assert -5e-8 < z.min() and z.max() < 1.5e-6
