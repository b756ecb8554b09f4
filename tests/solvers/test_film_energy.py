"""Energy of the lubricated model (MODEL.md §9): at zero cage speed the film element and the D4
damper only ever remove energy, and the energy that leaves is what they dissipate."""
from dataclasses import asdict, replace
import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid, quad

from bearing_cy import lubrication
from bearing_cy._model import Kernel
from bearing_cy.scenario import Options, Rig, Scenario
from bearing_cy.static import equilibrium
from solvers._cvode import CvodeIntegrator
from tests.conftest import hamrock_dowson_central


def _k_film(s, race, P):
    """The film spring's tangent dP/dz (N/m) at film force P: -dP/dh_c of Hamrock-Dowson's
    central film at P + q_reg, by hand (MODEL.md §6)."""
    Q = np.maximum(P, 0.0) + s.lubricant.q_reg
    return Q / (0.067 * hamrock_dowson_central(s, race, Q))


def _film_energy_table(s, race, P_max=2000.0, n=4000):
    """U(P) = int_0^P F dz = int_0^P F / k(F) dF, the film spring's stored energy, by
    quadrature on a grid (independent of the kernel's table)."""
    P = np.concatenate([[0.0], np.geomspace(1e-6, P_max, n)])
    dU = [quad(lambda F: F / float(_k_film(s, race, F)), a, b)[0]
          for a, b in zip(P[:-1], P[1:])]
    return P, np.concatenate([[0.0], np.cumsum(dU)])


@pytest.mark.parametrize("law", ["tangent", "none"])
def test_energy_leaves_only_through_the_dampers_at_zero_cage_speed(law):
    s = Scenario(lubricated=True, defects=(), rig=Rig(loss_factor=0.0),
                 options=Options(dry_damping=law, weights=False, slip=0.0))   # balls at rest
    p = replace(s.kernel_params(), omega_c=0.0, f_centrifugal=0.0)  # no cage speed, no F_c
    k = Kernel(p)
    p = asdict(p)
    # released from the static equilibrium of a 30 % larger load: the housing rings
    p2 = replace(s.with_(load=1.3 * s.load).kernel_params(), omega_c=0.0, f_centrifugal=0.0)
    y0 = equilibrium(s.with_(load=1.3 * s.load), kernel=Kernel(p2))
    nb, m = k.nb, 2 * (2 + k.nb)
    # a grid that resolves the unloaded films' relaxation (c_EHL (-dh_c/dP) ~ 1 us at q_reg)
    t = np.arange(1, 20001) * 5e-7
    integ = CvodeIntegrator(k, 0.0, y0, rtol=1e-10, atol=np.r_[np.full(m, 1e-14),
                                                                  np.full(2 * nb, 1e-9)])
    Y = np.vstack([y0, integ.advance(t)])
    t = np.concatenate([[0.0], t])
    assert integ.status == 0
    c = np.cos(p["theta0"] + 2 * np.pi * np.arange(nb) / nb)
    Xs, Xh, q = Y[:, :1], Y[:, 1:2], Y[:, 2:2 + nb]
    Vs, Vh, v = Y[:, m // 2:m // 2 + 1], Y[:, m // 2 + 1:m // 2 + 2], Y[:, m // 2 + 2:m]
    d_in = Xs * c - q - 0.5 * p["Pd"] * (1 - c)
    d_out = q - Xh * c
    dd_in, dd_out = Vs * c - v, v - Vh * c
    E = 0.5 * p["Ms"] * Vs[:, 0] ** 2 + 0.5 * p["Mh"] * Vh[:, 0] ** 2 \
        + 0.5 * p["Mb"] * np.sum(v ** 2, 1) + 0.5 * p["Ks"] * Xs[:, 0] ** 2 + p["Fr"] * Xh[:, 0]
    D = np.zeros(len(t))
    fi, fo, dY = k.on_grid(t, Y)
    for r, (race, d, dd, F) in enumerate((("inner", d_in, dd_in, fi), ("outer", d_out, dd_out,
                                                                         fo))):
        fc = s.films()[r]
        qr = s.lubricant.q_reg
        Pg, Ug = _film_energy_table(s, race)
        P = Y[:, m + r * nb:m + (r + 1) * nb]
        Pd = dY[:, m + r * nb:m + (r + 1) * nb]
        z = k.film_compression(race, P)[0]
        x = np.clip(d - z, 0.0, None)
        K = p["K_in"] if r == 0 else p["K_out"]
        FH = K * x ** 1.5
        E += np.sum(0.4 * K * x ** 2.5 + np.interp(np.maximum(P, 0.0), Pg, Ug), 1)
        kf = _k_film(s, race, P)
        cf = np.array(lubrication.c_ehl(fc, np.maximum(P, 0.0) + qr))
        zd = Pd / kf
        # the film damper, the D4 damper (or the no-pull clamp) across the approach
        D += np.sum(cf * zd ** 2 + (F - FH) * dd, 1)
    scale = np.ptp(E)
    assert np.ptp(Y[:, 1]) > 1e-6 and scale > 0          # the housing really moves
    assert np.all(D >= -1e-9 * np.max(D))                # nothing injects energy
    W = cumulative_trapezoid(D, t, initial=0.0)
    assert np.all(np.diff(E) <= 1e-6 * scale)           # monotone: energy only leaves
    # measured: 3e-6 (tangent) and 2e-5 (film alone) of the energy that left
    np.testing.assert_allclose(E + W, E[0], rtol=0, atol=5e-4 * scale)
