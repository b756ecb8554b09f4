# cython: language_level=3
"""Helpers shared by the compiled integrators (tier 2): the wall clock, finite checks, a C
array's copy as a NumPy array and Ctrl-C polling from inside nogil loops. Everything is inline:
each integrator module gets its own copy (and its own thread-local polling state)."""
from posix.time cimport clock_gettime, timespec, CLOCK_MONOTONIC
from libc.math cimport isfinite
from libc.string cimport memcpy
from cpython.ref cimport PyObject
cimport numpy as cnp


cdef inline double now() noexcept nogil:
    """Monotonic wall clock, s."""
    cdef timespec ts
    clock_gettime(CLOCK_MONOTONIC, &ts)
    return ts.tv_sec + 1e-9 * ts.tv_nsec


cdef inline bint all_finite(const double* x, Py_ssize_t m) noexcept nogil:
    cdef Py_ssize_t i
    for i in range(m):
        if not isfinite(x[i]):
            return False
    return True


cdef inline object copy_doubles(const double* x, Py_ssize_t m):
    """A new float64 array (m,) holding x[0 .. m-1] (the module must call cnp.import_array)."""
    cdef cnp.npy_intp dim = m
    out = cnp.PyArray_SimpleNew(1, &dim, cnp.NPY_FLOAT64)
    if m > 0:
        memcpy(cnp.PyArray_DATA(out), x, m * sizeof(double))
    return out


# Ctrl-C inside one long C loop (a CVode call): poll_signals() looks at the clock every
# SIG_EVERY calls and, once SIG_WALL s of wall time have passed, runs the signal handlers with
# the GIL. A pending exception (KeyboardInterrupt) is fetched into this thread's slots and
# poll_signals returns True, so the caller stops at once; raise_pending() restores and raises it
# once the GIL is back. Thread-local, so integrators in other threads are unaffected (signal
# handlers only run in the main thread anyway).
cdef extern from *:
    """
    static __thread int bcy_sig_count = 0;
    static __thread int bcy_sig_pending = 0;
    static __thread double bcy_sig_last = 0.0;
    static __thread PyObject *bcy_sig_type = NULL, *bcy_sig_value = NULL, *bcy_sig_tb = NULL;
    #define BCY_SIG_EVERY 32
    #define BCY_SIG_WALL 0.01
    """
    int bcy_sig_count
    int bcy_sig_pending
    double bcy_sig_last
    PyObject* bcy_sig_type
    PyObject* bcy_sig_value
    PyObject* bcy_sig_tb
    int BCY_SIG_EVERY
    double BCY_SIG_WALL
    int _check_signals_nx "PyErr_CheckSignals"() noexcept
    void _err_fetch "PyErr_Fetch"(PyObject**, PyObject**, PyObject**) noexcept
    void _err_restore "PyErr_Restore"(PyObject*, PyObject*, PyObject*) noexcept


cdef inline bint poll_signals() noexcept nogil:
    """True when a signal handler raised (the exception is stashed, see above)."""
    global bcy_sig_count, bcy_sig_pending, bcy_sig_last
    cdef double t
    bcy_sig_count += 1
    if bcy_sig_count < BCY_SIG_EVERY:
        return bcy_sig_pending
    bcy_sig_count = 0
    t = now()
    if t - bcy_sig_last < BCY_SIG_WALL or bcy_sig_pending:
        return bcy_sig_pending
    bcy_sig_last = t
    with gil:
        if _check_signals_nx() != 0:
            _err_fetch(&bcy_sig_type, &bcy_sig_value, &bcy_sig_tb)
            bcy_sig_pending = 1
    return bcy_sig_pending


cdef inline bint signal_pending() noexcept nogil:
    return bcy_sig_pending


cdef inline int raise_pending() except -1:
    """Re-raise the exception a poll stashed (no-op when none)."""
    global bcy_sig_pending, bcy_sig_type, bcy_sig_value, bcy_sig_tb
    if not bcy_sig_pending:
        return 0
    bcy_sig_pending = 0
    _err_restore(bcy_sig_type, bcy_sig_value, bcy_sig_tb)
    bcy_sig_type = bcy_sig_value = bcy_sig_tb = NULL
    return -1
