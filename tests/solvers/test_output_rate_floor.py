"""The output-rate floor (issue 14, finding 7, deliverable 4; derivation in bearing_cy/rates.py).

RK4 takes the same fixed 1 us steps whatever the output rate (outputs come from each step's
cubic Hermite interpolant), so runs at different rates sample the *same* trajectory: what
differs between their 1 kHz spectra is aliasing alone, not solver noise."""
import math

import numpy as np
import pytest

from bearing_cy import Options, Scenario
from bearing_cy.signals.spectra import amplitude_spectrum
from bearing_cy.rates import output_rate_floor
from solvers import simulate

DT = 1e-6


def _rate_at_least(f):
    """f rounded up to 100 Hz (a ratio to 1 kHz that decimate_to takes exactly)."""
    return 100.0 * math.ceil(f / 100.0)


def _spectrum_1k(s, rate):
    r = simulate(s, "rk4", duration=0.6, settle=0.1, output_rate=rate, dt=DT, progress=False)
    _, v = r.sensor("velocity", 1000.0)
    return amplitude_spectrum(v * 1e3, 1000.0)[1]


def _rel(a, ref):
    return float(np.linalg.norm(a - ref) / np.linalg.norm(ref))


@pytest.mark.parametrize("scenario", [Scenario(), Scenario(bearing="skf6205")],
                         ids=["default", "skf6205"])
def test_1khz_spectrum_unchanged_from_the_floor_up_to_20khz(scenario):
    fl = output_rate_floor(scenario)
    assert fl.reason == "carried" and 1e4 < fl.floor < 2e4
    floor = _rate_at_least(fl.floor)
    assert fl.floor <= floor < 2e4
    ref = _spectrum_1k(scenario, 20000.0)
    at_floor = _spectrum_1k(scenario, floor)
    err = _rel(at_floor, ref)
    print(f"floor {fl.floor:.0f} Hz (run at {floor:.0f}): 1 kHz spectrum {100 * err:.3f} % "
          f"from 20 kHz")
    assert err <= 0.01
    assert float(np.max(np.abs(at_floor - ref))) <= 0.01 * ref.max()
    # and the floor is not far above what is needed: at 0.3 x the floor aliasing already moves
    # the spectrum by more than 1 % (at 0.4 x, with the centrifugal force and slip on, the
    # smoother 6205 signal is at 0.89 %: too close to call)
    below = _spectrum_1k(scenario, _rate_at_least(0.3 * fl.floor))
    assert _rel(below, ref) > 0.01


def test_the_reported_aliasing_case_is_below_the_floor():
    """Finding 7: 1500 Hz passed validation and gave a velocity RMS of 5.00 mm/s against 1.77 at
    20 kHz; 2 kHz gave 2.20. Both are far below the floor."""
    fl = output_rate_floor(Scenario())
    assert 1500.0 < 2000.0 < fl.floor / 5


def test_grounded_housing_needs_a_far_higher_rate():
    """The printed model's grounded housing rings up to ~100 kHz: its floor is above 100 kHz,
    and 20 kHz samples (the default) are wrong at 1 kHz by far more than 1 %."""
    s = Scenario(options=Options(housing="grounded"))
    fl = output_rate_floor(s)
    assert fl.floor > 1e5
    r = simulate(s, "rk4", duration=0.3, settle=0.05, output_rate=2e5, dt=DT, progress=False)
    v = r.v_h
    from bearing_cy.signals.spectra import decimate_to
    fine = amplitude_spectrum(decimate_to(v, 2e5, 1000.0) * 1e3, 1000.0)[1]
    coarse = amplitude_spectrum(decimate_to(v[9::10], 2e4, 1000.0) * 1e3, 1000.0)[1]
    assert _rel(coarse, fine) > 0.5
