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
    b0 = Scenario(lubricated=True)
    base = b0.film_summary()
    s = Scenario(lubricated=True, lubricant=Lubricant(k_ehl_scale=2.0, c_ehl_scale=0.5))
    for f0, f in zip(b0.films(), s.films()):
        Q = 150.0
        assert lubrication.k_ehl(f, Q) == pytest.approx(2.0 * lubrication.k_ehl(f0, Q), rel=1e-12)
        assert lubrication.c_ehl(f, Q) == pytest.approx(0.5 * lubrication.c_ehl(f0, Q), rel=1e-12)
        # the central film's law: h_c / 2 thick, twice as stiff (its zero stays consistent)
        assert lubrication.h_c(f, Q) == pytest.approx(0.5 * lubrication.h_c(f0, Q), rel=1e-12)
        assert lubrication.k_central(f, Q) == pytest.approx(2 * lubrication.k_central(f0, Q),
                                                            rel=1e-12)
        assert lubrication.h_min(f, Q) == lubrication.h_min(f0, Q)
    # the kernel gets the scaled factors, also when the coefficients are frozen
    fz = Scenario(lubricated=True, lubricant=Lubricant(c_ehl_scale=2.0),
                  options=Options(ehl="frozen")).kernel_params().film_out
    from bearing_cy.static import load_distribution
    qm = load_distribution(b0)["q_max"]              # frozen at Harris' dry Q_max
    assert fz.c_const == pytest.approx(2.0 * float(lubrication.c_ehl(b0.films()[1], qm)),
                                          rel=1e-9)
    assert base["c_ehl_out"] > 0
    assert Scenario.from_json(s.to_json()) == s
    with pytest.raises(ValueError, match="k_ehl_scale"):
        Lubricant(k_ehl_scale=0.0)


def test_central_film_is_hamrock_dowson_by_hand():
    """The film's zero (MODEL.md §6): h_c of bearing_cy.lubrication, and the film element's
    unloaded and loaded thickness in the kernel, against Hamrock-Dowson's central film computed
    by hand from the geometry and the lubricant; 0.55-0.7 um at these loads (MODEL.md)."""
    from tests.conftest import hamrock_dowson_central
    s = Scenario(lubricated=True)
    k = s.kernel()
    q = s.lubricant.q_reg
    for race, fc in zip(("inner", "outer"), s.films()):
        for Q in (0.1, 1.0, 50.0, 150.0, 1000.0):
            ref = float(hamrock_dowson_central(s, race, Q))
            assert float(lubrication.h_c(fc, Q)) == pytest.approx(ref, rel=1e-12)
            # the kernel's table: z(P) = -h_c(P + q_reg)
            assert k.film_compression(race, Q)[0] == pytest.approx(
                -float(hamrock_dowson_central(s, race, Q + q)), rel=1e-7)
        assert 0.5e-6 < float(hamrock_dowson_central(s, race, 150.0)) < 0.75e-6
    # the central film is thicker than the minimum film (h_c / h_min ~ 1.2 here)
    for fc in s.films():
        assert 1.0 < float(lubrication.h_c(fc, 150.0) / lubrication.h_min(fc, 150.0)) < 1.5


def test_lubricated_static_q_max_is_below_dry():
    """The film takes clearance: the static Q_max at 22 kg falls from dry 162.6 N to about
    153 N (docs/model.md), the load spread over a wider zone. With the films' zero at the
    contact (the first implementation's sign) it would rise."""
    from bearing_cy.static import equilibrium
    for cf in (True, False):
        o = Options(centrifugal=cf, slip=0.0)     # the balls at 2 pi i / 8 (no wander)
        dry = Scenario(defects=(), options=o)
        lub = Scenario(defects=(), lubricated=True, options=o)
        q_dry, q_lub = dry.static_q_max(), lub.static_q_max()
        assert q_lub < q_dry - 5.0
        # both carry the same load: the lubricated zone is wider
        for sc in (dry, lub):
            kk = sc.kernel()
            fi, fo = kk.forces(0.0, equilibrium(sc, kernel=kk))
            c = np.cos(2 * np.pi * np.arange(8) / 8)
            Fc = sc.bearing.m_ball * sc.omega_c ** 2 * sc.bearing.D / 2 if cf else 0.0
            own = np.sum((Fc - sc.bearing.m_ball * G * c) * c)
            assert np.dot(fo, c) == pytest.approx(sc.radial_load, rel=1e-9)
            assert np.dot(fi, c) == pytest.approx(sc.radial_load - own, rel=1e-9)
