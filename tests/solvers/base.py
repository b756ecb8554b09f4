"""Checks every solver must pass, subclassed once per solver (tests/solvers/test_*.py)."""
import numpy as np
import pytest

from bearing_cy.defects import Defect
from bearing_cy.kinematics import crossings
from bearing_cy.scenario import Options, Scenario
from bearing_cy.static import equilibrium
from solvers import simulate


class SolverChecks:
    solver = None
    options = {}
    settle_time = 0.25      # s, shaft mode decays as exp(-t / 36 ms)
    event_span = 0.1        # s
    reports_steps = True    # scikit-sundae 1.2 does not expose CVODE's step count

    def run(self, scenario, **kw):
        opts = dict(self.options)
        opts.update(kw.pop("options", {}))
        return simulate(scenario, solver=self.solver, **kw, **opts)

    def test_settles_to_the_static_solution(self):
        # started away from equilibrium, damping on, no defect: the quasi-static ball loads at
        # the final cage angle are reached (MODEL.md D6)
        s = Scenario(defects=())
        y = equilibrium(s)
        y[1] += 3e-6
        y[0] -= 1e-6
        r = self.run(s, duration=0.005, settle=self.settle_time, output_rate=2e4, y0=y)
        t = r.t[-1]
        k = s.kernel()
        k.set_modes_from_geometry(t)
        fi, fo = k.forces(t, equilibrium(s, t))
        loaded = fo > 0.1 * fo.max()
        np.testing.assert_allclose(r.f_out[-1][loaded], fo[loaded], rtol=0.01)
        np.testing.assert_allclose(r.f_in[-1][loaded], fi[loaded], rtol=0.01)

    @pytest.mark.parametrize("race", ["outer", "inner"])
    def test_event_times_are_the_kinematic_crossings(self, race):
        s = Scenario(defects=(Defect(race, 0.5e-3, angle=0.2),))
        r = self.run(s, duration=self.event_span, settle=0.0, output_rate=1e4)
        ref = crossings(s, 0.0, r.t[-1])
        ev = r.events
        assert len(ev) == len(ref["t"]) > 0
        np.testing.assert_allclose(ev.t, ref["t"], rtol=0, atol=1e-9)
        np.testing.assert_array_equal(ev.ball, ref["ball"])
        np.testing.assert_array_equal(ev.kind, ref["kind"])
        assert np.all(ev.race == (0 if race == "inner" else 1))
        assert r.stats["events"] == len(ev)

    def test_outer_defect_entry_unloads_the_ball(self):
        # the paper's rectangle: the full psi appears at the entry and vanishes at the exit
        s = Scenario(options=Options(defect_profile="step"))
        r = self.run(s, duration=0.05, settle=0.0, output_rate=1e4)
        ev = r.events
        assert set(ev.kind) == {-1, 1}
        entries = ev.select(ev.kind == 1)
        assert len(entries) >= 2
        # psi = 4.9 um > the ball's outer Hertz deflection (~3 um): it drops out of contact
        assert np.all(entries.f_out_after < entries.f_out_before)
        exits = ev.select(ev.kind == -1)
        assert np.all(exits.f_out_after >= exits.f_out_before)

    def test_ball_path_force_is_continuous_at_entry_and_exit(self):
        # the ball path (default): psi rises from 0 with zero slope, so the contact force has no
        # jump at the edges; at the centre the trailing edge starts to lift the ball
        s = Scenario(defects=(Defect("outer", 1.0e-3, angle=0.2),))
        r = self.run(s, duration=0.05, settle=0.0, output_rate=1e4)
        ev = r.events
        edge = ev.select(ev.kind != 0)
        assert len(edge) >= 4 and np.sum(ev.kind == 0) >= 2
        np.testing.assert_allclose(edge.f_out_after, edge.f_out_before, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(edge.f_in_after, edge.f_in_before, rtol=1e-9, atol=1e-9)

    def test_result_type(self):
        r = self.run(Scenario(), duration=0.01, settle=0.0, output_rate=1e4)
        assert r.success and r.status >= 0 and isinstance(r.message, str)
        assert r.y.shape == (100, 20) and r.f_in.shape == (100, 8) and r.acc.shape == (100, 2)
        for key in ("steps", "rhs_evals", "jac_evals", "root_evals", "events", "wall_s"):
            assert key in r.stats
        assert r.stats["rhs_evals"] > 0 and r.stats["rhs_evals"] >= r.stats["steps"]
        if self.reports_steps:
            assert r.stats["steps"] > 0
        assert np.all(np.isfinite(r.y))
