# cython: language_level=3, embedsignature=True
"""Compiled kernels of the bearing model (tier 2) and the thin :class:`Kernel` wrapper.

Equations of motion (MODEL.md §9), SI units, state
``y = [X_s, X_h, q_0..q_{nb-1}, V_s, V_h, v_0..v_{nb-1}]``::

    delta_in,i  = X_s cos th_i - q_i - C_r,i - beta_in,i psi
    delta_out,i = q_i - X_h cos th_i - beta_out,i psi
    M_s X_s'' = -C_s V_s - K_s X_s - sum F_in,i cos th_i - W_s + F_unb cos(w_s t + phi)
    M_b q_i'' = F_in,i - F_out,i + F_c - W_b cos th_i
    M_h X_h'' = sum F_out,i cos th_i - F_r - K_h X_h - C_h V_h

Each contact force is ``F = max(0, S(delta) + D(delta) delta')`` for ``delta > 0`` and 0 otherwise:
``S`` is the elastic law (Hertz, or Hertz and film in series, or the paper's sum) and ``D`` the
damping coefficient (dry law ``c delta^p``, or the film's ``c_EHL``). Both vanish as delta -> 0, so
the force is continuous at contact onset.

All kernels are ``noexcept nogil`` and trust their inputs: validation happens once, in Python, in
:mod:`bearing_cy.scenario`.
"""
import numpy as np
cimport numpy as cnp

from bearing_cy.c_math cimport sqrt, sin, cos, exp, log, pow, cbrt, fabs, M_PI
from posix.time cimport clock_gettime, timespec, CLOCK_MONOTONIC

cnp.import_array()

# exponents of the reconstructed film regressions (bearing_cy.lubrication)
DEF W_H = -0.073
DEF KL_W = 1.1678
DEF KL_LE = -0.928
DEF KL_LP = 0.3368
DEF KC_W = 0.7239
DEF KC_LP = 0.5396
DEF KC_LE = 1.6221
DEF CC_W = 1.1963
DEF CC_LE = -0.8472
DEF CC_LP = 0.3521


# ---------------------------------------------------------------------------------------------
# film coefficients as functions of the contact load Q (N)
cdef inline void film_k(const Film* f, double Q, double* k, double* dk) noexcept nogil:
    cdef double lq, ll, lam_e, kl, lk, kc
    if f.frozen:
        k[0] = f.k_const
        dk[0] = 0.0
        return
    if Q <= 1e-300:
        k[0] = 0.0
        dk[0] = 0.0
        return
    lq = log(Q)
    ll = f.log_lam1 + W_H * lq           # ln lambda
    lam_e = exp(KL_LE * ll)               # lambda^-0.928
    kl = f.kl1 * exp(KL_W * lq - lam_e + KL_LP * ll)
    lk = exp(KC_LE * ll)                  # lambda^1.6221
    kc = f.kc1 * exp(KC_W * lq + KC_LP * ll - lk)
    k[0] = kl + kc
    # d ln lambda / d ln Q = W_H
    dk[0] = (kl * (KL_W + W_H * (-KL_LE * lam_e + KL_LP))
             + kc * (KC_W + W_H * (KC_LP - KC_LE * lk))) / Q


cdef inline void film_c(const Film* f, double Q, double* c, double* dc) noexcept nogil:
    cdef double lq, ll, lam_e
    if f.frozen:
        c[0] = f.c_const
        dc[0] = 0.0
        return
    if Q <= 1e-300:
        c[0] = 0.0
        dc[0] = 0.0
        return
    lq = log(Q)
    ll = f.log_lam1 + W_H * lq
    lam_e = exp(CC_LE * ll)
    c[0] = f.c1 * exp(CC_W * lq - lam_e + CC_LP * ll)
    dc[0] = c[0] * (CC_W + W_H * (-CC_LE * lam_e + CC_LP)) / Q


cdef inline double contact_law(const Params* p, int r, double d, double dd,
                               double* dFd, double* dFv) noexcept nogil:
    """Force of one contact (race r) at approach d (m) and approach rate dd (m/s).

    Also returns dF/d(delta) and dF/d(delta') for the Jacobian."""
    cdef double K, sd, S, Sp, Dc, Dp, FH, dFH, k, dk, a, s, g, gp, ds, x, sx, dadd, dxdd
    cdef double c, dc, F, kk, e
    cdef int it
    dFd[0] = 0.0
    dFv[0] = 0.0
    if d <= 0.0:
        return 0.0
    K = p.K[r]
    sd = sqrt(d)
    if p.coupling == DRY:
        S = K * d * sd
        Sp = 1.5 * K * sd
        if p.cdry[r] > 0.0:
            # the default laws have exponent 1/2 or 3/2: avoid pow()
            if p.pdry == 0.5:
                Dc = p.cdry[r] * sd
            elif p.pdry == 1.5:
                Dc = p.cdry[r] * d * sd
            else:
                Dc = p.cdry[r] * pow(d, p.pdry)
            Dp = p.pdry * Dc / d
        else:
            Dc = 0.0
            Dp = 0.0
    else:
        # film coefficients follow the dry Hertz load of the same approach (MODEL.md D5; this
        # keeps the series law well-posed, see docs/model.md)
        FH = K * d * sd
        dFH = 1.5 * K * sd
        film_k(&p.film[r], FH, &k, &dk)
        if p.coupling == SERIES:
            if k <= 0.0:
                return 0.0
            # solve x + a x^1.5 = d for the Hertz part x, in s = sqrt(x): g(s) = s^2 + a s^3 - d
            # is convex, so Newton from an upper bound converges monotonically
            a = K / k
            e = a * sd                      # film compliance against Hertz's, at this approach
            if e < 0.25:
                # Hertz-dominated (the usual case): s = sqrt(d) (1 - e/2 + 5 e^2/8 + O(e^3)),
                # a start within ~1e-3 (Newton: three or four steps, no cbrt)
                s = sd * (1.0 - 0.5 * e + 0.625 * e * e)
            else:
                s = sd
                g = cbrt(d / a)
                if g < s:
                    s = g
            for it in range(100):
                g = s * s + a * s * s * s - d
                gp = 2.0 * s + 3.0 * a * s * s
                ds = g / gp
                s -= ds
                if fabs(ds) <= 1e-15 * s:
                    break
            x = s * s
            sx = s
            S = K * x * sx
            dadd = -K / (k * k) * dk * dFH
            dxdd = (1.0 - x * sx * dadd) / (1.0 + 1.5 * a * sx)
            Sp = 1.5 * K * sx * dxdd
        else:
            # PAPER: (K_H + k_EHL) delta^1.5 with k_EHL in N/mm and delta in mm
            kk = K + k * p.inv_sqrt_mm
            S = kk * d * sd
            Sp = 1.5 * kk * sd + dk * dFH * p.inv_sqrt_mm * d * sd
        film_c(&p.film[r], S, &c, &dc)
        Dc = c
        Dp = dc * Sp
    F = S + Dc * dd
    if F <= 0.0:
        # the contact cannot pull: the damper is not allowed to make the force negative
        return 0.0
    dFd[0] = Sp + Dp * dd
    dFv[0] = Dc
    return F


cdef inline void ball_psi(const Params* p, int i, double* psi_in, double* psi_out) noexcept nogil:
    # extra deflection of ball i from the defects it is inside (the deepest one counts)
    cdef int k
    psi_in[0] = 0.0
    psi_out[0] = 0.0
    for k in range(p.nd):
        if p.inside[i * p.nd + k]:
            if p.d_race[k] == INNER:
                if p.d_psi[k] > psi_in[0]:
                    psi_in[0] = p.d_psi[k]
            elif p.d_psi[k] > psi_out[0]:
                psi_out[0] = p.d_psi[k]


cdef void set_modes_from_geometry(double t, Params* p) noexcept nogil:
    cdef int r
    cdef double g[MAXR]
    bearing_roots(t, NULL, g, p)
    for r in range(p.nb * p.nd):
        p.inside[r] = 1 if g[r] > 0.0 else 0


cdef void bearing_roots(double t, const double* y, double* g, const Params* p) noexcept nogil:
    # g = sin^2(h/2) - sin^2(Delta/2): smooth, no wrap-around jump, > 0 inside the window
    cdef int i, k
    cdef double base = p.theta0 + p.omega_c * t
    cdef double dlt, s
    for i in range(p.nb):
        for k in range(p.nd):
            dlt = base + 2.0 * M_PI * i / p.nb - p.d_angle[k]
            if p.d_race[k] == INNER:
                dlt -= p.omega_s * t
            s = sin(0.5 * dlt)
            g[i * p.nd + k] = p.d_s2[k] - s * s


cdef inline void _balls(double t, const double* y, double* dy, double* f_in, double* f_out,
                        const Params* p) noexcept nogil:
    cdef int nb = p.nb
    cdef int i
    cdef double Xs = y[0], Xh = y[1], Vs = y[2 + nb], Vh = y[3 + nb]
    cdef double th = p.theta0 + p.omega_c * t
    cdef double c = cos(th), s = sin(th), ct
    cdef double half_pd = 0.5 * p.Pd
    cdef double psi_in, psi_out, d_in, d_out, Fi, Fo, a, b
    cdef double sum_s = 0.0, sum_h = 0.0
    for i in range(nb):
        ball_psi(p, i, &psi_in, &psi_out)
        d_in = Xs * c - y[2 + i] - half_pd * (1.0 - c) - psi_in
        d_out = y[2 + i] - Xh * c - psi_out
        Fi = contact_law(p, INNER, d_in, Vs * c - y[4 + nb + i], &a, &b)
        Fo = contact_law(p, OUTER, d_out, y[4 + nb + i] - Vh * c, &a, &b)
        if f_in != NULL:
            f_in[i] = Fi
            f_out[i] = Fo
        if dy != NULL:
            dy[4 + nb + i] = (Fi - Fo + p.f_centrifugal - p.g_ball * c) / p.Mb
        sum_s += Fi * c
        sum_h += Fo * c
        # rotate (c, s) to the next ball: one sin/cos per call instead of one per ball
        ct = c * p.cstep - s * p.sstep
        s = s * p.cstep + c * p.sstep
        c = ct
    if dy != NULL:
        for i in range(2 + nb):
            dy[i] = y[2 + nb + i]
        dy[2 + nb] = (-p.Cs * Vs - p.Ks * Xs - sum_s - p.g_shaft
                      + p.unb_force * cos(p.omega_s * t + p.unb_phase)) / p.Ms
        dy[3 + nb] = (sum_h - p.Fr - p.Kh * Xh - p.Ch * Vh) / p.Mh


cdef void bearing_rhs(double t, const double* y, double* dy, const Params* p) noexcept nogil:
    _balls(t, y, dy, NULL, NULL, p)


cdef void bearing_forces(double t, const double* y, double* f_in, double* f_out,
                         const Params* p) noexcept nogil:
    _balls(t, y, NULL, f_in, f_out, p)


cdef void bearing_jac(double t, const double* y, double* J, const Params* p) noexcept nogil:
    # column-major, J[j * n + i] = d f_i / d y_j (the SUNDIALS dense layout)
    cdef int nb = p.nb, n = p.n
    cdef int i, j, iq, iv, ia
    cdef int iXs = 0, iXh = 1, iVs = 2 + nb, iVh = 3 + nb, aS = 2 + nb, aH = 3 + nb
    cdef double Xs = y[0], Xh = y[1], Vs = y[2 + nb], Vh = y[3 + nb]
    cdef double th = p.theta0 + p.omega_c * t
    cdef double c = cos(th), s = sin(th), ct
    cdef double half_pd = 0.5 * p.Pd
    cdef double psi_in, psi_out, d_in, d_out, ai, bi, ao, bo
    for j in range(n * n):
        J[j] = 0.0
    for i in range(2 + nb):
        J[(2 + nb + i) * n + i] = 1.0
    J[iXs * n + aS] = -p.Ks / p.Ms
    J[iVs * n + aS] = -p.Cs / p.Ms
    J[iXh * n + aH] = -p.Kh / p.Mh
    J[iVh * n + aH] = -p.Ch / p.Mh
    for i in range(nb):
        iq = 2 + i
        iv = 4 + nb + i
        ia = 4 + nb + i
        ball_psi(p, i, &psi_in, &psi_out)
        d_in = Xs * c - y[iq] - half_pd * (1.0 - c) - psi_in
        d_out = y[iq] - Xh * c - psi_out
        contact_law(p, INNER, d_in, Vs * c - y[iv], &ai, &bi)
        contact_law(p, OUTER, d_out, y[iv] - Vh * c, &ao, &bo)
        # ball row: (F_in - F_out) / M_b
        J[iXs * n + ia] += ai * c / p.Mb
        J[iq * n + ia] += (-ai - ao) / p.Mb
        J[iXh * n + ia] += ao * c / p.Mb
        J[iVs * n + ia] += bi * c / p.Mb
        J[iv * n + ia] += (-bi - bo) / p.Mb
        J[iVh * n + ia] += bo * c / p.Mb
        # shaft row: -sum F_in c / M_s
        J[iXs * n + aS] -= ai * c * c / p.Ms
        J[iq * n + aS] += ai * c / p.Ms
        J[iVs * n + aS] -= bi * c * c / p.Ms
        J[iv * n + aS] += bi * c / p.Ms
        # housing row: +sum F_out c / M_h
        J[iq * n + aH] += ao * c / p.Mh
        J[iXh * n + aH] -= ao * c * c / p.Mh
        J[iv * n + aH] += bo * c / p.Mh
        J[iVh * n + aH] -= bo * c * c / p.Mh
        ct = c * p.cstep - s * p.sstep
        s = s * p.cstep + c * p.sstep
        c = ct


# ---------------------------------------------------------------------------------------------
_RACES = {"inner": INNER, "outer": OUTER}
_COUPLINGS = {"dry": DRY, "series": SERIES, "paper": PAPER}


cdef void _fill_film(Film* f, dict d):
    f.lam1 = d.get("lam1", 1.0)
    f.log_lam1 = np.log(f.lam1) if f.lam1 > 0 else -np.inf
    f.kl1 = d.get("kl1", 0.0)
    f.kc1 = d.get("kc1", 0.0)
    f.c1 = d.get("c1", 0.0)
    f.frozen = 1 if d.get("frozen", False) else 0
    f.k_const = d.get("k_const", 0.0)
    f.c_const = d.get("c_const", 0.0)


cdef class Kernel:
    """The compiled model for one scenario: right-hand side, Jacobian, roots and contact forces.

    Built from the plain dict of :meth:`bearing_cy.scenario.Scenario.kernel_params` (SI units),
    which has validated everything; the methods here are thin, checked wrappers for Python use
    (tests, cross-check backends). Integrators cimport the C functions instead.

    Parameters
    ----------
    params : dict
        Model parameters; see :meth:`bearing_cy.scenario.Scenario.kernel_params`.

    Examples
    --------
    >>> import numpy as np
    >>> from bearing_cy.scenario import Scenario
    >>> k = Scenario().kernel()
    >>> k.n, k.nb
    (20, 8)
    >>> dy = k.rhs(0.0, np.zeros(k.n))
    """

    def __init__(self, dict params):
        cdef int k
        nb = int(params["nb"])
        defects = list(params.get("defects", ()))
        if not 1 <= nb <= MAXB:
            raise ValueError(f"nb = {nb}: accepted range [1, {MAXB}]")
        if len(defects) > MAXD:
            raise ValueError(f"defects: at most {MAXD} defects per bearing, got {len(defects)}")
        self.info = dict(params)
        p = &self.p
        p.nb = nb
        p.nd = len(defects)
        p.n = 2 * (2 + nb)
        p.Ms, p.Mh, p.Mb = params["Ms"], params["Mh"], params["Mb"]
        p.Ks, p.Cs = params["Ks"], params["Cs"]
        p.Kh, p.Ch = params.get("Kh", 0.0), params.get("Ch", 0.0)
        p.K[0], p.K[1] = params["K_in"], params["K_out"]
        p.cdry[0], p.cdry[1] = params.get("cdry_in", 0.0), params.get("cdry_out", 0.0)
        p.pdry = params.get("pdry", 0.5)
        p.Pd = params["Pd"]
        p.Fr = params["Fr"]
        p.g_shaft = params.get("g_shaft", 0.0)
        p.g_ball = params.get("g_ball", 0.0)
        p.f_centrifugal = params.get("f_centrifugal", 0.0)
        p.unb_force = params.get("unb_force", 0.0)
        p.unb_phase = params.get("unb_phase", 0.0)
        p.omega_s = params["omega_s"]
        p.omega_c = params["omega_c"]
        p.theta0 = params.get("theta0", 0.0)
        p.cstep = np.cos(2 * np.pi / nb)
        p.sstep = np.sin(2 * np.pi / nb)
        p.coupling = _COUPLINGS[params.get("coupling", "dry")]
        _fill_film(&p.film[0], dict(params.get("film_in", {})))
        _fill_film(&p.film[1], dict(params.get("film_out", {})))
        p.inv_sqrt_mm = 1.0 / np.sqrt(1e-3)
        for k, d in enumerate(defects):
            p.d_race[k] = _RACES[d["race"]]
            p.d_angle[k] = d["angle"]
            p.d_s2[k] = np.sin(0.5 * d["half_angle"]) ** 2
            p.d_psi[k] = d["psi"]
        for k in range(MAXR):
            p.inside[k] = 0
        set_modes_from_geometry(0.0, p)

    @property
    def n(self):
        """Number of states, 2 (2 + nb)."""
        return self.p.n

    @property
    def nb(self):
        return self.p.nb

    @property
    def nd(self):
        return self.p.nd

    def copy(self):
        """An independent kernel with the same parameters and modes."""
        cdef Kernel k = Kernel(self.info)
        k.p = self.p
        return k

    def _state(self, y):
        a = np.ascontiguousarray(y, dtype=np.float64)
        if a.ndim != 1 or a.shape[0] != self.p.n:
            raise ValueError(f"y: expected a state vector of length {self.p.n}, got shape {a.shape}")
        return a

    @property
    def modes(self):
        """Mode flags, int array (nb, nd): 1 while ball i is inside defect k (a copy)."""
        out = np.zeros((self.p.nb, self.p.nd), dtype=np.int32)
        for i in range(self.p.nb * self.p.nd):
            out.flat[i] = self.p.inside[i]
        return out

    @modes.setter
    def modes(self, value):
        v = np.asarray(value, dtype=np.int32).reshape(-1)
        if v.shape[0] != self.p.nb * self.p.nd:
            raise ValueError(f"modes: expected {self.p.nb * self.p.nd} flags, got {v.shape[0]}")
        for i in range(v.shape[0]):
            self.p.inside[i] = 1 if v[i] else 0

    def set_modes_from_geometry(self, double t):
        """Set the mode flags from the ball angles at time t (s)."""
        set_modes_from_geometry(t, &self.p)

    def rhs(self, double t, y):
        """dy/dt at (t, y) with the current modes."""
        cdef cnp.ndarray[cnp.float64_t, ndim=1] a = self._state(y)
        cdef cnp.ndarray[cnp.float64_t, ndim=1] dy = np.empty(self.p.n)
        bearing_rhs(t, &a[0], &dy[0], &self.p)
        return dy

    def jac(self, double t, y):
        """Analytic Jacobian, (n, n) array with J[i, j] = d f_i / d y_j."""
        cdef cnp.ndarray[cnp.float64_t, ndim=1] a = self._state(y)
        cdef cnp.ndarray[cnp.float64_t, ndim=1] J = np.empty(self.p.n * self.p.n)
        bearing_jac(t, &a[0], &J[0], &self.p)
        return J.reshape(self.p.n, self.p.n).T.copy()

    def roots(self, double t, y=None):
        """Root functions, (nb * nd,): > 0 while ball i is inside defect k (index i * nd + k)."""
        cdef cnp.ndarray[cnp.float64_t, ndim=1] g = np.empty(max(1, self.p.nb * self.p.nd))
        bearing_roots(t, NULL, &g[0], &self.p)
        return g[: self.p.nb * self.p.nd].copy()

    def forces(self, double t, y):
        """Per-ball contact forces (f_in, f_out), N, with the current modes."""
        cdef cnp.ndarray[cnp.float64_t, ndim=1] a = self._state(y)
        cdef cnp.ndarray[cnp.float64_t, ndim=1] fi = np.empty(self.p.nb)
        cdef cnp.ndarray[cnp.float64_t, ndim=1] fo = np.empty(self.p.nb)
        bearing_forces(t, &a[0], &fi[0], &fo[0], &self.p)
        return fi, fo

    def contact_force(self, str race, double delta, double ddelta=0.0):
        """One contact's force law: (F, dF/d delta, dF/d delta_dot) at approach delta (m)."""
        cdef double a, b, F
        F = contact_law(&self.p, _RACES[race], delta, ddelta, &a, &b)
        return F, a, b

    def on_grid(self, t, Y):
        """Per-ball forces and accelerations on an output grid, modes from the geometry.

        Parameters
        ----------
        t : (m,) array, s
        Y : (m, n) array of states

        Returns
        -------
        f_in, f_out : (m, nb) arrays, N
        dY : (m, n) array, the right-hand side at each row
        """
        cdef cnp.ndarray[cnp.float64_t, ndim=1] tt = np.ascontiguousarray(t, dtype=np.float64)
        cdef cnp.ndarray[cnp.float64_t, ndim=2] YY = np.ascontiguousarray(Y, dtype=np.float64)
        cdef int m = tt.shape[0], n = self.p.n, nb = self.p.nb, r
        if YY.shape[0] != m or YY.shape[1] != n:
            raise ValueError(f"Y: expected shape ({m}, {n}), got {(YY.shape[0], YY.shape[1])}")
        cdef cnp.ndarray[cnp.float64_t, ndim=2] fi = np.empty((m, nb))
        cdef cnp.ndarray[cnp.float64_t, ndim=2] fo = np.empty((m, nb))
        cdef cnp.ndarray[cnp.float64_t, ndim=2] dY = np.empty((m, n))
        cdef Params q = self.p
        if m == 0:
            return fi, fo, dY
        with nogil:
            for r in range(m):
                set_modes_from_geometry(tt[r], &q)
                _balls(tt[r], &YY[r, 0], &dY[r, 0], &fi[r, 0], &fo[r, 0], &q)
        return fi, fo, dY


# ---------------------------------------------------------------------------------------------
# timing loops for bench/run.py: the kernels called from C, without the GIL or Python in between

def time_rhs(Kernel kernel not None, y, long n=1000000, str what="rhs"):
    """Mean cost of one compiled kernel call, ns, over ``n`` calls in a nogil C loop.

    Parameters
    ----------
    kernel : Kernel
    y : array_like, (kernel.n,)
        State at which to evaluate (e.g. the static equilibrium).
    n : int
        Number of calls (>= 1).
    what : {"rhs", "jac", "roots"}
        Which kernel to time.

    Returns
    -------
    float
        Wall time per call, ns. The time advances by 1e-9 s per call, so the cage angle (and
        its sin/cos) changes from call to call as it does inside a solver.

    Examples
    --------
    >>> import numpy as np
    >>> from bearing_cy.scenario import Scenario
    >>> from bearing_cy.static import equilibrium
    >>> s = Scenario()
    >>> time_rhs(s.kernel(), equilibrium(s), n=1000) > 0
    True
    """
    cdef cnp.ndarray[cnp.float64_t, ndim=1] a = kernel._state(y)
    if n < 1:
        raise ValueError(f"n = {n}: accepted range n >= 1")
    if what not in ("rhs", "jac", "roots"):
        raise ValueError(f"what = {what!r}: accepted 'rhs', 'jac' or 'roots'")
    cdef int w = 0 if what == "rhs" else (1 if what == "jac" else 2)
    cdef Params q = kernel.p
    cdef double dy[MAXN]
    cdef double g[MAXR]
    cdef double* J = NULL
    cdef cnp.ndarray[cnp.float64_t, ndim=1] Jbuf = np.empty(q.n * q.n)
    cdef long i
    cdef double sink = 0.0
    cdef timespec t0, t1
    J = &Jbuf[0]
    with nogil:
        clock_gettime(CLOCK_MONOTONIC, &t0)
        for i in range(n):
            if w == 0:
                bearing_rhs(1e-9 * i, &a[0], dy, &q)
                sink += dy[q.n - 1]
            elif w == 1:
                bearing_jac(1e-9 * i, &a[0], J, &q)
                sink += J[q.n * q.n - 1]
            else:
                bearing_roots(1e-9 * i, &a[0], g, &q)
                sink += g[0]
        clock_gettime(CLOCK_MONOTONIC, &t1)
    if sink != sink:
        raise FloatingPointError("the kernel returned NaN at this state")
    return ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / n
