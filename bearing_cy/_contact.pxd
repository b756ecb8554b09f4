# cython: language_level=3
"""Contact laws of the bearing model (tier 2): inline nogil functions of one contact.

The film's load-dependent coefficients (bearing_cy.lubrication), the film element's elastic law
z(P) and damper, and the force laws: dry Hertz with the D4 damper and the paper's eq. 17
(:func:`contact_law`), the film element (:func:`film_contact`) and its quasi-static limit
(:func:`static_film`). See the contact-law summary in bearing_cy/_model.pyx.
"""
from bearing_cy.c_math cimport sqrt, exp, log, pow, fabs, frexp
from bearing_cy._params cimport Film, Params, DRY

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


cdef inline double damp_coef(const Params* p, int r, double x, double KH, double kf,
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
    D = damp_coef(p, r, x, KH, kf, 0.0, &Dx, &Dz)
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
