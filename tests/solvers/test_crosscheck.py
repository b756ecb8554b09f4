"""Cross-check backends (solvers.crosscheck): kinematic event times, agreement with RK4, counters,
option checks, failures.

One base class of checks (``BackendChecks``) is subclassed per backend. Each backend integrates
the default scenario once over ``T`` (the run is cached per class) and the checks read it.

Cost (2 cores): the Python right-hand side costs ~5 us per call and the model is stiff, so the
span is short: T = 0.03 s holds 5 defect crossings. Measured for that span at rtol 1e-7,
atol 1e-12: sksundae ~0.25 s (32k RHS), LSODA ~0.5 s (44k RHS), Radau ~3.5 s (123k RHS).
"""
import time

import numpy as np
import pytest

from bearing_cy.kinematics import crossings
from bearing_cy.scenario import Scenario
from bearing_cy.static import equilibrium
from solvers import simulate
from solvers._rk4 import Rk4Integrator
from solvers.crosscheck import ScipyIntegrator, SksundaeIntegrator
from solvers.result import EventLog

T = 0.03            # s; ball 0 leaves the defect at 0.15 ms, balls 7 and 6 enter and leave
N_OUT = 300         # outputs every 1e-4 s
T_SHORT = 0.014     # s; 3 crossings, for the chunked / event-on-output run
TOL = dict(rtol=1e-7, atol=1e-12)
# Velocity agreement with RK4 (dt = 1e-6 s), as a fraction of the housing velocity's
# peak-to-peak over the span. Measured on this span: RK4 at 1e-6 s differs from RK4 at
# 2.5e-7 s by 0.11 %, the adaptive backends at rtol 1e-7 differ from each other by <= 0.03 %
# and from RK4(1e-6) by ~0.1 % (RK4's own error). 1 % keeps a 10x margin over RK4's error
# and still catches a missed or misplaced crossing (a wrong mode over one defect window
# changes the housing response by tens of percent of its peak-to-peak).
V_TOL = 0.01
EVENT_TOL = 1e-9    # s


class Case:
    pass


@pytest.fixture(scope="module")
def case():
    c = Case()
    c.s = Scenario()
    c.kernel = c.s.kernel()
    c.modes0 = c.kernel.modes.copy()
    c.y0 = equilibrium(c.s, 0.0, c.kernel)
    c.nb = c.kernel.nb
    c.iv = 3 + c.nb                          # housing velocity index
    c.grid = T * np.arange(1, N_OUT + 1) / N_OUT
    c.ref = Rk4Integrator(c.kernel, 0.0, c.y0, dt=1e-6).advance(c.grid)
    c.ct = crossings(c.s, 0.0, T)
    c.ct_short = crossings(c.s, 0.0, T_SHORT)
    assert len(c.ct["t"]) >= 2 and len(c.ct_short["t"]) >= 2
    return c


_RUNS = {}


class BackendChecks:
    """Checks shared by every backend; subclasses set ``cls_``, ``options``, ``solver``."""

    cls_ = None
    options = {}
    solver = None           # name for solvers.simulate
    positive = ("steps", "rhs_evals", "jac_evals", "root_evals")
    bad_options = ()        # (option dict, name expected in the message)
    success_prefix = None

    def make(self, kernel, t0, y0, **kw):
        return self.cls_(kernel, t0, y0, **{**self.options, **kw})

    def run(self, case):
        key = type(self).__name__
        if key not in _RUNS:
            integ = self.make(case.kernel, 0.0, case.y0, **TOL)
            w = time.perf_counter()
            Y = integ.advance(case.grid)
            _RUNS[key] = (integ, Y, time.perf_counter() - w)
        return _RUNS[key]

    # (a) event times
    def test_event_times_match_kinematics(self, case):
        integ, Y, _ = self.run(case)
        assert integ.status == 0, integ.message
        ev, ct = integ.events, case.ct
        assert isinstance(ev, EventLog)
        assert len(ev) == len(ct["t"]) >= 2
        assert np.max(np.abs(ev.t - ct["t"])) < EVENT_TOL
        np.testing.assert_array_equal(ev.ball, ct["ball"])
        np.testing.assert_array_equal(ev.defect, ct["defect"])
        np.testing.assert_array_equal(ev.kind, ct["kind"])
        assert np.all(ev.race == 1)                      # the default defect is on the outer race
        assert np.all(np.diff(ev.t) > 0)

    def test_event_forces_jump_the_right_way(self, case):
        ev = self.run(case)[0].events
        # the state is continuous: the inner contact does not see an outer-race flip at once;
        # on the ball path the outer force is continuous at the edges, and at the centre the
        # trailing edge starts to rise under the ball (psi' changes sign): it can only grow
        np.testing.assert_array_equal(ev.f_in_before, ev.f_in_after)
        edge = ev.kind != 0
        assert np.any(edge) and np.any(~edge)
        np.testing.assert_allclose(ev.f_out_after[edge], ev.f_out_before[edge], rtol=1e-9,
                                   atol=1e-9)
        assert np.all(ev.f_out_after[~edge] >= ev.f_out_before[~edge])

    # (b) agreement with the reference integrator
    def test_housing_velocity_matches_rk4(self, case):
        integ, Y, _ = self.run(case)
        assert Y.shape == (N_OUT, case.kernel.n)
        assert np.all(np.isfinite(Y))
        v, vr = Y[:, case.iv], case.ref[:, case.iv]
        p2p = np.ptp(vr)
        assert p2p > 0
        assert np.max(np.abs(v - vr)) < V_TOL * p2p, np.max(np.abs(v - vr)) / p2p
        # displacements too, at the same relative level
        assert np.max(np.abs(Y[:, 1] - case.ref[:, 1])) < V_TOL * np.ptp(case.ref[:, 1])

    # (c) counters
    def test_stats(self, case):
        integ, _, wall = self.run(case)
        st = integ.stats()
        for key in ("steps", "rhs_evals", "jac_evals", "root_evals", "events",
                    "err_test_fails", "newton_fails"):
            assert key in st and isinstance(st[key], int) and st[key] >= 0, key
        for key in self.positive:
            assert st[key] > 0, key
        assert st["events"] == len(integ.events) == len(case.ct["t"])
        assert integ.t == pytest.approx(T, abs=1e-15)
        assert integ.message.startswith(self.success_prefix)
        print(f"\n{type(self).__name__}: {wall:.2f} s wall over {T} s, {st}")

    def test_caller_kernel_untouched(self, case):
        self.run(case)
        np.testing.assert_array_equal(case.kernel.modes, case.modes0)

    def test_chunks_and_events_on_output_times(self, case):
        # outputs exactly at the crossing times, advanced in uneven chunks (restarts at every
        # chunk): same events, same states as the one-call run
        base = case.grid[case.grid <= T_SHORT + 1e-15]
        grid = np.unique(np.concatenate([base, case.ct_short["t"]]))
        integ = self.make(case.kernel, 0.0, case.y0, **TOL)
        parts = [integ.advance(c) for c in np.array_split(grid, 5)]
        Y = np.concatenate(parts)
        assert integ.status == 0, integ.message
        ev = integ.events
        assert len(ev) == len(case.ct_short["t"])
        assert np.max(np.abs(ev.t - case.ct_short["t"])) < EVENT_TOL
        np.testing.assert_array_equal(ev.kind, case.ct_short["kind"])
        Y1 = self.run(case)[1]
        idx = np.searchsorted(grid, base)
        p2p = np.ptp(Y1[:, case.iv])
        assert np.max(np.abs(Y[idx, case.iv] - Y1[:len(base), case.iv])) < 1e-3 * p2p

    def test_advance_edge_cases(self, case):
        integ = self.make(case.kernel, 0.0, case.y0)
        assert integ.advance(np.array([])).shape == (0, case.kernel.n)
        Y = integ.advance([2e-4])                       # one output, past the first event
        assert Y.shape == (1, case.kernel.n) and integ.t == 2e-4 and len(integ.events) == 1
        Y2 = integ.advance([2e-4])                      # the current time: the current state
        np.testing.assert_allclose(Y2[0], Y[0], rtol=0, atol=0)
        with pytest.raises(ValueError, match="increasing"):
            integ.advance([3e-4, 2.5e-4])
        with pytest.raises(ValueError, match="before the current time"):
            integ.advance([1e-4])
        Y3 = integ.advance([3e-4, 4e-4])
        assert Y3.shape == (2, case.kernel.n) and Y3 is not Y2

    def test_simulate_api(self, case):
        r = simulate(solver=self.solver, duration=0.002, settle=0.0, output_rate=20000.0,
                     progress=False, **self.options)
        assert r.success and r.t.shape == (40,) and len(r.events) == 1
        assert abs(r.events.t[0] - case.ct["t"][0]) < EVENT_TOL

    # (d) options
    def test_bad_options(self, case):
        for opts, name in self.bad_options:
            with pytest.raises(ValueError, match=name):
                self.make(case.kernel, 0.0, case.y0, **opts)
        with pytest.raises(TypeError, match="rtol"):
            self.make(case.kernel, 0.0, case.y0, rtol="1e-6")
        with pytest.raises(ValueError, match="y0"):
            self.make(case.kernel, 0.0, case.y0[:-1])
        with pytest.raises(ValueError, match="y0"):
            self.make(case.kernel, 0.0, np.full_like(case.y0, np.nan))
        with pytest.raises(TypeError, match="kernel"):
            self.cls_(None, 0.0, case.y0)


_COMMON_BAD = (({"rtol": 0.0}, "rtol"), ({"rtol": -1e-6}, "rtol"), ({"rtol": 1.5}, "rtol"),
               ({"atol": 0.0}, "atol"), ({"atol": np.ones(3)}, "atol"),
               ({"jacobian": "numeric"}, "jacobian"))


class TestSksundae(BackendChecks):
    cls_ = SksundaeIntegrator
    options = {}
    solver = "sksundae"
    positive = ("rhs_evals", "jac_evals", "root_evals")       # sksundae reports no step count
    success_prefix = "CV_SUCCESS"
    bad_options = _COMMON_BAD + (({"method": "RK45"}, "method"),
                                 ({"max_num_steps": 0}, "max_num_steps"),
                                 ({"max_step": -1.0}, "max_step"),
                                 ({"first_step": -1e-6}, "first_step"),
                                 ({"first_step": 1e-3, "max_step": 1e-4}, "first_step"))

    def test_failure_is_reported(self, case):
        integ = self.make(case.kernel, 0.0, case.y0, max_num_steps=5)
        Y = integ.advance(np.linspace(1e-3, 1e-2, 10))
        assert Y.shape[0] < 10
        assert integ.status < 0
        assert integ.message.startswith("CV_TOO_MUCH_WORK:")
        assert integ.advance([2e-2]).shape == (0, case.kernel.n)

    def test_adams_and_dq_jacobian(self, case):
        for opts in ({"method": "adams"}, {"jacobian": "dq"}):
            integ = self.make(case.kernel, 0.0, case.y0, **opts)
            integ.advance([1e-3])
            assert integ.status == 0 and len(integ.events) == 1
        assert integ.stats()["jac_evals"] == 0                # dq: CVODE's own Jacobian


class ScipyChecks(BackendChecks):
    cls_ = ScipyIntegrator
    solver = "scipy"
    success_prefix = "SCIPY_SUCCESS"
    bad_options = _COMMON_BAD + (({"method": "CVODE"}, "method"),
                                 ({"max_step": 0.0}, "max_step"),
                                 ({"first_step": 0.0}, "first_step"),
                                 ({"first_step": 1e-3, "max_step": 1e-4}, "first_step"))

    def test_failure_is_reported(self, case):
        integ = self.make(case.kernel, 0.0, case.y0)
        integ.advance([1e-4])
        rhs = integ._rhs
        # a right-hand side that turns NaN after 2e-4 s
        integ._rhs = lambda t, y: rhs(t, y) * (np.nan if t > 2e-4 else 1.0)
        Y = integ.advance(np.linspace(1.5e-4, 1e-3, 10))
        assert 1 <= Y.shape[0] < 10 and np.all(np.isfinite(Y))
        assert integ.status < 0
        assert integ.message.startswith("SCIPY_FAILED:")
        assert integ.advance([2e-3]).shape == (0, case.kernel.n)


class TestScipyLSODA(ScipyChecks):
    options = {"method": "LSODA"}


class TestScipyRadau(ScipyChecks):
    options = {"method": "Radau"}


# the checks every solver passes, through the solver API
from tests.solvers.base import SolverChecks  # noqa: E402


class TestSksundaeSolverChecks(SolverChecks):
    solver = "sksundae"
    event_span = 0.05
    reports_steps = False


class TestScipySolverChecks(SolverChecks):
    solver = "scipy"
    options = {"method": "LSODA"}
    event_span = 0.05
