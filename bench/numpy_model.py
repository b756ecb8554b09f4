"""The bearing model's right-hand side in plain NumPy: how peers write it, and a cross-check.

An independent implementation of MODEL.md §6, §8-9 and D1-D12 (written from the equations, not
from ``bearing_cy/_model.pyx``): ball angles from ``np.cos`` of each ball's own angle (no
rotation recurrence), defect windows from the wrapped angle (not the sin^2 root functions), the
deepest of overlapping defects by ``np.maximum``, the ball's drop into a curved gap from the
quadratic of the ball-circle/edge-point distance (the kernel has a closed form in half-angles)
and its rate by implicit differentiation, the film element's compression z(P) = int dF/k_EHL by
an adaptive ODE solve in ln P (the kernel tabulates it with Gauss-Legendre and cubic Hermite).

Its parameters come from the scenario's inputs and docs/model.md, not from
:meth:`Scenario.kernel_params` (:func:`model_params`): so a wrong factor there (the damping law's
coefficient, the unbalance force, C_s, the weights, the centrifugal force, the grounded
housing's K_h and C_h, the rigid hanger's mass, the modal rig damping, the defect's window and
drop) makes the two disagree. What it takes from the package: the Hertz constants
(:mod:`bearing_cy.hertz`), the film regressions (:mod:`bearing_cy.lubrication`, pure Python,
with the scenario's scale factors) and, for frozen film coefficients, the static Q_max
(:func:`bearing_cy.static.load_distribution`); each is tested against MODEL.md's numbers on its
own. ``tests/bench/test_numpy_model.py`` checks it equals the compiled ``Kernel.rhs`` on
random states to ~1e-10 relative.

State ``y = [X_s, X_h, q_0..q_{nb-1}, V_s, V_h, v_0..v_{nb-1}]``, SI units, and with the
film element (lubricated, ``film_coupling="series"``) the film forces ``P_in_0..P_in_{nb-1},
P_out_0..P_out_{nb-1}`` (N).

The reduced model (``Options(balls="quasistatic")``, docs/model.md §5b) is written here from
its equations too: state ``[X_s, X_h, V_s, V_h]``; each ball's contact force from Brent's
method on the ball's static balance, delta_in(S) + delta_out(S + f) = Delta with each contact's
delta(S) = (S/K)^(2/3) + z(S) (the kernel: Newton on the lighter contact's S^(1/3), with the
films by Newton on the Hertz approach), the chain's damping from the contacts' compliances
d delta / dS (the kernel: from the Hertz tangents), and the balls' condensed mass.
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from bearing_cy import hertz, lubrication
from bearing_cy.defects import relative_speed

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
        self.coupling = p.get("coupling", "dry")
        self.nz = 2 * nb if self.coupling == "series" else 0
        self.n = 2 * (2 + nb) + self.nz
        self.pitch = 2 * np.pi * np.arange(nb) / nb
        self.defects = list(p.get("defects", ()))
        self.K = np.array([p["K_in"], p["K_out"]])
        if self.coupling in ("dry", "series"):
            self.cdry = np.array([p.get("cdry_in", 0.0), p.get("cdry_out", 0.0)])
            self.pdry = p.get("pdry", 0.5)
        if self.coupling != "dry":
            self.film = [p["film_in"], p["film_out"]]
        self._zP = [None, None]
        # explicit modes (ball i inside defect k), as the integrators keep them; None: geometry
        self.inside = None
        self.reduced = scenario.options.balls == "quasistatic"
        if self.reduced:
            self.n = 4
            law, val = scenario.options.dry_damping, scenario.options.dry_damping_value
            self.beta = (BETA_TANGENT if val is None else val) if law == "tangent" else 0.0

    # ---- geometry ---------------------------------------------------------------------------
    def theta(self, t):
        """Ball angles at t, rad: theta_0 + omega_c t + 2 pi i / N_b, or with slip (MODEL.md
        D13) theta_c(t) + 2 pi i / N_b + phi_i(t), each sine of the seeded draw evaluated on
        its own (the kernel: shared sines and cosines, a small-angle rotation)."""
        sl = self.p.get("slip")
        if sl is None:
            return self.p.get("theta0", 0.0) + self.p["omega_c"] * t + self.pitch
        th = self.p.get("theta0", 0.0) + self.p["omega_c"] * (1.0 - sl["s_m"]) * t
        for A, W, P in zip(*sl["cage"]):
            th = th + A * np.sin(W * t + P)
        a, w, ph = sl["pocket"]                      # (nb, J) each
        return th + self.pitch + np.sum(a * np.sin(w * t + ph), axis=1)

    def theta_rate(self, t):
        """d theta_i / dt, rad/s (nb,)."""
        sl = self.p.get("slip")
        if sl is None:
            return np.full(self.nb, self.p["omega_c"])
        w0 = self.p["omega_c"] * (1.0 - sl["s_m"])
        for A, W, P in zip(*sl["cage"]):
            w0 = w0 + A * W * np.cos(W * t + P)
        a, w, ph = sl["pocket"]
        return w0 + np.sum(a * w * np.cos(w * t + ph), axis=1)

    def _window_angle(self, t, d):
        """Wrapped angle (rad, nb) of each ball's contact from the centre of window d, and its
        rate (rad/s); a ball defect's window: its ball's spin from that race's contact (the
        other balls: pi, outside)."""
        th, w = self.theta(t), self.theta_rate(t)
        if d.get("kind") == "ball":
            k = d["ball"]
            spin = d["phi0"] + d["rho"] * (th[k] - self.theta(0.0)[k])
            out = np.full(self.nb, np.pi)
            out[k] = _wrap(spin - d["face"])
            rate = np.zeros(self.nb)
            rate[k] = d["rho"] * w[k]
            return out, rate
        inner = d["race"] == "inner"
        centre = d["angle"] + (self.p["omega_s"] * t if inner else 0.0)
        return _wrap(th - centre), w - (self.p["omega_s"] if inner else 0.0)

    def modes_from_geometry(self, t):
        """(nb, nd) bool: ball i inside defect window k at t (MODEL.md §8: |wrap(angle)| <=
        half angle)."""
        out = np.zeros((self.nb, len(self.defects)), dtype=bool)
        for k, d in enumerate(self.defects):
            out[:, k] = np.abs(self._window_angle(t, d)[0]) <= d["half_angle"]
        return out

    def _psi(self, t):
        """Extra deflections (m) and their rates (m/s) of every ball, (psi_in, psi_out, rate_in,
        rate_out): the deepest defect a ball is inside counts."""
        inside = self.modes_from_geometry(t) if self.inside is None else np.asarray(self.inside)
        psi = [np.zeros(self.nb), np.zeros(self.nb)]
        rate = [np.zeros(self.nb), np.zeros(self.nb)]
        for k, d in enumerate(self.defects):
            r = 0 if d["race"] == "inner" else 1
            if self.p["profile"] == "step":
                v, dv = np.full(self.nb, d["psi"]), np.zeros(self.nb)
            else:
                delta, w = self._window_angle(t, d)
                phi = d["half_angle"] - np.abs(delta)
                drop = pit_drop if d.get("kind") == "ball" else ball_drop
                v, dv_dphi = drop(d["race"], d["R"], self.p["rb"], np.maximum(phi, 0.0))
                # phi = h - |Delta|: phi' = -sign(Delta) Delta'
                dv = dv_dphi * (-np.sign(delta) * w)
                capped = v >= d["depth"]
                v = np.where(capped, d["depth"], v)
                dv = np.where(capped, 0.0, dv)
            v = np.where(inside[:, k], v, 0.0)
            dv = np.where(inside[:, k], dv, 0.0)
            deeper = v > psi[r]
            psi[r] = np.where(deeper, v, psi[r])
            rate[r] = np.where(deeper, dv, rate[r])
        return psi[0], psi[1], rate[0], rate[1]

    # ---- the film element ---------------------------------------------------------------------
    def film_compression(self, r, P):
        """Film compression z(P) (m) at film forces P (N), minus the film's thickness: the
        central film z = -h_c(P + q_reg) in closed form (Hamrock-Dowson, MODEL.md §6), linear
        with the tangent at 0 for P < 0; with the regressions' law z0 + int_0^P dF /
        k_EHL(F + q_reg), an adaptive ODE solve of dz/du = P / k_EHL(P + q_reg) in u = ln P,
        once per race, its dense output evaluated here; below 1e-6 N by quadrature."""
        f = self.film[r]
        P = np.asarray(P, dtype=float)
        if f.get("frozen"):
            return f["z0"] + P / f["k_const"]
        if f["law"] == "central_film":
            q = f["q_reg"]
            Pp = np.maximum(P, 0.0)
            z = -f["hc1"] * (Pp + q) ** -0.067
            return np.where(P >= 0, z, -f["hc1"] * q ** -0.067
                            + P * 0.067 * f["hc1"] * q ** -1.067)
        if self._zP[r] is None:
            from scipy.integrate import quad, solve_ivp
            q = f["q_reg"]
            fc = self._film(r)
            p0 = 1e-6
            z0 = quad(lambda F: 1.0 / float(lubrication.k_ehl(fc, F + q)), 0.0, p0,
                      epsabs=0.0, epsrel=1e-13)[0]
            sol = solve_ivp(lambda u, z: [np.exp(u) / float(lubrication.k_ehl(fc, np.exp(u) + q))],
                            (np.log(p0), np.log(1e7)), [z0], method="DOP853", rtol=1e-13,
                            atol=1e-22, dense_output=True)
            self._zP[r] = (p0, z0, sol.sol, 1.0 / float(lubrication.k_ehl(fc, q)))
        p0, z0, sol, s0 = self._zP[r]
        sol = (lambda u, _s=sol: _s(u) + f["z0"])
        # below 1e-6 N (and for P < 0) 1/k is constant to ~2e-6 relative: z = P / k(q_reg)
        out = np.atleast_1d(f["z0"] + P * s0).astype(float)
        Pa = np.atleast_1d(P)
        big = Pa >= p0
        if np.any(big):
            out[big] = sol(np.log(Pa[big]))[0]
        return out.reshape(P.shape)

    def _film_contact(self, r, d, dd, P):
        """Force (N) of the film-element contacts of race r at approaches d, rates dd and film
        forces P, and the film forces' rates P' (N/s)."""
        f = self.film[r]
        K = self.K[r]
        z = self.film_compression(r, P)
        x = np.clip(d - z, 0.0, None)
        FH = K * x ** 1.5
        Pp = np.maximum(P, 0.0)
        if f.get("frozen"):
            kf = np.full_like(P, f["k_const"])
            c = np.full_like(P, f["c_const"])
        else:
            kf = self._k_element(r, Pp)
            c = lubrication.c_ehl(self._film(r), Pp + f["q_reg"])
        # F_H = P + c z', z' = P' dz/dP = P' / k
        Pdot = kf * (FH - P) / c
        # the D4 damper across the whole approach ("tangent": beta times the series tangent)
        kh = 1.5 * K * np.sqrt(x)
        D = self.cdry[r] * x ** self.pdry
        if self.p.get("dtangent"):
            with np.errstate(invalid="ignore", divide="ignore"):
                D = np.where(x > 0, D * kf / (kh + kf), 0.0)
        F = FH + D * dd
        return np.where((x > 0) & (F > 0), F, 0.0), Pdot

    # ---- contact laws -------------------------------------------------------------------------
    def _film(self, r):
        f = self.film[r]
        return SimpleNamespace(lam1=f["lam1"], kl1=f["kl1"], kc1=f["kc1"], c1=f["c1"])

    def _k_element(self, r, P):
        """The film element's tangent dP/dz (N/m) at film forces P >= 0 (not frozen): the
        central film's P / (0.067 h_c) at P + q_reg, or the regression k_EHL(P + q_reg)."""
        f = self.film[r]
        Q = np.asarray(P, dtype=float) + f["q_reg"]
        if f["law"] == "central_film":
            return Q / (0.067 * f["hc1"] * Q ** -0.067)
        return lubrication.k_ehl(self._film(r), Q)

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
            # "paper": (K_H + k_EHL) delta^1.5, k_EHL taken in N/mm over mm^1.5
            S = (K + k / np.sqrt(1e-3)) * dp ** 1.5
            D = self._c_film(r, S)
        F = S + D * dd
        return np.where(pos & (F > 0), F, 0.0)

    # ---- equations of motion ------------------------------------------------------------------
    def _contacts(self, t, y):
        """(F_in, F_out, P'_in, P'_out): forces (N) and, with the film element, the film
        forces' rates (N/s; None otherwise)."""
        p, nb = self.p, self.nb
        m = 2 * (2 + nb)
        Xs, Xh = y[0], y[1]
        q = y[2:2 + nb]
        Vs, Vh = y[2 + nb], y[3 + nb]
        v = y[4 + nb:m]
        c = np.cos(self.theta(t))
        psi_in, psi_out, r_in, r_out = self._psi(t)
        Cr = 0.5 * p["Pd"] * (1.0 - c)          # radial clearance seen by ball i
        d_in, d_out = Xs * c - q - Cr - psi_in, q - Xh * c - psi_out
        # approach rates along the normal, with the race surface's own motion (ball path)
        dd_in, dd_out = Vs * c - v - r_in, v - Vh * c - r_out
        if self.coupling == "series":
            F_in, Pd_in = self._film_contact(0, d_in, dd_in, y[m:m + nb])
            F_out, Pd_out = self._film_contact(1, d_out, dd_out, y[m + nb:m + 2 * nb])
            return F_in, F_out, Pd_in, Pd_out
        return self.force(0, d_in, dd_in), self.force(1, d_out, dd_out), None, None

    def forces(self, t, y):
        """Per-ball (F_in, F_out), N."""
        if self.reduced:
            return self._reduced(t, np.asarray(y, dtype=float))[1:]
        return self._contacts(t, np.asarray(y, dtype=float))[:2]

    # ---- the reduced model (docs/model.md §5b) ---------------------------------------------
    def _delta(self, r, S):
        """Approach (m) of a contact of race r carrying S >= 0 N with its film at rest, and
        d delta / dS (m/N)."""
        K = self.K[r]
        x = (S / K) ** (2.0 / 3.0)
        dx = (2.0 / 3.0) * x / S if S > 0 else np.inf
        if self.coupling == "dry":
            return x, dx
        f = self.film[r]
        z = float(self.film_compression(r, np.array([S]))[0])
        k = f["k_const"] if f.get("frozen") else float(self._k_element(r, S))
        return x + z, dx + 1.0 / k

    def _film_c_k(self, r, S):
        f = self.film[r]
        if f.get("frozen"):
            return f["c_const"], f["k_const"]
        return (float(lubrication.c_ehl(self._film(r), S + f["q_reg"])),
                float(self._k_element(r, S)))

    def reduced_ball(self, Delta, Ddot, f):
        """One ball between the rings: (F_in, F_out, r) for the rings' approach Delta (m), its
        rate Ddot (m/s) and the ball's own radial force f (N); r is the housing's share in the
        ball's motion."""
        from scipy.optimize import brentq
        light, heavy = (0, 1) if f >= 0 else (1, 0)
        af = abs(f)
        closes = self._delta(heavy, af)[0] + (self._delta(light, 0.0)[0]
                                              if self.coupling == "series" else 0.0)
        if Delta <= closes:
            # the lighter contact open: the ball rests on the other race (or floats, f = 0)
            r = 1.0 if f > 0 else (0.0 if f < 0 else
                                   self.K[0] ** (-2 / 3) / (self.K[0] ** (-2 / 3)
                                                            + self.K[1] ** (-2 / 3)))
            S_in = af if f < 0 else 0.0
            return S_in, S_in + f, r

        def g(S):
            return self._delta(light, S)[0] + self._delta(heavy, S + af)[0] - Delta
        hi = 1.0
        while g(hi) < 0:
            hi *= 2.0
        S = brentq(g, 0.0, hi, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500)
        Sl, Sh = S, S + af
        Cl, Ch = self._delta(light, Sl)[1], self._delta(heavy, Sh)[1]
        C = Cl + Ch                              # the chain's compliance
        D = self.beta / C
        if self.coupling == "series":
            # the films' dampers at low frequency: (sum c / k^2) / C^2
            (cl, kl), (ch, kh) = self._film_c_k(light, Sl), self._film_c_k(heavy, Sh)
            D += (cl / kl ** 2 + ch / kh ** 2) / C ** 2
        S_in = Sl if light == 0 else Sh
        C_in = Cl if light == 0 else Ch
        F_in = max(S_in + D * Ddot, 0.0, -f)
        return F_in, F_in + f, C_in / C

    def _reduced(self, t, y):
        """(dy/dt, F_in, F_out) of the reduced model."""
        p, nb = self.p, self.nb
        Xs, Xh, Vs, Vh = y
        c = np.cos(self.theta(t))
        psi_in, psi_out, r_in, r_out = self._psi(t)
        Cr = 0.5 * p["Pd"] * (1.0 - c)
        Delta = (Xs - Xh) * c - Cr - psi_in - psi_out
        Ddot = (Vs - Vh) * c - r_in - r_out
        f = p.get("f_centrifugal", 0.0) - p.get("g_ball", 0.0) * c
        F_in, F_out, r = np.zeros(nb), np.zeros(nb), np.zeros(nb)
        for i in range(nb):
            F_in[i], F_out[i], r[i] = self.reduced_ball(Delta[i], Ddot[i], f[i])
        # the balls' mass with the rings, each in its share: M a = b
        w = p["Mb"] * c ** 2
        M = np.array([[p["Ms"] + np.sum(w * (1 - r) ** 2), np.sum(w * r * (1 - r))],
                      [np.sum(w * r * (1 - r)), p["Mh"] + np.sum(w * r ** 2)]])
        b = np.array([-p["Cs"] * Vs - p["Ks"] * Xs - np.dot(F_in, c) - p.get("g_shaft", 0.0)
                      + p.get("unb_force", 0.0) * np.cos(p["omega_s"] * t
                                                         + p.get("unb_phase", 0.0)),
                      np.dot(F_out, c) - p["Fr"] - p.get("Kh", 0.0) * Xh
                      - p.get("Ch", 0.0) * Vh])
        a = np.linalg.solve(M, b)
        # the balls' inertial forces, shared by their contacts
        qdd = c * ((1 - r) * a[0] + r * a[1])
        return (np.array([Vs, Vh, a[0], a[1]]), F_in + (1 - r) * p["Mb"] * qdd,
                F_out - r * p["Mb"] * qdd)

    def rhs(self, t, y):
        """dy/dt (MODEL.md §9; the reduced model's, docs/model.md §5b, with
        ``balls="quasistatic"``)."""
        if self.reduced:
            return self._reduced(t, np.asarray(y, dtype=float))[0]
        p, nb = self.p, self.nb
        m = 2 * (2 + nb)
        y = np.asarray(y, dtype=float)
        F_in, F_out, Pd_in, Pd_out = self._contacts(t, y)
        c = np.cos(self.theta(t))
        Xs, Xh, Vs, Vh = y[0], y[1], y[2 + nb], y[3 + nb]
        a_s = (-p["Cs"] * Vs - p["Ks"] * Xs - np.dot(F_in, c) - p.get("g_shaft", 0.0)
               + p.get("unb_force", 0.0) * np.cos(p["omega_s"] * t + p.get("unb_phase", 0.0)))
        a_h = np.dot(F_out, c) - p["Fr"] - p.get("Kh", 0.0) * Xh - p.get("Ch", 0.0) * Vh
        a_b = F_in - F_out + p.get("f_centrifugal", 0.0) - p.get("g_ball", 0.0) * c
        out = [y[2 + nb:m], [a_s / p["Ms"], a_h / p["Mh"]], a_b / p["Mb"]]
        if Pd_in is not None:
            out += [Pd_in, Pd_out]
        return np.concatenate(out)


def ball_drop(race, R, rb, phi):
    """Drop of a ball of radius rb (m) into a gap on a race of radius R (m) when its nearer edge
    is at angle phi (rad) from the ball centre, and d(drop)/d(phi). The ball centre sits on its
    radius at rho with |centre - edge point| = rb, rho^2 - 2 rho R cos(phi) + R^2 - rb^2 = 0;
    the root on the ball's side, by the product of the roots (no cancellation), and rho' from
    differentiating the quadratic."""
    c, s = np.cos(phi), np.sin(phi)
    root = np.sqrt(np.maximum(rb * rb - R * R * s * s, 0.0))
    if race == "outer":            # inside the outer race: the smaller root
        rho = (R * R - rb * rb) / (R * c + root)
        drop = rho - (R - rb)
        sign = 1.0
    else:                          # outside the inner race: the larger root
        rho = R * c + root
        drop = (R + rb) - rho
        sign = -1.0
    drho = -rho * R * s / (rho - R * c)
    return drop, sign * drho


def pit_drop(race, R, rb, phi):
    """A pit on the ball (MODEL.md D14): the approach of a race of radius R into it, and its
    derivative in phi, when the pit's nearer edge is at angle phi on the ball (radius rb) from
    the contact. The race circle through the two edge points rb (cos phi, +-sin phi), centred
    on the contact normal at distance L from the ball centre (outer, concave: L - (R - rb) is
    the approach; inner, convex: (R + rb) - L), from the quadratic |E - C|^2 = R^2."""
    c, s = np.cos(phi), np.sin(phi)
    root = np.sqrt(np.maximum(R * R - rb * rb * s * s, 0.0))
    droot = -rb * rb * s * c / np.where(root > 0, root, np.inf)
    if race == "outer":            # the outer race's centre beyond the ball centre
        L = root - rb * c          # (rb cos phi + L)^2 + rb^2 sin^2 phi = R^2
        return L - (R - rb), droot + rb * s
    L = rb * c + root              # (L - rb cos phi)^2 + rb^2 sin^2 phi = R^2
    return (R + rb) - L, rb * s - droot


def model_params(s):
    """The model's SI parameters, derived from the scenario's inputs as docs/model.md states
    them (the same keys as :meth:`Scenario.kernel_params`, computed independently)."""
    b, rig, opt = s.bearing, s.rig, s.options
    w = opt.weights
    m_ball = b.ball_mass if b.ball_mass is not None else STEEL_DENSITY * np.pi * b.d ** 3 / 6
    omega_c = 0.5 * s.speed * (1.0 - b.d * np.cos(b.contact_angle) / b.D)    # MODEL.md §2
    K_in, K_out = hertz.contact(b, "inner").K, hertz.contact(b, "outer").K
    grounded = opt.housing == "grounded"           # D1: the printed K_h, C_h only when grounded
    # D10: a rigid hanger moves with the housing, its mass and the weights' with it
    Mh = rig.M_h + ((rig.m_hanger + s.load / G) if opt.hanger == "rigid" else 0.0)
    if opt.rig_damping == "paper":                 # Genta, C = eta K / w_s
        Cs, Ch = rig.loss_factor * rig.K_s / s.speed, rig.loss_factor * rig.K_h / s.speed
    elif grounded:                                 # D12: zeta on each body's own support
        Cs, Ch = 2 * opt.zeta * np.sqrt(rig.K_s * rig.M_s), 2 * opt.zeta * np.sqrt(rig.K_h * Mh)
    else:                                          # D12: the shaft and housing on K_s
        Cs, Ch = 2 * opt.zeta * np.sqrt(rig.K_s * (rig.M_s + Mh)), 0.0
    p = {
        "nb": b.n_balls, "Ms": rig.M_s, "Mh": Mh, "Mb": m_ball,
        "Ks": rig.K_s, "Cs": Cs, "Kh": rig.K_h if grounded else 0.0, "Ch": Ch if grounded else 0.0,
        "K_in": K_in, "K_out": K_out, "Pd": b.clearance,
        "Fr": s.load + ((rig.m_hanger + rig.M_h) * G if w else 0.0),   # D3
        "g_shaft": rig.M_s * G if w else 0.0, "g_ball": m_ball * G if w else 0.0,
        "f_centrifugal": m_ball * (b.D / 2) * omega_c ** 2 if opt.centrifugal else 0.0,  # D7
        "unb_force": s.unbalance * s.speed ** 2, "unb_phase": s.unbalance_phase,
        "omega_s": s.speed, "omega_c": omega_c, "theta0": s.theta0,
        "profile": opt.defect_profile, "rb": 0.5 * b.d,
        "defects": [],
    }
    if opt.slip > 0.0:
        # D13: the seeded draw of the wander is an input (bearing_cy.kinematics draws it);
        # its evaluation here is this model's own
        kin = s.kinematics()
        # docs/model.md: the cage's mean slip is 0.3 x the slip (the jitter level)
        p["slip"] = {"s_m": 0.3 * opt.slip, "cage": kin.cage,
                     "pocket": (kin.pocket[0], kin.pocket[1], kin.pocket[2])}
    p["defects"] = _defect_windows(s, omega_c)
    if not s.lubricated or opt.film_coupling == "series":
        p.update(_dry_law(opt, K_in, K_out))
    if not s.lubricated:
        p["coupling"] = "dry"
        return p
    p.update(_film_params(s))
    return p


def _defect_windows(s, omega_c):
    """The defect windows of ``s`` (a ball defect: two, one at each race), from the
    geometry of MODEL.md §8 and D14."""
    b = s.bearing
    windows = []
    for d in s.defects:
        if d.race == "ball":
            # D14: two windows, the pit facing the outer race (spin 0) and the inner (pi); a
            # half-angle b / d on the ball; the spin turns (D + d) / d per radian of orbit
            h = d.width / b.d
            for race, face in (("outer", 0.0), ("inner", np.pi)):
                R = 0.5 * (b.D + b.d) if race == "outer" else 0.5 * (b.D - b.d)
                peak = float(pit_drop(race, R, 0.5 * b.d, h)[0])
                windows.append({"race": race, "kind": "ball", "ball": d.ball,
                                "phi0": d.angle, "face": face, "half_angle": h, "R": R,
                                "depth": d.depth, "psi": min(peak, d.depth),
                                "rho": (b.D + b.d) / b.d})
            continue
        # the window's half-angle b / (2 R) with R = (D + d) / 2 outer, (D - d) / 2 inner; the
        # peak drop is the ball between both edges (MODEL.md §8), capped at the depth
        R = 0.5 * (b.D + b.d) if d.race == "outer" else 0.5 * (b.D - b.d)
        h = d.width / (2 * R)
        peak = float(ball_drop(d.race, R, 0.5 * b.d, h)[0])
        windows.append({"race": d.race, "angle": d.angle, "half_angle": h, "R": R,
                        "depth": d.depth, "psi": min(peak, d.depth),
                        "w": relative_speed(d.race, s.speed, omega_c)})
    return windows


def _dry_law(opt, K_in, K_out):
    """The D4 law's coefficients ``cdry_in, cdry_out, pdry`` and ``dtangent``."""
    p = {}
    # the D4 law: on dry contacts, and across the whole approach of film elements
    law, val = opt.dry_damping, opt.dry_damping_value
    p["dtangent"] = law == "tangent"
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


def _film_params(s):
    """The film element's (or the paper's film law's) parameters of a lubricated ``s``."""
    opt = s.options
    p = {"coupling": opt.film_coupling}
    lub = s.lubricant
    k_over = lub.k_ehl if lub.k_ehl is not None else (None, None)
    c_over = lub.c_ehl if lub.c_ehl is not None else (None, None)
    # an override is a constant; so is every coefficient with ehl = "frozen" (at the static Q_max)
    frozen = opt.ehl == "frozen" or lub.k_ehl is not None or lub.c_ehl is not None
    qmax = None
    law = opt.film_stiffness
    from bearing_cy.static import load_distribution
    if frozen or law == "regression":
        qmax = load_distribution(s)["q_max"]
    q = lub.q_reg
    for tag, fc, ko, co in zip(("film_in", "film_out"), s.films(), k_over, c_over):
        hc1 = _central_film_factor(s, fc.race) / lub.k_ehl_scale
        f = {"lam1": fc.lam1, "kl1": fc.kl1, "kc1": fc.kc1, "c1": fc.c1, "frozen": frozen,
             "q_reg": q, "law": law, "hc1": hc1, "z0": 0.0}
        if frozen:
            q0 = max(qmax, 0.0)
            # the tangent at Q_max: the central film's -dP/dh_c, or the regression
            kc = (q0 + q) / (0.067 * hc1 * (q0 + q) ** -0.067) if law == "central_film" \
                else float(lubrication.k_ehl(fc, q0))
            f["k_const"] = ko if ko is not None else kc
            f["c_const"] = co if co is not None else float(lubrication.c_ehl(fc, qmax))
            # a linear film whose zero is the central film at Q_max (MODEL.md §6)
            f["z0"] = -hc1 * (q0 + q) ** -0.067 - q0 / f["k_const"]
        elif law == "regression" and opt.film_coupling == "series":
            from scipy.integrate import quad
            qa = max(qmax, 1.0)
            f["z0"] = -hc1 * (qa + q) ** -0.067 - quad(
                lambda F: 1.0 / float(lubrication.k_ehl(fc, F + q)), 0.0, qa,
                epsabs=0.0, epsrel=1e-12, limit=200)[0]
        p[tag] = f
    return p


def _central_film_factor(s, race):
    """hc1 (m N^0.067) of Hamrock & Dowson's central film h_c = hc1 Q^-0.067 (1977):
    H_c = 2.69 U^0.67 G^0.53 W^-0.067 (1 - 0.61 e^(-0.73 k)) with the geometry of MODEL.md §3
    (contact angle 0) and the entraining velocity of §5, written out here."""
    b, lub = s.bearing, s.lubricant
    d, D = b.d * np.cos(b.contact_angle), b.D
    Rx = b.d * (D - d) / (2 * D) if race == "inner" else b.d * (D + d) / (2 * D)
    r = b.r_i if race == "inner" else b.r_o
    Ry = r * b.d / (2 * r - b.d)
    E = b.e_prime
    u = (D ** 2 - d ** 2) * s.speed / (4 * D)
    U, Gp = lub.eta0 * u / (E * Rx), lub.alpha_p * E
    k = 1.0339 * (Ry / Rx) ** 0.636
    return (2.69 * Rx * U ** 0.67 * Gp ** 0.53 * (E * Rx ** 2) ** 0.067
            * (1.0 - 0.61 * np.exp(-0.73 * k)))
