"""Integration: the integrators, the options table, the solver API and the Result.

>>> from solvers import simulate
>>> r = simulate(duration=0.01, settle=0.0)     # the paper's default case, CVODE
>>> r.success
True
"""
from .api import AliasingWarning, SolverError, check_output_rate, resolve_output_rate, simulate
from .events import EventLog
from .integrators import METHODS, Integrator, make_integrator
from .options import OPTIONS, SOLVERS
from .result import Result

__all__ = ["simulate", "make_integrator", "Result", "EventLog", "SolverError", "SOLVERS",
           "OPTIONS", "METHODS", "Integrator", "AliasingWarning", "check_output_rate",
           "resolve_output_rate"]
