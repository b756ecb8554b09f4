# cython: language_level=3, embedsignature=True
"""Fixed-step classical Runge-Kutta 4 over the compiled right-hand side: the paper's method.

The defect modes are taken from the geometry at every stage time, as a fixed-step MATLAB script
would. Entries, exits and (ball path) passes of the defect centre are located between steps from
the purely kinematic root functions and refined inside the step by a bracketing root solve; the
state at the event comes from the step's cubic Hermite interpolant.
"""
import time

import numpy as np
cimport numpy as cnp
from libc.string cimport memcpy

from bearing_cy.c_math cimport fabs, isfinite
from bearing_cy._params cimport Params, EventRec, MAXG, MAXN
from bearing_cy._model cimport (Kernel, bearing_rhs, bearing_roots, root_event,
                                set_modes_from_geometry)
from solvers._common cimport poll_signals, raise_pending

cnp.import_array()


cdef inline void hermite(double th, double h, const double* y0, const double* f0,
                         const double* y1, const double* f1, double* out, int n) noexcept nogil:
    # cubic Hermite on [t_n, t_n + h] at fraction th
    cdef double h00 = (1 + 2 * th) * (1 - th) * (1 - th)
    cdef double h10 = th * (1 - th) * (1 - th)
    cdef double h01 = th * th * (3 - 2 * th)
    cdef double h11 = th * th * (th - 1)
    cdef int i
    for i in range(n):
        out[i] = h00 * y0[i] + h10 * h * f0[i] + h01 * y1[i] + h11 * h * f1[i]


cdef inline bint _crossed(double g0, double g1) noexcept nogil:
    # a sign change over the step; a root exactly zero at the step's start was counted by the
    # step that ended there (or, at t0, is not an event: CVODE does not report it either)
    return (g0 < 0.0 and g1 >= 0.0) or (g0 > 0.0 and g1 <= 0.0)


cdef double refine_root(Params* p, int r, double a, double b, double ga, double gb) noexcept nogil:
    # Illinois (modified regula falsi) on the kinematic root function r in [a, b]
    cdef double g[MAXG]
    cdef double c = a, gc
    cdef int it, side = 0
    for it in range(200):
        c = (a * gb - b * ga) / (gb - ga)
        bearing_roots(c, NULL, g, p)
        gc = g[r]
        if gc == 0.0 or fabs(b - a) < 1e-16 * (fabs(a) + 1e-300):
            break
        if (gc > 0) == (gb > 0):
            b = c
            gb = gc
            if side == -1:
                ga *= 0.5
            side = -1
        else:
            a = c
            ga = gc
            if side == 1:
                gb *= 0.5
            side = 1
        if fabs(b - a) < 1e-15:
            break
    return c


cdef class Rk4Integrator:
    """Fixed-step RK4 (dt default 1e-6 s) over :func:`bearing_rhs`.

    Parameters
    ----------
    kernel : bearing_cy._model.Kernel
        The compiled model; its parameters are copied.
    t0 : float
        Start time, s.
    y0 : array_like, (n,)
        Initial state.
    dt : float
        Step, s (0 < dt <= 1e-3).

    Examples
    --------
    >>> import numpy as np
    >>> from bearing_cy.scenario import Scenario
    >>> from bearing_cy.static import equilibrium
    >>> from solvers._rk4 import Rk4Integrator
    >>> s = Scenario()
    >>> integ = Rk4Integrator(s.kernel(), 0.0, equilibrium(s), dt=1e-6)
    >>> Y = integ.advance(np.linspace(1e-4, 1e-3, 10))
    >>> Y.shape
    (10, 20)
    """

    cdef Params p
    cdef int n, nroots
    cdef double dt, t0
    cdef long long nstep
    cdef double y[MAXN]
    cdef double f[MAXN]
    cdef double g[MAXG]
    cdef readonly long long rhs_evals
    cdef readonly int status
    cdef readonly str message
    cdef list _events

    def __init__(self, Kernel kernel, double t0, y0, double dt=1e-6):
        if not (dt > 0.0 and dt <= 1e-3):
            raise ValueError(f"dt (s) = {dt:g} is out of range; accepted range (0, 1e-3]")
        a = np.ascontiguousarray(y0, dtype=np.float64)
        if a.ndim != 1 or a.shape[0] != kernel.n:
            raise ValueError(f"y0: expected a state vector of length {kernel.n}, got shape "
                             f"{a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError("y0: the initial state must be finite (no NaN or inf)")
        self.p = kernel.p
        self.n = kernel.n
        self.nroots = kernel.nroots
        self.dt = dt
        self.t0 = t0
        self.nstep = 0
        for i in range(self.n):
            self.y[i] = a[i]
        set_modes_from_geometry(t0, &self.p)
        bearing_rhs(t0, self.y, self.f, &self.p)
        bearing_roots(t0, NULL, self.g, &self.p)
        self.rhs_evals = 1
        self.status = 0
        self.message = "RK4_SUCCESS: integration reached the requested times"
        self._events = []

    @property
    def t(self):
        """Current time, s."""
        return self.t0 + self.nstep * self.dt

    @property
    def events(self):
        """Event log so far: dict of arrays (t, ball, defect, race, kind, f_*_before/after)."""
        from solvers.result import EventLog
        return EventLog.from_rows(self._events)

    def stats(self):
        """Counters: steps, rhs_evals, jac_evals (0), root_evals, events."""
        return {"steps": int(self.nstep), "rhs_evals": int(self.rhs_evals), "jac_evals": 0,
                "root_evals": int(self.nstep), "events": len(self._events),
                "err_test_fails": 0, "newton_fails": 0}

    cdef int _step(self, double tn, double t1, const double* y0, const double* f0, double* g1,
                   int* bad) noexcept nogil:
        """One classical RK4 step from (tn, y0, f0) to t1 into self.y, self.f; the roots at t1
        into g1. Returns 1 when a root changes sign over the step; *bad = 1 on a non-finite
        state. The modes come from the geometry at each stage time; the roots are kinematic:
        if none changes sign, the modes are those of t_n throughout and need no recomputation."""
        cdef int n = self.n, nr = self.nroots, i, r, cross = 0
        cdef double h = self.dt
        cdef double k2[MAXN]
        cdef double k3[MAXN]
        cdef double k4[MAXN]
        cdef double tmp[MAXN]
        cdef Params* p = &self.p
        if nr:
            bearing_roots(t1, NULL, g1, p)
            for r in range(nr):
                if _crossed(self.g[r], g1[r]):
                    cross = 1
        for i in range(n):
            tmp[i] = y0[i] + 0.5 * h * f0[i]
        if cross:
            set_modes_from_geometry(tn + 0.5 * h, p)
        bearing_rhs(tn + 0.5 * h, tmp, k2, p)
        for i in range(n):
            tmp[i] = y0[i] + 0.5 * h * k2[i]
        bearing_rhs(tn + 0.5 * h, tmp, k3, p)
        for i in range(n):
            tmp[i] = y0[i] + h * k3[i]
        if cross:
            set_modes_from_geometry(t1, p)
        bearing_rhs(t1, tmp, k4, p)
        for i in range(n):
            self.y[i] = y0[i] + h / 6.0 * (f0[i] + 2 * k2[i] + 2 * k3[i] + k4[i])
            if not isfinite(self.y[i]):
                bad[0] = 1
        self.nstep += 1
        bearing_rhs(t1, self.y, self.f, p)
        self.rhs_evals += 4
        return cross

    cdef void _step_events(self, double tn, double t1, const double* y0, const double* f0,
                           const double* g1) noexcept nogil:
        """The crossings of the step just taken: each root that changed sign, refined inside
        the step, the state there from the step's Hermite interpolant, recorded by the
        kernel's root_event; then the roots and the modes of t1."""
        cdef int r
        cdef double te, h = self.dt
        cdef double tmp[MAXN]
        cdef EventRec e
        cdef Params* p = &self.p
        for r in range(self.nroots):
            if _crossed(self.g[r], g1[r]):
                te = refine_root(p, r, tn, t1, self.g[r], g1[r])
                hermite((te - tn) / h, h, y0, f0, self.y, self.f, tmp, self.n)
                # the modes are the geometry's at t1: flipped already
                root_event(te, tmp, r, 1 if self.g[r] < 0 else -1, True, p, &e)
                with gil:
                    self._events.append((e.t, e.ball, e.defect, e.race, e.kind,
                                         e.f_in_before, e.f_in_after, e.f_out_before,
                                         e.f_out_after))
            self.g[r] = g1[r]
        set_modes_from_geometry(t1, p)

    def advance(self, t_out):
        """Integrate through the increasing times ``t_out`` (s); return the states there.

        Returns
        -------
        ndarray, (len(t_out), n)
            States at ``t_out`` (cubic Hermite inside a step). Fewer rows if the state became
            non-finite; ``status`` and ``message`` then say so.
        """
        cdef cnp.ndarray[cnp.float64_t, ndim=1] tt = np.ascontiguousarray(t_out, dtype=np.float64)
        cdef int m = tt.shape[0]
        cdef cnp.ndarray[cnp.float64_t, ndim=2] Y = np.empty((m, self.n))
        if m == 0:
            return Y
        if np.any(np.diff(tt) < 0):
            raise ValueError("t_out must be increasing")
        if tt[0] < self.t - 1e-12:
            raise ValueError(f"t_out[0] = {tt[0]:g} s is before the current time {self.t:g} s")
        if self.status != 0:
            return Y[:0]
        cdef int n = self.n, nr = self.nroots, j = 0, r, bad = 0, cross
        cdef double h = self.dt, tn, t1
        cdef double y0[MAXN]
        cdef double f0[MAXN]
        cdef double g1[MAXG]
        while j < m:
            with nogil:
                while j < m:
                    tn = self.t0 + self.nstep * h
                    # outputs that fall at or before the current time
                    while j < m and tt[j] <= tn + 1e-12 * h:
                        memcpy(&Y[j, 0], self.y, n * sizeof(double))
                        j += 1
                    if j >= m:
                        break
                    t1 = self.t0 + (self.nstep + 1) * h
                    memcpy(y0, self.y, n * sizeof(double))
                    memcpy(f0, self.f, n * sizeof(double))
                    cross = self._step(tn, t1, y0, f0, g1, &bad)
                    if bad:
                        break
                    # outputs inside this step
                    while j < m and tt[j] < t1 - 1e-12 * h:
                        hermite((tt[j] - tn) / h, h, y0, f0, self.y, self.f, &Y[j, 0], n)
                        j += 1
                    if cross:
                        self._step_events(tn, t1, y0, f0, g1)
                    elif nr:
                        for r in range(nr):
                            self.g[r] = g1[r]
                    if poll_signals():
                        break              # Ctrl-C: raised below, with the GIL
            if bad:
                self.status = -1
                self.message = (f"RK4_NONFINITE: the state became NaN or inf near t = {self.t:.9g}"
                                f" s; dt = {h:g} s is beyond RK4's stability limit for this model "
                                f"(the paper's film law: stable below 5e-7 s, accurate at "
                                f"2.5e-7 s; dry and the film element: 1e-6 s)")
                return Y[:j].copy()
            raise_pending()
        return Y
