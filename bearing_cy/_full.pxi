# Included by _model.pyx (one C unit: the contact laws and the kinematics inline into the
# per-ball loops). The full model (docs/model.md §5): every ball a mass of its own between its
# two contacts, the films' forces as states.

cdef inline void _balls(double t, const double* y, double* dy, double* f_in, double* f_out,
                        const Params* p) noexcept nogil:
    cdef int nb = p.nb, m = 2 + nb
    cdef int i
    cdef double Xs = y[0], Xh = y[1], Vs = y[2 + nb], Vh = y[3 + nb]
    cdef BallFrame fr
    cdef double c
    cdef double half_pd = 0.5 * p.Pd
    cdef double psi_in, psi_out, dpsi_in, dpsi_out, d_in, d_out, dd_in, dd_out, Fi, Fo, a, b
    cdef double zdi, zdo
    cdef double sum_s = 0.0, sum_h = 0.0
    cdef bint film = p.coupling == SERIES
    ball_frame(t, p, &fr)
    for i in range(nb):
        c = frame_cos(p, &fr, i)
        ball_psi(t, p, i, fr.th[i], fr.w[i], &psi_in, &psi_out, &dpsi_in, &dpsi_out)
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
        frame_next(p, &fr)
    if dy != NULL:
        for i in range(m):
            dy[i] = y[m + i]
        dy[m] = (-p.Cs * Vs - p.Ks * Xs - sum_s - p.g_shaft
                 + p.unb_force * cos(p.omega_s * t + p.unb_phase)) / p.Ms
        dy[m + 1] = (sum_h - p.Fr - p.Kh * Xh - p.Ch * Vh) / p.Mh


cdef void _balls_jac(double t, const double* y, double* J, const Params* p) noexcept nogil:
    # column-major, J[j * n + i] = d f_i / d y_j (the SUNDIALS dense layout)
    cdef int nb = p.nb, n = p.n, m = 2 + nb
    cdef int i, j, iq, iv, ia, izi, izo
    cdef int iXs = 0, iXh = 1, iVs = m, iVh = m + 1, aS = m, aH = m + 1
    cdef double Xs = y[0], Xh = y[1], Vs = y[m], Vh = y[m + 1]
    cdef BallFrame fr
    cdef double c
    cdef double half_pd = 0.5 * p.Pd
    cdef double psi_in, psi_out, dpsi_in, dpsi_out, d_in, d_out, dd_in, dd_out
    cdef double ai, bi, ei, ao, bo, eo, zd, gdi, gzi, gdo, gzo
    cdef bint film = p.coupling == SERIES
    for j in range(n * n):
        J[j] = 0.0
    for i in range(m):
        J[(m + i) * n + i] = 1.0
    J[iXs * n + aS] = -p.Ks / p.Ms
    J[iVs * n + aS] = -p.Cs / p.Ms
    J[iXh * n + aH] = -p.Kh / p.Mh
    J[iVh * n + aH] = -p.Ch / p.Mh
    ei = eo = 0.0
    ball_frame(t, p, &fr)
    for i in range(nb):
        iq = 2 + i
        iv = m + 2 + i
        ia = m + 2 + i
        c = frame_cos(p, &fr, i)
        ball_psi(t, p, i, fr.th[i], fr.w[i], &psi_in, &psi_out, &dpsi_in, &dpsi_out)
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
        frame_next(p, &fr)
