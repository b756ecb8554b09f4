# cython: language_level=3
"""The arrowhead linear solver (a custom SUNLinearSolver), for the CVODE driver."""
from solvers.c_sundials cimport SUNLinearSolver, SUNContext

cdef SUNLinearSolver arrow_new(int nb, int nz, SUNContext ctx) noexcept nogil
cdef dict arrow_stats(SUNLinearSolver S)
cdef int arrow_shadow_on(SUNLinearSolver S) noexcept nogil
cdef void arrow_shadow_off(SUNLinearSolver S) noexcept nogil
cdef void arrow_set_check(SUNLinearSolver S, bint check) noexcept nogil
