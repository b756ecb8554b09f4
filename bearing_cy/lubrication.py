"""Elastohydrodynamic film: thickness, stiffness and damping of a lubricated ball-race contact.

Film thickness is Hamrock & Dowson's: the minimum film (MODEL.md §5, standard) for the film
parameter lambda of the regressions, and the central film h_c, which sets the film element's zero
and its compliance (MODEL.md §6, "the film's zero": a contact carrying P has the geometric
approach delta = (P/K_H)^(2/3) - h_c(P + q_reg), and the element's tangent is -dh_c/dP).

Film stiffness and damping follow the regressions of Sarangi et al. as used by the paper
(eqs. 13-16, 19). **The original regressions could not be found: the coefficients and exponents below
are the project's reconstruction** (MODEL.md §6: exponents of G, U, W with strong dimensional
support, the rest a best reconstruction). They are kept in this one module; a user who has better
values overrides ``k_ehl`` / ``c_ehl`` directly (see :class:`bearing_cy.scenario.Lubricant`).

All functions take SI inputs (Q in N, lengths in m, viscosity in Pa s, pressure-viscosity
coefficient in 1/Pa) and return SI (m, N/m, N s/m).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# exponents of the reconstructed regressions (MODEL.md §6)
W_H = -0.073                     # Hamrock-Dowson load exponent (minimum film)
W_C = -0.067                     # Hamrock-Dowson load exponent (central film)
KL = dict(a=0.4053, G=-0.2521, U=-0.6995, W=1.1678, lam_e=-0.928, lam_p=0.3368, Kd=-0.0358,
          gs=0.0399)
KC = dict(a=0.1828, G=-0.1065, U=-0.4931, W=0.7239, lam_p=0.5396, lam_e=1.6221, Kd=1.0418,
          gs=0.0861)
CC = dict(a=0.7300, G=-0.7511, U=-0.5871, W=1.1963, lam_e=-0.8472, lam_p=0.3521, Kd=-0.0013,
          gs=0.0366)


def entrainment_velocity(bearing, omega_s: float) -> float:
    """Mean entraining velocity u = (D^2 - d^2) omega_s / (4 D), m/s (outer ring fixed, pure
    rolling; the same for both contacts)."""
    d = bearing.d * math.cos(bearing.contact_angle)
    return (bearing.D ** 2 - d ** 2) * omega_s / (4.0 * bearing.D)


def ellipticity_hd(R_x: float, R_y: float) -> float:
    """Hamrock-Dowson ellipticity parameter k = 1.0339 (R_y/R_x)^0.636."""
    return 1.0339 * (R_y / R_x) ** 0.636


@dataclass(frozen=True)
class FilmCoefficients:
    """Load-independent factors of one contact, so that for a contact load Q (N)

    * lambda(Q) = lam1 Q^-0.073
    * k_EHL(Q)  = kl1 Q^1.1678 exp(-lambda^-0.928) lambda^0.3368
                + kc1 Q^0.7239 lambda^0.5396 exp(-lambda^1.6221)            [N/m]
    * c_EHL(Q)  = c1 Q^1.1963 exp(-lambda^-0.8472) lambda^0.3521             [N s/m]
    * h_min(Q)  = h1 Q^-0.073                                                [m]
    * h_c(Q)    = hc1 Q^-0.067   (Hamrock-Dowson central film)                 [m]

    The compiled kernel evaluates exactly these expressions.
    """

    race: str
    h1: float
    lam1: float
    kl1: float
    kc1: float
    c1: float
    k_ell: float
    U: float
    G: float
    u: float
    hc1: float = 0.0


def film_coefficients(bearing, contact, omega_s, eta0, alpha_p, sigma, K_d=1.2e-4, gamma_s=1.0):
    """Build :class:`FilmCoefficients` for one Hertz contact (``bearing_cy.hertz.Contact``)."""
    Ep = bearing.e_prime
    Rx, Ry = contact.R_x, contact.R_y
    u = entrainment_velocity(bearing, omega_s)
    U = eta0 * u / (Ep * Rx)
    G = alpha_p * Ep
    k = ellipticity_hd(Rx, Ry)
    wq = 1.0 / (Ep * Rx ** 2)       # W = Q * wq
    h1 = 3.63 * Rx * U ** 0.68 * G ** 0.49 * wq ** W_H * (1.0 - math.exp(-0.68 * k))
    # Hamrock & Dowson (1977) central film: H_c = 2.69 U^0.67 G^0.53 W^-0.067 (1 - 0.61 e^-0.73k)
    hc1 = 2.69 * Rx * U ** 0.67 * G ** 0.53 * wq ** W_C * (1.0 - 0.61 * math.exp(-0.73 * k))
    lam1 = h1 / sigma
    fl = 0.5891 + 0.3102 * k * math.exp(-k)
    fc = (0.1263 + 0.2377 * k * math.exp(-k ** 0.2462)) if k <= 4 else \
        (0.0588 + 0.4420 * k * math.exp(-k ** 0.1081))
    fcc = 0.5188 + 0.1275 * k * math.exp(-k ** 0.4548)
    kl1 = (KL["a"] * G ** KL["G"] * U ** KL["U"] * wq ** KL["W"] * fl * K_d ** KL["Kd"]
           * gamma_s ** KL["gs"]) * Ep * Rx
    kc1 = (KC["a"] * G ** KC["G"] * U ** KC["U"] * wq ** KC["W"] * fc * K_d ** KC["Kd"]
           * gamma_s ** KC["gs"]) * Ep * Rx
    c1 = (CC["a"] * G ** CC["G"] * U ** CC["U"] * wq ** CC["W"] * fcc * K_d ** CC["Kd"]
          * gamma_s ** CC["gs"]) * Ep * (bearing.d / 2) ** 2 / u
    return FilmCoefficients(contact.race, h1, lam1, kl1, kc1, c1, k, U, G, u, hc1)


def h_min(fc: FilmCoefficients, Q):
    """Minimum film thickness, m, at contact load Q (N)."""
    return fc.h1 * np.power(Q, W_H)


def h_c(fc: FilmCoefficients, Q):
    """Central film thickness (Hamrock & Dowson 1977), m, at contact load Q (N)."""
    return fc.hc1 * np.power(Q, W_C)


def k_central(fc: FilmCoefficients, Q):
    """The central film's stiffness -dP/dh_c = Q / (0.067 h_c(Q)), N/m, at load Q (N): the
    tangent of the film element's default law (MODEL.md §6, "the film's zero")."""
    Q = np.asarray(Q, dtype=float)
    return Q / (-W_C * h_c(fc, Q))


def regression_zero(fc: FilmCoefficients, q_anchor: float, q_reg: float) -> float:
    """z(0) (m) of the film element with the regressions' tangent (``Options(film_stiffness=
    "regression")``): its law z(P) = z(0) + int_0^P dF / k_EHL(F + q_reg) is anchored so that
    at the anchor load it gives the central film, z(q_anchor) = -h_c(q_anchor + q_reg)."""
    from scipy.integrate import quad
    integral = quad(lambda F: 1.0 / float(k_ehl(fc, F + q_reg)), 0.0, q_anchor,
                    epsabs=0.0, epsrel=1e-12, limit=200)[0]
    return float(-h_c(fc, q_anchor + q_reg) - integral)


def film_lambda(fc: FilmCoefficients, Q):
    """Film parameter lambda = h_min / sigma."""
    return fc.lam1 * np.power(Q, W_H)


def k_ehl(fc: FilmCoefficients, Q):
    """Film stiffness, N/m, at contact load Q (N) (reconstructed regression, eq. 13)."""
    Q = np.asarray(Q, dtype=float)
    lam = film_lambda(fc, Q)
    return (fc.kl1 * Q ** KL["W"] * np.exp(-lam ** KL["lam_e"]) * lam ** KL["lam_p"]
            + fc.kc1 * Q ** KC["W"] * lam ** KC["lam_p"] * np.exp(-lam ** KC["lam_e"]))


def c_ehl(fc: FilmCoefficients, Q):
    """Film damping, N s/m, at contact load Q (N) (reconstructed regression, eq. 19)."""
    Q = np.asarray(Q, dtype=float)
    lam = film_lambda(fc, Q)
    return fc.c1 * Q ** CC["W"] * np.exp(-lam ** CC["lam_e"]) * lam ** CC["lam_p"]
