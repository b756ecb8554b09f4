"""The CVODE driver through the solver API: cross-checks against RK4 and the Python backends."""
import numpy as np
import pytest

from bearing_cy.defects import Defect
from bearing_cy.scenario import Options
from bearing_cy.kinematics import crossings
from bearing_cy.scenario import Scenario
from solvers import SolverError, simulate
from tests.solvers.base import SolverChecks


class TestCvode(SolverChecks):
    solver = "cvode"


class TestCvodeAdams(SolverChecks):
    solver = "cvode"
    options = {"method": "adams"}


def harmonic_amplitudes(r, f0, n=3):
    """Velocity amplitudes (mm/s) at 1..n x f0 in the 1 kHz instrument's spectrum."""
    f, A = r.spectrum(fs=1000.0)
    df = f[1] - f[0]
    return np.array([A[np.abs(f - h * f0) <= 1.01 * df].max() for h in range(1, n + 1)])


@pytest.mark.parametrize("race", ["outer", "inner"])
def test_defect_harmonics_agree_with_rk4_dry(race):
    # the paper's kinematics (slip 0): the default tolerances' margin here (3x BPFI 0.9 %) is
    # issue 19 item 5's; with slip both solvers are compared in tests/solvers/test_slip.py
    s = Scenario(defects=(Defect(race, 0.5e-3),), options=Options(slip=0.0))
    fr = s.frequencies()
    f0 = fr["bpfo"] if race == "outer" else fr["bpfi"]
    a_cv = harmonic_amplitudes(simulate(s, "cvode", duration=0.5, settle=0.2), f0)
    a_rk = harmonic_amplitudes(simulate(s, "rk4", duration=0.5, settle=0.2, dt=1e-6), f0)
    np.testing.assert_allclose(a_cv, a_rk, rtol=0.01)


def test_defect_harmonics_agree_with_rk4_lubricated():
    # with the film element RK4 is accurate at 1e-6 s (1x-3x BPFO equal to 2.5e-7 s to 0.1 %)
    s = Scenario(lubricated=True)
    f0 = s.frequencies()["bpfo"]
    a_cv = harmonic_amplitudes(simulate(s, "cvode", duration=0.5, settle=0.2), f0)
    a_rk = harmonic_amplitudes(simulate(s, "rk4", duration=0.5, settle=0.2, dt=1e-6), f0)
    np.testing.assert_allclose(a_cv, a_rk, rtol=0.01)


@pytest.mark.parametrize("solver, opts", [("sksundae", {}), ("scipy", {"method": "LSODA"}),
                                          ("scipy", {"method": "BDF"})])
def test_python_backends_agree_with_cvode(solver, opts):
    s = Scenario()
    kw = dict(duration=0.03, settle=0.0, output_rate=2e4, rtol=1e-6)
    ref = simulate(s, "cvode", **kw)
    r = simulate(s, solver, **kw, **opts)
    scale = np.ptp(ref.v_h)
    assert np.max(np.abs(r.v_h - ref.v_h)) < 0.01 * scale
    np.testing.assert_allclose(r.events.t, ref.events.t, rtol=0, atol=1e-9)


def test_no_event_missed_over_one_second():
    s = Scenario(defects=(Defect("outer", 0.5e-3, angle=0.1), Defect("inner", 0.3e-3, angle=2.0)))
    r = simulate(s, "cvode", duration=1.0, settle=0.0, output_rate=5e3)
    ref = crossings(s, 0.0, r.t[-1])
    assert len(r.events) == len(ref["t"]) > 400
    np.testing.assert_allclose(r.events.t, ref["t"], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(r.events.defect, ref["defect"])
    np.testing.assert_array_equal(r.events.ball, ref["ball"])


def test_failure_raises_with_the_flag_name():
    with pytest.raises(SolverError) as e:
        simulate(Scenario(), "cvode", duration=0.01, settle=0.0, max_num_steps=5)
    assert e.value.flag == "CV_TOO_MUCH_WORK" and e.value.status == -1
    assert "CV_TOO_MUCH_WORK" in str(e.value)
    part = e.value.result
    assert not part.success and len(part.t) < 200
    r = simulate(Scenario(), "cvode", duration=0.01, settle=0.0, max_num_steps=5,
                 raise_on_failure=False)
    assert r.status == -1 and r.message.startswith("CV_TOO_MUCH_WORK")


@pytest.mark.parametrize("kw, field", [(dict(duration=-1.0), "duration (s)"),
                                       (dict(output_rate=float("nan")), "output_rate (Hz)"),
                                       (dict(settle=-0.1), "settle (s)"),
                                       (dict(solver="euler"), "solver"),
                                       (dict(rtol=-1.0), "rtol")])
def test_bad_arguments_raise_before_any_c_code(kw, field):
    with pytest.raises((ValueError, TypeError)) as e:
        simulate(Scenario(), **{"duration": 0.01, **kw})
    assert field in str(e.value)


def test_save_and_load_round_trip(tmp_path):
    s = Scenario(lubricated=True, defects=(Defect("inner", 1e-3),))
    r = simulate(s, "cvode", duration=0.02, settle=0.0)
    p = tmp_path / "r.npz"
    r.save(p)
    from solvers import Result
    q = Result.load(p)
    assert q.scenario == s and q.solver == "cvode" and q.stats == r.stats
    np.testing.assert_array_equal(q.y, r.y)
    np.testing.assert_array_equal(q.events.t, r.events.t)
    np.testing.assert_array_equal(q.f_out, r.f_out)


@pytest.mark.parametrize("solver", ["cvode", "rk4"])
def test_ctrl_c_stops_a_long_run_cleanly(solver, sigint_raises):
    import _thread
    import threading
    import time
    timer = threading.Timer(0.5, _thread.interrupt_main)
    t0 = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            simulate(Scenario(), solver, duration=100.0, settle=0.0, output_rate=1e3)
        elapsed = time.monotonic() - t0
    finally:
        # disarmed whatever happened: a failing test must not interrupt the rest of the session
        timer.cancel()
        timer.join()
    assert elapsed < 3.0          # stopped within a chunk, not after 100 s
    # nothing is left in a bad state: the next run works
    assert simulate(Scenario(), solver, duration=0.01, settle=0.0).success
