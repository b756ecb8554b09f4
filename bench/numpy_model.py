"""The bearing model's right-hand side in plain NumPy: how peers write it, and a cross-check.

An independent implementation of MODEL.md §8-9 and D4-D5 (written from the equations, not from
``bearing_cy/_model.pyx``): ball angles from ``np.cos`` of each ball's own angle (no rotation
recurrence), defect windows from the wrapped angle (not the sin^2 root functions), the series film
law solved for the force F in F-space by bisection-safeguarded Newton (the kernel solves for the
Hertz approach in sqrt space). Parameters come from :meth:`Scenario.kernel_params` and the film
regressions from :mod:`bearing_cy.lubrication` (pure Python). ``tests/bench/test_numpy_model.py``
checks it equals the compiled ``Kernel.rhs`` on random states to ~1e-10 relative.

State ``y = [X_s, X_h, q_0..q_{nb-1}, V_s, V_h, v_0..v_{nb-1}]``, SI units.
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from bearing_cy import lubrication


def _wrap(a):
    """Angle into (-pi, pi]."""
    return np.pi - np.mod(np.pi - a, 2 * np.pi)


class NumpyModel:
    """Vectorised NumPy right-hand side of one scenario.

    Parameters
    ----------
    scenario : bearing_cy.scenario.Scenario

    Examples
    --------
    >>> from bearing_cy.scenario import Scenario
    >>> m = NumpyModel(Scenario())
    >>> m.rhs(0.0, np.zeros(m.n)).shape
    (20,)
    """

    def __init__(self, scenario):
        p = scenario.kernel_params()
        self.p = p
        self.nb = nb = int(p["nb"])
        self.n = 2 * (2 + nb)
        self.pitch = 2 * np.pi * np.arange(nb) / nb
        self.defects = list(p.get("defects", ()))
        self.coupling = p.get("coupling", "dry")
        self.K = np.array([p["K_in"], p["K_out"]])
        if self.coupling == "dry":
            self.cdry = np.array([p.get("cdry_in", 0.0), p.get("cdry_out", 0.0)])
            self.pdry = p.get("pdry", 0.5)
        else:
            self.film = [p["film_in"], p["film_out"]]
        # explicit modes (ball i inside defect k), as the integrators keep them; None: geometry
        self.inside = None

    # ---- geometry ---------------------------------------------------------------------------
    def theta(self, t):
        """Ball angles at t, rad."""
        return self.p.get("theta0", 0.0) + self.p["omega_c"] * t + self.pitch

    def modes_from_geometry(self, t):
        """(nb, nd) bool: ball i inside defect k at t (MODEL.md §8: |wrap(angle)| <= half
        angle)."""
        th = self.theta(t)
        out = np.zeros((self.nb, len(self.defects)), dtype=bool)
        for k, d in enumerate(self.defects):
            centre = d["angle"] + (self.p["omega_s"] * t if d["race"] == "inner" else 0.0)
            out[:, k] = np.abs(_wrap(th - centre)) <= d["half_angle"]
        return out

    def _psi(self, t):
        inside = self.modes_from_geometry(t) if self.inside is None else np.asarray(self.inside)
        psi_in = np.zeros(self.nb)
        psi_out = np.zeros(self.nb)
        for k, d in enumerate(self.defects):
            tgt = psi_in if d["race"] == "inner" else psi_out
            np.maximum(tgt, np.where(inside[:, k], d["psi"], 0.0), out=tgt)
        return psi_in, psi_out

    # ---- contact laws -------------------------------------------------------------------------
    def _film(self, r):
        f = self.film[r]
        return SimpleNamespace(lam1=f["lam1"], kl1=f["kl1"], kc1=f["kc1"], c1=f["c1"])

    def _k_film(self, r, Q):
        f = self.film[r]
        if f.get("frozen"):
            return np.full_like(Q, f["k_const"])
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(Q > 0, lubrication.k_ehl(self._film(r), np.maximum(Q, 1e-300)), 0.0)

    def _c_film(self, r, Q):
        f = self.film[r]
        if f.get("frozen"):
            return np.full_like(Q, f["c_const"])
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(Q > 0, lubrication.c_ehl(self._film(r), np.maximum(Q, 1e-300)), 0.0)

    def force(self, r, d, dd):
        """Contact force (N) of race r (0 inner, 1 outer) at approaches d (m), rates dd (m/s)."""
        K = self.K[r]
        pos = d > 0
        dp = np.where(pos, d, 0.0)
        if self.coupling == "dry":
            S = K * dp ** 1.5
            D = self.cdry[r] * dp ** self.pdry
        else:
            # film stiffness at the dry Hertz load of the same approach (MODEL.md D5)
            k = self._k_film(r, K * dp ** 1.5)
            if self.coupling == "series":
                S = self._series(K, k, dp)
            else:   # "paper": (K_H + k_EHL) delta^1.5, k_EHL taken in N/mm over mm^1.5
                S = (K + k / np.sqrt(1e-3)) * dp ** 1.5
            D = self._c_film(r, S)
        F = S + D * dd
        return np.where(pos & (F > 0), F, 0.0)

    @staticmethod
    def _series(K, k, d):
        """F with (F/K)^(2/3) + F/k = d (Hertz and film in series), per element."""
        F = np.zeros_like(d)
        ok = (d > 0) & (k > 0)
        if not np.any(ok):
            return F
        dd, kk = d[ok], k[ok]
        lo = np.zeros_like(dd)
        hi = np.minimum(K * dd ** 1.5, kk * dd)      # each spring alone carries more
        x = 0.5 * (lo + hi)
        for _ in range(200):
            h = (x / K) ** (2.0 / 3.0) + x / kk - dd
            lo = np.where(h < 0, x, lo)
            hi = np.where(h >= 0, x, hi)
            dh = (2.0 / 3.0) * (x / K) ** (-1.0 / 3.0) / K + 1.0 / kk
            xn = x - h / dh
            bad = ~((xn > lo) & (xn < hi))
            xn = np.where(bad, 0.5 * (lo + hi), xn)
            if np.all(np.abs(xn - x) <= 1e-15 * np.abs(xn)):
                x = xn
                break
            x = xn
        F[ok] = x
        return F

    # ---- equations of motion ------------------------------------------------------------------
    def forces(self, t, y):
        """Per-ball (F_in, F_out), N."""
        p, nb = self.p, self.nb
        Xs, Xh = y[0], y[1]
        q = y[2:2 + nb]
        Vs, Vh = y[2 + nb], y[3 + nb]
        v = y[4 + nb:]
        c = np.cos(self.theta(t))
        psi_in, psi_out = self._psi(t)
        Cr = 0.5 * p["Pd"] * (1.0 - c)          # radial clearance seen by ball i
        F_in = self.force(0, Xs * c - q - Cr - psi_in, Vs * c - v)
        F_out = self.force(1, q - Xh * c - psi_out, v - Vh * c)
        return F_in, F_out

    def rhs(self, t, y):
        """dy/dt (MODEL.md §9)."""
        p, nb = self.p, self.nb
        y = np.asarray(y, dtype=float)
        F_in, F_out = self.forces(t, y)
        c = np.cos(self.theta(t))
        Xs, Xh, Vs, Vh = y[0], y[1], y[2 + nb], y[3 + nb]
        a_s = (-p["Cs"] * Vs - p["Ks"] * Xs - np.dot(F_in, c) - p.get("g_shaft", 0.0)
               + p.get("unb_force", 0.0) * np.cos(p["omega_s"] * t + p.get("unb_phase", 0.0)))
        a_h = np.dot(F_out, c) - p["Fr"] - p.get("Kh", 0.0) * Xh - p.get("Ch", 0.0) * Vh
        a_b = F_in - F_out + p.get("f_centrifugal", 0.0) - p.get("g_ball", 0.0) * c
        return np.concatenate((y[2 + nb:], [a_s / p["Ms"], a_h / p["Mh"]], a_b / p["Mb"]))
