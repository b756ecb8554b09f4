"""Hertz constants against MODEL.md §3 (exact elliptic integrals) and Hamrock-Brewe."""
import pytest

from bearing_cy.geometry import preset
from bearing_cy.hertz import N_MM15, combined_stiffness, contact, contact_hamrock_brewe


@pytest.fixture(scope="module")
def b():
    return preset("shah2019")


def test_inner_contact(b):
    c = contact(b, "inner")
    assert c.sum_rho * 1e-3 == pytest.approx(0.25698, rel=1e-4)   # 1/mm
    assert c.f_rho == pytest.approx(0.94415, rel=1e-4)
    assert c.kappa == pytest.approx(9.712, rel=1e-3)
    assert c.delta_star == pytest.approx(0.5928, rel=1e-3)
    assert c.K / N_MM15 == pytest.approx(9.31e5, rel=5e-3)


def test_outer_contact(b):
    c = contact(b, "outer")
    assert c.sum_rho * 1e-3 == pytest.approx(0.16788, rel=1e-4)
    assert c.f_rho == pytest.approx(0.87409, rel=1e-4)
    assert c.kappa == pytest.approx(5.772, rel=1e-3)
    assert c.delta_star == pytest.approx(0.7163, rel=1e-3)
    assert c.K / N_MM15 == pytest.approx(8.68e5, rel=5e-3)


def test_combined(b):
    K = combined_stiffness(contact(b, "inner").K, contact(b, "outer").K)
    assert K / N_MM15 == pytest.approx(3.18e5, rel=5e-3)
    assert K == pytest.approx(1.00e10, rel=5e-3)


def test_harris_steel_shortcut(b):
    # for steel K = 2.15e5 sum_rho^-1/2 delta*^-3/2 (N, mm) (Harris)
    for race in ("inner", "outer"):
        c = contact(b, race)
        harris = 2.15e5 * (c.sum_rho * 1e-3) ** -0.5 * c.delta_star ** -1.5
        assert c.K / N_MM15 == pytest.approx(harris, rel=1e-2)


@pytest.mark.parametrize("name", ["shah2019", "skf6205", "skf6203"])
@pytest.mark.parametrize("race", ["inner", "outer"])
def test_hamrock_brewe_within_2_percent(name, race):
    bb = preset(name)
    assert contact_hamrock_brewe(bb, race).K == pytest.approx(contact(bb, race).K, rel=0.02)
