"""output_rate="auto": the first round rate at or above the scenario's alias-free floor, for the
API, the CLI and the sweeps alike (a lubricated 1.5 mm inner-race case used to be refused by the
CLI at its 20 kHz default)."""
import warnings

import pytest

from bearing_cy import Defect, Options, Scenario
from bearing_cy.signals.spectra import decimation_factors
from bearing_cy.rates import AUTO_RATES, auto_output_rate, output_rate_floor
from solvers import AliasingWarning, resolve_output_rate, simulate

# the paper's choice, no centrifugal force: the unloaded balls fly across the clearance and ring
# on their contacts at tens of kHz (with it they ride the outer race: 6.8 kHz carried)
STIFF = Scenario(lubricated=True, defects=(Defect("inner", 1.5e-3),),
                 options=Options(centrifugal=False))


@pytest.mark.parametrize("s", [Scenario(), STIFF, Scenario(bearing="skf6205", speed=30.0)],
                         ids=["default", "lubricated inner 1.5 mm no centrifugal", "skf6205 287 rpm"])
def test_auto_is_the_first_round_rate_at_or_above_the_floor(s):
    floor = output_rate_floor(s).floor
    r = auto_output_rate(s)
    assert r >= floor and r in AUTO_RATES
    assert all(a < floor for a in AUTO_RATES if a < r)     # nothing smaller would do
    decimation_factors(r, 1000.0)                          # the instrument is reachable
    assert resolve_output_rate(s, "auto") == r


def test_the_default_case_stays_at_20_khz_and_a_stiff_one_goes_higher():
    assert auto_output_rate(Scenario()) == AUTO_RATES[0] == 20e3
    assert output_rate_floor(STIFF).floor > 20e3 and auto_output_rate(STIFF) > 20e3


def test_simulate_defaults_to_auto_without_an_aliasing_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error", AliasingWarning)
        r = simulate(STIFF, duration=0.01, settle=0.01, progress=False)
    assert r.fs == pytest.approx(auto_output_rate(STIFF), rel=1e-9)   # fs from the time grid
    with pytest.warns(AliasingWarning):
        simulate(STIFF, duration=0.01, settle=0.01, output_rate=20e3, progress=False)


@pytest.mark.parametrize("bad", ["fast", "", 50.0 + 0j])
def test_a_rate_that_is_neither_a_number_nor_auto_is_refused(bad):
    with pytest.raises((ValueError, TypeError), match="output_rate"):
        resolve_output_rate(Scenario(), bad)


def test_sweep_cases_hold_the_rate_they_run_at():
    from studies.cases import build_case
    s, run = build_case({"race": "inner", "width_mm": 1.5, "lubricated": True,
                         "centrifugal": False})
    assert run["output_rate"] == auto_output_rate(s) > 20e3
    _, run = build_case({"output_rate": 40e3})
    assert run["output_rate"] == 40e3
