# Included by _model.pyx (one C unit: the contact laws and the kinematics inline into the
# per-ball loops).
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


ctypedef struct QSide:
    # one contact of a ball in the split: elastic force S (N), Hertz compression x (m), Hertz
    # tangent KH (N/m), film compression z (m) and its slopes zp = dz/dP (m/N), zpp (0 dry)
    double S, x, KH, z, zp, zpp


cdef inline bint _qs_closed(const Params* p, double Delta, double af, int light, bint rest,
                            double* cb, double* xh0, QSide* h) noexcept nogil:
    """Whether both contacts of the split carry load: Delta above the heavier contact's
    compression under |f| alone. With films (when Delta may close the gap, or ``rest``)
    that contact's film under |f| goes into h, cb = |f|^(1/3) and xh0 its Hertz part."""
    cdef int heavy = 1 - light
    cdef double ah = p.qa[heavy]
    if p.coupling == SERIES:
        if Delta > p.film[0].zmin + p.film[1].zmin or rest:
            if af > 0.0:
                cb[0] = cbrt(af)
                xh0[0] = ah * cb[0] * cb[0]
            h.z = film_compression(&p.film[heavy], af, &h.zp, &h.zpp)
            return Delta > xh0[0] + h.z + p.film[light].zmin
        return False
    # Dh <= a_h |f|^(2/3) is Dh^3 <= a_h^3 f^2 (no cbrt)
    return Delta > 0.0 and Delta * Delta * Delta > ah * ah * ah * af * af


cdef inline double _film_split_root(const Params* p, double Delta, double af, int light,
                                    double zh0, double* cb, QSide* l, QSide* h) noexcept nogil:
    """The lighter contact's t = S_l^(1/3) of a closed split with films (their z and slopes
    into l and h; zh0 = z_h(|f|)).

    Newton on the Hertz approach Dh: h(Dh) = Dh + z_l(S_l(Dh)) + z_h(S_h(Dh)) - Delta,
    increasing (h' = 1 + k_H (z_l' + z_h') >= 1), safeguarded in the bracket [the lighter
    contact's onset, Delta - z_l(0) - z_h(|f|)] (z rises with the load, so h >= 0 at the upper
    end), from its upper end. A loaded ball needs three or four steps (h' ~ 1.02: the films are
    stiff against the Hertz contacts)."""
    cdef int heavy = 1 - light, it
    cdef double al = p.qa[light], ah = p.qa[heavy], t, lo, hi, G, Gp, Dh, Dhn, dt
    hi = Delta - p.film[light].zmin - zh0
    Dh = hi
    lo = ah * cbrt(af) ** 2 if af > 0.0 else 0.0
    t = _dry_root(p, Dh, af, al, ah, 0.0, cb)
    for it in range(100):
        l.S = t * t * t
        h.S = l.S + af
        l.z = film_compression(&p.film[light], l.S, &l.zp, &l.zpp)
        h.z = film_compression(&p.film[heavy], h.S, &h.zp, &h.zpp)
        G = Dh + l.z + h.z - Delta
        if G > 0.0:
            hi = Dh
        else:
            lo = Dh
        l.KH = 1.5 * t * p.qa_inv[light]
        h.KH = 1.5 * cb[0] * p.qa_inv[heavy]
        Gp = 1.0 + (l.zp + h.zp) * l.KH * h.KH / (l.KH + h.KH)
        Dhn = Dh - G / Gp
        if not (Dhn > lo and Dhn < hi):
            Dhn = 0.5 * (lo + hi)
        dt = Dhn - Dh
        if fabs(dt) <= 1e-15 * hi or G == 0.0:
            break
        t = _dry_root(p, Dhn, af, al, ah, t * sqrt(Dhn / Dh), cb)
        Dh = Dhn
    return t


cdef inline void _qs_store(QSplit* s, int light, const QSide* l, const QSide* h) noexcept nogil:
    # the lighter and the heavier contact into the inner and outer slots
    if light == INNER:
        s.Sin, s.Sout, s.xi, s.xo, s.KHi, s.KHo = l.S, h.S, l.x, h.x, l.KH, h.KH
        s.zi, s.zo, s.zpi, s.zpo, s.zppi, s.zppo = l.z, h.z, l.zp, h.zp, l.zpp, h.zpp
    else:
        s.Sin, s.Sout, s.xi, s.xo, s.KHi, s.KHo = h.S, l.S, h.x, l.x, h.KH, l.KH
        s.zi, s.zo, s.zpi, s.zpo, s.zppi, s.zppo = h.z, l.z, h.zp, l.zp, h.zpp, l.zpp


cdef inline void qs_split(const Params* p, double Delta, double f, QSplit* s,
                          bint rest) noexcept nogil:
    """Split the approach Delta (m) of one ball between its contacts, with the ball's own
    radial force f (N, outward +): S_in + f = S_out, delta_in + delta_out = Delta, each
    delta = x + z(S) (Hertz x = (S / K)^(2/3), the film at rest carrying S; z = 0 when dry).

    The lighter contact (inner when f >= 0) carries t^3 and the heavier t^3 + |f|. When Delta
    is below the heavier contact's compression under |f| alone, the lighter contact is open:
    the ball rests on the other race and passes |f| to it (its compression there is computed
    only when ``rest`` asks: the forces do not need it). Dry, t comes from :func:`_dry_root`;
    with films, from :func:`_film_split_root` (the films' z < 0 take clearance: the Hertz
    approach is above Delta, below Delta - z_l(0) - z_h(|f|))."""
    cdef int light = INNER if f >= 0.0 else OUTER, heavy = 1 - light
    cdef double af = fabs(f), al = p.qa[light], ah = p.qa[heavy]
    cdef bint film = p.coupling == SERIES
    cdef double cb = 0.0, xh0 = 0.0, t
    cdef bint closed
    cdef QSide l, h
    l.z = l.zp = l.zpp = 0.0
    h.z = h.zp = h.zpp = 0.0
    if not _qs_closed(p, Delta, af, light, rest, &cb, &xh0, &h):
        if af > 0.0 and rest and not film:
            cb = cbrt(af)
            xh0 = ah * cb * cb
        l.S = 0.0
        h.S = af
        l.x = 0.0
        h.x = xh0
        l.KH = 0.0
        h.KH = 1.5 * cb * p.qa_inv[heavy] if af > 0.0 else 0.0
        if film:
            l.z = film_compression(&p.film[light], 0.0, &l.zp, &l.zpp)
        s.kch = 0.0
        s.closed = 0
    else:
        if film:
            t = _film_split_root(p, Delta, af, light, h.z, &cb, &l, &h)
        else:
            t = _dry_root(p, Delta, af, al, ah, 0.0, &cb)
        l.S = t * t * t
        h.S = l.S + af
        l.x = al * t * t
        h.x = ah * cb * cb
        l.KH = 1.5 * t * p.qa_inv[light]
        h.KH = 1.5 * cb * p.qa_inv[heavy]
        # (t = 0 only at the onset itself, to rounding: the lighter contact carries nothing)
        closed = t > 0.0
        s.closed = closed
        s.kch = 1.0 / (1.0 / l.KH + 1.0 / h.KH + l.zp + h.zp) if closed else 0.0
    _qs_store(s, light, &l, &h)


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


cdef inline void _qs_place(const Params* p, int i, const QBall* b, double f, double A,
                           double B, double dA, double dB, double Ddot,
                           double* yf) noexcept nogil:
    # ball i in the full layout yf: on both races; on the one its own force presses it to; or,
    # with no force either way, in its gap at the share r; its rate moves with the shares. The
    # inner contact opens at q = A, the outer at q = B (rates dA, dB)
    cdef int nb = p.nb, m = 2 + nb
    cdef double r = b.r, ddi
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
    if p.coupling == SERIES:
        yf[2 * m + i] = b.s.Sin
        yf[2 * m + nb + i] = b.s.Sout


cdef inline void _qs_accel(double t, const double* y, const Params* p, double sum_s,
                           double sum_h, double mss, double msh, double mhh, double* a_s,
                           double* a_h) noexcept nogil:
    # the shaft's and housing's accelerations: M a = b with the balls' masses in M (their
    # shares mss, msh, mhh) and the contact forces' sums along X in b
    cdef double Xs = y[0], Xh = y[1], Vs = y[2], Vh = y[3], bs, bh, a11, a12, a22, det
    bs = (-p.Cs * Vs - p.Ks * Xs - sum_s - p.g_shaft
          + p.unb_force * cos(p.omega_s * t + p.unb_phase))
    bh = sum_h - p.Fr - p.Kh * Xh - p.Ch * Vh
    a11 = p.Ms + mss
    a12 = msh
    a22 = p.Mh + mhh
    det = a11 * a22 - a12 * a12
    a_s[0] = (a22 * bs - a12 * bh) / det
    a_h[0] = (a11 * bh - a12 * bs) / det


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
    cdef BallFrame fr
    cdef double c, Cr
    cdef double half_pd = 0.5 * p.Pd
    cdef double psi_in, psi_out, dpsi_in, dpsi_out, Delta, Ddot, f, A, B, dA, dB, r, w
    cdef double sum_s = 0.0, sum_h = 0.0, mss = 0.0, msh = 0.0, mhh = 0.0, a_s, a_h, qdd
    cdef double cc[MAXB]
    cdef double rr[MAXB]
    cdef QBall b
    ball_frame(t, p, &fr)
    for i in range(nb):
        c = frame_cos(p, &fr, i)
        ball_psi(t, p, i, fr.th[i], fr.w[i], &psi_in, &psi_out, &dpsi_in, &dpsi_out)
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
            _qs_place(p, i, &b, f, A, B, dA, dB, Ddot, yf)
        sum_s += b.Fi * c
        sum_h += b.Fo * c
        frame_next(p, &fr)
    if yf != NULL:
        yf[0] = Xs
        yf[1] = Xh
        yf[m] = Vs
        yf[m + 1] = Vh
    if dy == NULL and f_in == NULL:
        return
    _qs_accel(t, y, p, sum_s, sum_h, mss, msh, mhh, &a_s, &a_h)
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
    cdef BallFrame fr
    cdef double c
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
    ball_frame(t, p, &fr)
    for i in range(nb):
        c = frame_cos(p, &fr, i)
        ball_psi(t, p, i, fr.th[i], fr.w[i], &psi_in, &psi_out, &dpsi_in, &dpsi_out)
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
        frame_next(p, &fr)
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
