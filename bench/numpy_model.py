"""The bearing model's right-hand side in plain NumPy: how peers write it, and a cross-check.

An independent implementation of MODEL.md §8-9 and D1-D7 (written from the equations, not from
``bearing_cy/_model.pyx``): ball angles from ``np.cos`` of each ball's own angle (no rotation
recurrence), defect windows from the wrapped angle (not the sin^2 root functions), the deepest of
overlapping defects by ``np.maximum``, the series film law solved for the force F in F-space by
bisection-safeguarded Newton (the kernel solves for the Hertz approach in sqrt space).

Its parameters come from the scenario's inputs and docs/model.md, not from
:meth:`Scenario.kernel_params` (:func:`model_params`): so a wrong factor there (the damping law's
coefficient, the unbalance force, C_s, the weights, the centrifugal force, the grounded
housing's K_h and C_h) makes the two disagree. What it takes from the package: the Hertz
constants (:mod:`bearing_cy.hertz`), the defect's psi and angular window
(:class:`bearing_cy.defects.Defect`), the film regressions (:mod:`bearing_cy.lubrication`,
pure Python, with the scenario's scale factors) and, for frozen film coefficients, the static
Q_max (:func:`bearing_cy.static.load_distribution`); each is tested against MODEL.md's numbers
on its own. ``tests/bench/test_numpy_model.py`` checks it equals the compiled ``Kernel.rhs`` on
random states to ~1e-10 relative.

State ``y = [X_s, X_h, q_0..q_{nb-1}, V_s, V_h, v_0..v_{nb-1}]``, SI units.
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from bearing_cy import hertz, lubrication

G = 9.80665                 # m/s^2, standard gravity
STEEL_DENSITY = 7850.0      # kg/m^3, the ball when the bearing gives no mass (docs/model.md §1)
BETA_TANGENT = 1e-5         # s, the "tangent" dry law's default (docs/model.md §5, Kraemer)
ALPHA_HC = 0.2              # s/m, the Hunt-Crossley default (docs/model.md §5)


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
        p = model_params(scenario)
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


def model_params(s):
    """The model's SI parameters, derived from the scenario's inputs as docs/model.md states
    them (the same keys as :meth:`Scenario.kernel_params`, computed independently)."""
    b, rig, opt = s.bearing, s.rig, s.options
    w = opt.weights
    m_ball = b.ball_mass if b.ball_mass is not None else STEEL_DENSITY * np.pi * b.d ** 3 / 6
    omega_c = 0.5 * s.speed * (1.0 - b.d * np.cos(b.contact_angle) / b.D)    # MODEL.md §2
    K_in, K_out = hertz.contact(b, "inner").K, hertz.contact(b, "outer").K
    grounded = opt.housing == "grounded"           # D1: the printed K_h, C_h only when grounded
    p = {
        "nb": b.n_balls, "Ms": rig.M_s, "Mh": rig.M_h, "Mb": m_ball,
        "Ks": rig.K_s, "Cs": rig.loss_factor * rig.K_s / s.speed,     # Genta, C = eta K / w_s
        "Kh": rig.K_h if grounded else 0.0,
        "Ch": rig.loss_factor * rig.K_h / s.speed if grounded else 0.0,
        "K_in": K_in, "K_out": K_out, "Pd": b.clearance,
        "Fr": s.load + ((rig.m_hanger + rig.M_h) * G if w else 0.0),   # D3
        "g_shaft": rig.M_s * G if w else 0.0, "g_ball": m_ball * G if w else 0.0,
        "f_centrifugal": m_ball * (b.D / 2) * omega_c ** 2 if opt.centrifugal else 0.0,  # D7
        "unb_force": s.unbalance * s.speed ** 2, "unb_phase": s.unbalance_phase,
        "omega_s": s.speed, "omega_c": omega_c, "theta0": s.theta0,
        "defects": [{"race": d.race, "angle": d.angle, "half_angle": d.half_angle(b),
                     "psi": d.psi(b)} for d in s.defects],
    }
    if not s.lubricated:
        p["coupling"] = "dry"
        law, val = opt.dry_damping, opt.dry_damping_value
        # D(delta) = cdry delta^pdry in F = K delta^1.5 + D(delta) delta'
        if law == "tangent":             # beta dF/d(delta) = beta 1.5 K delta^(1/2)
            beta = BETA_TANGENT if val is None else val
            p["cdry_in"], p["cdry_out"], p["pdry"] = 1.5 * beta * K_in, 1.5 * beta * K_out, 0.5
        elif law == "sqrt":              # one c for both contacts, default the tangent's inner
            c = 1.5 * BETA_TANGENT * K_in if val is None else val
            p["cdry_in"], p["cdry_out"], p["pdry"] = c, c, 0.5
        elif law == "hunt_crossley":     # K delta^1.5 (1 + 1.5 alpha delta')
            a = ALPHA_HC if val is None else val
            p["cdry_in"], p["cdry_out"], p["pdry"] = 1.5 * a * K_in, 1.5 * a * K_out, 1.5
        else:
            p["cdry_in"], p["cdry_out"], p["pdry"] = 0.0, 0.0, 0.5
        return p
    p["coupling"] = opt.film_coupling
    lub = s.lubricant
    k_over = lub.k_ehl if lub.k_ehl is not None else (None, None)
    c_over = lub.c_ehl if lub.c_ehl is not None else (None, None)
    # an override is a constant; so is every coefficient with ehl = "frozen" (at the static Q_max)
    frozen = opt.ehl == "frozen" or lub.k_ehl is not None or lub.c_ehl is not None
    qmax = None
    if frozen:
        from bearing_cy.static import load_distribution
        qmax = load_distribution(s)["q_max"]
    for tag, fc, ko, co in zip(("film_in", "film_out"), s.films(), k_over, c_over):
        f = {"lam1": fc.lam1, "kl1": fc.kl1, "kc1": fc.kc1, "c1": fc.c1, "frozen": frozen}
        if frozen:
            f["k_const"] = ko if ko is not None else float(lubrication.k_ehl(fc, qmax))
            f["c_const"] = co if co is not None else float(lubrication.c_ehl(fc, qmax))
        p[tag] = f
    return p
