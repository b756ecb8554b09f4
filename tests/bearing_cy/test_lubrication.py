"""Film thickness, stiffness and damping (MODEL.md §5-6)."""
import numpy as np
import pytest

from bearing_cy import lubrication
from bearing_cy.scenario import G, Options, Scenario


@pytest.fixture(scope="module")
def films():
    return Scenario(load=22 * G, lubricated=True, options=Options(weights=False)).films()


def test_entrainment_velocity():
    s = Scenario()
    assert lubrication.entrainment_velocity(s.bearing, s.speed) == pytest.approx(1.698, rel=1e-3)


def test_hamrock_dowson_at_qmax(films):
    fi, fo = films
    assert lubrication.h_min(fi, 149.1) == pytest.approx(0.455e-6, rel=5e-3)
    assert lubrication.h_min(fo, 149.1) == pytest.approx(0.554e-6, rel=5e-3)
    assert lubrication.film_lambda(fi, 149.1) == pytest.approx(4.1, rel=0.02)
    assert lubrication.film_lambda(fo, 149.1) == pytest.approx(5.0, rel=0.02)


def test_hamrock_dowson_formula_directly(films):
    # the textbook formula evaluated here, independent of the factorised coefficients
    s = Scenario()
    b = s.bearing
    ci = s.contacts()[0]
    Ep = b.e_prime
    u = (b.D ** 2 - b.d ** 2) * s.speed / (4 * b.D)
    U, Gm, W = 0.1 * u / (Ep * ci.R_x), 2e-8 * Ep, 149.1 / (Ep * ci.R_x ** 2)
    k = 1.0339 * (ci.R_y / ci.R_x) ** 0.636
    h = 3.63 * ci.R_x * U ** 0.68 * Gm ** 0.49 * W ** -0.073 * (1 - np.exp(-0.68 * k))
    assert lubrication.h_min(films[0], 149.1) == pytest.approx(h, rel=1e-12)


def test_film_stiffness_and_damping_reference_values(films):
    fi, fo = films
    assert lubrication.k_ehl(fi, 149.1) / 1e3 == pytest.approx(2.1e6, rel=0.03)   # N/mm
    assert lubrication.k_ehl(fo, 149.1) / 1e3 == pytest.approx(1.8e6, rel=0.03)
    assert lubrication.c_ehl(fi, 149.1) / 1e3 == pytest.approx(9.9, rel=0.03)     # N s/mm
    assert lubrication.c_ehl(fo, 149.1) / 1e3 == pytest.approx(4.9, rel=0.03)


def test_coefficients_vanish_with_the_load(films):
    for f in films:
        q = np.array([1e-6, 1e-3, 1.0, 100.0])
        k = lubrication.k_ehl(f, q)
        c = lubrication.c_ehl(f, q)
        assert np.all(np.diff(k) > 0) and np.all(np.diff(c) > 0)
        assert k[0] < 1e-6 * k[-1] and c[0] < 1e-6 * c[-1]


def test_regression_scales_multiply_film_stiffness_and_damping_only():
    from bearing_cy.scenario import Lubricant
    base = Scenario(lubricated=True).film_summary()
    s = Scenario(lubricated=True, lubricant=Lubricant(k_ehl_scale=2.0, c_ehl_scale=0.5))
    f = s.film_summary()
    for tag in ("in", "out"):
        assert f[f"k_ehl_{tag}"] == pytest.approx(2.0 * base[f"k_ehl_{tag}"], rel=1e-12)
        assert f[f"c_ehl_{tag}"] == pytest.approx(0.5 * base[f"c_ehl_{tag}"], rel=1e-12)
        assert f[f"h_min_{tag}"] == base[f"h_min_{tag}"]
    # the kernel gets the scaled factors, also when the coefficients are frozen
    fz = Scenario(lubricated=True, lubricant=Lubricant(c_ehl_scale=2.0),
                  options=Options(ehl="frozen")).kernel_params()["film_out"]
    assert fz["c_const"] == pytest.approx(2.0 * base["c_ehl_out"], rel=1e-9)
    assert Scenario.from_json(s.to_json()) == s
    with pytest.raises(ValueError, match="k_ehl_scale"):
        Lubricant(k_ehl_scale=0.0)
