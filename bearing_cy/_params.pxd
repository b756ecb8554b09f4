# cython: language_level=3
"""C structs and constants of the bearing model (tier 2): ``Params``, a contact's ``Film``,
an event's ``EventRec``. The kernels that read them are declared in ``_model.pxd``; the state
layout and the root functions are described there.
"""

cdef enum:
    MAXB = 64        # most balls a bearing may have
    MAXD = 8         # most defects a bearing may carry
    MAXR = MAXB * MAXD
    MAXG = 2 * MAXR  # most root functions (window + centre)
    MAXN = 4 + 4 * MAXB   # most states: 2 (2 + nb) mechanical + 2 nb film
    MAXT = 448       # most nodes of a film table
    MAXW = 4         # most sinusoids of the cage wander and of each ball's pocket wander

cdef enum Race:
    INNER = 0
    OUTER = 1

cdef enum Coupling:
    DRY = 0          # Hertz only (+ dry contact damping law)
    SERIES = 1       # Hertz spring in series with the film element k_EHL || c_EHL (state z)
    PAPER = 2        # paper's eq. 17: (K_H + k_EHL) delta^1.5, N-mm units

cdef enum DefectKind:
    ON_RACE = 0      # a race defect: ball i's angle against the defect centre
    ON_BALL = 1      # a ball defect's window at one contact: ball d_ball's spin (MODEL.md D14)

cdef enum Profile:
    STEP = 0         # the paper's rectangle: psi appears/vanishes at the edges
    PATH = 1         # the ball's path over the gap (MODEL.md D11)

ctypedef struct Film:
    # load-dependent film coefficients of one contact (see bearing_cy.lubrication)
    double lam1, kl1, kc1, c1
    double log_lam1       # log(lam1), precomputed (saves two logs per contact)
    int frozen            # 1: use k_const, c_const whatever the load
    double k_const, c_const
    double q_reg          # N: the film element takes its coefficients at P + q_reg
    # the film element's elastic law (SERIES): z(P) is minus the film's thickness, so that the
    # contact's approach is delta = x + z (x Hertz's). Central film (law 0, the default):
    # z(P) = -h_c(P + q_reg) = -hc1 (P + q_reg)^-0.067, slopes dz/dP = -dh_c/dP; regression
    # (law 1): z(P) = z0 + int_0^P dF / k_EHL(F + q_reg); frozen: z(P) = z0 + P / k_const.
    # Not frozen, a cubic Hermite in P on the nodes with the exact slopes
    int law
    double hc1            # m N^0.067: the central film h_c(Q) = hc1 Q^-0.067
    double z0             # m: z(0) of the regression's and of the frozen law
    double zmin           # m: z(0), the film's thickness unloaded (negated)
    int nt
    double idl            # 1 / ln(P_{j+1} / P_j), the log spacing of the nodes j >= 1
    double tp[MAXT]       # P_j, N (tp[0] = 0, then log-spaced)
    double tz[MAXT]       # z_j, m
    double tzp[MAXT]      # dz/dP at P_j, m/N
    double tih[MAXT]      # 1 / (P_{j+1} - P_j), 1/N
    double itp1           # 1 / P_1

ctypedef struct Params:
    int nb, nd, n, nz, nroots
    double Ms, Mh, Mb
    double Ks, Cs, Kh, Ch          # shaft support; housing ground spring/damper (0 when hanging)
    double K[2]                    # Hertz constants, N/m^1.5, [inner, outer]
    double cdry[2]                 # contact damping coefficient: D = cdry * x^pdry
    double pdry
    int dtangent                   # 1: the "tangent" law; on film contacts D = beta dF/d(delta)
    double Pd                      # diametral clearance, m
    double Fr                      # radial load on the housing, N (acts along -X)
    double g_shaft                 # shaft weight, N (acts along -X)
    double g_ball                  # ball weight, N (acts along -X)
    double f_centrifugal           # outward force on each ball, N
    double unb_force, unb_phase    # unbalance m e omega_s^2 (N) and phase (rad)
    double omega_s, omega_c, theta0
    # slip (MODEL.md D13, bearing_cy.kinematics): theta_i = theta0 + omega_k t + sum_j
    # wc_a sin(wc_w t + wc_p) + 2 pi i / nb + sum_j (wb_A[i, j] sin(wb_w[j] t) +
    # wb_B[i, j] cos(wb_w[j] t)) (the pockets share their frequencies, not their phases);
    # slip_on = 0: the paper's theta0 + omega_c t + 2 pi i / nb, evaluated as before
    int slip_on
    double omega_k                 # mean cage speed omega_c (1 - s), rad/s
    int nwc, nwb
    double wc_a[MAXW]
    double wc_w[MAXW]
    double wc_p[MAXW]
    double wb_w[MAXW]
    double wb_A[MAXB * MAXW]
    double wb_B[MAXB * MAXW]
    double cstep, sstep            # cos, sin of the ball spacing 2 pi / nb
    double chstep, shstep          # cos, sin of half of it (the root functions' half-angles)
    int coupling
    int profile
    Film film[2]
    double inv_sqrt_mm             # 1/sqrt(1 mm) in m^-1/2, for the paper coupling
    # the reduced model (massless balls, docs/model.md §5b)
    int quasi                      # 1: Options.balls = "quasistatic": n = 4
    double beta                    # s: the D4 tangent law's c / k (0: no contact damping)
    double qa[2]                   # K_r^(-2/3), m / N^(2/3): a Hertz contact's compliance
    double qa_inv[2]               # 1 / qa
    double qk13                    # K_c^(1/3) of the combined constant (qa[0] + qa[1])^(-3/2)
    double qs_mb                   # kg: each ball's mass, carried with the rings (0: massless)
    double rb                      # ball radius, m
    # defects
    int d_race[MAXD]
    double d_angle[MAXD]           # centre at t = 0, rad
    double d_half[MAXD]            # half-angle h of the window, rad
    double d_s2[MAXD]              # sin^2(h / 2)
    double d_psi[MAXD]             # peak extra deflection, m (already capped at the depth)
    double d_depth[MAXD]           # depth, m (caps the path)
    double d_R[MAXD]               # radius of the defective race at the contact, m
    double d_w[MAXD]               # angular speed of the balls relative to the defect, rad/s
    int d_kind[MAXD]               # ON_RACE or ON_BALL
    int d_ball[MAXD]               # ON_BALL: the pitted ball
    int d_src[MAXD]                # index of the scenario's defect (a ball defect has two)
    double d_rho[MAXD]             # ON_BALL: spin per radian of orbit, (D + d) / d
    double d_th0[MAXD]             # ON_BALL: the ball's angle at t = 0, rad
    # modes: inside[i * nd + k] = 1 while ball i is inside defect k; side[i * nd + k] = +1 or -1,
    # the sign of the angle from the defect centre on the branch in use (ball path: which edge
    # is nearer). The RHS trusts them; the integrators set them (RK4 from the geometry at every
    # stage, CVODE at its roots).
    int inside[MAXR]
    int side[MAXR]

ctypedef struct EventRec:
    # one defect crossing, the fields of solvers.events.EVENT_FIELDS in their order
    double t
    int ball, defect, race, kind
    double f_in_before, f_in_after, f_out_before, f_out_after
