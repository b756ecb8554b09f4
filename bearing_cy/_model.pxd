# cython: language_level=3
"""The nogil kernels of the bearing model (tier 2), their structs in ``_params.pxd``.

State vector, n = 2 (2 + nb) + nz::

    y = [X_s, X_h, q_0 .. q_{nb-1},            positions (m)
         V_s, V_h, v_0 .. v_{nb-1},            velocities (m/s)
         P_in_0 .. P_in_{nb-1}, P_out_0 .. P_out_{nb-1}]   film forces (N)

In the reduced model (``Options(balls="quasistatic")``, docs/model.md §5b) the balls and the
films carry no state: n = 4, y = [X_s, X_h, V_s, V_h]; each ball's position and forces are the
static balance of its two contacts, the films at rest (:func:`qs_full_state` gives the full
layout back, with the algebraic ball positions and the films' forces); nz still counts the
full layout's film states.

The film states are present (nz = 2 nb) only on lubricated runs with the film element
(``Options(film_coupling="series")``, the default); otherwise nz = 0. Each is the elastic
force P of one contact's film; its compression is z = z(P), a monotone function (the state is
the force rather than z because z(P) saturates as k_EHL grows faster than the load, which
makes Newton's iteration in z ill-conditioned: docs/model.md §5).

Root functions, nroots = nb nd (1 + path):
    g[i nd + k]          = sin^2(h_k / 2) - sin^2(Delta_ik / 2)   > 0 while ball i is inside defect k
    g[nb nd + i nd + k]  = sin(Delta_ik / 2)    (ball path only) changes sign at the defect centre
"""

from bearing_cy._params cimport (Params, Film, EventRec, MAXB, MAXD, MAXR, MAXG, MAXN, MAXT,
                                 MAXW, INNER, OUTER, DRY, SERIES, PAPER, ON_RACE, ON_BALL,
                                 STEP, PATH)

cdef void set_modes_from_geometry(double t, Params* p) noexcept nogil
cdef void root_event(double t, const double* y, int r, int sign, bint flipped, Params* p,
                     EventRec* e) noexcept nogil
cdef void bearing_rhs(double t, const double* y, double* dy, const Params* p) noexcept nogil
cdef void bearing_jac(double t, const double* y, double* J, const Params* p) noexcept nogil
cdef void bearing_roots(double t, const double* y, double* g, const Params* p) noexcept nogil
cdef void bearing_forces(double t, const double* y, double* f_in, double* f_out,
                         const Params* p) noexcept nogil
cdef int geometric_side(double t, int i, int k, const Params* p) noexcept nogil
cdef void ball_angles(double t, const Params* p, double* th, double* w) noexcept nogil
cdef void qs_full_state(double t, const double* y, double* yf, const Params* p) noexcept nogil

cdef class Kernel:
    cdef Params p
    cdef readonly object spec    # the KernelSpec it was built from
