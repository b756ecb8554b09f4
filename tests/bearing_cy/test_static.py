"""Static load distribution (MODEL.md §4) and the static equilibrium of the dynamic model."""
import numpy as np
import pytest

from bearing_cy.scenario import G, Options, Scenario
from bearing_cy.static import equilibrium, load_distribution


@pytest.mark.parametrize("kg, qmax, zone", [(12, 89.6, 115), (22, 149.1, 126), (32, 206.8, 133)])
def test_without_weights(kg, qmax, zone):
    d = load_distribution(Scenario(load=kg * G, options=Options(weights=False)))
    assert d["q_max"] == pytest.approx(qmax, rel=0.01)
    assert d["load_zone_deg"] == pytest.approx(zone, rel=0.01)


@pytest.mark.parametrize("kg, qmax", [(0, 22.8), (12, 103.7), (22, 162.6), (32, 220.0)])
def test_with_weights(kg, qmax):
    d = load_distribution(Scenario(load=kg * G))
    assert d["q_max"] == pytest.approx(qmax, rel=0.01)
    assert d["radial_load"] == pytest.approx((kg + 0.5 + 1.82) * G, rel=1e-12)


def test_distribution_balances_the_load():
    d = load_distribution(Scenario())
    assert np.sum(d["ball_loads"] * np.cos(d["theta"])) == pytest.approx(d["radial_load"], rel=1e-10)


@pytest.mark.parametrize("lub", [False, True])
def test_equilibrium_is_a_rest_point(lub):
    s = Scenario(defects=(), lubricated=lub)
    k = s.kernel()
    y0 = equilibrium(s)
    dy = k.rhs(0.0, y0)
    fi, fo = k.forces(0.0, y0)
    # accelerations vanish: forces balance to round-off relative to the load
    assert np.max(np.abs(dy[10:12])) * 1.8 < 1e-9 * s.radial_load
    assert np.max(np.abs(dy[12:])) * s.bearing.m_ball < 1e-9 * s.radial_load
    # the hanging housing passes the whole load through the balls (at their angles, slip on)
    c = np.cos(k.ball_angles(0.0)[0])
    assert np.sum(fo * c) == pytest.approx(s.radial_load, rel=1e-9)


def test_equilibrium_matches_harris_when_dry_and_weightless():
    # no ball gravity or centrifugal force, no defect: each ball carries Q = K <delta>^1.5
    # with the combined K, at the paper's ball positions (slip 0), where Harris' distribution
    # is taken
    s = Scenario(defects=(), options=Options(weights=False, centrifugal=False, slip=0.0))
    fi, fo = s.kernel().forces(0.0, equilibrium(s))
    d = load_distribution(s)
    np.testing.assert_allclose(fo, d["ball_loads"], rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(fi, d["ball_loads"], rtol=1e-6, atol=1e-9)


def test_grounded_housing_leaves_the_bearing_unloaded():
    # MODEL.md D1: the printed K_h ties the housing to ground in parallel with the bearing
    s = Scenario(defects=(), options=Options(housing="grounded"))
    y0 = equilibrium(s)
    fi, fo = s.kernel().forces(0.0, y0)
    hanging = load_distribution(Scenario(defects=()))["q_max"]
    # what remains is the balls' own forces: the centrifugal m_b omega_c^2 D / 2 (0.377 N)
    # and the weight (4.49 g -> 0.044 N)
    b = s.bearing
    own = b.m_ball * s.omega_c ** 2 * b.D / 2 + b.m_ball * 9.80665
    assert fo.max() < 1.01 * own and fo.max() < 3e-3 * hanging
    assert y0[1] == pytest.approx(-s.radial_load / s.rig.K_h, rel=1e-3)
