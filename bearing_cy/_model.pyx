# cython: language_level=3, embedsignature=True
"""Compiled kernels of the bearing model (tier 2) and the thin :class:`Kernel` wrapper.

The kernel families have their own files: the contact laws (inline functions) in
``_contact.pxd``, the full ball model in ``_full.pxi`` and the reduced one in ``_reduced.pxi``,
included here so that the contact laws and the kinematics inline into their per-ball loops (one C
unit); this file keeps the kinematics, the defects, the root functions and the :class:`Kernel`.

Equations of motion (MODEL.md §9, docs/model.md §5), SI units, state
``y = [X_s, X_h, q_0..q_{nb-1}, V_s, V_h, v_0..v_{nb-1}, (P_in_0..P_in_{nb-1},
P_out_0..P_out_{nb-1})]`` (the film forces, N, with the film element)::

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
  ``dP/dz = -dP/dh_c`` is the element's stiffness. The state is the film force ``P`` (its
  compression ``z = z(P)`` follows): ``P' = (F_H - P) / (c_EHL dz/dP)``. The D4 damper acts
  across the whole approach:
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

from bearing_cy.c_math cimport (sqrt, sin, cos, log1p, expm1, cbrt, fabs, nearbyint, M_PI)
from bearing_cy._contact cimport (film_k, film_compression, film_damping, contact_law,
                                  damp_coef, film_contact, static_film)
from posix.time cimport clock_gettime, timespec, CLOCK_MONOTONIC

from bearing_cy.kernel_spec import KernelSpec

cnp.import_array()

# film tables: nodes per decade of the film force, and the range they cover (N)
DEF TABLE_PPD = 32
DEF TABLE_PLO = 1e-4          # x q_reg
DEF TABLE_PHI = 1e6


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


ctypedef struct BallFrame:
    # the balls at one time, for a loop over them: each ball's angle th (rad, unwrapped), its
    # pocket wander phi (rad, with slip) and its rate w (rad/s); (cb, sb) the cos and sin of the
    # current ball's place in the cage, rotated ball by ball (one sin/cos per call, not per ball)
    double th[MAXB]
    double phi[MAXB]
    double w[MAXB]
    double cb, sb


cdef inline void ball_frame(double t, const Params* p, BallFrame* fr) noexcept nogil:
    """The balls' angles and rates at t, and (cb, sb) for ball 0."""
    cdef double th
    if p.slip_on:
        th = slip_angles(t, p, fr.th, fr.phi, fr.w)
    else:
        th = p.theta0 + p.omega_c * t
        ball_angles(t, p, fr.th, fr.w)
    fr.cb = cos(th)
    fr.sb = sin(th)


cdef inline double frame_cos(const Params* p, const BallFrame* fr, int i) noexcept nogil:
    """cos theta_i of the current ball i: its place in the cage and, with slip, its wander."""
    if p.slip_on:
        return fr.cb * cos_small(fr.phi[i]) - fr.sb * sin_small(fr.phi[i])
    return fr.cb


cdef inline void frame_next(const Params* p, BallFrame* fr) noexcept nogil:
    # rotate (cb, sb) by the ball spacing, to the next ball
    cdef double ct = fr.cb * p.cstep - fr.sb * p.sstep
    fr.sb = fr.sb * p.cstep + fr.cb * p.sstep
    fr.cb = ct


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


include "_full.pxi"
include "_reduced.pxi"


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
    if p.quasi:
        _qs_jac(t, y, J, p)
    else:
        _balls_jac(t, y, J, p)


# ---------------------------------------------------------------------------------------------
_RACES = {"inner": INNER, "outer": OUTER}
_COUPLINGS = {"dry": DRY, "series": SERIES, "paper": PAPER}
_PROFILES = {"step": STEP, "path": PATH}


cdef void _fill_film(Film* f, d, bint table):
    # d: a FilmSpec, or None (no film: the coefficients unused)
    cdef int j, nt, npts
    cdef double kq, dkq
    f.lam1, f.kl1, f.kc1, f.c1 = (1.0, 0.0, 0.0, 0.0) if d is None else (d.lam1, d.kl1, d.kc1, d.c1)
    f.log_lam1 = np.log(f.lam1) if f.lam1 > 0 else -np.inf
    f.frozen = 0 if d is None or not d.frozen else 1
    f.k_const, f.c_const, f.q_reg = (0.0, 0.0, 0.0) if d is None else (d.k_const, d.c_const,
                                                                          d.q_reg)
    f.law = 1 if d is not None and d.law == "regression" else 0
    f.hc1, f.z0 = (0.0, 0.0) if d is None else (d.hc1, d.z0)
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


cdef void _fill_mechanics(Params* p, spec):
    # masses, supports, contact constants and damping, loads, speeds (SI, as the spec)
    p.Ms, p.Mh, p.Mb = spec.Ms, spec.Mh, spec.Mb
    p.Ks, p.Cs = spec.Ks, spec.Cs
    p.Kh, p.Ch = spec.Kh, spec.Ch
    p.K[0], p.K[1] = spec.K_in, spec.K_out
    p.cdry[0], p.cdry[1] = spec.cdry_in, spec.cdry_out
    p.pdry = spec.pdry
    p.dtangent = 1 if spec.dtangent else 0
    p.Pd = spec.Pd
    p.Fr = spec.Fr
    p.g_shaft = spec.g_shaft
    p.g_ball = spec.g_ball
    p.f_centrifugal = spec.f_centrifugal
    p.unb_force = spec.unb_force
    p.unb_phase = spec.unb_phase
    p.omega_s = spec.omega_s
    p.omega_c = spec.omega_c
    p.theta0 = spec.theta0


cdef void _fill_slip(Params* p, slip) except *:
    # the cage's and the pockets' wander (a SlipSpec); off: the paper's rigid kinematics
    cdef int k, nb = p.nb
    p.slip_on = 1 if slip.on else 0
    p.omega_k = float(slip.omega)
    p.nwc = p.nwb = 0
    if not p.slip_on:
        return
    cage = np.asarray(slip.cage, dtype=float).reshape(3, -1)
    pw = np.asarray(slip.pocket_w, dtype=float).ravel()
    nwb = pw.shape[0]
    pA = np.asarray(slip.pocket_A, dtype=float).reshape(nb * nwb)
    pB = np.asarray(slip.pocket_B, dtype=float).reshape(nb * nwb)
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


cdef void _fill_reduced(Params* p) noexcept:
    # the reduced model's constants (docs/model.md §5b). Its contact laws (dry or the film
    # element, the tangent law or none) are the Scenario's to check: here beta = D / (dF/d
    # delta), the same on both contacts, and the balls' mass carried with the rings
    p.qa[0] = p.K[0] ** (-2.0 / 3.0)
    p.qa[1] = p.K[1] ** (-2.0 / 3.0)
    p.qk13 = (p.qa[0] + p.qa[1]) ** -0.5
    p.qa_inv[0] = 1.0 / p.qa[0]
    p.qa_inv[1] = 1.0 / p.qa[1]
    p.beta = 0.0
    p.qs_mb = p.Mb
    if p.quasi and (p.cdry[0] > 0.0 or p.cdry[1] > 0.0):
        p.beta = p.cdry[0] / (1.5 * p.K[0])


cdef void _fill_defects(Params* p, tuple defects) except *:
    # the defect windows (DefectWindow), then each ball defect's ball angle at t = 0
    cdef int k, nb = p.nb
    cdef double th0[MAXB]
    for k, d in enumerate(defects):
        p.d_race[k] = _RACES[d.race]
        p.d_angle[k] = d.angle
        p.d_half[k] = d.half_angle
        p.d_s2[k] = np.sin(0.5 * d.half_angle) ** 2
        p.d_psi[k] = d.psi
        p.d_depth[k] = d.depth
        p.d_R[k] = d.R
        p.d_src[k] = int(d.source)
        if d.kind == "ball":
            p.d_kind[k] = ON_BALL
            p.d_ball[k] = int(d.ball)
            if not 0 <= p.d_ball[k] < nb:
                raise ValueError(f"defect ball = {p.d_ball[k]}: accepted range [0, {nb - 1}]")
            p.d_rho[k] = d.rho
            p.d_th0[k] = p.theta0 + 2.0 * M_PI * p.d_ball[k] / nb
            p.d_w[k] = p.d_rho[k] * p.omega_c
        else:
            p.d_kind[k] = ON_RACE
            p.d_ball[k] = -1
            p.d_rho[k] = 0.0
            p.d_th0[k] = 0.0
            p.d_w[k] = p.omega_c - (p.omega_s if p.d_race[k] == INNER else 0.0)
        if p.profile == PATH and not (p.d_R[k] > 0.0 and p.rb > 0.0):
            raise ValueError("the ball path needs the race radius 'R' of every defect "
                             "and the ball radius 'rb' (m)")
    ball_angles(0.0, p, th0, NULL)
    for k in range(p.nd):
        if p.d_kind[k] == ON_BALL:
            p.d_th0[k] = th0[p.d_ball[k]]


cdef class Kernel:
    """The compiled model for one scenario: right-hand side, Jacobian, roots and contact forces.

    Built from the :class:`~bearing_cy.kernel_spec.KernelSpec` of
    :meth:`bearing_cy.scenario.Scenario.kernel_params` (SI units), which has validated
    everything; the methods here are thin, checked wrappers for Python use (tests, cross-check
    backends). Integrators cimport the C functions instead.

    Parameters
    ----------
    spec : KernelSpec
        Model parameters, kept as the attribute ``spec``.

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

    def __init__(self, spec):
        cdef Params* p = &self.p
        cdef int k
        if not isinstance(spec, KernelSpec):
            raise TypeError(f"spec must be a bearing_cy.kernel_spec.KernelSpec (Scenario."
                            f"kernel_params()), got {type(spec).__name__}")
        nb, defects = int(spec.nb), tuple(spec.defects)
        if not 1 <= nb <= MAXB:
            raise ValueError(f"nb = {nb}: accepted range [1, {MAXB}]")
        if len(defects) > MAXD:
            raise ValueError(f"defects: at most {MAXD} defects per bearing, got {len(defects)}")
        if spec.balls not in ("dynamic", "quasistatic"):
            raise ValueError(f"balls = {spec.balls!r}: accepted 'dynamic' or 'quasistatic'")
        self.spec = spec
        p.nb = nb
        p.nd = len(defects)
        p.coupling = _COUPLINGS[spec.coupling]
        p.profile = _PROFILES[spec.profile]
        p.nz = 2 * nb if p.coupling == SERIES else 0
        p.quasi = 1 if spec.balls == "quasistatic" else 0
        p.n = 4 if p.quasi else 2 * (2 + nb) + p.nz
        p.nroots = nb * p.nd * (2 if p.profile == PATH else 1)
        _fill_mechanics(p, spec)
        _fill_slip(p, spec.slip)
        p.cstep = np.cos(2 * np.pi / nb)
        p.sstep = np.sin(2 * np.pi / nb)
        p.chstep = np.cos(np.pi / nb)
        p.shstep = np.sin(np.pi / nb)
        p.rb = spec.rb
        _fill_film(&p.film[0], spec.film_in, p.coupling == SERIES)
        _fill_film(&p.film[1], spec.film_out, p.coupling == SERIES)
        p.inv_sqrt_mm = 1.0 / np.sqrt(1e-3)
        _fill_reduced(p)
        _fill_defects(p, defects)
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
        cdef Kernel k = Kernel(self.spec)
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
        (solvers.events.EVENT_FIELDS).

        Examples
        --------
        >>> from bearing_cy.scenario import Scenario
        >>> from bearing_cy.static import equilibrium
        >>> s = Scenario()
        >>> k = s.kernel()
        >>> int(k.modes[0, 0])          # ball 0 starts inside the outer-race defect
        1
        >>> row = k.root_event(0.0, equilibrium(s), 0, -1)   # ... and leaves it
        >>> row[1:5], int(k.modes[0, 0])   # ball, defect, race (outer), kind (exit)
        ((0, 0, 1, -1), 0)
        >>> row[8] > row[7]             # the outer contact carries more out of the gap
        True
        """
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
        D = damp_coef(&self.p, r, x, KH, 1.0 / zp, 0.0, &Dx, &Dz)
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
