"""Bearing-level stiffness and damping (MODEL.md D4, §6), the rigid hanger (D10) and the modal
rig damping (D12), held against independent references: the quasi-static series of each ball's
two contacts, and two-mass models of the rig."""
import math

from dataclasses import replace

import numpy as np
import pytest

from bearing_cy import lubrication
from bearing_cy.scenario import G, Options, Scenario
from bearing_cy.static import equilibrium

BETA = 1e-5       # s, Kraemer's value, the D4 default


def ball_series(s, t=0.0):
    """Radial stiffness and damping of the healthy bearing from its balls at rest: each ball's
    inner and outer contacts in series (the ball's inertia is nothing at w -> 0), projected on
    X. Each contact is its static tangent k (Hertz K_H' = 1.5 K^(2/3) Q^(1/3), in series with
    the film's tangent when lubricated: -dP/dh_c = Q / (0.067 h_c(Q)) at Q = F + q_reg for the
    central film, k_EHL(F + q_reg) for the regression) with damping beta k (+ the film's
    c_eff = c_EHL (K_H' / (K_H' + k_f))^2)."""
    # at the paper's ball positions (slip 0), as Scenario.bearing_damping takes them
    h = s.with_(defects=(), options=replace(s.options, slip=0.0))
    k = h.kernel()
    y = equilibrium(h, t, k)
    fi, fo = k.forces(t, y)
    nb = k.nb
    c = np.cos(h.theta0 + h.omega_c * t + 2 * np.pi * np.arange(nb) / nb)
    q = h.lubricant.q_reg
    K_R = 0.0
    C_R = 0.0
    for i in range(nb):
        ks, cs = [], []
        for r, F in enumerate((fi[i], fo[i])):
            Kc = h.contacts()[r].K
            kh = 1.5 * Kc ** (2 / 3) * F ** (1 / 3)
            if h.film_element and F > 0:
                fc = h.films()[r]
                if h.options.film_stiffness == "central_film":
                    kf = (F + q) / (0.067 * float(lubrication.h_c(fc, F + q)))
                else:
                    kf = float(lubrication.k_ehl(fc, F + q))
                cf = float(lubrication.c_ehl(fc, F + q))
                kt = kh * kf / (kh + kf)
                ct = BETA * kt + cf * (kh / (kh + kf)) ** 2
            else:
                kt, ct = kh, BETA * kh
            ks.append(kt)
            cs.append(ct)
        if min(ks) <= 0:
            continue
        a, b = ks
        K_R += a * b / (a + b) * c[i] ** 2
        C_R += (cs[0] * b ** 2 + cs[1] * a ** 2) / (a + b) ** 2 * c[i] ** 2
    return K_R, C_R


def two_mass(s, k_r, c_r):
    """Eigenvalues of the shaft (M_s on K_s, C_s) and the housing (M_h) on the bearing
    (k_r, c_r): [shaft-and-housing mode, housing-on-bearing mode], each (f Hz, zeta)."""
    Ms, Mh, Ks = s.rig.M_s, s.housing_mass, s.rig.K_s
    Cs, _ = s.structural_damping()
    M = np.diag([Ms, Mh])
    K = np.array([[Ks + k_r, -k_r], [-k_r, k_r]])
    C = np.array([[Cs + c_r, -c_r], [-c_r, c_r]])
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    lam = np.linalg.eigvals(A)
    lam = sorted(lam[lam.imag > 0], key=abs)
    return [(abs(x) / (2 * np.pi), -x.real / abs(x)) for x in lam]


@pytest.mark.parametrize("lub", [False, True])
@pytest.mark.parametrize("kg", [12, 22, 32])
def test_radial_stiffness_and_damping_match_the_balls_in_series(lub, kg):
    s = Scenario(lubricated=lub, load=kg * G)
    d = s.bearing_damping()
    K_R, C_R = ball_series(s)
    assert d["k_radial"] == pytest.approx(K_R, rel=1e-4)
    assert d["c_radial"] == pytest.approx(C_R, rel=1e-3)
    if not lub:
        # every contact's damping is beta times its stiffness: so is the bearing's
        assert d["c_radial"] / d["k_radial"] == pytest.approx(BETA, rel=1e-9)
    else:
        # the film adds a little (MODEL.md §6: lubrication hardly changes the damping)
        assert 0 < d["c_radial"] - BETA * d["k_radial"] < 0.05 * d["c_radial"]
    # Kraemer's (0.25 ... 2.5) 1e-5 s x stiffness, and of the order of Mitsuya's
    # 0.15-0.35 N s/mm on a 6200 (ours: 0.54-0.73 N s/mm on this larger bearing)
    assert 0.25e-5 <= d["c_radial"] / d["k_radial"] <= 2.5e-5
    assert 0.1 < d["c_radial"] * 1e-3 < 1.0
    # the housing-on-bearing mode of the two-mass rig with these bearing numbers
    f, zeta = two_mass(s, d["k_radial"], d["c_radial"])[1]
    assert d["f_housing"] == pytest.approx(f, rel=0.01)
    assert d["zeta_housing"] == pytest.approx(zeta, rel=0.03)
    assert 0.02 < d["zeta_housing"] < 0.06           # Mitsuya: 2-4 %


def test_bearing_damping_follows_beta():
    d1 = Scenario().bearing_damping()
    d2 = Scenario(options=Options(dry_damping_value=2e-5)).bearing_damping()
    assert d2["k_radial"] == pytest.approx(d1["k_radial"], rel=1e-12)
    assert d2["c_radial"] == pytest.approx(2 * d1["c_radial"], rel=1e-9)
    assert d2["zeta_housing"] > 1.8 * d1["zeta_housing"]


@pytest.mark.parametrize("kg", [12, 22, 32])
def test_rigid_hanger_adds_its_mass_to_the_housing(kg):
    """D10: the hanger and the weights move with the housing. MODEL.md's 204 / 160 / 136 Hz
    are the rigid-bearing estimate sqrt(K_s / (M_s + M_h + m_hanger + m)); with the bearing's
    own compliance (54-73 N/um, only 2-3 K_s) the shaft-and-housing mode of the model sits
    lower, where the two-mass rig puts it."""
    s = Scenario(load=kg * G, defects=(), options=Options(hanger="rigid"))
    assert s.housing_mass == pytest.approx(1.82 + 0.5 + kg, rel=1e-12)
    assert s.radial_load == Scenario(load=kg * G).radial_load           # the same force
    rigid = math.sqrt(s.rig.K_s / (s.rig.M_s + s.housing_mass)) / (2 * math.pi)
    assert rigid == pytest.approx({12: 204, 22: 160, 32: 136}[kg], abs=1.0)
    k = s.kernel()
    kk = k.copy()
    kk.set_modes_from_geometry(0.0)
    lam = np.linalg.eigvals(kk.jac(0.0, equilibrium(s)))
    f = np.sort(np.abs(lam[lam.imag > 2 * np.pi * 50])) / (2 * np.pi)
    d = s.bearing_damping()
    f2 = two_mass(s, d["k_radial"], d["c_radial"])
    assert f[0] == pytest.approx(f2[0][0], rel=0.005)
    assert f[0] < 0.9 * rigid
    # the pure force (default) leaves the mode near 430 Hz
    f_force = np.sort(np.abs(np.linalg.eigvals(Scenario(load=kg * G, defects=()).kernel().jac(
        0.0, equilibrium(Scenario(load=kg * G, defects=())))))) / (2 * np.pi)
    assert np.any(np.abs(f_force - 406) < 10)


def test_modal_rig_damping_gives_zeta_whatever_the_speed():
    """D12: C_s = 2 zeta sqrt(K_s (M_s + M_h)); the shaft-and-housing mode then has that
    damping ratio (the bearing's compliance takes a little of the shaft's motion, so slightly
    less), at every speed; the paper's eta K / omega_s falls as 1 / speed."""
    zs = {}
    for rpm in (750, 3000):
        w = 2 * math.pi * rpm / 60
        for rd in ("modal", "paper"):
            s = Scenario(speed=w, defects=(), options=Options(rig_damping=rd, zeta=0.03))
            Cs, Ch = s.structural_damping()
            if rd == "modal":
                assert Cs == pytest.approx(2 * 0.03 * math.sqrt(2.638e7 * 3.61), rel=1e-12)
                assert Ch == 0.0
            d = s.bearing_damping()
            zs[rpm, rd] = two_mass(s, d["k_radial"], d["c_radial"])[0][1]
            kk = s.kernel()
            lam = np.linalg.eigvals(kk.jac(0.0, equilibrium(s)))
            lam = lam[lam.imag > 2 * np.pi * 50]
            low = lam[np.argmin(np.abs(lam))]
            assert -low.real / abs(low) == pytest.approx(zs[rpm, rd], rel=0.02)
    assert zs[750, "modal"] == pytest.approx(zs[3000, "modal"], rel=1e-3)
    assert 0.025 < zs[750, "modal"] < 0.03
    # the paper's C_s = eta K_s / omega_s: 4x at a quarter of the speed; the bearing's own
    # damping (D4) adds a part independent of speed
    Cs750 = Scenario(speed=2 * math.pi * 12.5).structural_damping()[0]
    Cs3000 = Scenario(speed=2 * math.pi * 50).structural_damping()[0]
    assert Cs750 == pytest.approx(4 * Cs3000, rel=1e-12)
    assert zs[750, "paper"] > 2.5 * zs[3000, "paper"]
    # grounded housing: each body on its own support
    g = Scenario(defects=(), options=Options(rig_damping="modal", housing="grounded"))
    Cs, Ch = g.structural_damping()
    assert Cs == pytest.approx(2 * 0.02 * math.sqrt(2.638e7 * 1.79), rel=1e-12)
    assert Ch == pytest.approx(2 * 0.02 * math.sqrt(2.42e10 * 1.82), rel=1e-12)


@pytest.mark.parametrize("law", ["central_film", "regression"])
def test_film_summary_reports_c_eff(law):
    s = Scenario(lubricated=True, options=Options(film_stiffness=law))
    f = s.film_summary()
    Q = f["q_max"]
    for tag, con, fc in zip(("in", "out"), s.contacts(), s.films()):
        kh = 1.5 * con.K ** (2 / 3) * Q ** (1 / 3)
        q = Q + s.lubricant.q_reg
        # the element's tangent: -dP/dh_c of h_c = hc1 Q^-0.067, or the regression
        kf = q / (0.067 * fc.hc1 * q ** -0.067) if law == "central_film" else \
            float(lubrication.k_ehl(fc, Q))
        assert f[f"k_film_{tag}"] == pytest.approx(kf, rel=1e-9)
        ref = f[f"c_ehl_{tag}"] * (kh / (kh + kf)) ** 2
        assert f[f"c_eff_{tag}"] == pytest.approx(ref, rel=1e-12)
        assert f[f"c_eff_{tag}"] < 1e-2 * f[f"c_ehl_{tag}"]
    if law == "regression":
        # MODEL.md §6: about 11 / 7 N s/m with the regressions' k_EHL
        assert f["c_eff_in"] == pytest.approx(11, rel=0.1)
        assert f["c_eff_out"] == pytest.approx(7, rel=0.1)
