# cython: language_level=3
"""C structs and nogil kernels of the bearing model (tier 2).

State vector (n = 2 (2 + nb)):
    y = [X_s, X_h, q_0 .. q_{nb-1}, V_s, V_h, v_0 .. v_{nb-1}]
"""

cdef enum:
    MAXB = 64        # most balls a bearing may have
    MAXD = 8         # most defects a bearing may carry
    MAXR = MAXB * MAXD
    MAXN = 2 * (2 + MAXB)   # most states

cdef enum Race:
    INNER = 0
    OUTER = 1

cdef enum Coupling:
    DRY = 0          # Hertz only (+ dry contact damping law)
    SERIES = 1       # Hertz and film in series on the same force (MODEL.md D5 default)
    PAPER = 2        # paper's eq. 17: (K_H + k_EHL) delta^1.5, N-mm units

ctypedef struct Film:
    # load-dependent film coefficients of one contact (see bearing_cy.lubrication)
    double lam1, kl1, kc1, c1
    double log_lam1       # log(lam1), precomputed (saves two logs per contact)
    int frozen            # 1: use k_const, c_const whatever the load
    double k_const, c_const

ctypedef struct Params:
    int nb, nd, n
    double Ms, Mh, Mb
    double Ks, Cs, Kh, Ch          # shaft support; housing ground spring/damper (0 when hanging)
    double K[2]                    # Hertz constants, N/m^1.5, [inner, outer]
    double cdry[2]                 # dry damping coefficient: D = cdry * delta^pdry
    double pdry
    double Pd                      # diametral clearance, m
    double Fr                      # radial load on the housing, N (acts along -X)
    double g_shaft                 # shaft weight, N (acts along -X)
    double g_ball                  # ball weight, N (acts along -X)
    double f_centrifugal           # outward force on each ball, N
    double unb_force, unb_phase    # unbalance m e omega_s^2 (N) and phase (rad)
    double omega_s, omega_c, theta0
    double cstep, sstep            # cos, sin of the ball spacing 2 pi / nb
    int coupling
    Film film[2]
    double inv_sqrt_mm             # 1/sqrt(1 mm) in m^-1/2, for the paper coupling
    # defects
    int d_race[MAXD]
    double d_angle[MAXD]           # centre at t = 0, rad
    double d_s2[MAXD]              # sin^2(half_angle / 2)
    double d_psi[MAXD]             # extra deflection, m (already capped at the depth)
    # mode: inside[i * nd + k] = 1 while ball i is inside defect k. The RHS trusts it; the
    # integrators set it (RK4 from the geometry at every stage, CVODE at its roots).
    int inside[MAXR]

cdef void set_modes_from_geometry(double t, Params* p) noexcept nogil
cdef void bearing_rhs(double t, const double* y, double* dy, const Params* p) noexcept nogil
cdef void bearing_jac(double t, const double* y, double* J, const Params* p) noexcept nogil
cdef void bearing_roots(double t, const double* y, double* g, const Params* p) noexcept nogil
cdef void bearing_forces(double t, const double* y, double* f_in, double* f_out,
                         const Params* p) noexcept nogil

cdef class Kernel:
    cdef Params p
    cdef readonly object info
