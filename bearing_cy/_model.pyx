# cython: language_level=3, embedsignature=True
"""Compiled kernels of the bearing model (tier 2) and the thin :class:`Kernel` wrapper.

Equations of motion (MODEL.md §9, docs/model.md §5), SI units, state
``y = [X_s, X_h, q_0..q_{nb-1}, V_s, V_h, v_0..v_{nb-1}, (z_in_0..z_in_{nb-1},
z_out_0..z_out_{nb-1})]``::

    delta_in,i  = X_s cos th_i - q_i - C_r,i - psi_in,i(t)
    delta_out,i = q_i - X_h cos th_i - psi_out,i(t)
    M_s X_s'' = -C_s V_s - K_s X_s - sum F_in,i cos th_i - W_s + F_unb cos(w_s t + phi)
    M_b q_i'' = F_in,i - F_out,i + F_c - W_b cos th_i
    M_h X_h'' = sum F_out,i cos th_i - F_r - K_h X_h - C_h V_h

Contact laws (``F >= 0`` always, every force continuous at contact onset):

- dry: ``F = K delta^1.5 + D(delta) delta'``, ``D = c delta^p`` (the D4 law);
- film element (``series``, the default when lubricated): Hertz compression ``x = delta - z``,
  ``F_H = K x^1.5``; the film (massless) carries the same force, ``F_H = P(z) + c_EHL z'``, with
  ``P`` the film's elastic law: by default ``z(P) = -h_c(P + q_reg)``, minus Hamrock and
  Dowson's central film (the film separates the surfaces: MODEL.md §6), whose tangent
  ``dP/dz = -dP/dh_c`` is the element's stiffness; so ``z' = (F_H - P(z)) / c_EHL``. The D4 damper acts across the whole approach:
  ``F = F_H + D delta'`` with ``D = beta dF/d(delta)``, the quasi-static series tangent
  ``K_H' k / (K_H' + k)``. Film coefficients are taken at ``F + q_reg`` so that an unloaded
  film relaxes to ``z = 0`` with a bounded time constant.
- ``paper``: eq. 17 as printed, ``F = (K_H + k_EHL) delta^1.5 + c_EHL delta'``.

``psi`` is the defect's extra deflection: the rectangle (``step``) or the ball's path over the
gap (``path``, MODEL.md D11), whose rate ``psi'`` enters ``delta'``.

All kernels are ``noexcept nogil`` and trust their inputs: validation happens once, in Python, in
:mod:`bearing_cy.scenario`.
"""
import numpy as np
cimport numpy as cnp

from bearing_cy.c_math cimport (sqrt, sin, cos, exp, log, log1p, expm1, pow, cbrt, fabs,
                                frexp, nearbyint, isfinite, M_PI)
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

# film tables: nodes per decade of the film force, and the range they cover (N)
DEF TABLE_PPD = 32
DEF TABLE_PLO = 1e-4          # x q_reg
DEF TABLE_PHI = 1e6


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


# ---------------------------------------------------------------------------------------------
# the film element's elastic law: compression z (m) as a function of the film force P (N)

cdef inline double film_compression(const Film* f, double P, double* zp,
                                    double* zpp) noexcept nogil:
    """Film compression z(P) (m) at film force P (N), dz/dP = 1 / k (m/N) and d2z/dP2.

    z(P) = -h_c(P + q_reg) (central film) or z0 + int_0^P dF / k_EHL(F + q_reg) (regression):
    cubic Hermite on the table's nodes (log-spaced in P, so the index is found in O(1)) with
    the exact slopes; linear beyond the last node and below 0 (a negative P comes only from an
    integrator's overshoot). z < 0: the film's thickness takes clearance."""
    cdef int j, nt = f.nt, ex
    cdef double h, ih, u, z0, z1, s0, s1
    if f.frozen:
        zp[0] = 1.0 / f.k_const
        zpp[0] = 0.0
        return f.z0 + P / f.k_const
    if P <= 0.0:
        zp[0] = f.tzp[0]
        zpp[0] = 0.0
        return f.tz[0] + P * f.tzp[0]
    if P >= f.tp[nt - 1]:
        zp[0] = f.tzp[nt - 1]
        zpp[0] = 0.0
        return f.tz[nt - 1] + (P - f.tp[nt - 1]) * f.tzp[nt - 1]
    if P < f.tp[1]:
        j = 0
    else:
        # the node from ln(P / P_1) estimated from the binary exponent (frexp) and a quadratic
        # for ln(x) on [1, 2) (within 0.007, a tenth of a node: the loops below settle it)
        u = 2.0 * frexp(P * f.itp1, &ex) - 1.0
        j = 1 + <int>(((ex - 1) * 0.6931471805599453 + u * (0.94075924 - 0.25433892 * u))
                      * f.idl)
        if j < 1:
            j = 1
        if j > nt - 2:
            j = nt - 2
        while j > 1 and f.tp[j] > P:
            j -= 1
        while j < nt - 2 and f.tp[j + 1] <= P:
            j += 1
    h = f.tp[j + 1] - f.tp[j]
    ih = 1.0 / h
    u = (P - f.tp[j]) / h
    z0 = f.tz[j]
    z1 = f.tz[j + 1]
    s0 = f.tzp[j] * h
    s1 = f.tzp[j + 1] * h
    zp[0] = ((6 * u * u - 6 * u) * (z0 - z1) + (3 * u * u - 4 * u + 1) * s0
             + (3 * u * u - 2 * u) * s1) / h
    zpp[0] = ((12 * u - 6) * (z0 - z1) + (6 * u - 4) * s0 + (6 * u - 2) * s1) / (h * h)
    return ((1 + 2 * u) * (1 - u) * (1 - u) * z0 + u * (1 - u) * (1 - u) * s0
            + u * u * (3 - 2 * u) * z1 + u * u * (u - 1) * s1)


cdef inline void film_damping(const Film* f, double P, double* c, double* dc) noexcept nogil:
    """Film damping c_EHL (N s/m) and dc/dP of a film carrying the elastic force P: taken at
    P+ + q_reg, like its stiffness (the film's coefficients follow its own load).

    Taking c_EHL at the contact force F_H = P + c z' instead makes the damper ill-posed,
    because c_EHL grows faster than the force (c ~ Q^1.2): a film being loaded would then
    compress the slower, the harder it is pushed (docs/model.md §5)."""
    cdef double dcq
    if P > 0.0:
        film_c(f, P + f.q_reg, c, &dcq)
        dc[0] = dcq
    else:
        film_c(f, f.q_reg, c, &dcq)
        dc[0] = 0.0


# ---------------------------------------------------------------------------------------------
# contact laws

cdef inline double contact_law(const Params* p, int r, double d, double dd,
                               double* dFd, double* dFv) noexcept nogil:
    """Force of one contact without a film state (dry, paper), race r, at approach d (m)
    and approach rate dd (m/s). Also returns dF/d(delta) and dF/d(delta') for the Jacobian."""
    cdef double K, sd, S, Sp, Dc, Dp, FH, dFH, k, dk, c, dc, F, kk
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
        # PAPER: (K_H + k_EHL) delta^1.5 with k_EHL in N/mm and delta in mm, the film
        # coefficients taken at the dry Hertz load of the same approach
        FH = K * d * sd
        dFH = 1.5 * K * sd
        film_k(&p.film[r], FH, &k, &dk)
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


cdef inline double _damp_coef(const Params* p, int r, double x, double KH, double kf,
                              double kf2, double* Dx, double* Dz) noexcept nogil:
    """The D4 damper across a film contact: D (N s/m) at Hertz compression x > 0, with
    dD/dx and dD/dz at fixed delta. "tangent": D = beta K_H' kf / (K_H' + kf)."""
    cdef double Dl, Dlx, s, sx, w
    if p.cdry[r] <= 0.0:
        Dx[0] = 0.0
        Dz[0] = 0.0
        return 0.0
    sx = sqrt(x)
    if p.pdry == 0.5:
        Dl = p.cdry[r] * sx
    elif p.pdry == 1.5:
        Dl = p.cdry[r] * x * sx
    else:
        Dl = p.cdry[r] * pow(x, p.pdry)
    Dlx = p.pdry * Dl / x
    if not p.dtangent:
        Dx[0] = Dlx
        Dz[0] = -Dlx
        return Dl
    w = 1.0 / (KH + kf)
    s = kf * w
    # ds/dx = -kf (dK_H'/dx) / (K_H' + kf)^2 with dK_H'/dx = 0.75 K / sqrt(x); Dl/sqrt(x) is
    # finite as x -> 0, so the product is formed from it
    Dx[0] = Dlx * s - kf * w * w * 0.75 * p.K[r] * (Dl / sx)
    Dz[0] = -Dx[0] + Dl * KH * w * w * kf2
    return Dl * s


cdef inline double film_contact(const Params* p, int r, double d, double dd, double P,
                                double* Pd, double* dFd, double* dFv, double* dFP,
                                double* dPd, double* dPP) noexcept nogil:
    """Film-element contact (SERIES) of race r: force F (N) at approach d (m), rate dd (m/s)
    and film force P (N, the state), and the state's rate Pd = P' (N/s). With dFd != NULL also
    the derivatives dF/d(delta), dF/d(delta'), dF/dP, dP'/d(delta), dP'/dP.

    The film carries the Hertz force through its spring and damper: F_H = P + c_EHL z', with
    z = z(P) the film compression (negative: minus the film's thickness), so P' = z' / z'(P) =
    (F_H - P) / (c_EHL dz/dP), and the Hertz compression is x = delta - z."""
    cdef const Film* f = &p.film[r]
    cdef double K = p.K[r]
    cdef double z, zp, zpp, zq, x, sx, FH, KH, c, dc, Pdot, kf, D, Dx, Dz, F, w, Dl, Dk
    cdef double pos
    z = film_compression(f, P, &zp, &zpp)
    pos = 1.0
    x = d - z
    if x > 0.0:
        sx = sqrt(x)
        FH = K * x * sx
        KH = 1.5 * K * sx
    else:
        FH = 0.0
        KH = 0.0
    film_damping(f, P, &c, &dc)
    Pdot = (FH - P) / (c * zp)
    Pd[0] = Pdot
    if dFd != NULL:
        dPd[0] = KH / (c * zp)
        dPP[0] = -pos * KH / c - 1.0 / (c * zp) - Pdot * (dc / c + zpp / zp)
        dFd[0] = 0.0
        dFv[0] = 0.0
        dFP[0] = 0.0
    if x <= 0.0:
        return 0.0
    kf = 1.0 / zp
    D = _damp_coef(p, r, x, KH, kf, 0.0, &Dx, &Dz)
    F = FH + D * dd
    if F <= 0.0:
        return 0.0
    if dFd != NULL:
        dFd[0] = KH + Dx * dd
        # through x (dz/dP = zp while z > 0) and through kf = 1 / zp (dkf/dP = -zpp / zp^2)
        Dk = 0.0
        if p.dtangent and p.cdry[r] > 0.0:
            w = 1.0 / (KH + kf)
            Dl = D / (kf * w)
            Dk = Dl * KH * w * w
        dFP[0] = -pos * zp * (KH + Dx * dd) - Dk * zpp / (zp * zp) * dd
        dFv[0] = D
    return F


cdef inline double static_film(const Params* p, int r, double d, double* kt) noexcept nogil:
    """Quasi-static film contact (z' = 0): the force F = P (N) at approach d when the film
    carries it, F_H(d - z(P)) = P, and the series tangent stiffness kt = K_H' k / (K_H' + k)
    (N/m). g(P) = P - F_H(d - z(P)) rises with P (z(P) rises): safeguarded Newton on
    [0, F_H(d - z(0))]; no force while d <= z(0), the unloaded film's thickness (negated)."""
    cdef const Film* f = &p.film[r]
    cdef double K = p.K[r], lo, hi, P, Pn, z, zp, zpp, x, sx, g, KH
    cdef int it
    kt[0] = 0.0
    x = d - f.zmin
    if x <= 0.0:
        return 0.0
    lo = 0.0
    hi = K * x * sqrt(x)
    P = hi
    for it in range(200):
        z = film_compression(f, P, &zp, &zpp)
        x = d - z
        if x > 0.0:
            sx = sqrt(x)
            g = P - K * x * sx
            KH = 1.5 * K * sx
        else:
            g = P
            KH = 0.0
        if g > 0.0:
            hi = P
        else:
            lo = P
        Pn = P - g / (1.0 + KH * zp)
        if not (Pn > lo and Pn < hi):
            Pn = 0.5 * (lo + hi)
        if fabs(Pn - P) <= 1e-15 * (fabs(P) + 1e-300) or hi - lo <= 1e-15 * hi:
            P = Pn
            break
        P = Pn
    z = film_compression(f, P, &zp, &zpp)
    x = d - z
    if x <= 0.0:
        return 0.0
    KH = 1.5 * K * sqrt(x)
    kt[0] = KH / (1.0 + KH * zp)
    return P


# ---------------------------------------------------------------------------------------------
# defects: extra deflection and its rate

cdef inline double psi_curved(int race, double R, double rb, double phi,
                              double* dpsi) noexcept nogil:
    """Drop of the ball centre (m) when the nearer edge of the gap is at angle phi from it, on a
    race of radius R (outer: concave, inner: convex), and d psi / d phi. Written without the
    cancellation of R cos(phi) - (R - r_b) for small phi."""
    cdef double sh = sin(0.5 * phi), ch = cos(0.5 * phi)
    cdef double s = 2.0 * sh * ch, c = 1.0 - 2.0 * sh * sh
    cdef double a = rb * rb - R * R * s * s, S, v
    S = sqrt(a) if a > 0.0 else 0.0
    v = R * R * s * s / (rb + S)
    if race == OUTER:
        dpsi[0] = -R * s + (R * R * s * c / S if S > 0.0 else 0.0)
        return v - 2.0 * R * sh * sh
    dpsi[0] = R * s + (R * R * s * c / S if S > 0.0 else 0.0)
    return v + 2.0 * R * sh * sh


cdef inline double _wrap(double a) noexcept nogil:
    return a - 2.0 * M_PI * nearbyint(a / (2.0 * M_PI))


cdef inline double slip_angles(double t, const Params* p, double* th, double* phi,
                               double* w) noexcept nogil:
    """With slip: the cage angle theta_c(t) (returned), each ball's pocket wander phi_i(t)
    into phi, its angle theta_c + 2 pi i / nb + phi_i into th (rad) and its rate into w
    (rad/s)."""
    cdef int i, j, r
    cdef double base, rate, a, b, x
    cdef double sj[MAXW]
    cdef double cj[MAXW]
    base = p.theta0 + p.omega_k * t
    rate = p.omega_k
    for j in range(p.nwc):
        x = p.wc_w[j] * t + p.wc_p[j]
        base += p.wc_a[j] * sin(x)
        rate += p.wc_a[j] * p.wc_w[j] * cos(x)
    for j in range(p.nwb):
        x = p.wb_w[j] * t
        sj[j] = sin(x)
        cj[j] = cos(x)
    for i in range(p.nb):
        a = 0.0
        b = rate
        for j in range(p.nwb):
            r = i * p.nwb + j
            a += p.wb_A[r] * sj[j] + p.wb_B[r] * cj[j]
            b += p.wb_w[j] * (p.wb_A[r] * cj[j] - p.wb_B[r] * sj[j])
        phi[i] = a
        th[i] = base + 2.0 * M_PI * i / p.nb + a
        w[i] = b
    return base


cdef inline double cos_small(double x) noexcept nogil:
    # cos x for |x| <= 0.06 rad (the pocket wander), to rounding (next term x^10 / 10!)
    cdef double x2 = x * x
    return 1.0 - x2 * (0.5 - x2 * (1.0 / 24 - x2 * (1.0 / 720 - x2 / 40320.0)))


cdef inline double sin_small(double x) noexcept nogil:
    # sin x for |x| <= 0.06 rad, to rounding (next term x^11 / 11!)
    cdef double x2 = x * x
    return x * (1.0 - x2 * (1.0 / 6 - x2 * (1.0 / 120 - x2 * (1.0 / 5040 - x2 / 362880.0))))


cdef void ball_angles(double t, const Params* p, double* th, double* w) noexcept nogil:
    """theta_i(t) (rad, unwrapped) of every ball into th, and (w != NULL) its rate (rad/s):
    with slip the cage's mean speed and wander plus each ball's pocket wander (MODEL.md D13,
    bearing_cy.kinematics); without, the paper's theta0 + omega_c t + 2 pi i / nb."""
    cdef int i
    cdef double base
    cdef double phi[MAXB]
    cdef double wv[MAXB]
    if not p.slip_on:
        base = p.theta0 + p.omega_c * t
        for i in range(p.nb):
            th[i] = base + 2.0 * M_PI * i / p.nb
            if w != NULL:
                w[i] = p.omega_c
        return
    slip_angles(t, p, th, phi, wv)
    if w != NULL:
        for i in range(p.nb):
            w[i] = wv[i]


cdef inline double _delta_th(double t, double th, int i, int k, const Params* p) noexcept nogil:
    # unwrapped angle of ball i (at angle th) from the centre of defect k; for a ball defect,
    # the spin angle of the pitted ball from the centre of that window (its contact)
    cdef double dlt
    if p.d_kind[k] == ON_BALL:
        return p.d_rho[k] * (th - p.d_th0[k]) - p.d_angle[k]
    dlt = th - p.d_angle[k]
    if p.d_race[k] == INNER:
        dlt -= p.omega_s * t
    return dlt


cdef inline double _rate(double w, int k, const Params* p) noexcept nogil:
    # d Delta / dt of a ball turning at w (rad/s) against defect k
    if not p.slip_on:
        return p.d_w[k]
    if p.d_kind[k] == ON_BALL:
        return p.d_rho[k] * w
    return w - (p.omega_s if p.d_race[k] == INNER else 0.0)


cdef inline double psi_ball(int race, double R, double rb, double phi,
                            double* dpsi) noexcept nogil:
    """Approach (m) of a race of radius R (outer: concave, inner: convex) into a pit on a ball
    of radius rb whose nearer edge is at angle phi (on the ball) from the contact, and
    d psi / d phi: the construction of psi_curved with the ball as the pitted body,
    outer: rb (1 - cos phi) - (R - sqrt(R^2 - rb^2 sin^2 phi)); inner: rb (1 - cos phi) +
    R - sqrt(R^2 - rb^2 sin^2 phi) (MODEL.md D14)."""
    cdef double sh = sin(0.5 * phi), ch = cos(0.5 * phi)
    cdef double s = 2.0 * sh * ch, c = 1.0 - 2.0 * sh * sh
    cdef double a = R * R - rb * rb * s * s, S, v
    S = sqrt(a) if a > 0.0 else 0.0
    v = rb * rb * s * s / (R + S)
    if race == OUTER:
        dpsi[0] = rb * s - (rb * rb * s * c / S if S > 0.0 else 0.0)
        return 2.0 * rb * sh * sh - v
    dpsi[0] = rb * s + (rb * rb * s * c / S if S > 0.0 else 0.0)
    return 2.0 * rb * sh * sh + v


cdef inline void ball_psi(double t, const Params* p, int i, double th, double w,
                          double* psi_in, double* psi_out, double* dpsi_in,
                          double* dpsi_out) noexcept nogil:
    # extra deflection of ball i (at angle th, turning at w) from the defects it is inside (the deepest one
    # counts), and its rate (ball path only; the rectangle's is zero between its edges)
    cdef int k, r
    cdef double v, dv, phi, dphi
    psi_in[0] = 0.0
    psi_out[0] = 0.0
    dpsi_in[0] = 0.0
    dpsi_out[0] = 0.0
    for k in range(p.nd):
        r = i * p.nd + k
        if not p.inside[r]:
            continue
        if p.profile == STEP:
            v = p.d_psi[k]
            dv = 0.0
        else:
            # the nearer edge is at phi = h - side * Delta (the branch of this side, continued
            # smoothly past the centre until the integrator flips it there)
            phi = p.d_half[k] - p.side[r] * _wrap(_delta_th(t, th, i, k, p))
            if p.d_kind[k] == ON_BALL:
                v = psi_ball(p.d_race[k], p.d_R[k], p.rb, phi, &dphi)
            else:
                v = psi_curved(p.d_race[k], p.d_R[k], p.rb, phi, &dphi)
            if v >= p.d_depth[k]:
                v = p.d_depth[k]          # the ball touches the bottom
                dv = 0.0
            else:
                dv = -p.side[r] * _rate(w, k, p) * dphi
        if p.d_race[k] == INNER:
            if v > psi_in[0]:
                psi_in[0] = v
                dpsi_in[0] = dv
        elif v > psi_out[0]:
            psi_out[0] = v
            dpsi_out[0] = dv


cdef int geometric_side(double t, int i, int k, const Params* p) noexcept nogil:
    """Sign of the wrapped angle of ball i from the centre of defect k at t; exactly at the
    centre, the side the ball moves into."""
    cdef double th[MAXB]
    cdef double a
    ball_angles(t, p, th, NULL)
    if p.d_kind[k] == ON_BALL and i != p.d_ball[k]:
        return 1
    a = _wrap(_delta_th(t, th[i], i, k, p))
    if a > 0.0:
        return 1
    if a < 0.0:
        return -1
    return 1 if p.d_w[k] > 0.0 else -1


cdef void set_modes_from_geometry(double t, Params* p) noexcept nogil:
    cdef int r, i, k, nw = p.nb * p.nd
    cdef double g[MAXG]
    bearing_roots(t, NULL, g, p)
    for r in range(nw):
        p.inside[r] = 1 if g[r] > 0.0 else 0
    for i in range(p.nb):
        for k in range(p.nd):
            p.side[i * p.nd + k] = geometric_side(t, i, k, p)


cdef void root_event(double t, const double* y, int r, int sign, bint flipped, Params* p,
                     EventRec* e) noexcept nogil:
    """Root r of :func:`bearing_roots` crossed at t (state y), rising (sign > 0) or falling:
    flip its mode and record the event in e, with the ball's contact forces just before and
    just after the flip. The one place that decodes a root, for every integrator.

    r < nb nd is a window root: ``inside`` flips (sign > 0: an entry, whose side is the edge
    entered); r >= nb nd a centre root of the ball path: ``side`` flips (kind 0). The modes in
    p are those before the crossing, or with ``flipped`` those after it (RK4 takes them from
    the geometry at the step's end): they are stepped back for the forces before, and this
    root's side is left as it was."""
    cdef int nw = p.nb * p.nd
    cdef bint centre = r >= nw
    cdef int rr = r - nw if centre else r
    cdef int i = rr // p.nd, k = rr % p.nd, side0 = p.side[rr]
    cdef int kind = 0 if centre else (1 if sign > 0 else -1)
    cdef double f_in[MAXB]
    cdef double f_out[MAXB]
    e.t = t
    e.ball = i
    e.defect = p.d_src[k]
    e.race = p.d_race[k]
    e.kind = kind
    if flipped:
        if centre:
            p.side[rr] = -side0
        else:
            p.inside[rr] = 0 if kind > 0 else 1
    bearing_forces(t, y, f_in, f_out, p)
    e.f_in_before = f_in[i]
    e.f_out_before = f_out[i]
    if centre:
        p.side[rr] = -p.side[rr]
    else:
        p.inside[rr] = 1 if kind > 0 else 0
        if kind > 0:
            p.side[rr] = geometric_side(t, i, k, p)
    bearing_forces(t, y, f_in, f_out, p)
    e.f_in_after = f_in[i]
    e.f_out_after = f_out[i]
    if flipped:
        p.side[rr] = side0


cdef void bearing_roots(double t, const double* y, double* g, const Params* p) noexcept nogil:
    # window: g = sin^2(h/2) - sin^2(Delta/2): smooth, no wrap-around jump, > 0 inside.
    # centre (path): sin(Delta/2) of the unwrapped angle changes sign at every pass of the
    # centre and nowhere else (it is +-1 opposite the defect). A ball defect's windows belong
    # to its ball: for every other ball they are the constants -1 (outside) and 1.
    cdef int i, k, nw = p.nb * p.nd
    cdef double s
    cdef double th[MAXB]
    ball_angles(t, p, th, NULL)
    for i in range(p.nb):
        for k in range(p.nd):
            if p.d_kind[k] == ON_BALL and i != p.d_ball[k]:
                g[i * p.nd + k] = -1.0
                if p.profile == PATH:
                    g[nw + i * p.nd + k] = 1.0
                continue
            s = sin(0.5 * _delta_th(t, th[i], i, k, p))
            g[i * p.nd + k] = p.d_s2[k] - s * s
            if p.profile == PATH:
                g[nw + i * p.nd + k] = s


cdef inline void _balls(double t, const double* y, double* dy, double* f_in, double* f_out,
                        const Params* p) noexcept nogil:
    cdef int nb = p.nb, m = 2 + nb
    cdef int i
    cdef double Xs = y[0], Xh = y[1], Vs = y[2 + nb], Vh = y[3 + nb]
    cdef double th = p.theta0 + p.omega_c * t
    cdef double thv[MAXB]
    cdef double phv[MAXB]
    cdef double wv[MAXB]
    cdef double cb, sb
    cdef double c = cos(th), s = sin(th), ct
    cdef double half_pd = 0.5 * p.Pd
    cdef double psi_in, psi_out, dpsi_in, dpsi_out, d_in, d_out, dd_in, dd_out, Fi, Fo, a, b
    cdef double zdi, zdo
    cdef double sum_s = 0.0, sum_h = 0.0
    cdef bint film = p.coupling == SERIES
    if p.slip_on:
        th = slip_angles(t, p, thv, phv, wv)
        cb = cos(th)
        sb = sin(th)
    else:
        ball_angles(t, p, thv, wv)
        cb = c
        sb = s
    for i in range(nb):
        if p.slip_on:
            c = cb * cos_small(phv[i]) - sb * sin_small(phv[i])
        else:
            c = cb
        ball_psi(t, p, i, thv[i], wv[i], &psi_in, &psi_out, &dpsi_in, &dpsi_out)
        d_in = Xs * c - y[2 + i] - half_pd * (1.0 - c) - psi_in
        d_out = y[2 + i] - Xh * c - psi_out
        # approach rates along the contact normal, with the race surface's own motion
        dd_in = Vs * c - y[m + 2 + i] - dpsi_in
        dd_out = y[m + 2 + i] - Vh * c - dpsi_out
        if film:
            Fi = film_contact(p, INNER, d_in, dd_in, y[2 * m + i], &zdi, NULL, NULL, NULL,
                              NULL, NULL)
            Fo = film_contact(p, OUTER, d_out, dd_out, y[2 * m + nb + i], &zdo, NULL, NULL,
                              NULL, NULL, NULL)
            if dy != NULL:
                dy[2 * m + i] = zdi
                dy[2 * m + nb + i] = zdo
        else:
            Fi = contact_law(p, INNER, d_in, dd_in, &a, &b)
            Fo = contact_law(p, OUTER, d_out, dd_out, &a, &b)
        if f_in != NULL:
            f_in[i] = Fi
            f_out[i] = Fo
        if dy != NULL:
            dy[m + 2 + i] = (Fi - Fo + p.f_centrifugal - p.g_ball * c) / p.Mb
        sum_s += Fi * c
        sum_h += Fo * c
        # rotate (c, s) to the next ball: one sin/cos per call instead of one per ball
        ct = cb * p.cstep - sb * p.sstep
        sb = sb * p.cstep + cb * p.sstep
        cb = ct
    if dy != NULL:
        for i in range(m):
            dy[i] = y[m + i]
        dy[m] = (-p.Cs * Vs - p.Ks * Xs - sum_s - p.g_shaft
                 + p.unb_force * cos(p.omega_s * t + p.unb_phase)) / p.Ms
        dy[m + 1] = (sum_h - p.Fr - p.Kh * Xh - p.Ch * Vh) / p.Mh


# ---------------------------------------------------------------------------------------------
# the reduced model: balls without their own dynamics (Options.balls = "quasistatic",
# docs/model.md §5b)
#
# A ball whose own inertia is left out of its balance transmits what it receives: F_in + f =
# F_out, f = F_c - W_b cos(theta) its own radial force. Its two contacts then share the rings'
# approach Delta = delta_in + delta_out with S_in + f = S_out for the elastic forces (Hertz, and
# in series each contact's film at rest, z(S)): one monotone scalar equation per ball. The
# D4 dampers (D = beta dF/d delta on both contacts, the same beta) of the two contacts in series
# are beta times the chain's tangent, and the films' own dampers add their low-frequency share
# k^2 sum c_EHL / k_EHL^2. The balls' mass moves with the rings in each ball's static share
# (a Guyan condensation), so the rings' modes keep it.

ctypedef struct QSplit:
    double Sin, Sout      # elastic forces of the inner and outer contact, N (films at rest)
    double xi, xo         # Hertz compressions, m
    double KHi, KHo       # Hertz tangents 1.5 K x^0.5, N/m
    double zi, zo         # film compressions, m (0 when dry)
    double zpi, zpo       # dz/dP, m/N (0 when dry): 1 / k_EHL
    double zppi, zppo     # d2z/dP2
    double kch            # the chain's tangent dS/dDelta, N/m (0 while one contact is open)
    int closed            # both contacts carry load


cdef inline double _dry_root(const Params* p, double Dh, double af, double al, double ah,
                             double tg, double* cbo) noexcept nogil:
    """The lighter contact's t = S_l^(1/3) for a dry split of the Hertz approach Dh with both
    contacts closed (Dh^3 > a_h^3 |f|^2): G(t) = a_l t^2 + a_h (t^3 + |f|)^(2/3) - Dh = 0,
    a = K^(-2/3). G is convex and increasing for t >= 0, so from any t > 0 a Newton step lands
    on or above the root and from there Newton falls monotonically onto it. The start: ``tg``
    when > 0 (a close guess), else the first-order correction for |f| of t0 = K_c^(1/3)
    Dh^(1/2), the root for f = 0. *cbo = (t^3 + |f|)^(1/3)."""
    cdef double t = p.qk13 * sqrt(Dh), tn, w, e, cb, c1, c2, d, u, G, Gp, dt
    cdef int it
    if af <= 0.0:
        cbo[0] = t
        return t
    if tg > 0.0:
        t = tg
    e = af / (t * t * t)
    if e < 0.1:
        # |f| well below the lighter contact's load: G(t0 + e) ~ 2 (a_l + a_h) t0 e +
        # (2/3) a_h |f| / t0
        if not tg > 0.0:
            tn = t - ah * af / (3.0 * (al + ah) * t * t)
            if tn > 0.0:
                t = tn
            e = af / (t * t * t)
        w = t * t * t + af
        # w^(1/3) = t (1 + e)^(1/3): the series to e^2, then Newton steps (no cbrt)
        cb = t * (1.0 + e * (1.0 / 3.0 - e / 9.0))
        cb -= (cb * cb * cb - w) / (3.0 * cb * cb)
        if e > 1e-3:
            cb -= (cb * cb * cb - w) / (3.0 * cb * cb)
        for it in range(60):
            G = al * t * t + ah * cb * cb - Dh
            Gp = 2.0 * al * t + 2.0 * ah * t * t / cb
            dt = G / Gp
            t -= dt
            # d(w^(1/3)) = t^2 dt / w^(2/3): cb follows t (its error is second order in dt);
            # over the larger steps of a lighter ball, settled by a Newton step for the root
            cb -= t * t * dt / (cb * cb)
            if e > 1e-3:
                w = t * t * t + af
                cb -= (cb * cb * cb - w) / (3.0 * cb * cb)
            # quadratic convergence: the error after this step is ~ (dt / t)^2 / 2
            if fabs(dt) <= 1e-8 * t:
                break
        cbo[0] = cb
        return t
    # a lightly loaded ball, near the lighter contact's onset: G without the cancellation of
    # a_h (t^3 + |f|)^(2/3) against a_h |f|^(2/3): g(t) = a_l t^2 + a_h |f|^(2/3)
    # expm1((2/3) log1p(t^3 / |f|)) - d, d = Dh - a_h |f|^(2/3) > 0; sqrt(d / a_l) is above
    # the root (g is convex)
    c1 = cbrt(af)
    c2 = ah * c1 * c1
    d = Dh - c2
    t = sqrt(d / al) if d > 0.0 else 0.0
    for it in range(100):
        if not t > 0.0:
            break
        u = t * t * t / af
        G = al * t * t + c2 * expm1((2.0 / 3.0) * log1p(u)) - d
        Gp = 2.0 * al * t + 2.0 * ah * t * t / (c1 * cbrt(1.0 + u))
        dt = G / Gp
        t -= dt
        if fabs(dt) <= 1e-12 * t:
            break
    if not t > 0.0:
        t = 0.0
    cbo[0] = cbrt(t * t * t + af)
    return t


cdef inline void qs_split(const Params* p, double Delta, double f, QSplit* s,
                          bint rest) noexcept nogil:
    """Split the approach Delta (m) of one ball between its contacts, with the ball's own
    radial force f (N, outward +): S_in + f = S_out, delta_in + delta_out = Delta, each
    delta = x + z(S) (Hertz x = (S / K)^(2/3), the film at rest carrying S; z = 0 when dry).

    The lighter contact (inner when f >= 0) carries t^3 and the heavier t^3 + |f|. When Delta
    is below the heavier contact's compression under |f| alone, the lighter contact is open:
    the ball rests on the other race and passes |f| to it (its compression there is computed
    only when ``rest`` asks: the forces do not need it). Dry, t comes from :func:`_dry_root`;
    with films, a safeguarded Newton iteration on the Hertz approach (the films' z < 0 take
    clearance: the Hertz approach is above Delta, below Delta - z_l(0) - z_h(|f|))."""
    cdef int light = INNER if f >= 0.0 else OUTER, heavy = 1 - light, it
    cdef double af = fabs(f), al = p.qa[light], ah = p.qa[heavy]
    cdef bint film = p.coupling == SERIES
    cdef double cb = 0.0, xh0 = 0.0, zh0 = 0.0, zph0 = 0.0, zpph0 = 0.0, t, lo, hi, tn
    cdef double Sl, Sh, xl, xh, KHl, KHh, zl = 0.0, zh = 0.0, zpl = 0.0, zph = 0.0
    cdef double zppl = 0.0, zpph = 0.0, G, Gp, e, Dh, Dhn, dt
    cdef bint closed
    if film:
        closed = False
        if Delta > p.film[0].zmin + p.film[1].zmin or rest:
            if af > 0.0:
                cb = cbrt(af)
                xh0 = ah * cb * cb
            zh0 = film_compression(&p.film[heavy], af, &zph0, &zpph0)
            closed = Delta > xh0 + zh0 + p.film[light].zmin
    else:
        # Dh <= a_h |f|^(2/3) is Dh^3 <= a_h^3 f^2 (no cbrt)
        closed = Delta > 0.0 and Delta * Delta * Delta > ah * ah * ah * af * af
    if not closed:
        if af > 0.0 and rest and not film:
            cb = cbrt(af)
            xh0 = ah * cb * cb
        Sl = 0.0
        Sh = af
        xl = 0.0
        xh = xh0
        KHl = 0.0
        KHh = 1.5 * cb * p.qa_inv[heavy] if af > 0.0 else 0.0
        zh = zh0
        zph = zph0
        zpph = zpph0
        if film:
            zl = film_compression(&p.film[light], 0.0, &zpl, &zppl)
        s.kch = 0.0
        s.closed = 0
    else:
        if film:
            # Newton on the Hertz approach Dh: h(Dh) = Dh + z_l(S_l(Dh)) + z_h(S_h(Dh)) - Delta,
            # increasing (h' = 1 + k_H (z_l' + z_h') >= 1), safeguarded in the bracket [the
            # lighter contact's onset, Delta - z_l(0) - z_h(|f|)] (z rises with the load, so h
            # >= 0 at the upper end), from its upper end. A loaded ball needs three or four
            # steps (h' ~ 1.02: the films are stiff against the Hertz contacts)
            hi = Delta - p.film[light].zmin - zh0
            Dh = hi
            lo = ah * cbrt(af) ** 2 if af > 0.0 else 0.0
            t = _dry_root(p, Dh, af, al, ah, 0.0, &cb)
            for it in range(100):
                Sl = t * t * t
                Sh = Sl + af
                zl = film_compression(&p.film[light], Sl, &zpl, &zppl)
                zh = film_compression(&p.film[heavy], Sh, &zph, &zpph)
                G = Dh + zl + zh - Delta
                if G > 0.0:
                    hi = Dh
                else:
                    lo = Dh
                KHl = 1.5 * t * p.qa_inv[light]
                KHh = 1.5 * cb * p.qa_inv[heavy]
                Gp = 1.0 + (zpl + zph) * KHl * KHh / (KHl + KHh)
                Dhn = Dh - G / Gp
                if not (Dhn > lo and Dhn < hi):
                    Dhn = 0.5 * (lo + hi)
                dt = Dhn - Dh
                if fabs(dt) <= 1e-15 * hi or G == 0.0:
                    break
                t = _dry_root(p, Dhn, af, al, ah, t * sqrt(Dhn / Dh), &cb)
                Dh = Dhn
        else:
            t = _dry_root(p, Delta, af, al, ah, 0.0, &cb)
        Sl = t * t * t
        Sh = Sl + af
        xl = al * t * t
        xh = ah * cb * cb
        KHl = 1.5 * t * p.qa_inv[light]
        KHh = 1.5 * cb * p.qa_inv[heavy]
        # (t = 0 only at the onset itself, to rounding: the lighter contact carries nothing)
        closed = t > 0.0
        s.closed = closed
        s.kch = 1.0 / (1.0 / KHl + 1.0 / KHh + zpl + zph) if closed else 0.0
    if light == INNER:
        s.Sin, s.Sout, s.xi, s.xo, s.KHi, s.KHo = Sl, Sh, xl, xh, KHl, KHh
        s.zi, s.zo, s.zpi, s.zpo, s.zppi, s.zppo = zl, zh, zpl, zph, zppl, zpph
    else:
        s.Sin, s.Sout, s.xi, s.xo, s.KHi, s.KHo = Sh, Sl, xh, xl, KHh, KHl
        s.zi, s.zo, s.zpi, s.zpo, s.zppi, s.zppo = zh, zl, zph, zpl, zpph, zppl


ctypedef struct QBall:
    QSplit s
    double Fi, Fo              # total contact forces, N (F_o = F_i + f)
    double D                   # the chain's damping coefficient, N s/m
    int clipped                # the force is held at its floor max(0, -f)
    double aD                  # dF/dDelta (N/m); dF/dDdot is D
    double r                   # the share of the housing in the ball's motion (qs_share)
    double dr                  # dr/dDelta


cdef inline void qs_ball(const Params* p, double Delta, double Ddot, double f, bint jac,
                         QBall* b, bint rest) noexcept nogil:
    """One ball between the rings: approach Delta (m) and its rate Ddot (m/s) along the
    ball's radius (the defect's drops and their rates included), the ball's radial force f
    (N). Forces, damping, the ball's share r of the housing's motion and with ``jac`` the
    derivatives."""
    cdef bint film = p.coupling == SERIES
    cdef double lower, F, cl, dcl, ch, dch, Cf = 0.0, k, Ci, Co, dCi, dCo, dk, dCf, dD, w
    cdef QSplit* s = &b.s
    qs_split(p, Delta, f, s, rest)
    k = s.kch
    b.D = 0.0
    if s.closed:
        b.D = p.beta * k
        if film:
            # the films' dampers at low frequency: k^2 sum c_EHL z'^2 (c_EHL at S + q_reg)
            film_damping(&p.film[0], s.Sin, &cl, &dcl)
            film_damping(&p.film[1], s.Sout, &ch, &dch)
            Cf = cl * s.zpi * s.zpi + ch * s.zpo * s.zpo
            b.D += k * k * Cf
    lower = -f if f < 0.0 else 0.0
    F = s.Sin + b.D * Ddot
    b.clipped = F < lower
    if b.clipped:
        F = lower
    b.Fi = F
    b.Fo = F + f
    # the share of each ring in the ball's motion: the contacts' compliances C = 1/K_H + z'
    b.dr = 0.0
    b.aD = 0.0
    if s.closed:
        Ci = 1.0 / s.KHi + s.zpi
        Co = 1.0 / s.KHo + s.zpo
        b.r = Ci / (Ci + Co)
    elif f > 0.0:
        b.r = 1.0                    # on the outer race: it moves with the housing
    elif f < 0.0:
        b.r = 0.0                    # on the inner race: with the shaft
    else:
        # free in its gap (no weight, no centrifugal force): with the two rings in the dry
        # contacts' ratio, the limit of the closed branch at the onset
        b.r = p.qa[0] / (p.qa[0] + p.qa[1])
    if not jac or not s.closed:
        return
    # dC/dDelta on each contact: dK_H/dDelta = 0.5 k / x, dz'/dDelta = z'' k
    dCi = -0.5 * k / (s.xi * s.KHi * s.KHi) + s.zppi * k
    dCo = -0.5 * k / (s.xo * s.KHo * s.KHo) + s.zppo * k
    w = 1.0 / (Ci + Co)
    b.dr = (dCi * Co - Ci * dCo) * w * w
    dk = -k * k * (dCi + dCo)
    dD = p.beta * dk
    if film:
        dCf = k * (dcl * s.zpi * s.zpi + 2.0 * cl * s.zpi * s.zppi
                   + dch * s.zpo * s.zpo + 2.0 * ch * s.zpo * s.zppo)
        dD += 2.0 * k * dk * Cf + k * k * dCf
    if not b.clipped:
        b.aD = k + Ddot * dD


cdef inline void _qs_balls(double t, const double* y, double* dy, double* f_in, double* f_out,
                           double* yf, const Params* p) noexcept nogil:
    """The reduced model's right-hand side (dy), forces (f_in, f_out) and full-layout state
    (yf: the algebraic ball positions and rates, the films at rest), each when not NULL.

    The balls' mass moves with the rings: the shaft and housing accelerations solve the 2 x 2
    system M a = b, M = diag(M_s, M_h) + sum_i M_b c_i^2 [[(1 - r)^2, r (1 - r)], [r (1 - r),
    r^2]], and each ball's inertial force M_b q'' is shared by its contacts like any force on
    the ball (the share 1 - r to the inner one)."""
    cdef int nb = p.nb, m = 2 + nb, i
    cdef double Xs = y[0], Xh = y[1], Vs = y[2], Vh = y[3]
    cdef double th = p.theta0 + p.omega_c * t
    cdef double thv[MAXB]
    cdef double phv[MAXB]
    cdef double wv[MAXB]
    cdef double cb, sb
    cdef double c = cos(th), s = sin(th), ct, Cr
    cdef double half_pd = 0.5 * p.Pd
    cdef double psi_in, psi_out, dpsi_in, dpsi_out, Delta, Ddot, f, A, B, dA, dB, ddi, r, w
    cdef double sum_s = 0.0, sum_h = 0.0, mss = 0.0, msh = 0.0, mhh = 0.0
    cdef double bs, bh, a11, a12, a22, det, a_s, a_h, qdd
    cdef bint film = p.coupling == SERIES
    cdef double cc[MAXB]
    cdef double rr[MAXB]
    cdef QBall b
    if p.slip_on:
        th = slip_angles(t, p, thv, phv, wv)
        cb = cos(th)
        sb = sin(th)
    else:
        ball_angles(t, p, thv, wv)
        cb = c
        sb = s
    for i in range(nb):
        if p.slip_on:
            c = cb * cos_small(phv[i]) - sb * sin_small(phv[i])
        else:
            c = cb
        ball_psi(t, p, i, thv[i], wv[i], &psi_in, &psi_out, &dpsi_in, &dpsi_out)
        Cr = half_pd * (1.0 - c)
        # the inner contact opens at q = A, the outer at q = B: Delta = A - B
        A = Xs * c - Cr - psi_in
        B = Xh * c + psi_out
        dA = Vs * c - dpsi_in
        dB = Vh * c + dpsi_out
        Delta = A - B
        Ddot = dA - dB
        f = p.f_centrifugal - p.g_ball * c
        qs_ball(p, Delta, Ddot, f, False, &b, yf != NULL)
        r = b.r
        cc[i] = c
        rr[i] = r
        w = p.qs_mb * c * c
        mss += w * (1.0 - r) * (1.0 - r)
        msh += w * r * (1.0 - r)
        mhh += w * r * r
        if f_in != NULL:
            f_in[i] = b.Fi
            f_out[i] = b.Fo
        if yf != NULL:
            # where the ball is: on both races; on the one its own force presses it to; or, with
            # no force either way, in its gap at the share r; its rate moves with the shares
            if b.s.closed:
                ddi = Ddot * b.s.kch * (1.0 / b.s.KHi + b.s.zpi)
                yf[2 + i] = A - b.s.xi - b.s.zi
                yf[m + 2 + i] = dA - ddi
            elif f > 0.0:
                yf[2 + i] = B + b.s.xo + b.s.zo
                yf[m + 2 + i] = dB
            elif f < 0.0:
                yf[2 + i] = A - b.s.xi - b.s.zi
                yf[m + 2 + i] = dA
            else:
                yf[2 + i] = (1.0 - r) * A + r * B
                yf[m + 2 + i] = (1.0 - r) * dA + r * dB
            if film:
                yf[2 * m + i] = b.s.Sin
                yf[2 * m + nb + i] = b.s.Sout
        sum_s += b.Fi * c
        sum_h += b.Fo * c
        ct = cb * p.cstep - sb * p.sstep
        sb = sb * p.cstep + cb * p.sstep
        cb = ct
    if yf != NULL:
        yf[0] = Xs
        yf[1] = Xh
        yf[m] = Vs
        yf[m + 1] = Vh
    if dy == NULL and f_in == NULL:
        return
    bs = (-p.Cs * Vs - p.Ks * Xs - sum_s - p.g_shaft
          + p.unb_force * cos(p.omega_s * t + p.unb_phase))
    bh = sum_h - p.Fr - p.Kh * Xh - p.Ch * Vh
    a11 = p.Ms + mss
    a12 = msh
    a22 = p.Mh + mhh
    det = a11 * a22 - a12 * a12
    a_s = (a22 * bs - a12 * bh) / det
    a_h = (a11 * bh - a12 * bs) / det
    if dy != NULL:
        dy[0] = Vs
        dy[1] = Vh
        dy[2] = a_s
        dy[3] = a_h
    if f_in != NULL and p.qs_mb > 0.0:
        # each ball's inertial force, shared by its contacts
        for i in range(nb):
            r = rr[i]
            qdd = cc[i] * ((1.0 - r) * a_s + r * a_h)
            f_in[i] += (1.0 - r) * p.qs_mb * qdd
            f_out[i] -= r * p.qs_mb * qdd


cdef void qs_full_state(double t, const double* y, double* yf, const Params* p) noexcept nogil:
    """The reduced state y (n = 4) in the full model's layout (2 (2 + nb) + nz), with each
    ball's algebraic position and its rate and the films' forces at rest (the current modes)."""
    _qs_balls(t, y, NULL, NULL, NULL, yf, p)


cdef void _qs_jac(double t, const double* y, double* J, const Params* p) noexcept nogil:
    # column-major, J[j * n + i] = d f_i / d y_j; y = [X_s, X_h, V_s, V_h]. Rows 2, 3 are
    # a = M^-1 b: first d b / dy and - (dM/dy) a into them, then M^-1 per column.
    cdef int nb = p.nb, n = p.n, i, j
    cdef double Xs = y[0], Xh = y[1], Vs = y[2], Vh = y[3]
    cdef double th = p.theta0 + p.omega_c * t
    cdef double thv[MAXB]
    cdef double phv[MAXB]
    cdef double wv[MAXB]
    cdef double cb, sb
    cdef double c = cos(th), s = sin(th), ct
    cdef double half_pd = 0.5 * p.Pd
    cdef double psi_in, psi_out, dpsi_in, dpsi_out, Delta, Ddot, f, r, w, gs, gh, c2
    cdef double mss = 0.0, msh = 0.0, mhh = 0.0, a11, a12, a22, det, u, v
    cdef double dy[4]
    cdef QBall b
    # the accelerations, for the dM/dy a terms
    _qs_balls(t, y, dy, NULL, NULL, NULL, p)
    for j in range(n * n):
        J[j] = 0.0
    J[2 * n + 0] = 1.0
    J[3 * n + 1] = 1.0
    J[0 * n + 2] = -p.Ks
    J[2 * n + 2] = -p.Cs
    J[1 * n + 3] = -p.Kh
    J[3 * n + 3] = -p.Ch
    if p.slip_on:
        th = slip_angles(t, p, thv, phv, wv)
        cb = cos(th)
        sb = sin(th)
    else:
        ball_angles(t, p, thv, wv)
        cb = c
        sb = s
    for i in range(nb):
        if p.slip_on:
            c = cb * cos_small(phv[i]) - sb * sin_small(phv[i])
        else:
            c = cb
        ball_psi(t, p, i, thv[i], wv[i], &psi_in, &psi_out, &dpsi_in, &dpsi_out)
        Delta = (Xs - Xh) * c - half_pd * (1.0 - c) - psi_in - psi_out
        Ddot = (Vs - Vh) * c - dpsi_in - dpsi_out
        f = p.f_centrifugal - p.g_ball * c
        qs_ball(p, Delta, Ddot, f, True, &b, False)
        r = b.r
        c2 = c * c
        w = p.qs_mb * c2
        mss += w * (1.0 - r) * (1.0 - r)
        msh += w * r * (1.0 - r)
        mhh += w * r * r
        # b_s = ... - F_in c; b_h = ... + F_out c (F_out - F_in = f: the same derivatives);
        # dDelta/dX_s = c, dDelta/dX_h = -c, dDdot/dV_s = c, dDdot/dV_h = -c
        J[0 * n + 2] -= b.aD * c2
        J[1 * n + 2] += b.aD * c2
        J[2 * n + 2] -= b.D * c2
        J[3 * n + 2] += b.D * c2
        J[0 * n + 3] += b.aD * c2
        J[1 * n + 3] -= b.aD * c2
        J[2 * n + 3] += b.D * c2
        J[3 * n + 3] -= b.D * c2
        # - (dM/dDelta) a
        if b.dr != 0.0:
            w = p.qs_mb * c2 * b.dr
            gs = -w * (-2.0 * (1.0 - r) * dy[2] + (1.0 - 2.0 * r) * dy[3])
            gh = -w * ((1.0 - 2.0 * r) * dy[2] + 2.0 * r * dy[3])
            J[0 * n + 2] += gs * c
            J[1 * n + 2] -= gs * c
            J[0 * n + 3] += gh * c
            J[1 * n + 3] -= gh * c
        ct = cb * p.cstep - sb * p.sstep
        sb = sb * p.cstep + cb * p.sstep
        cb = ct
    # rows 2, 3: apply M^-1 to every column
    a11 = p.Ms + mss
    a12 = msh
    a22 = p.Mh + mhh
    det = a11 * a22 - a12 * a12
    for j in range(n):
        u = J[j * n + 2]
        v = J[j * n + 3]
        J[j * n + 2] = (a22 * u - a12 * v) / det
        J[j * n + 3] = (a11 * v - a12 * u) / det


cdef void bearing_rhs(double t, const double* y, double* dy, const Params* p) noexcept nogil:
    if p.quasi:
        _qs_balls(t, y, dy, NULL, NULL, NULL, p)
    else:
        _balls(t, y, dy, NULL, NULL, p)


cdef void bearing_forces(double t, const double* y, double* f_in, double* f_out,
                         const Params* p) noexcept nogil:
    if p.quasi:
        _qs_balls(t, y, NULL, f_in, f_out, NULL, p)
    else:
        _balls(t, y, NULL, f_in, f_out, p)


cdef void bearing_jac(double t, const double* y, double* J, const Params* p) noexcept nogil:
    # column-major, J[j * n + i] = d f_i / d y_j (the SUNDIALS dense layout)
    cdef int nb = p.nb, n = p.n, m = 2 + nb
    cdef int i, j, iq, iv, ia, izi, izo
    cdef int iXs = 0, iXh = 1, iVs = m, iVh = m + 1, aS = m, aH = m + 1
    cdef double Xs = y[0], Xh = y[1], Vs = y[m], Vh = y[m + 1]
    cdef double th = p.theta0 + p.omega_c * t
    cdef double thv[MAXB]
    cdef double phv[MAXB]
    cdef double wv[MAXB]
    cdef double cb, sb
    cdef double c = cos(th), s = sin(th), ct
    cdef double half_pd = 0.5 * p.Pd
    cdef double psi_in, psi_out, dpsi_in, dpsi_out, d_in, d_out, dd_in, dd_out
    cdef double ai, bi, ei, ao, bo, eo, zd, gdi, gzi, gdo, gzo
    cdef bint film = p.coupling == SERIES
    if p.quasi:
        _qs_jac(t, y, J, p)
        return
    for j in range(n * n):
        J[j] = 0.0
    for i in range(m):
        J[(m + i) * n + i] = 1.0
    J[iXs * n + aS] = -p.Ks / p.Ms
    J[iVs * n + aS] = -p.Cs / p.Ms
    J[iXh * n + aH] = -p.Kh / p.Mh
    J[iVh * n + aH] = -p.Ch / p.Mh
    ei = eo = 0.0
    if p.slip_on:
        th = slip_angles(t, p, thv, phv, wv)
        cb = cos(th)
        sb = sin(th)
    else:
        ball_angles(t, p, thv, wv)
        cb = c
        sb = s
    for i in range(nb):
        iq = 2 + i
        iv = m + 2 + i
        ia = m + 2 + i
        if p.slip_on:
            c = cb * cos_small(phv[i]) - sb * sin_small(phv[i])
        else:
            c = cb
        ball_psi(t, p, i, thv[i], wv[i], &psi_in, &psi_out, &dpsi_in, &dpsi_out)
        d_in = Xs * c - y[iq] - half_pd * (1.0 - c) - psi_in
        d_out = y[iq] - Xh * c - psi_out
        dd_in = Vs * c - y[iv] - dpsi_in
        dd_out = y[iv] - Vh * c - dpsi_out
        if film:
            izi = 2 * m + i
            izo = 2 * m + nb + i
            film_contact(p, INNER, d_in, dd_in, y[izi], &zd, &ai, &bi, &ei, &gdi, &gzi)
            film_contact(p, OUTER, d_out, dd_out, y[izo], &zd, &ao, &bo, &eo, &gdo, &gzo)
            # film rows: P_in' depends on delta_in (X_s, q_i) and P_in; P_out' likewise
            J[iXs * n + izi] = gdi * c
            J[iq * n + izi] = -gdi
            J[izi * n + izi] = gzi
            J[iq * n + izo] = gdo
            J[iXh * n + izo] = -gdo * c
            J[izo * n + izo] = gzo
            # the contact forces' dependence on the film states
            J[izi * n + ia] += ei / p.Mb
            J[izo * n + ia] -= eo / p.Mb
            J[izi * n + aS] -= ei * c / p.Ms
            J[izo * n + aH] += eo * c / p.Mh
        else:
            contact_law(p, INNER, d_in, dd_in, &ai, &bi)
            contact_law(p, OUTER, d_out, dd_out, &ao, &bo)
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
        ct = cb * p.cstep - sb * p.sstep
        sb = sb * p.cstep + cb * p.sstep
        cb = ct


# ---------------------------------------------------------------------------------------------
_RACES = {"inner": INNER, "outer": OUTER}
_COUPLINGS = {"dry": DRY, "series": SERIES, "paper": PAPER}
_PROFILES = {"step": STEP, "path": PATH}


cdef void _fill_film(Film* f, dict d, bint table):
    cdef int j, nt, npts
    cdef double kq, dkq
    f.lam1 = d.get("lam1", 1.0)
    f.log_lam1 = np.log(f.lam1) if f.lam1 > 0 else -np.inf
    f.kl1 = d.get("kl1", 0.0)
    f.kc1 = d.get("kc1", 0.0)
    f.c1 = d.get("c1", 0.0)
    f.frozen = 1 if d.get("frozen", False) else 0
    f.k_const = d.get("k_const", 0.0)
    f.c_const = d.get("c_const", 0.0)
    f.q_reg = d.get("q_reg", 0.0)
    f.law = 1 if d.get("law", "central_film") == "regression" else 0
    f.hc1 = d.get("hc1", 0.0)
    f.z0 = d.get("z0", 0.0)
    f.zmin = f.z0
    f.nt = 0
    f.idl = 0.0
    if not table or f.frozen:
        return
    # nodes: 0, then log-spaced from TABLE_PLO q_reg to TABLE_PHI
    dec = np.log10(TABLE_PHI / (TABLE_PLO * f.q_reg))
    npts = min(int(np.ceil(dec * TABLE_PPD)) + 1, MAXT - 1)
    P = np.concatenate([[0.0], TABLE_PLO * f.q_reg * np.logspace(0.0, dec, npts)])
    nt = P.shape[0]
    f.nt = nt
    f.idl = (npts - 1) / (dec * np.log(10.0))
    if f.law == 0:
        # the central film: z = -h_c(P + q_reg), dz/dP = 0.067 h_c / (P + q_reg)
        Q = P + f.q_reg
        z = -f.hc1 * Q ** -0.067
        for j in range(nt):
            f.tp[j] = P[j]
            f.tz[j] = z[j]
            f.tzp[j] = -0.067 * z[j] / Q[j]
        for j in range(nt - 1):
            f.tih[j] = 1.0 / (P[j + 1] - P[j])
        f.itp1 = 1.0 / P[1]
        f.zmin = f.tz[0]
        return
    # the regression: z_j = z0 + int_0^P_j dF/k(F + q_reg) by 8-point Gauss-Legendre on each
    # interval (1/k is smooth there)
    xg, wg = np.polynomial.legendre.leggauss(8)
    a, b = P[:npts], P[1:]                 # P holds npts + 1 nodes
    pts = 0.5 * (a + b)[:, None] + 0.5 * (b - a)[:, None] * xg[None, :]
    inv = np.empty_like(pts)
    for j in range(pts.size):
        film_k(f, pts.flat[j] + f.q_reg, &kq, &dkq)
        inv.flat[j] = 1.0 / kq
    z = f.z0 + np.concatenate([[0.0], np.cumsum(0.5 * (b - a) * (inv @ wg))])
    for j in range(nt):
        f.tp[j] = P[j]
        f.tz[j] = z[j]
        film_k(f, P[j] + f.q_reg, &kq, &dkq)
        f.tzp[j] = 1.0 / kq
    for j in range(nt - 1):
        f.tih[j] = 1.0 / (P[j + 1] - P[j])
    f.itp1 = 1.0 / P[1]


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
    >>> k.n, k.nb, k.nz, k.nroots       # dry: no film states; ball path: 2 roots per ball
    (20, 8, 0, 16)
    >>> Scenario(lubricated=True).kernel().n          # + P_in, P_out of every ball
    36
    >>> from bearing_cy import Options
    >>> Scenario(options=Options(balls="quasistatic")).kernel().n   # massless balls
    4
    >>> dy = k.rhs(0.0, np.zeros(k.n))
    """

    def __init__(self, dict params):
        cdef int k
        cdef double th0[MAXB]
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
        p.coupling = _COUPLINGS[params.get("coupling", "dry")]
        p.profile = _PROFILES[params.get("profile", "step")]
        p.nz = 2 * nb if p.coupling == SERIES else 0
        balls = params.get("balls", "dynamic")
        if balls not in ("dynamic", "quasistatic"):
            raise ValueError(f"balls = {balls!r}: accepted 'dynamic' or 'quasistatic'")
        p.quasi = 1 if balls == "quasistatic" else 0
        p.n = 4 if p.quasi else 2 * (2 + nb) + p.nz
        p.nroots = nb * p.nd * (2 if p.profile == PATH else 1)
        p.Ms, p.Mh, p.Mb = params["Ms"], params["Mh"], params["Mb"]
        p.Ks, p.Cs = params["Ks"], params["Cs"]
        p.Kh, p.Ch = params.get("Kh", 0.0), params.get("Ch", 0.0)
        p.K[0], p.K[1] = params["K_in"], params["K_out"]
        p.cdry[0], p.cdry[1] = params.get("cdry_in", 0.0), params.get("cdry_out", 0.0)
        p.pdry = params.get("pdry", 0.5)
        p.dtangent = 1 if params.get("dtangent", False) else 0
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
        slip = dict(params.get("slip") or {})
        p.slip_on = 1 if slip.get("on", False) else 0
        p.omega_k = float(slip.get("omega", p.omega_c))
        p.nwc = p.nwb = 0
        if p.slip_on:
            cage = np.asarray(slip["cage"], dtype=float).reshape(3, -1)
            pw = np.asarray(slip["pocket_w"], dtype=float).ravel()
            nwb = pw.shape[0]
            pA = np.asarray(slip["pocket_A"], dtype=float).reshape(nb * nwb)
            pB = np.asarray(slip["pocket_B"], dtype=float).reshape(nb * nwb)
            if cage.shape[1] > MAXW or nwb > MAXW:
                raise ValueError(f"slip: at most {MAXW} sinusoids in the cage and pocket wander")
            p.nwc = cage.shape[1]
            p.nwb = nwb
            for k in range(p.nwc):
                p.wc_a[k], p.wc_w[k], p.wc_p[k] = cage[0, k], cage[1, k], cage[2, k]
            for k in range(nwb):
                p.wb_w[k] = pw[k]
            for k in range(nb * nwb):
                p.wb_A[k], p.wb_B[k] = pA[k], pB[k]
        p.cstep = np.cos(2 * np.pi / nb)
        p.sstep = np.sin(2 * np.pi / nb)
        p.chstep = np.cos(np.pi / nb)
        p.shstep = np.sin(np.pi / nb)
        p.rb = params.get("rb", 0.0)
        table = p.coupling == SERIES
        _fill_film(&p.film[0], dict(params.get("film_in", {})), table)
        _fill_film(&p.film[1], dict(params.get("film_out", {})), table)
        p.inv_sqrt_mm = 1.0 / np.sqrt(1e-3)
        p.qa[0] = p.K[0] ** (-2.0 / 3.0)
        p.qa[1] = p.K[1] ** (-2.0 / 3.0)
        p.qk13 = (p.qa[0] + p.qa[1]) ** -0.5
        p.qa_inv[0] = 1.0 / p.qa[0]
        p.qa_inv[1] = 1.0 / p.qa[1]
        p.beta = 0.0
        # the balls' mass carried with the rings in the reduced model (False: strictly
        # massless, a diagnostic: docs/model.md §5b)
        p.qs_mb = p.Mb if params.get("qs_ball_mass", True) else 0.0
        if p.quasi:
            # the reduced model needs the same ratio beta = D / (dF/d delta) on both contacts
            # (docs/model.md §5b): the tangent law, or no contact damping
            if p.coupling not in (DRY, SERIES):
                raise ValueError("balls = 'quasistatic' needs dry contacts or the film element "
                                 "(film_coupling = 'series')")
            if p.cdry[0] > 0.0 or p.cdry[1] > 0.0:
                if not (p.dtangent and p.pdry == 0.5):
                    raise ValueError("balls = 'quasistatic' needs the 'tangent' contact damping "
                                     "law (or 'none')")
                p.beta = p.cdry[0] / (1.5 * p.K[0])
        for k, d in enumerate(defects):
            p.d_race[k] = _RACES[d["race"]]
            p.d_angle[k] = d["angle"]
            p.d_half[k] = d["half_angle"]
            p.d_s2[k] = np.sin(0.5 * d["half_angle"]) ** 2
            p.d_psi[k] = d["psi"]
            p.d_depth[k] = d.get("depth", d["psi"])
            p.d_R[k] = d.get("R", 0.0)
            p.d_src[k] = int(d.get("source", k))
            if d.get("kind", "race") == "ball":
                p.d_kind[k] = ON_BALL
                p.d_ball[k] = int(d["ball"])
                if not 0 <= p.d_ball[k] < nb:
                    raise ValueError(f"defect ball = {p.d_ball[k]}: accepted range [0, {nb - 1}]")
                p.d_rho[k] = d["rho"]
                p.d_th0[k] = p.theta0 + 2.0 * M_PI * p.d_ball[k] / nb
                p.d_w[k] = p.d_rho[k] * p.omega_c
            else:
                p.d_kind[k] = ON_RACE
                p.d_ball[k] = -1
                p.d_rho[k] = 0.0
                p.d_th0[k] = 0.0
                p.d_w[k] = p.omega_c - (p.omega_s if p.d_race[k] == INNER else 0.0)
        if p.profile == PATH:
            for k, d in enumerate(defects):
                if not (p.d_R[k] > 0.0 and p.rb > 0.0):
                    raise ValueError("the ball path needs the race radius 'R' of every defect "
                                     "and the ball radius 'rb' (m)")
        ball_angles(0.0, p, th0, NULL)
        for k in range(p.nd):
            if p.d_kind[k] == ON_BALL:
                p.d_th0[k] = th0[p.d_ball[k]]
        for k in range(MAXR):
            p.inside[k] = 0
            p.side[k] = 1
        set_modes_from_geometry(0.0, p)

    @property
    def n(self):
        """Number of states: 2 (2 + nb) + nz, or 4 in the reduced model."""
        return self.p.n

    @property
    def nb(self):
        return self.p.nb

    @property
    def quasistatic(self):
        """True for the reduced model (massless balls, ``Options(balls="quasistatic")``)."""
        return bool(self.p.quasi)

    @property
    def n_full(self):
        """Length of the full model's state, 2 (2 + nb) + nz: the layout of a Result's ``y``
        (:meth:`full_state` maps the reduced state onto it)."""
        return 2 * (2 + self.p.nb) + self.p.nz

    @property
    def accel_index(self):
        """Indices of the shaft and housing accelerations in dy/dt: (2 + nb, 3 + nb), or
        (2, 3) in the reduced model."""
        return (2, 3) if self.p.quasi else (2 + self.p.nb, 3 + self.p.nb)

    def reduce_state(self, y):
        """A full-layout state (n_full,) as this kernel's state: itself, or for the reduced
        model [X_s, X_h, V_s, V_h] (the balls and the films dropped)."""
        a = np.asarray(y, dtype=np.float64)
        if a.shape != (self.n_full,):
            raise ValueError(f"y: expected a full-layout state of length {self.n_full}, got "
                             f"shape {a.shape}")
        if not self.p.quasi:
            return a.copy()
        m = 2 + self.p.nb
        return np.concatenate([a[:2], a[m:m + 2]])

    def full_state(self, t, Y):
        """States of this kernel at times t in the full model's layout (n_full columns): the
        reduced model's balls at their algebraic positions and rates (on both races; on the
        race their own force presses them to; in the middle of the gap when no force acts),
        modes from the geometry. The full model's states are returned as they are (a copy).

        Parameters
        ----------
        t : float or (m,) array, s
        Y : (n,) or (m, n) array

        Returns
        -------
        (n_full,) or (m, n_full) array
        """
        tt = np.atleast_1d(np.asarray(t, dtype=np.float64))
        Ya = np.asarray(Y, dtype=np.float64)
        one = Ya.ndim == 1
        Ya = np.ascontiguousarray(np.atleast_2d(Ya))
        cdef int m = Ya.shape[0], r
        if Ya.shape[1] != self.p.n or tt.shape[0] != m:
            raise ValueError(f"Y: expected shape ({tt.shape[0]}, {self.p.n}), got {Ya.shape}")
        if not self.p.quasi:
            out = Ya.copy()
            return out[0] if one else out
        cdef cnp.ndarray[cnp.float64_t, ndim=1] tv = np.ascontiguousarray(tt)
        cdef cnp.ndarray[cnp.float64_t, ndim=2] Yv = Ya
        cdef cnp.ndarray[cnp.float64_t, ndim=2] F = np.empty((m, self.n_full))
        cdef Params q = self.p
        with nogil:
            for r in range(m):
                set_modes_from_geometry(tv[r], &q)
                qs_full_state(tv[r], &Yv[r, 0], &F[r, 0], &q)
        return F[0] if one else F

    @property
    def nd(self):
        return self.p.nd

    @property
    def nz(self):
        """Number of film states: 2 nb with the film element, else 0."""
        return self.p.nz

    @property
    def nroots(self):
        """Number of root functions: nb nd window roots, and as many centre roots on the path."""
        return self.p.nroots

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

    @property
    def sides(self):
        """Branch signs, int array (nb, nd) of +1 / -1: the side of the defect centre whose edge
        the ball path uses (a copy)."""
        out = np.zeros((self.p.nb, self.p.nd), dtype=np.int32)
        for i in range(self.p.nb * self.p.nd):
            out.flat[i] = self.p.side[i]
        return out

    @sides.setter
    def sides(self, value):
        v = np.asarray(value, dtype=np.int32).reshape(-1)
        if v.shape[0] != self.p.nb * self.p.nd:
            raise ValueError(f"sides: expected {self.p.nb * self.p.nd} signs, got {v.shape[0]}")
        for i in range(v.shape[0]):
            self.p.side[i] = 1 if v[i] > 0 else -1

    def set_modes_from_geometry(self, double t):
        """Set the mode flags and sides from the ball angles at time t (s)."""
        set_modes_from_geometry(t, &self.p)

    def geometry_modes(self, double t):
        """(inside, sides) from the ball angles at t, each (nb, nd), without changing the kernel."""
        cdef Params q = self.p
        set_modes_from_geometry(t, &q)
        inside = np.array([q.inside[i] for i in range(q.nb * q.nd)], dtype=np.int32)
        side = np.array([q.side[i] for i in range(q.nb * q.nd)], dtype=np.int32)
        return inside.reshape(q.nb, q.nd), side.reshape(q.nb, q.nd)

    def root_event(self, double t, y, int r, int sign):
        """Root r crossed at t (state y) rising (sign > 0) or falling: flip this kernel's mode
        of r as the compiled integrators do (:func:`root_event`) and return the event's row
        ``(t, ball, defect, race, kind, f_in_before, f_in_after, f_out_before, f_out_after)``
        (solvers.events.EVENT_FIELDS)."""
        cdef cnp.ndarray[cnp.float64_t, ndim=1] a = self._state(y)
        cdef EventRec e
        if not 0 <= r < self.p.nroots:
            raise ValueError(f"r = {r}: accepted range [0, {self.p.nroots - 1}]")
        root_event(t, &a[0], r, sign, False, &self.p, &e)
        return (e.t, e.ball, e.defect, e.race, e.kind, e.f_in_before, e.f_in_after,
                e.f_out_before, e.f_out_after)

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
        """Root functions, (nroots,): the window roots g[i * nd + k] (> 0 while ball i is
        inside defect k), then on the ball path the centre roots g[nb nd + i nd + k]."""
        cdef cnp.ndarray[cnp.float64_t, ndim=1] g = np.empty(max(1, self.p.nroots))
        bearing_roots(t, NULL, &g[0], &self.p)
        return g[: self.p.nroots].copy()

    def forces(self, double t, y):
        """Per-ball contact forces (f_in, f_out), N, with the current modes."""
        cdef cnp.ndarray[cnp.float64_t, ndim=1] a = self._state(y)
        cdef cnp.ndarray[cnp.float64_t, ndim=1] fi = np.empty(self.p.nb)
        cdef cnp.ndarray[cnp.float64_t, ndim=1] fo = np.empty(self.p.nb)
        bearing_forces(t, &a[0], &fi[0], &fo[0], &self.p)
        return fi, fo

    def psi(self, double t):
        """Extra deflections and their rates with the current modes, four (nb,) arrays:
        psi_in, psi_out (m), dpsi_in, dpsi_out (m/s)."""
        out = np.zeros((4, self.p.nb))
        cdef double a, b, c, d
        cdef double th[MAXB]
        cdef double w[MAXB]
        cdef int i
        ball_angles(t, &self.p, th, w)
        for i in range(self.p.nb):
            ball_psi(t, &self.p, i, th[i], w[i], &a, &b, &c, &d)
            out[0, i], out[1, i], out[2, i], out[3, i] = a, b, c, d
        return out[0], out[1], out[2], out[3]

    def ball_angles(self, t):
        """Ball angles theta_i(t) (rad, unwrapped) and their rates (rad/s) as the kernel
        evaluates them: two arrays of shape t.shape + (nb,) (MODEL.md D13)."""
        tt = np.ascontiguousarray(np.atleast_1d(np.asarray(t, dtype=np.float64)).ravel())
        cdef int m = tt.shape[0], j, i, nb = self.p.nb
        th = np.empty((m, nb))
        w = np.empty((m, nb))
        cdef double a[MAXB]
        cdef double b[MAXB]
        for j in range(m):
            ball_angles(tt[j], &self.p, a, b)
            for i in range(nb):
                th[j, i] = a[i]
                w[j, i] = b[i]
        shape = np.shape(t) + (nb,)
        return th.reshape(shape), w.reshape(shape)

    @property
    def defect_source(self):
        """Index, in the scenario's defects, of each kernel defect (a ball defect has two
        windows: its outer and its inner contact), int array (nd,)."""
        return np.array([self.p.d_src[k] for k in range(self.p.nd)], dtype=int)

    def contact_force(self, str race, double delta, double ddelta=0.0):
        """One contact's force law: (F, dF/d delta, dF/d delta_dot) at approach delta (m).

        With the film element the film is taken at rest (z' = 0, the quasi-static law):
        dF/d delta is then the series tangent K_H' k / (K_H' + k)."""
        cdef double a, b, F, kt, D, Dx, Dz, x, KH, zp, zpp, z
        cdef int r = _RACES[race]
        if self.p.coupling != SERIES:
            F = contact_law(&self.p, r, delta, ddelta, &a, &b)
            return F, a, b
        F = static_film(&self.p, r, delta, &kt)
        if F <= 0.0:
            return 0.0, 0.0, 0.0
        z = film_compression(&self.p.film[r], F, &zp, &zpp)
        x = delta - z
        KH = 1.5 * self.p.K[r] * sqrt(x)
        D = _damp_coef(&self.p, r, x, KH, 1.0 / zp, 0.0, &Dx, &Dz)
        if F + D * ddelta <= 0.0:
            return 0.0, 0.0, 0.0
        return F + D * ddelta, kt, D

    def ball_chain(self, double delta, double ddelta=0.0, double f=0.0):
        """One ball of the reduced model between the rings (docs/model.md §5b): the rings'
        approach ``delta`` (m) along its radius and its rate ``ddelta`` (m/s), the ball's own
        radial force ``f`` (N, outward +).

        Returns
        -------
        dict
            ``S_in``, ``S_out`` (N, the contacts' elastic forces, S_out = S_in + f), ``F_in``,
            ``F_out`` (N, with the damping; F_out = F_in + f), ``k`` (N/m, dS/d delta, the
            chain's tangent), ``D`` (N s/m, its damping), ``r`` (the housing's share of the
            ball's motion), ``closed`` (both contacts loaded), ``x_in``, ``x_out`` (m, Hertz
            compressions), ``z_in``, ``z_out`` (m, films at rest).

        Examples
        --------
        >>> from bearing_cy import Options, Scenario
        >>> k = Scenario(options=Options(balls="quasistatic")).kernel()
        >>> c = k.ball_chain(3e-6)
        >>> round(c["S_in"] / (3e-6) ** 1.5 / 1e10, 3)    # the combined K, 1e10 N/m^1.5
        1.005
        """
        cdef QBall b
        qs_ball(&self.p, delta, ddelta, f, True, &b, True)
        return {"S_in": b.s.Sin, "S_out": b.s.Sout, "F_in": b.Fi, "F_out": b.Fo, "k": b.s.kch,
                "D": b.D, "r": b.r, "closed": bool(b.s.closed), "x_in": b.s.xi,
                "x_out": b.s.xo, "z_in": b.s.zi, "z_out": b.s.zo, "dF_ddelta": b.aD}

    def film_contact(self, str race, double delta, double ddelta, double P):
        """The film-element contact (``film_coupling="series"``) at approach delta (m), rate
        ddelta (m/s) and film force P (N), the film's state.

        Returns
        -------
        tuple
            ``(F, Pdot, dF/d delta, dF/d delta_dot, dF/dP, dPdot/d delta, dPdot/dP)``:
            the contact force (N), the film state's rate (N/s) and their derivatives (SI).
        """
        if self.p.coupling != SERIES:
            raise ValueError("film_contact: this kernel has no film element "
                             "(film_coupling = 'series' on a lubricated scenario)")
        cdef double Pd, a, b, e, gd, gz, F
        F = film_contact(&self.p, _RACES[race], delta, ddelta, P, &Pd, &a, &b, &e, &gd, &gz)
        return F, Pd, a, b, e, gd, gz

    def film_compression(self, str race, P):
        """The film compression z(P) (m) at film force P (N, scalar or array), and its
        tangent stiffness dP/dz (N/m): ``(z, k)``."""
        if self.p.coupling != SERIES:
            raise ValueError("film_compression: this kernel has no film element")
        cdef Film* f = &self.p.film[_RACES[race]]
        cdef double zp, zpp
        a = np.asarray(P, dtype=np.float64)
        z = np.empty(a.shape)
        k = np.empty(a.shape)
        for j in range(a.size):
            z.flat[j] = film_compression(f, a.flat[j], &zp, &zpp)
            k.flat[j] = 1.0 / zp
        if a.ndim == 0:
            return float(z), float(k)
        return z, k

    def film_table(self, str race):
        """The film element's table, (P_j N, z_j m, k_j N/m) arrays, or None when the film
        coefficients are constants (``ehl="frozen"`` or overrides)."""
        cdef Film* f = &self.p.film[_RACES[race]]
        if self.p.coupling != SERIES or f.frozen:
            return None
        return (np.array([f.tp[j] for j in range(f.nt)]), np.array([f.tz[j] for j in range(f.nt)]),
                np.array([1.0 / f.tzp[j] for j in range(f.nt)]))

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
                if q.quasi:
                    _qs_balls(tt[r], &YY[r, 0], &dY[r, 0], &fi[r, 0], &fo[r, 0], NULL, &q)
                else:
                    _balls(tt[r], &YY[r, 0], &dY[r, 0], &fi[r, 0], &fo[r, 0], &q)
        return fi, fo, dY


    def output_rows(self, t, Y):
        """What a Result keeps of each output row, in one pass: the states in the full
        model's layout (:meth:`full_state`), the per-ball forces and the shaft and housing
        accelerations, modes from the geometry.

        Returns
        -------
        Yf : (m, n_full) array
        f_in, f_out : (m, nb) arrays, N
        acc : (m, 2) array, m/s^2
        """
        if not self.p.quasi:
            f1, f2, dY1 = self.on_grid(t, Y)
            ia, ib = self.accel_index
            return np.ascontiguousarray(Y, dtype=np.float64), f1, f2, dY1[:, [ia, ib]]
        cdef cnp.ndarray[cnp.float64_t, ndim=1] tt = np.ascontiguousarray(t, dtype=np.float64)
        cdef cnp.ndarray[cnp.float64_t, ndim=2] YY = np.ascontiguousarray(Y, dtype=np.float64)
        cdef int m = tt.shape[0], n = self.p.n, nb = self.p.nb, r
        if YY.shape[0] != m or YY.shape[1] != n:
            raise ValueError(f"Y: expected shape ({m}, {n}), got {(YY.shape[0], YY.shape[1])}")
        cdef cnp.ndarray[cnp.float64_t, ndim=2] fi = np.empty((m, nb))
        cdef cnp.ndarray[cnp.float64_t, ndim=2] fo = np.empty((m, nb))
        cdef cnp.ndarray[cnp.float64_t, ndim=2] dY = np.empty((m, n))
        cdef cnp.ndarray[cnp.float64_t, ndim=2] Yf = np.empty((m, self.n_full))
        cdef Params q = self.p
        if m > 0:
            with nogil:
                for r in range(m):
                    set_modes_from_geometry(tt[r], &q)
                    _qs_balls(tt[r], &YY[r, 0], &dY[r, 0], &fi[r, 0], &fo[r, 0], &Yf[r, 0],
                              &q)
        return Yf, fi, fo, dY[:, 2:4].copy()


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
    cdef double g[MAXG]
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
