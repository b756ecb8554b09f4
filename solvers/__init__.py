"""Integrators and the solver API of bearing_cy.

>>> from solvers import simulate
>>> r = simulate(duration=0.01, settle=0.0)     # the paper's default case, CVODE
>>> r.success
True
"""
from .api import SOLVERS, SolverError, make_integrator, simulate
from .result import EventLog, Result

__all__ = ["simulate", "make_integrator", "Result", "EventLog", "SolverError", "SOLVERS"]
