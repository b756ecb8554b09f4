# cython: language_level=3
"""The arrowhead linear solver: a custom SUNLinearSolver (type DIRECT, on the dense SUNMatrix)
for the Newton systems (I - gamma J) x = r of the bearing model, in O(nb) (tier 2).

With m = 2 + nb positions and nz film states (0, or 2 nb with the film element), CVODE hands the
solver A = I - gamma J in the dense matrix, which for y = [x; v; z] has the blocks::

    A = [[I,    D,   0  ],     D   = diag(d) (= -gamma I)
         [A21,  A22, A23],     A21 = -gamma Kx, A22 = I - gamma Kv   (arrowheads)
         [A31,  0,   A33]]     A33 diagonal; A31, A23 couple film k of ball i to X_s, X_h, q_i

A21 and A22 are arrowheads: rows/columns 0, 1 (shaft, housing) dense, the ball block diagonal
(ball i's acceleration sees only X_s, X_h, q_i and V_s, V_h, v_i). Film state k (z_in_i or
z_out_i) has a row with entries in columns X_s, X_h, q_i and its own, and a column with entries
in the shaft, housing and ball-i acceleration rows and its own.

The films are eliminated first: z_k = (r3_k - A31_k x) / A33_kk, which changes A21 only inside
its pattern (rows shaft, housing, ball i; columns X_s, X_h, q_i) and r2 by -A23 A33^-1 r3. What
remains is the mechanical arrowhead system: with a = positions, b = velocities,

    a = r1 - d * b,   B b = r2' - A21' r1,   B = A22 - A21' diag(d)   (an arrowhead too)

and B b = c is solved in O(nb) by eliminating the balls onto the 2x2 shaft/housing Schur
complement, factored with partial pivoting. The solver reads every entry from A itself (never
gamma), so it is exact for the analytic Jacobian and for difference quotients. A zero or
non-finite pivot makes setup return SUNLS_LUFACT_FAIL (recoverable: CVODE retries with a smaller
step, like the dense LU).
"""
import numpy as np
cimport numpy as cnp

from libc.stdlib cimport malloc, free
from libc.string cimport memcpy
from libc.math cimport isfinite, fabs, fmax

from solvers.c_sundials cimport *
from solvers._common cimport all_finite, copy_doubles

cnp.import_array()


ctypedef struct ArrowLS:
    int nb, m, nz, n          # balls; m = 2 + nb positions; nz film states; n = 2 m + nz
    bint ready                # the last setup succeeded: the factors are valid
    bint check                # debug: verify A's sparsity pattern at every setup
    long last_flag
    long n_setups, n_solves
    long n_bad                # setups that met a non-zero entry outside the pattern
    double max_off            # the largest |entry| outside the pattern seen
    double* d                 # (m)      d[k] = A(k, m + k)
    double* a21t              # (2, m)   A21' rows 0, 1: a21t[r m + j] = A(m + r, j) - ...
    double* a21b              # (nb, 3)  A21' ball rows: columns X_s, X_h, q_i
    double* w                 # (2, nb)  B(r, 2 + i) / B(2 + i, 2 + i)
    double* lp                # (nb, 2)  B(2 + i, k) / B(2 + i, 2 + i)
    double* pinv              # (nb)     1 / B(2 + i, 2 + i)
    double* c                 # (m)      work
    double* zinv              # (nz)     1 / A33(k, k)
    double* zr                # (nz, 3)  A31 row k: columns X_s, X_h, q_i
    double* zc                # (nz, 3)  A23 column k: rows shaft, housing, ball i
    int swap                  # Schur LU: rows swapped
    double u00, u01, l10, u11 # Schur LU: [[1, 0], [l10, 1]] [[u00, u01], [0, u11]]
    # debug shadow (NULL unless switched on): SUNDIALS' dense LU on a copy of every matrix and
    # right-hand side CVODE passes, to compare the two solutions solve by solve
    SUNMatrix sh_A
    SUNLinearSolver sh_LS
    N_Vector sh_x
    N_Vector sh_b
    int sh_setup_flag         # the dense LU's flag for the current matrix
    long sh_solves            # solves compared
    long sh_disagree          # setups or solves where exactly one of the two solvers failed
    double sh_err_x           # max over solves of the relative difference, position block
    double sh_err_v           # the same, velocity block
    double sh_err_z           # the same, film block


cdef inline int _zball(const ArrowLS* L, int k) noexcept nogil:
    # ball of film state k (z_in_0..z_in_{nb-1}, z_out_0..z_out_{nb-1})
    return k % L.nb


cdef SUNLinearSolver_Type _als_gettype(SUNLinearSolver S) noexcept nogil:
    return SUNLINEARSOLVER_DIRECT


cdef SUNLinearSolver_ID _als_getid(SUNLinearSolver S) noexcept nogil:
    return SUNLINEARSOLVER_CUSTOM


cdef int _als_initialize(SUNLinearSolver S) noexcept nogil:
    cdef ArrowLS* L = <ArrowLS*>S.content
    if L == NULL:
        return SUNLS_MEM_NULL
    L.ready = False
    L.last_flag = SUNLS_SUCCESS
    return SUNLS_SUCCESS


cdef inline bint _pivot_ok(double p) noexcept nogil:
    return isfinite(p) and p != 0.0


cdef bint _in_pattern(const ArrowLS* L, int i, int j) noexcept nogil:
    """Whether A(i, j) may be non-zero (the diagonal of A11 is checked separately)."""
    cdef int m = L.m, r, b
    if i < m:                                      # position rows: I and the A12 diagonal
        return j == m + i
    if i < 2 * m:                                  # acceleration rows
        r = i - m
        if j >= 2 * m:                             # A23: film k couples to its ball's row
            b = _zball(L, j - 2 * m)
            return r < 2 or r == 2 + b
        if r < 2:
            return True                            # shaft and housing rows are dense
        return j == 0 or j == 1 or j == r or j == m or j == m + 1 or j == m + r
    b = _zball(L, i - 2 * m)                       # film rows
    return j == 0 or j == 1 or j == 2 + b or j == i


cdef void _als_check_pattern(ArrowLS* L, sunrealtype** col) noexcept nogil:
    """Debug only: record the largest |entry| of A outside the arrowhead pattern."""
    cdef int m = L.m, n = L.n, i, j
    cdef double e, worst = 0.0
    for j in range(n):
        for i in range(n):
            e = col[j][i]
            if i < m and j < m:
                e = e - (1.0 if i == j else 0.0)     # A11 = I
            elif _in_pattern(L, i, j):
                continue
            if not fabs(e) <= worst:                 # NaN counts as off-pattern too
                worst = fabs(e) if isfinite(e) else 1.0 / 0.0
    if worst > 0.0:
        L.n_bad += 1
        if not worst <= L.max_off:
            L.max_off = worst


cdef void _als_shadow_free(ArrowLS* L) noexcept nogil:
    if L.sh_LS != NULL:
        SUNLinSolFree(L.sh_LS)
        L.sh_LS = NULL
    if L.sh_A != NULL:
        SUNMatDestroy(L.sh_A)
        L.sh_A = NULL
    if L.sh_x != NULL:
        N_VDestroy(L.sh_x)
        L.sh_x = NULL
    if L.sh_b != NULL:
        N_VDestroy(L.sh_b)
        L.sh_b = NULL


cdef int arrow_shadow_on(SUNLinearSolver S) noexcept nogil:
    """Debug: create the dense shadow (idempotent). 0, or -1 on no memory (nothing kept)."""
    cdef ArrowLS* L = <ArrowLS*>S.content
    if L.sh_LS != NULL:
        return 0
    L.sh_A = SUNDenseMatrix(L.n, L.n, S.sunctx)
    L.sh_x = N_VNew_Serial(L.n, S.sunctx)
    L.sh_b = N_VNew_Serial(L.n, S.sunctx)
    if L.sh_A != NULL and L.sh_x != NULL and L.sh_b != NULL:
        L.sh_LS = SUNLinSol_Dense(L.sh_x, L.sh_A, S.sunctx)
    if L.sh_LS == NULL or SUNLinSolInitialize(L.sh_LS) != 0:
        _als_shadow_free(L)
        return -1
    L.sh_setup_flag = -1                     # no matrix yet
    return 0


cdef void arrow_shadow_off(SUNLinearSolver S) noexcept nogil:
    _als_shadow_free(<ArrowLS*>S.content)


cdef void arrow_set_check(SUNLinearSolver S, bint check) noexcept nogil:
    (<ArrowLS*>S.content).check = check


cdef double _block_rel_diff(const double* a, const double* b, int m) noexcept nogil:
    """max |a - b| / max |b| over one block (absolute when b is zero there)."""
    cdef int k
    cdef double num = 0.0, den = 0.0
    for k in range(m):
        num = fmax(num, fabs(a[k] - b[k]))
        den = fmax(den, fabs(b[k]))
    if not isfinite(num):
        return 1.0 / 0.0
    return num / den if den > 0.0 else num


cdef int _als_setup(SUNLinearSolver S, SUNMatrix A) noexcept nogil:
    cdef int flag = _als_factor(S, A)
    cdef ArrowLS* L = <ArrowLS*>S.content
    if L != NULL and L.sh_LS != NULL and flag != SUNLS_ILL_INPUT and flag != SUNLS_MEM_NULL:
        memcpy(SM_DATA_D(L.sh_A), SM_DATA_D(A), <size_t>L.n * L.n * sizeof(double))
        L.sh_setup_flag = SUNLinSolSetup(L.sh_LS, L.sh_A)
        if (L.sh_setup_flag == 0) != (flag == 0):
            L.sh_disagree += 1
    return flag


cdef int _als_films(ArrowLS* L, sunrealtype** col) noexcept nogil:
    """Eliminate the films: A21' = A21 - A23 A33^-1 A31, inside the pattern (0, or
    SUNLS_LUFACT_FAIL on a bad pivot)."""
    cdef int m = L.m, k, zk, b
    cdef double piv, g, cs, ch, cb, r0, r1, rq
    for k in range(L.nz):
        zk = 2 * m + k
        b = _zball(L, k)
        piv = col[zk][zk]
        if not _pivot_ok(piv):
            return SUNLS_LUFACT_FAIL
        g = 1.0 / piv
        L.zinv[k] = g
        r0 = col[0][zk]
        r1 = col[1][zk]
        rq = col[2 + b][zk]
        cs = col[zk][m]
        ch = col[zk][m + 1]
        cb = col[zk][m + 2 + b]
        L.zr[3 * k] = r0
        L.zr[3 * k + 1] = r1
        L.zr[3 * k + 2] = rq
        L.zc[3 * k] = cs
        L.zc[3 * k + 1] = ch
        L.zc[3 * k + 2] = cb
        L.a21t[0] -= cs * r0 * g
        L.a21t[1] -= cs * r1 * g
        L.a21t[2 + b] -= cs * rq * g
        L.a21t[m] -= ch * r0 * g
        L.a21t[m + 1] -= ch * r1 * g
        L.a21t[m + 2 + b] -= ch * rq * g
        L.a21b[3 * b] -= cb * r0 * g
        L.a21b[3 * b + 1] -= cb * r1 * g
        L.a21b[3 * b + 2] -= cb * rq * g
    return 0


cdef int _als_balls(ArrowLS* L, sunrealtype** col, double* B) noexcept nogil:
    """B = A22 - A21' diag(d): the 2x2 corner B (row-major) less every ball's elimination (0,
    or SUNLS_LUFACT_FAIL on a bad pivot)."""
    cdef int m = L.m, nb = L.nb, i, j
    cdef double* d = L.d
    cdef double b00, b01, b10, b11, piv, pi, u0, u1, l0, l1
    b00 = col[m][m] - L.a21t[0] * d[0]
    b01 = col[m + 1][m] - L.a21t[1] * d[1]
    b10 = col[m][m + 1] - L.a21t[m] * d[0]
    b11 = col[m + 1][m + 1] - L.a21t[m + 1] * d[1]
    for i in range(nb):
        j = 2 + i
        piv = col[m + j][m + j] - L.a21b[3 * i + 2] * d[j]
        if not _pivot_ok(piv):
            return SUNLS_LUFACT_FAIL
        pi = 1.0 / piv
        u0 = col[m + j][m] - L.a21t[j] * d[j]            # B(0, j)
        u1 = col[m + j][m + 1] - L.a21t[m + j] * d[j]    # B(1, j)
        l0 = col[m][m + j] - L.a21b[3 * i] * d[0]        # B(j, 0)
        l1 = col[m + 1][m + j] - L.a21b[3 * i + 1] * d[1]  # B(j, 1)
        L.pinv[i] = pi
        u0 *= pi
        u1 *= pi
        L.w[i] = u0
        L.w[nb + i] = u1
        L.lp[2 * i] = l0 * pi
        L.lp[2 * i + 1] = l1 * pi
        b00 -= u0 * l0
        b01 -= u0 * l1
        b10 -= u1 * l0
        b11 -= u1 * l1
    B[0] = b00
    B[1] = b01
    B[2] = b10
    B[3] = b11
    return 0


cdef int _als_corner(ArrowLS* L, double b00, double b01, double b10,
                     double b11) noexcept nogil:
    """LU of the 2x2 Schur complement with partial pivoting (0, or SUNLS_LUFACT_FAIL)."""
    cdef double t
    L.swap = fabs(b10) > fabs(b00)
    if L.swap:
        t = b00; b00 = b10; b10 = t
        t = b01; b01 = b11; b11 = t
    if not _pivot_ok(b00):
        return SUNLS_LUFACT_FAIL
    L.u00 = b00
    L.u01 = b01
    L.l10 = b10 / b00
    L.u11 = b11 - L.l10 * b01
    if not _pivot_ok(L.u11):
        return SUNLS_LUFACT_FAIL
    return 0


cdef int _als_factor(SUNLinearSolver S, SUNMatrix A) noexcept nogil:
    cdef ArrowLS* L = <ArrowLS*>S.content
    cdef sunrealtype** col
    cdef int m, nb, i, j, r
    cdef double* d
    cdef double B[4]
    if L == NULL or A == NULL:
        return SUNLS_MEM_NULL
    m = L.m
    nb = L.nb
    d = L.d
    L.ready = False
    L.n_setups += 1
    if SM_ROWS_D(A) != L.n or SM_COLUMNS_D(A) != L.n:
        L.last_flag = SUNLS_ILL_INPUT
        return SUNLS_ILL_INPUT
    col = SM_COLS_D(A)                       # col[j][i] = A(i, j)
    if L.check:
        _als_check_pattern(L, col)
    for j in range(m):
        d[j] = col[m + j][j]
    for r in range(2):
        for j in range(m):
            L.a21t[r * m + j] = col[j][m + r]
    for i in range(nb):
        j = 2 + i
        L.a21b[3 * i] = col[0][m + j]
        L.a21b[3 * i + 1] = col[1][m + j]
        L.a21b[3 * i + 2] = col[j][m + j]
    if (_als_films(L, col) != 0 or _als_balls(L, col, B) != 0
            or _als_corner(L, B[0], B[1], B[2], B[3]) != 0):
        L.last_flag = SUNLS_LUFACT_FAIL
        return SUNLS_LUFACT_FAIL
    L.ready = True
    L.last_flag = SUNLS_SUCCESS
    return SUNLS_SUCCESS


cdef int _als_solve(SUNLinearSolver S, SUNMatrix A, N_Vector x, N_Vector b,
                    sunrealtype tol) noexcept nogil:
    cdef ArrowLS* L = <ArrowLS*>S.content
    cdef int flag, fd
    cdef bint shadow = L != NULL and L.sh_LS != NULL and L.sh_setup_flag == 0 and b != NULL
    if shadow:
        memcpy(NV_DATA_S(L.sh_b), NV_DATA_S(b), <size_t>L.n * sizeof(double))
    flag = _als_backsolve(S, x, b)
    if shadow:
        fd = SUNLinSolSolve(L.sh_LS, L.sh_A, L.sh_x, L.sh_b, 0.0)
        if (fd == 0) != (flag == 0):
            L.sh_disagree += 1
        elif flag == 0:
            L.sh_solves += 1
            L.sh_err_x = fmax(L.sh_err_x,
                              _block_rel_diff(NV_DATA_S(x), NV_DATA_S(L.sh_x), L.m))
            L.sh_err_v = fmax(L.sh_err_v,
                              _block_rel_diff(NV_DATA_S(x) + L.m, NV_DATA_S(L.sh_x) + L.m, L.m))
            if L.nz:
                L.sh_err_z = fmax(L.sh_err_z, _block_rel_diff(NV_DATA_S(x) + 2 * L.m,
                                                               NV_DATA_S(L.sh_x) + 2 * L.m,
                                                               L.nz))
    return flag


cdef int _als_backsolve(SUNLinearSolver S, N_Vector x, N_Vector b) noexcept nogil:
    cdef ArrowLS* L = <ArrowLS*>S.content
    cdef int m, nb, i, j, r, k, bb
    cdef const double* r1
    cdef const double* r2
    cdef const double* r3
    cdef const double* row
    cdef double* xd
    cdef double* c
    cdef double acc, ci, s0, s1, t, b0, b1, q
    cdef double e2[2]
    if L == NULL or x == NULL or b == NULL:
        return SUNLS_MEM_NULL
    if not L.ready:                          # no valid factors: let CVODE redo the setup
        L.last_flag = SUNLS_PACKAGE_FAIL_REC
        return SUNLS_PACKAGE_FAIL_REC
    L.n_solves += 1
    m = L.m
    nb = L.nb
    c = L.c
    r1 = NV_DATA_S(b)
    r2 = r1 + m
    r3 = r1 + 2 * m
    xd = NV_DATA_S(x)                        # may be b itself: b is read before it is written
    # r2' = r2 - A23 A33^-1 r3 (shaft, housing and ball rows of each film), kept in c
    e2[0] = 0.0
    e2[1] = 0.0
    for j in range(m):
        c[j] = r2[j]
    for k in range(L.nz):
        bb = _zball(L, k)
        q = r3[k] * L.zinv[k]
        c[0] -= L.zc[3 * k] * q
        c[1] -= L.zc[3 * k + 1] * q
        c[2 + bb] -= L.zc[3 * k + 2] * q
    # c = r2' - A21' r1, and the Schur right-hand side
    for r in range(2):
        acc = c[r]
        row = L.a21t + r * m
        for j in range(m):
            acc -= row[j] * r1[j]
        e2[r] = acc
    s0 = e2[0]
    s1 = e2[1]
    for i in range(nb):
        ci = c[2 + i] - (L.a21b[3 * i] * r1[0] + L.a21b[3 * i + 1] * r1[1]
                         + L.a21b[3 * i + 2] * r1[2 + i])
        c[2 + i] = ci
        s0 -= L.w[i] * ci
        s1 -= L.w[nb + i] * ci
    if L.swap:
        t = s0; s0 = s1; s1 = t
    b1 = (s1 - L.l10 * s0) / L.u11
    b0 = (s0 - L.u01 * b1) / L.u00
    c[0] = b0
    c[1] = b1
    for i in range(nb):
        c[2 + i] = c[2 + i] * L.pinv[i] - L.lp[2 * i] * b0 - L.lp[2 * i + 1] * b1
    # films last (they need the positions; r3[k] is read before xd[2 m + k] is written)
    for k in range(L.nz):
        bb = _zball(L, k)
        q = r3[k]
        q -= L.zr[3 * k] * (r1[0] - L.d[0] * c[0])
        q -= L.zr[3 * k + 1] * (r1[1] - L.d[1] * c[1])
        q -= L.zr[3 * k + 2] * (r1[2 + bb] - L.d[2 + bb] * c[2 + bb])
        xd[2 * m + k] = q * L.zinv[k]
    for j in range(m):
        xd[j] = r1[j] - L.d[j] * c[j]
    for j in range(m):
        xd[m + j] = c[j]
    if not all_finite(xd, L.n):
        L.last_flag = SUNLS_PACKAGE_FAIL_REC
        return SUNLS_PACKAGE_FAIL_REC
    L.last_flag = SUNLS_SUCCESS
    return SUNLS_SUCCESS


cdef sunindextype _als_lastflag(SUNLinearSolver S) noexcept nogil:
    cdef ArrowLS* L = <ArrowLS*>S.content
    return L.last_flag if L != NULL else SUNLS_MEM_NULL


cdef int _als_space(SUNLinearSolver S, long int* lenrw, long int* leniw) noexcept nogil:
    cdef ArrowLS* L = <ArrowLS*>S.content
    if L == NULL:
        return SUNLS_MEM_NULL
    lenrw[0] = 4 * L.m + 8 * L.nb + 7 * L.nz + 4
    leniw[0] = 8
    return SUNLS_SUCCESS


cdef int _als_free(SUNLinearSolver S) noexcept nogil:
    # content and its arrays are one block (see arrow_new)
    if S == NULL:
        return SUNLS_SUCCESS
    if S.content != NULL:
        _als_shadow_free(<ArrowLS*>S.content)
        free(S.content)
        S.content = NULL
    SUNLinSolFreeEmpty(S)                    # the ops table and the object
    return SUNLS_SUCCESS


cdef SUNLinearSolver arrow_new(int nb, int nz, SUNContext ctx) noexcept nogil:
    """A new arrowhead solver for nb balls and nz film states (n = 2 (2 + nb) + nz), or NULL
    (no memory)."""
    cdef int m = 2 + nb
    cdef size_t nd = 4 * m + 8 * nb + 7 * nz
    cdef size_t head = (sizeof(ArrowLS) + sizeof(double) - 1) // sizeof(double) * sizeof(double)
    cdef ArrowLS* L
    cdef double* p
    cdef size_t k
    cdef SUNLinearSolver S = SUNLinSolNewEmpty(ctx)
    if S == NULL:
        return NULL
    L = <ArrowLS*>malloc(head + nd * sizeof(double))
    if L == NULL:
        SUNLinSolFreeEmpty(S)
        return NULL
    p = <double*>((<char*>L) + head)
    for k in range(nd):
        p[k] = 0.0
    L.nb = nb
    L.m = m
    L.nz = nz
    L.n = 2 * m + nz
    L.ready = False
    L.check = False
    L.last_flag = SUNLS_SUCCESS
    L.n_setups = 0
    L.n_solves = 0
    L.n_bad = 0
    L.max_off = 0.0
    L.d = p
    L.a21t = L.d + m
    L.a21b = L.a21t + 2 * m
    L.w = L.a21b + 3 * nb
    L.lp = L.w + 2 * nb
    L.pinv = L.lp + 2 * nb
    L.c = L.pinv + nb
    L.zinv = L.c + m
    L.zr = L.zinv + nz
    L.zc = L.zr + 3 * nz                     # ends at 4 m + 8 nb + 7 nz
    L.swap = 0
    L.u00 = L.u01 = L.l10 = L.u11 = 0.0
    L.sh_A = NULL
    L.sh_LS = NULL
    L.sh_x = NULL
    L.sh_b = NULL
    L.sh_setup_flag = -1
    L.sh_solves = 0
    L.sh_disagree = 0
    L.sh_err_x = 0.0
    L.sh_err_v = 0.0
    L.sh_err_z = 0.0
    S.content = <void*>L
    S.ops.gettype = _als_gettype
    S.ops.getid = _als_getid
    S.ops.initialize = _als_initialize
    S.ops.setup = _als_setup
    S.ops.solve = _als_solve
    S.ops.lastflag = _als_lastflag
    S.ops.space = _als_space
    S.ops.free = _als_free
    return S


cdef dict arrow_stats(SUNLinearSolver S):
    cdef ArrowLS* L = <ArrowLS*>S.content
    return {"setups": L.n_setups, "solves": L.n_solves, "bad_setups": L.n_bad,
            "max_off_pattern": L.max_off, "check": bool(L.check),
            "shadow_solves": L.sh_solves, "shadow_disagree": L.sh_disagree,
            "shadow_rel_diff_x": L.sh_err_x, "shadow_rel_diff_v": L.sh_err_v,
            "shadow_rel_diff_z": L.sh_err_z}


def _arrowhead_solve(M, r, bint check=True, nb=None):
    """Test hook: solve M z = r with the arrowhead solver's own setup and solve.

    M must have the pattern CVODE produces (see the module docstring): n x n with
    n = 2 (2 + nb) + nz, nz = 0 or 2 nb. ``nb`` (balls) is needed only with film states;
    without it n = 2 (2 + nb). Returns ``(setup_flag, solve_flag, z, stats)``; z is None unless
    both flags are 0.
    """
    Ma = np.ascontiguousarray(np.asarray(M, dtype=np.float64))
    ra = np.ascontiguousarray(np.asarray(r, dtype=np.float64))
    if Ma.ndim != 2 or Ma.shape[0] != Ma.shape[1] or Ma.shape[0] < 6:
        raise ValueError(f"M must be n x n with n = 2 (2 + nb) + nz, nb >= 1; got {Ma.shape}")
    cdef int n = Ma.shape[0]
    cdef int nbv, nz
    if nb is None:
        if n % 2:
            raise ValueError(f"M must be n x n with n = 2 (2 + nb), nb >= 1; got {Ma.shape}")
        nbv, nz = n // 2 - 2, 0
    else:
        nbv = int(nb)
        nz = n - 2 * (2 + nbv)
        if nbv < 1 or nz not in (0, 2 * nbv):
            raise ValueError(f"M is {n} x {n}: with nb = {nbv} balls n must be "
                             f"{2 * (2 + nbv)} or {2 * (2 + nbv) + 2 * nbv}")
    if ra.shape != (n,):
        raise ValueError(f"r must have shape ({n},), got {ra.shape}")
    cdef double[:, ::1] mv = Ma
    cdef double[::1] rv = ra
    cdef SUNContext ctx = NULL
    cdef SUNMatrix A = NULL
    cdef N_Vector x = NULL
    cdef N_Vector b = NULL
    cdef SUNLinearSolver S = NULL
    cdef sunrealtype** col
    cdef int i, j, fs = 0, fv = -1
    z = None
    try:
        if SUNContext_Create(NULL, &ctx) != 0 or ctx == NULL:
            ctx = NULL
            raise MemoryError("SUNContext_Create failed")
        A = SUNDenseMatrix(n, n, ctx)
        x = N_VNew_Serial(n, ctx)
        b = N_VNew_Serial(n, ctx)
        S = arrow_new(nbv, nz, ctx)
        if A == NULL or x == NULL or b == NULL or S == NULL:
            raise MemoryError("cannot allocate the test objects")
        (<ArrowLS*>S.content).check = check
        col = SM_COLS_D(A)
        for j in range(n):
            for i in range(n):
                col[j][i] = mv[i, j]
        for i in range(n):
            NV_DATA_S(b)[i] = rv[i]
            NV_DATA_S(x)[i] = 0.0
        fs = S.ops.initialize(S)
        if fs == 0:
            fs = S.ops.setup(S, A)
        if fs == 0:
            fv = S.ops.solve(S, A, x, b, 0.0)
            if fv == 0:
                z = copy_doubles(NV_DATA_S(x), n)
        stats = arrow_stats(S)
    finally:
        if S != NULL:
            SUNLinSolFree(S)
        if b != NULL:
            N_VDestroy(b)
        if x != NULL:
            N_VDestroy(x)
        if A != NULL:
            SUNMatDestroy(A)
        if ctx != NULL:
            SUNContext_Free(&ctx)
    return fs, fv, z, stats
