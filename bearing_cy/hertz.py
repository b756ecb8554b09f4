"""Hertz point-contact stiffness of the ball-race contacts (MODEL.md §3, Harris).

Load-deflection law per contact: Q = K delta^(3/2). Values here are SI: K in N/m^1.5.
(1 N/mm^1.5 = 31 622.8 N/m^1.5.)
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.optimize import brentq
from scipy.special import ellipe, ellipk

N_MM15 = 1e3 ** 1.5  # N/mm^1.5 -> N/m^1.5


@dataclass(frozen=True)
class Contact:
    """Hertz quantities of one ball-race contact (SI)."""

    race: str
    sum_rho: float      # curvature sum, 1/m
    f_rho: float        # curvature difference F(rho)
    kappa: float        # ellipticity a/b
    ell_F: float        # complete elliptic integral of the first kind
    ell_E: float        # complete elliptic integral of the second kind
    delta_star: float   # dimensionless deflection
    K: float            # N/m^1.5
    R_x: float          # equivalent radius in the rolling direction, m
    R_y: float          # equivalent radius across the groove, m


def curvatures(bearing, race: str):
    """Principal curvatures (1/m) of ball and race for ``race`` in {"inner", "outer"}."""
    d = bearing.d
    g = bearing.gamma
    if race == "inner":
        r2, r = (2.0 / d) * g / (1.0 - g), bearing.r_i
    elif race == "outer":
        r2, r = -(2.0 / d) * g / (1.0 + g), bearing.r_o
    else:
        raise ValueError(f"race = {race!r}; choose 'inner' or 'outer'")
    return 2.0 / d, 2.0 / d, r2, -1.0 / r


def _f_of_kappa(kappa: float) -> float:
    m = 1.0 - 1.0 / kappa ** 2  # e^2: scipy's ellipk/ellipe take the parameter m = e^2
    E = ellipe(m)
    return ((kappa ** 2 + 1.0) * E - 2.0 * ellipk(m)) / ((kappa ** 2 - 1.0) * E)


KAPPA_MAX = 1e4      # the largest contact-ellipse aspect ratio solved for
_F_MAX = _f_of_kappa(KAPPA_MAX)


def _too_conforming(bearing, race):
    """ValueError naming the groove radius when the groove hugs the ball so closely that the
    contact ellipse's aspect ratio passes KAPPA_MAX (the groove radius is then d/2 to within
    about 1e-7 d: no bearing is made so)."""
    name = "r_i" if race == "inner" else "r_o"
    r = getattr(bearing, name)

    def excess(rr):
        b = bearing.with_(**{name: rr})
        p11, p12, p21, p22 = curvatures(b, race)
        return ((p11 - p12) + (p21 - p22)) / (p11 + p12 + p21 + p22) - _F_MAX

    half = bearing.d / 2
    r_min = brentq(excess, half * (1 + 1e-15), half * 1.5, xtol=1e-18)
    raise ValueError(f"bearing.{name} (m) = {r:.10g} is too close to the ball radius d/2 = "
                     f"{half:.10g} m: the Hertz contact ellipse would be more than "
                     f"{KAPPA_MAX:g} times longer than wide; accepted range "
                     f"({r_min:.10g}, ...), a conformity {name}/d above {r_min / bearing.d:.8f}")


def equivalent_radii(bearing, race: str):
    """R_x (rolling direction) and R_y (across the groove), m."""
    d, D = bearing.d * math.cos(bearing.contact_angle), bearing.D
    r = bearing.r_i if race == "inner" else bearing.r_o
    R_x = bearing.d * (D - d) / (2 * D) if race == "inner" else bearing.d * (D + d) / (2 * D)
    R_y = r * bearing.d / (2 * r - bearing.d)
    return R_x, R_y


def contact(bearing, race: str) -> Contact:
    """Exact Hertz constants of the ``race`` contact from the complete elliptic integrals.

    Examples
    --------
    >>> from bearing_cy.geometry import preset
    >>> from bearing_cy.hertz import contact, N_MM15
    >>> round(contact(preset("shah2019"), "inner").K / N_MM15 / 1e5, 2)
    9.31
    """
    p11, p12, p21, p22 = curvatures(bearing, race)
    srho = p11 + p12 + p21 + p22
    frho = ((p11 - p12) + (p21 - p22)) / srho
    if not frho < _F_MAX:
        _too_conforming(bearing, race)
    # F(kappa) rises monotonically from 0 (kappa -> 1) to 1 (kappa -> inf)
    kappa = brentq(lambda k: _f_of_kappa(k) - frho, 1.0 + 1e-9, 1e4, xtol=1e-14, rtol=1e-14)
    m = 1.0 - 1.0 / kappa ** 2
    F, E = float(ellipk(m)), float(ellipe(m))
    dstar = (2.0 * F / math.pi) * (math.pi / (2.0 * kappa ** 2 * E)) ** (1.0 / 3.0)
    K = (bearing.e_prime / 3.0) * (2.0 / dstar) ** 1.5 * srho ** -0.5
    R_x, R_y = equivalent_radii(bearing, race)
    return Contact(race, srho, frho, kappa, F, E, dstar, K, R_x, R_y)


def contact_hamrock_brewe(bearing, race: str) -> Contact:
    """The same constants from Hamrock & Brewe's closed-form approximations (check, ~2 %)."""
    p11, p12, p21, p22 = curvatures(bearing, race)
    srho = p11 + p12 + p21 + p22
    R_x, R_y = equivalent_radii(bearing, race)
    kappa = 1.0339 * (R_y / R_x) ** 0.636
    E = 1.0003 + 0.5968 * R_x / R_y
    F = 1.5277 + 0.6023 * math.log(R_y / R_x)
    dstar = (2.0 * F / math.pi) * (math.pi / (2.0 * kappa ** 2 * E)) ** (1.0 / 3.0)
    K = (bearing.e_prime / 3.0) * (2.0 / dstar) ** 1.5 * srho ** -0.5
    frho = ((p11 - p12) + (p21 - p22)) / srho
    return Contact(race, srho, frho, kappa, F, E, dstar, K, R_x, R_y)


def combined_stiffness(K_in: float, K_out: float) -> float:
    """Series combination of the two contacts of one ball (eq. 2, n = 3/2), N/m^1.5."""
    return (K_in ** (-2.0 / 3.0) + K_out ** (-2.0 / 3.0)) ** -1.5


def contact_ellipse(contact: Contact, Q, e_prime: float):
    """Semi-axes (a, b), m, of the contact ellipse under load Q (N): a = a* (3 Q / (Sum rho
    E'))^(1/3), b = b* (...)^(1/3), with a* = (2 kappa^2 E / pi)^(1/3) and b* = (2 E /
    (pi kappa))^(1/3) (Harris), E' = E / (1 - nu^2) of either body (steel on steel).

    Examples
    --------
    >>> from bearing_cy.geometry import preset
    >>> b = preset("shah2019")
    >>> a, bb = contact_ellipse(contact(b, "outer"), 162.6, b.e_prime)
    >>> bool(a > bb)      # the long axis across the groove
    True
    """
    import numpy as np
    k, E = contact.kappa, contact.ell_E
    s = np.cbrt(3.0 * np.asarray(Q, dtype=float) / (contact.sum_rho * e_prime))
    return (2 * k * k * E / math.pi) ** (1 / 3) * s, (2 * E / (math.pi * k)) ** (1 / 3) * s


def max_pressure(contact: Contact, Q, e_prime: float):
    """Hertz maximum contact pressure 3 Q / (2 pi a b), Pa, at load Q (N)."""
    import numpy as np
    a, b = contact_ellipse(contact, Q, e_prime)
    Q = np.asarray(Q, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(Q > 0, 3.0 * Q / (2.0 * math.pi * a * b), 0.0)
    return float(out) if out.ndim == 0 else out
