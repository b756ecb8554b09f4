"""CVODE's output='steps' mode (outputs interpolated after each internal step, the reduced
model's default) against the CV_NORMAL mode: the same steps, so the same trajectory to the
interpolation's rounding and the root search's tolerance; the state at ``t`` is the last output
row even though CVODE has stepped beyond it; chunked advances equal one advance."""
import numpy as np

from bearing_cy import Scenario
from bearing_cy.scenario import Options
from bearing_cy.static import equilibrium
from solvers._cvode import CvodeIntegrator
from solvers.options import solver_options


def _integ(k, y0, output):
    o = solver_options("cvode", k)
    o["output"] = output
    return CvodeIntegrator(k, 0.0, y0, **o)


def _case(balls):
    s = Scenario(options=Options(balls=balls))
    k = s.kernel()
    y0 = equilibrium(s, 0.0, k)
    return k, (k.reduce_state(y0) if len(y0) != k.n else y0)


def test_steps_mode_matches_normal_mode_through_events():
    k, y0 = _case("quasistatic")
    grid = np.arange(1, 601) / 20000.0            # 30 ms: several defect events
    a, b = _integ(k, y0, "normal"), _integ(k, y0, "steps")
    Ya, Yb = a.advance(grid), b.advance(grid)
    assert a.status == b.status == 0 and Ya.shape == Yb.shape
    ea, eb = np.asarray(a.events["t"]), np.asarray(b.events["t"])
    assert len(ea) == len(eb) > 2 and np.max(np.abs(ea - eb)) < 1e-9
    scale = np.max(np.abs(Ya), axis=0)
    # rtol 3e-5: the two differ only by where the root search stopped (~1e-14 s)
    assert np.max(np.abs(Ya - Yb) / scale) < 1e-6
    # steps identical up to the root search: within a few
    assert abs(a.stats()["steps"] - b.stats()["steps"]) <= 5
    # fewer root-function evaluations: none at the output times
    assert b.stats()["root_evals"] < a.stats()["root_evals"]


def test_state_at_t_and_chunked_advances():
    k, y0 = _case("quasistatic")
    grid = np.arange(1, 401) / 20000.0
    one = _integ(k, y0, "steps")
    Y1 = one.advance(grid)
    two = _integ(k, y0, "steps")
    Y2 = np.concatenate([two.advance(grid[:123]), two.advance(grid[123:])])
    np.testing.assert_array_equal(Y1, Y2)
    assert one.t == grid[-1]
    np.testing.assert_array_equal(one.y, Y1[-1])


def test_full_model_takes_the_option():
    k, y0 = _case("dynamic")
    grid = np.arange(1, 101) / 20000.0
    a, b = _integ(k, y0, "normal"), _integ(k, y0, "steps")
    Ya, Yb = a.advance(grid), b.advance(grid)
    assert np.max(np.abs(Ya - Yb) / np.max(np.abs(Ya), axis=0)) < 1e-6
