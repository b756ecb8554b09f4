"""The cross-check integrators: scikit-sundae's CVODE and SciPy's solve_ivp over the compiled
kernel, with the integrator interface of docs/architecture.md (:class:`solvers.Integrator`).

:class:`SksundaeIntegrator` drives scikit-sundae's CVODE (its own bundled SUNDIALS 7) and
:class:`ScipyIntegrator` drives :func:`scipy.integrate.solve_ivp`. Both call the compiled kernel
(:class:`bearing_cy._model.Kernel`) through its Python methods, so every right-hand side costs a
Python call (about 5 us): they are slow, independent checks of the Cython CVODE driver and of
RK4, not production solvers.

Defect crossings are events of the purely kinematic root functions ``kernel.roots(t)`` (one per
ball and defect, > 0 inside the window, and on the ball path one more per ball and defect that
changes sign at the defect centre). Every event is terminal: at a crossing the located time
is refined on ``g_r(t)`` (bracketing root solve, then moved to the first floating-point time on
the far side of the root), the ball's mode flag (window) or side (centre) is flipped, the event
is logged with that ball's contact forces just before and just after the flip, and the backend
is restarted there, because the right-hand side (or its derivative) is discontinuous at a
crossing.

Examples
--------
>>> import numpy as np
>>> from bearing_cy.scenario import Scenario
>>> from bearing_cy.static import equilibrium
>>> from solvers.crosscheck import SksundaeIntegrator
>>> s = Scenario()
>>> integ = SksundaeIntegrator(s.kernel(), 0.0, equilibrium(s), rtol=1e-6, atol=1e-9)
>>> Y = integ.advance(np.linspace(1e-4, 1e-3, 10))
>>> Y.shape, integ.status, len(integ.events)      # ball 0's strike and exit
((10, 20), 0, 2)
"""
from __future__ import annotations

import math

import numpy as np

from bearing_cy.plumbing.validate import check_real
from .events import EventLog
from .options import DEFAULT_RTOL, OPTIONS, default_atol

__all__ = ["SksundaeIntegrator", "ScipyIntegrator", "CV_FLAG_NAMES"]

# SUNDIALS CVODE return flags (cvode/cvode.h), for messages like "CV_TOO_MUCH_WORK: ..."
CV_FLAG_NAMES = {
    0: "CV_SUCCESS", 1: "CV_TSTOP_RETURN", 2: "CV_ROOT_RETURN", 99: "CV_WARNING",
    -1: "CV_TOO_MUCH_WORK", -2: "CV_TOO_MUCH_ACC", -3: "CV_ERR_FAILURE", -4: "CV_CONV_FAILURE",
    -5: "CV_LINIT_FAIL", -6: "CV_LSETUP_FAIL", -7: "CV_LSOLVE_FAIL", -8: "CV_RHSFUNC_FAIL",
    -9: "CV_FIRST_RHSFUNC_ERR", -10: "CV_REPTD_RHSFUNC_ERR", -11: "CV_UNREC_RHSFUNC_ERR",
    -12: "CV_RTFUNC_FAIL", -13: "CV_NLS_INIT_FAIL", -14: "CV_NLS_SETUP_FAIL",
    -15: "CV_CONSTR_FAIL", -16: "CV_NLS_FAIL", -20: "CV_MEM_FAIL", -21: "CV_MEM_NULL",
    -22: "CV_ILL_INPUT", -23: "CV_NO_MALLOC", -24: "CV_BAD_K", -25: "CV_BAD_T",
    -26: "CV_BAD_DKY", -27: "CV_TOO_CLOSE", -28: "CV_VECTOROP_ERR", -29: "CV_PROJ_MEM_NULL",
    -30: "CV_PROJFUNC_FAIL", -31: "CV_REPTD_PROJFUNC_ERR", -32: "CV_CONTEXT_ERR",
    -99: "CV_UNRECOGNIZED_ERR",
}

# status of an event that the kinematics cannot confirm (a backend bug, never seen)
EVENT_INCONSISTENT = -100

_SCIPY_IMPLICIT = ("LSODA", "Radau", "BDF")


def _checked(solver, name, value, n, options=None):
    """``value`` through the option's check of the options table (solvers.options)."""
    return OPTIONS[solver][name].check(name, value, options or {}, n)




# ---------------------------------------------------------------------------------------------
class _EventIntegrator:
    """Shared driver: output grid, event refinement, mode flips, event log and counters.

    Subclasses implement ``_segment(tt)``: integrate from ``(self._t, self._y)`` through the
    output times ``tt`` (all > ``self._t``), stopping at the first root, and return
    ``(Y, event, fail)``: ``Y`` the rows reached (a prefix of ``tt``), ``event`` None or
    ``(t, y, roots, directions)`` as located by the backend, ``fail`` None or
    ``(status, message, t, y)``.
    """

    _ok_message = "OK"
    _fail_name = "FAILED"

    def __init__(self, kernel, t0, y0):
        from bearing_cy._model import Kernel
        if not isinstance(kernel, Kernel):
            raise TypeError(f"kernel must be a bearing_cy._model.Kernel, got "
                            f"{type(kernel).__name__}")
        t0 = check_real("t0", t0, "s", accepted="a finite time")
        try:
            y = np.array(y0, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise TypeError(f"y0 must be an array of real numbers ({exc})") from None
        n = kernel.n
        if y.ndim != 1 or y.shape[0] != n:
            raise ValueError(f"y0 must be a 1-D array of length n = {n}, got shape {y.shape}")
        if not np.all(np.isfinite(y)):
            bad = np.flatnonzero(~np.isfinite(y))
            raise ValueError(f"y0 must be finite; non-finite entries at indices {bad.tolist()}")
        # a private kernel: the caller's mode flags are never touched
        self._k = kernel.copy()
        self._n = n
        self._nb = kernel.nb
        self._nd = kernel.nd
        self._nw = kernel.nb * kernel.nd          # window roots; then the centre roots
        self._nr = kernel.nroots
        self._rows = []
        self._status = 0
        self._message = self._ok_message
        self._n_rhs = 0
        self._n_jac = 0
        self._n_root = 0
        self._n_steps = 0
        self._n_restarts = 0
        self._gcache_t = None
        self._gcache = None
        self._t = t0
        self._y = y
        self._k.set_modes_from_geometry(t0)
        if self._nr:
            # a root exactly zero at t0: take the modes from just after t0, and start where no
            # root function vanishes (a backend may report or miss a root sitting on t0)
            g = self._g(t0)
            if np.any(g == 0.0):
                t1 = self._clear_zero(t0)
                self._k.set_modes_from_geometry(t1)
                self._y = self._y + (t1 - t0) * self._rhs(t0, self._y)
                self._t = t1

    # ---- interface ----------------------------------------------------------------------------
    @property
    def t(self):
        """Current time, s."""
        return self._t

    @property
    def status(self):
        """0 while fine; negative after a failure (the backend's flag)."""
        return self._status

    @property
    def message(self):
        """Flag-like name and explanation, e.g. ``"CV_TOO_MUCH_WORK: ..."``."""
        return self._message

    @property
    def events(self):
        """Every defect entry, centre pass and exit found so far
        (:class:`~solvers.result.EventLog`)."""
        return EventLog.from_rows(self._rows)

    @property
    def modes(self):
        """Current mode flags (nb, nd) of the private kernel (a copy)."""
        return self._k.modes

    def stats(self):
        """Counters over the whole run, restarts included.

        ``rhs_evals``, ``jac_evals`` and ``root_evals`` count the Python callbacks actually made
        (difference-quotient Jacobians included; one root evaluation = the vector of all root
        functions at one time); ``steps`` is what the backend reports (0 where it does not);
        ``err_test_fails`` and ``newton_fails`` are 0 (neither backend exposes them);
        ``restarts`` counts solver (re)starts.
        """
        return {"steps": int(self._n_steps), "rhs_evals": int(self._n_rhs),
                "jac_evals": int(self._n_jac), "root_evals": int(self._n_root),
                "events": len(self._rows), "err_test_fails": 0, "newton_fails": 0,
                "restarts": int(self._n_restarts)}

    def advance(self, t_out):
        """Integrate through the increasing times ``t_out`` (s, >= ``t``); return the states.

        Returns
        -------
        ndarray, (len(t_out), n)
            ``Y[j] = y(t_out[j])`` (a copy). After a failure only the rows computed before it
            (fewer than len(t_out)); ``status`` and ``message`` say why, and later calls return
            no rows.

        Notes
        -----
        An exception raised inside a backend call (Ctrl-C in a callback) propagates; the
        integrator then stays at its last restart point (``t``), and the rows of this call are
        lost.
        """
        tt = _times_array(t_out)
        m = tt.shape[0]
        out = np.empty((m, self._n))
        if m == 0:
            return out
        self._check_times(tt)
        if self._status < 0:
            return out[:0]
        j = 0
        f_cur = None
        while j < m:
            tol = self._tol(self._t)
            if tt[j] <= self._t + tol:
                # an output on (or within round-off of) the current point, e.g. an event that
                # falls on an output time: first-order extrapolation from the current point
                if f_cur is None:
                    f_cur = self._rhs(self._t, self._y)
                out[j] = self._y + (tt[j] - self._t) * f_cur
                j += 1
                continue
            f_cur = None
            self._n_restarts += 1
            Y, event, fail = self._screen_nan(*self._segment(tt[j:]), tt, j)
            k = Y.shape[0]
            out[j:j + k] = Y
            j += k
            if fail is not None:
                status, message, tf, yf = fail
                self._status = int(status)
                self._message = message
                if tf is not None and np.all(np.isfinite(yf)):
                    self._t, self._y = float(tf), np.array(yf, dtype=np.float64)
                elif k:
                    self._t, self._y = float(tt[j - 1]), out[j - 1].copy()
                return out[:j].copy()
            if event is None:
                if j < m:      # cannot happen: a segment without event reaches its end
                    self._status = -1
                    self._message = (f"{self._fail_name}: the backend stopped at "
                                     f"t = {self._t:.9g} s without an event or an error")
                    return out[:j].copy()
                self._t, self._y = float(tt[-1]), out[-1].copy()
                break
            if not self._handle_event(*event):
                return out[:j].copy()
        self._status = 0
        self._message = self._ok_message
        return out

    # ---- helpers ------------------------------------------------------------------------------
    def _check_times(self, tt):
        """Raise if the output times ``tt`` (a non-empty 1-D array, s) are not finite,
        increasing and from the current time on (a step of :meth:`advance`)."""
        m = tt.shape[0]
        if not np.all(np.isfinite(tt)):
            raise ValueError("t_out must be finite")
        if m > 1 and not np.all(np.diff(tt) > 0):
            raise ValueError("t_out must be strictly increasing")
        if tt[0] < self._t - self._tol(self._t):
            raise ValueError(f"t_out[0] = {tt[0]!r} s is before the current time t = "
                             f"{self._t!r} s")

    def _screen_nan(self, Y, event, fail, tt, j):
        """A segment's ``(Y, event, fail)`` cut at its first non-finite row, which becomes a
        failure (a step of :meth:`advance`; ``tt[j:]`` the segment's output times)."""
        m = tt.shape[0]
        k = Y.shape[0]
        bad = ~np.all(np.isfinite(Y), axis=1)
        if np.any(bad) or (event is not None and not np.all(np.isfinite(event[1]))):
            # some backends (LSODA) accept NaN steps silently
            k = int(np.argmax(bad)) if np.any(bad) else k
            Y = Y[:k]
            tb = tt[j + k] if j + k < m else event[0]
            fail = (-1, f"{self._fail_name}: the state became NaN or inf near t = "
                    f"{tb:.9g} s (the backend did not stop)", None, None)
            event = None
        return Y, event, fail

    @staticmethod
    def _tol(t):
        return 1e-12 * max(1.0, abs(t))

    def _rhs(self, t, y):
        self._n_rhs += 1
        return self._k.rhs(t, y)

    def _jac(self, t, y):
        self._n_jac += 1
        return self._k.jac(t, y)

    def _g(self, t):
        """All root functions at t (they depend on t only); cached for the last t."""
        if t != self._gcache_t:
            self._n_root += 1
            self._gcache = self._k.roots(t)
            self._gcache_t = t
        return self._gcache

    def _clear_zero(self, t):
        """A time >= t, within ~1e-12 s, where no root function is exactly zero (the nearest
        float first, then growing steps: near t = 0 the phase moves by less than one ulp)."""
        t0 = t
        d = float(np.spacing(abs(t0))) if t0 != 0.0 else 1e-300
        for _ in range(1100):
            if not np.any(self._g(t) == 0.0):
                return t
            if t - t0 > self._tol(t0):
                break
            t = t0 + d
            d *= 2.0 if d > 1e-30 else 1e10
        return t

    def _refine(self, r, t_guess, s):
        """Root of g_r near t_guess where g_r changes to sign s; returns the first float on the
        far side (s * g_r > 0), or None if the kinematics show no such crossing nearby."""
        from scipy.optimize import brentq

        def g(t):
            return float(self._g(t)[r])

        a = b = None
        scale = max(1.0, abs(t_guess))
        for d in (1e-15, 1e-13, 1e-11, 1e-9, 1e-7):
            lo, hi = t_guess - d * scale, t_guess + d * scale
            if s * g(lo) < 0 and s * g(hi) > 0:
                a, b = lo, hi
                break
        if a is None:
            return None
        root = brentq(g, a, b, xtol=1e-17, rtol=4 * np.finfo(float).eps, maxiter=200)
        te = float(min(max(root, a), b))
        for _ in range(64):
            if s * g(te) > 0:
                return te
            te = float(np.nextafter(te, math.inf))
        return b

    def _disagreeing(self, t):
        """Root functions whose mode disagrees with the geometry at t: window roots whose
        inside flag differs, centre roots whose side differs for a ball inside on both counts
        (the side of a ball outside plays no part)."""
        gi, gs = (a.reshape(-1) for a in self._k.geometry_modes(t))
        ki, ks = self._k.modes.reshape(-1), self._k.sides.reshape(-1)
        bad = list(np.flatnonzero(gi != ki))
        if self._nr > self._nw:
            bad += [self._nw + int(r) for r in np.flatnonzero((gi > 0) & (ki > 0) & (gs != ks))]
        return [int(r) for r in bad]

    def _handle_event(self, t_ev, y_ev, roots, directions):
        """Refine, flip the modes, log, and set the restart point. False on inconsistency."""
        modes = self._k.modes.reshape(-1)
        g0 = self._g(self._t)          # no root vanishes at the restart point (_clear_zero)
        batch = {}
        for r, dr in zip(roots, directions):
            if r < self._nw:
                s = -1 if modes[r] else 1        # entering when outside, leaving when inside
            else:
                s = -1 if g0[r] > 0 else 1       # the centre root changes sign
            if dr and dr != s:
                self._fail_event(r, t_ev, f"the backend reports direction {dr:+d} but the "
                                 f"mode says {s:+d}")
                return False
            te = self._refine(r, t_ev, s)
            if te is None:
                self._fail_event(r, t_ev, "no sign change of the root function nearby")
                return False
            batch[r] = (te, s)
        if not batch:
            self._fail_event(-1, t_ev, "the backend stopped at a root but named none")
            return False
        t_new = max(te for te, _ in batch.values())
        # roots that crossed at (almost) the same time but were not reported: the geometry
        # at the restart point disagrees with their mode
        for r in self._disagreeing(t_new):
            r = int(r)
            if r in batch:
                continue
            s = (-1 if modes[r] else 1) if r < self._nw else (-1 if g0[r] > 0 else 1)
            te = self._refine(r, t_new, s)
            if te is None:
                self._fail_event(r, t_new, "an unreported crossing could not be located")
                return False
            batch[r] = (te, s)
        t_new = max(te for te, _ in batch.values())
        t_new = self._clear_zero(t_new)
        # state at the restart time (it moved by round-off to a few ns from the backend's)
        y_new = np.asarray(y_ev, dtype=np.float64)
        if t_new != t_ev:
            y_new = y_new + (t_new - t_ev) * self._rhs(t_ev, y_new)
        else:
            y_new = y_new.copy()
        for r, (te, s) in sorted(batch.items(), key=lambda kv: (kv[1][0], kv[0])):
            # the compiled integrators' own flip and record (bearing_cy._model.root_event)
            self._rows.append(self._k.root_event(te, y_new, r, s))
        # the geometry must now agree with every mode
        if len(self._disagreeing(t_new)):
            self._fail_event(-1, t_new, "modes disagree with the geometry after the flip")
            return False
        self._t, self._y = float(t_new), y_new
        return True

    def _fail_event(self, r, t, why):
        self._status = EVENT_INCONSISTENT
        self._message = (f"EVENT_INCONSISTENT: root {r} at t = {t:.12g} s: {why}; the "
                         f"backend's event disagrees with the kinematic root functions")


# ---------------------------------------------------------------------------------------------
class SksundaeIntegrator(_EventIntegrator):
    """scikit-sundae CVODE over the compiled kernel (a slow, independent cross-check).

    Parameters
    ----------
    kernel : bearing_cy._model.Kernel
        The model; a copy is used, so the caller's mode flags never change.
    t0 : float
        Start time, s. The modes are set from the geometry at t0.
    y0 : array_like, (n,)
        Initial state.
    rtol : float
        Relative tolerance, (0, 1); default :data:`solvers.options.DEFAULT_RTOL`.
    atol : float or array_like (n,), optional
        Absolute tolerance(s), > 0; default :func:`solvers.options.default_atol`.
    method : {"BDF", "Adams"}
        Linear multistep method (case-insensitive).
    max_num_steps : int
        Maximum internal steps between two outputs (>= 1).
    max_step : float
        Largest step, s; 0 = no limit.
    first_step : float
        First step after every (re)start, s; 0 = CVODE's estimate.
    jacobian : {"analytic", "dq"}
        ``analytic``: ``kernel.jac`` through sksundae's ``jacfn``; ``dq``: CVODE's difference
        quotients (n extra right-hand sides per Jacobian).

    Notes
    -----
    sksundae 1.2 reports only ``nfev``/``njev``, so ``stats()["steps"]`` is 0 (unknown).
    Every root is terminal; the solve restarts (``CVodeReInit`` inside sksundae) after each
    event and at every ``advance`` call.

    Examples
    --------
    >>> import numpy as np
    >>> from bearing_cy.scenario import Scenario
    >>> from bearing_cy.static import equilibrium
    >>> s = Scenario()
    >>> integ = SksundaeIntegrator(s.kernel(), 0.0, equilibrium(s))
    >>> integ.advance(np.array([1e-3])).shape
    (1, 20)
    """

    _ok_message = "CV_SUCCESS: the requested times were reached"
    _fail_name = "SKSUNDAE_FAILED"

    def __init__(self, kernel, t0, y0, rtol=DEFAULT_RTOL, atol=None, method="BDF",
                 max_num_steps=100000, max_step=0.0, first_step=0.0, jacobian="analytic"):
        super().__init__(kernel, t0, y0)
        n = self._n
        self.rtol = _checked("sksundae", "rtol", rtol, n)
        atol_v = _checked("sksundae", "atol", default_atol(self._nb, kernel.nz, kernel.spec.balls) if atol is None else atol, n)
        self.method = _checked("sksundae", "method", method, n)
        self.max_num_steps = _checked("sksundae", "max_num_steps", max_num_steps, n)
        self.max_step = _checked("sksundae", "max_step", max_step, n)
        self.first_step = _checked("sksundae", "first_step", first_step, n)
        self.jacobian = _checked("sksundae", "jacobian", jacobian, n)
        if self.max_step and self.first_step > self.max_step:
            raise ValueError(f"first_step = {self.first_step!r} s exceeds max_step = "
                             f"{self.max_step!r} s")
        from sksundae.cvode import CVODE

        k = self._k

        def rhsfn(t, y, yp):
            self._n_rhs += 1
            yp[:] = k.rhs(t, y)

        def jacfn(t, y, yp, JJ):
            self._n_jac += 1
            JJ[:, :] = k.jac(t, y)

        opts = dict(method=self.method, rtol=self.rtol,
                    atol=atol_v if np.ndim(atol_v) == 0 else np.asarray(atol_v),
                    max_num_steps=self.max_num_steps, max_step=self.max_step,
                    first_step=self.first_step, linsolver="dense")
        if self.jacobian == "analytic":
            opts["jacfn"] = jacfn
        if self._nr:
            def eventsfn(t, y, ev):
                ev[:] = self._g(t)
            eventsfn.terminal = [True] * self._nr
            eventsfn.direction = [0] * self._nr
            opts["eventsfn"] = eventsfn
            opts["num_events"] = self._nr
            self._eventsfn = eventsfn
        else:
            self._eventsfn = None
        self._solver = CVODE(rhsfn, **opts)

    def _reset_event_lists(self):
        # sksundae keeps its event history on the function object across solves
        fn = self._eventsfn
        if fn is not None:
            for name in ("_i", "_t", "_y"):
                if isinstance(getattr(fn, name, None), list):
                    getattr(fn, name).clear()

    def _segment(self, tt):
        t_cur = self._t
        req = list(tt)
        is_out = [True] * len(req)
        if len(req) == 1:
            # two-point tspans switch sksundae to one-step output; add a discarded midpoint
            req.insert(0, 0.5 * (t_cur + req[0]))
            is_out.insert(0, False)
        tspan = np.array([t_cur] + req)
        self._reset_event_lists()
        res = self._solver.solve(tspan, self._y)
        st = int(res.status)
        t_rows = np.asarray(res.t)[1:]
        y_rows = np.asarray(res.y)[1:]
        if st in (0, 1, 99):
            n_out = len(req)
            last = None
        else:
            n_out = len(t_rows) - 1
            last = (float(t_rows[-1]), y_rows[-1].copy())
        n_out = max(0, min(n_out, len(req)))
        if n_out and not np.array_equal(t_rows[:n_out], tspan[1:1 + n_out]):
            raise RuntimeError("sksundae returned rows at unexpected times")
        keep = [i for i in range(n_out) if is_out[i]]
        Y = y_rows[keep].copy()
        if st in (0, 1, 99):
            return Y, None, None
        if st == 2:
            te, ye = last
            iev = np.asarray(res.i_events)[-1]
            roots = [int(r) for r in np.flatnonzero(iev)]
            dirs = [int(np.sign(iev[r])) for r in roots]
            return Y, (te, ye, roots, dirs), None
        name = CV_FLAG_NAMES.get(st, f"CV_FLAG_{st}")
        msg = (f"{name}: {res.message} (sksundae CVODE, status {st}, near t = {last[0]:.9g} s; "
               f"rtol = {self.rtol:g}, max_num_steps = {self.max_num_steps})")
        return Y, None, (st, msg, last[0], last[1])


# ---------------------------------------------------------------------------------------------
def _counting_solver(base, box):
    """A subclass of the OdeSolver ``base`` that counts accepted steps and leaves its instance
    in ``box[0]`` (solve_ivp does not expose the solver)."""

    class Counted(base):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            self.n_accepted = 0
            box[0] = self

        def _step_impl(self):
            ok, msg = super()._step_impl()
            if ok:
                self.n_accepted += 1
            elif base.__name__ == "LSODA":
                try:
                    from scipy.integrate._ode import lsoda
                    ist = int(self._lsoda_solver._integrator.istate)
                    msg = f"{msg} istate = {ist}: {lsoda.messages.get(ist, 'unknown')}"
                except Exception:   # private API: keep scipy's own message
                    pass
            return ok, msg

    Counted.__name__ = f"Counted{base.__name__}"
    return Counted


class ScipyIntegrator(_EventIntegrator):
    """:func:`scipy.integrate.solve_ivp` over the compiled kernel (a slow, independent check).

    Parameters
    ----------
    kernel : bearing_cy._model.Kernel
        The model; a copy is used, so the caller's mode flags never change.
    t0 : float
        Start time, s. The modes are set from the geometry at t0.
    y0 : array_like, (n,)
        Initial state.
    method : {"LSODA", "Radau", "BDF", "RK45", "RK23", "DOP853"}
        solve_ivp's method (case-insensitive). The model is stiff: use an implicit one.
    rtol : float
        Relative tolerance, (0, 1); default :data:`solvers.options.DEFAULT_RTOL`.
    atol : float or array_like (n,), optional
        Absolute tolerance(s), > 0; default :func:`solvers.options.default_atol`.
    max_step : float
        Largest step, s, > 0 (inf: no limit).
    first_step : float or None
        First step after every (re)start, s, > 0; None: the solver's estimate.
    jacobian : {"analytic", "dq"}
        For the implicit methods: ``kernel.jac`` or scipy's finite differences.

    Notes
    -----
    Outputs come from solve_ivp's ``t_eval`` (the step's dense output). Each root function is
    a terminal event of its own; the solve restarts after each event and at every ``advance``.
    ``stats()["steps"]`` counts accepted steps (through a counting subclass of the method).

    Examples
    --------
    >>> import numpy as np
    >>> from bearing_cy.scenario import Scenario
    >>> from bearing_cy.static import equilibrium
    >>> s = Scenario()
    >>> integ = ScipyIntegrator(s.kernel(), 0.0, equilibrium(s))
    >>> integ.advance(np.array([1e-3])).shape
    (1, 20)
    """

    _ok_message = "SCIPY_SUCCESS: the requested times were reached"
    _fail_name = "SCIPY_FAILED"

    def __init__(self, kernel, t0, y0, method="LSODA", rtol=DEFAULT_RTOL, atol=None,
                 max_step=math.inf, first_step=None, jacobian="analytic"):
        super().__init__(kernel, t0, y0)
        import scipy.integrate as si

        n = self._n
        self.method = _checked("scipy", "method", method, n)
        self.rtol = _checked("scipy", "rtol", rtol, n)
        if self.rtol < 100 * np.finfo(float).eps:
            raise ValueError(f"rtol = {rtol!r} is out of range; accepted range [2.2e-14, 1) "
                             f"(scipy raises smaller values to 100 eps)")
        self.atol = _checked("scipy", "atol", default_atol(self._nb, kernel.nz, kernel.spec.balls) if atol is None else atol, n)
        self.max_step = _checked("scipy", "max_step", max_step, n)
        self.first_step = _checked("scipy", "first_step", first_step, n)
        if self.first_step is not None:
            if self.first_step > self.max_step:
                raise ValueError(f"first_step = {first_step!r} s exceeds max_step = "
                                 f"{max_step!r} s")
        self.jacobian = _checked("scipy", "jacobian", jacobian, n)
        self._box = [None]
        self._cls = _counting_solver(getattr(si, self.method), self._box)
        self._solve_ivp = si.solve_ivp
        evs = []
        for r in range(self._nr):
            def ev(t, y, r=r):
                return self._g(t)[r]
            ev.terminal = True
            ev.direction = 0
            evs.append(ev)
        self._evs = evs or None

    def _segment(self, tt):
        t_cur = self._t
        t_end = float(tt[-1])
        kw = dict(method=self._cls, t_eval=tt, rtol=self.rtol, atol=self.atol,
                  max_step=self.max_step, events=self._evs)
        if self.first_step is not None:
            kw["first_step"] = min(self.first_step, t_end - t_cur)
        if self.method in _SCIPY_IMPLICIT and self.jacobian == "analytic":
            kw["jac"] = self._jac
        self._box[0] = None
        try:
            sol = self._solve_ivp(self._rhs, (t_cur, t_end), self._y, **kw)
        finally:
            solver = self._box[0]
            self._box[0] = None
            if solver is not None:
                self._n_steps += solver.n_accepted
        Y = np.ascontiguousarray(np.asarray(sol.y, dtype=np.float64).reshape(self._n, -1).T)
        if Y.shape[0] and not np.array_equal(np.asarray(sol.t), tt[:Y.shape[0]]):
            raise RuntimeError("solve_ivp returned rows at unexpected times")
        if sol.status == 0:
            return Y, None, None
        if sol.status == 1:
            found = [(float(te[-1]), r, np.asarray(ye[-1]))
                     for r, (te, ye) in enumerate(zip(sol.t_events, sol.y_events)) if len(te)]
            t_ev = min(f[0] for f in found)
            first = [f for f in found if f[0] == t_ev]
            roots = [f[1] for f in first]
            return Y, (t_ev, first[0][2], roots, [0] * len(roots)), None
        msg = (f"SCIPY_FAILED: {sol.message} (solve_ivp {self.method}, status {sol.status}, "
               f"after t = {float(sol.t[-1]) if len(sol.t) else t_cur:.9g} s; "
               f"rtol = {self.rtol:g})")
        return Y, None, (-1, msg, None, None)


def _times_array(t_out):
    """``t_out`` as a 1-D float64 array of times (s), or a clear error (a step of
    :meth:`_EventIntegrator.advance`)."""
    try:
        tt = np.array(t_out, dtype=np.float64).reshape(-1) if np.ndim(t_out) <= 1 else None
    except (TypeError, ValueError) as exc:
        raise TypeError(f"t_out must be an array of times (s) ({exc})") from None
    if tt is None:
        raise ValueError(f"t_out must be a 1-D array of times (s), got shape "
                         f"{np.shape(t_out)}")
    return tt
