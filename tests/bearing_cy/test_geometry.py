"""Geometry, presets and characteristic frequencies against hand calculation."""
import math

import pytest

from bearing_cy.geometry import preset, preset_names


def test_paper_frequencies_at_1500_rpm():
    f = preset("shah2019").frequencies(2 * math.pi * 25.0)
    assert f["bpfo"] == pytest.approx(77.28, abs=0.005)
    assert f["bpfi"] == pytest.approx(122.72, abs=0.005)
    assert f["ftf"] == pytest.approx(9.660, abs=0.001)
    assert f["bsf"] == pytest.approx(52.18, abs=0.01)
    # N_b * FTF is BPFO and BPFO + BPFI = N_b f_r (hand identities)
    assert f["bpfo"] == pytest.approx(8 * f["ftf"], rel=1e-12)
    assert f["bpfo"] + f["bpfi"] == pytest.approx(8 * 25.0, rel=1e-12)


def test_skf6205_multipliers_at_1797_rpm():
    b = preset("skf6205")
    fr = 1797 / 60
    f = b.frequencies(2 * math.pi * fr)
    assert f["bpfo"] / fr == pytest.approx(3.5848, abs=1e-4)
    assert f["bpfi"] / fr == pytest.approx(5.4152, abs=1e-4)
    assert b.n_balls == 9 and b.d == pytest.approx(7.94e-3) and b.D == pytest.approx(39.04e-3)


def test_skf6203_preset():
    b = preset("SKF-6203-2RS")
    assert (b.n_balls, b.d, b.D) == (8, pytest.approx(6.746e-3), pytest.approx(28.5e-3))
    assert "assumed" in b.source


def test_contact_angle_enters_through_d_cos_alpha():
    b = preset("shah2019").with_(contact_angle=math.radians(15))
    g = b.d * math.cos(math.radians(15)) / b.D
    f = b.frequencies(2 * math.pi * 25)
    assert f["bpfo"] == pytest.approx(4 * 25 * (1 - g), rel=1e-12)
    assert f["bpfi"] == pytest.approx(4 * 25 * (1 + g), rel=1e-12)


def test_ball_mass_default_is_a_steel_sphere():
    b = preset("skf6205")
    assert b.m_ball == pytest.approx(7850 * math.pi * 7.94e-3 ** 3 / 6, rel=1e-12)
    assert preset("shah2019").m_ball == 4.49e-3


@pytest.mark.parametrize("changes, field", [
    (dict(d=50e-3), "bearing.D"),              # ball larger than the pitch diameter
    (dict(n_balls=20), "bearing.n_balls"),     # 20 balls of 10 mm do not fit on 45.6 mm
    (dict(r_i=4e-3), "bearing.r_i"),           # groove tighter than the ball
    (dict(clearance=-60e-6), "bearing.clearance"),  # a preload beyond -50 um
    (dict(d=float("nan")), "bearing.d"),
])
def test_bad_geometry_names_field_unit_range(changes, field):
    with pytest.raises(ValueError) as e:
        preset("shah2019").with_(**changes)
    msg = str(e.value)
    assert field in msg and ("range" in msg or "fit" in msg)


def test_unknown_preset():
    with pytest.raises(ValueError, match="unknown preset.*shah2019"):
        preset("nope")
    assert set(preset_names()) == {"shah2019", "skf6205", "skf6203"}
