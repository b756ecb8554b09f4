"""The cost estimate of a run (issue 14, findings 4-6): samples, memory kept, disk streamed and
integrator steps are counted from the inputs by hand here, and a run above a limit is refused
with the number and the limit before anything is integrated."""
import math

import pytest

from bearing_cy import Scenario
from bearing_cy.plumbing.limits import LIMITS, TooLargeError, check_limit, grid_size
from solvers.cost import ADAPTIVE_STEPS_PER_S, check_run, estimate_run


def test_estimate_counts_by_hand():
    s = Scenario()                                    # 8 balls: n = 2 (2 + 8) = 20 states
    c = estimate_run(s, "rk4", duration=0.5, settle=0.1, output_rate=1e4)
    assert c.samples == 5000
    assert c.row_bytes == 8 * (1 + 20 + 16 + 2)       # t, y, f_in, f_out, two accelerations
    assert c.memory == 2 * 5000 * 312 and c.disk == 5000 * 312
    assert c.steps == 600000 and c.steps_exact        # 0.6 s / 1e-6 s
    lub = estimate_run(Scenario(lubricated=True), "rk4", duration=0.5, settle=0.1,
                       output_rate=1e4)
    assert lub.steps == 0.6 / 2.5e-7                  # the lubricated default step
    cv = estimate_run(s, "cvode", duration=0.5, settle=0.1, output_rate=1e4, keep="none")
    assert cv.steps == pytest.approx(0.6 * ADAPTIVE_STEPS_PER_S) and not cv.steps_exact
    assert cv.memory == 0                             # streamed: nothing kept


@pytest.mark.parametrize("kw, name, parts", [
    # finding 5: 1e4 s at 10 MHz: 1e11 samples
    (dict(duration=1e4, settle=0.2, output_rate=1e7), "samples",
     ["duration * output_rate", "1e+11 samples", "limit is 1e+09 samples", "allow_large"]),
    # finding 6: RK4 at 1e-15 s: 5e13 steps
    (dict(solver="rk4", duration=0.05, settle=0.0, output_rate=2e4, dt=1e-15), "steps",
     ["RK4 steps", "5e+13 steps", "limit is 2e+08 steps"]),
    # finding 6: a 10000 s settle with CVODE
    (dict(duration=1.0, settle=1e4, output_rate=2e4), "steps",
     ["cvode steps", "10001 s", "1e+09 steps", "limit is 2e+08 steps"]),
    # memory kept in full: 2000 s at 100 kHz (2e8 samples of 312 bytes, twice)
    (dict(duration=2000.0, settle=0.0, output_rate=1e5, solver="rk4", dt=1e-5), "memory",
     ["memory kept", "2e+08 samples", "GiB", "stream_to DIR keeps nothing in memory"]),
])
def test_refused_with_the_number_and_the_limit(kw, name, parts):
    solver = kw.pop("solver", "cvode")
    c = estimate_run(Scenario(), solver, **kw)
    with pytest.raises(TooLargeError) as e:
        check_run(c)
    assert e.value.name == name and e.value.value > e.value.limit == LIMITS[name]
    for p in parts:
        assert p in str(e.value), (p, str(e.value))
    assert isinstance(e.value, ValueError)            # the CLI's exit status 2


def test_allow_large_lifts_the_limits_but_not_the_disk(tmp_path):
    c = estimate_run(Scenario(), "rk4", duration=2000.0, settle=0.0, output_rate=1e5, dt=1e-5)
    assert check_run(c, allow_large=True) is c
    streamed = estimate_run(Scenario(), "cvode", duration=1e4, settle=0.0, output_rate=1e7 / 10,
                            keep="none")
    with pytest.raises(TooLargeError, match="free"):
        check_run(streamed, allow_large=True, stream_to=tmp_path / "run")   # 3.1e12 bytes


def test_cli_names_are_used_in_messages():
    c = estimate_run(Scenario(), "rk4", duration=0.05, settle=0.0, output_rate=2e4, dt=1e-15)
    with pytest.raises(TooLargeError, match=r"\(--settle \+ --duration\) / --dt"):
        check_run(c, names={"duration": "--duration", "settle": "--settle", "dt": "--dt"})


def test_harmonic_count_is_capped():
    """Finding 4: at 1e-6 rpm, 500 Hz would hold ~1e10 BPFO harmonics (a hang, then a
    MemoryError); at 1 rpm the labels read "1941xBPFO". The band builder stops at its cap."""
    from bearing_cy.signals.spectra import MAX_HARMONICS, spectrum_bands
    for rpm in (1e-6, 1.0):
        f = Scenario(speed=rpm * 2 * math.pi / 60).frequencies()
        assert 500.0 / f["bpfo"] > 1e3
        bands = spectrum_bands(f, 500.0)
        top = max(int(b.label.split("x")[0]) for b in bands if b.family == "BPFO")
        assert top <= MAX_HARMONICS == 50 and len(bands) < 5 * MAX_HARMONICS * 5


def test_grid_is_counted_before_it_is_built():
    axes = {f"a{i}": list(range(30)) for i in range(6)}              # 7.3e8 cases
    n = grid_size(axes)
    assert n == 30 ** 6
    with pytest.raises(TooLargeError, match="7.29e\\+08 cases.*limit is 1e\\+04 cases"):
        check_limit("cases", n, "the grid")
    with pytest.raises(TooLargeError, match="even with --allow-large the ceiling is 1e\\+06"):
        check_limit("cases", n, "the grid", allow_large=True)
    assert check_limit("cases", 5e4, "the grid", allow_large=True) == 5e4
