"""The integrator interface and the name -> class registry (as SciPy's ``METHODS``).

Every integrator :func:`make_integrator` returns follows :class:`Integrator` (docs/architecture.md),
with ``events`` always an :class:`~solvers.events.EventLog`: the compiled CVODE driver reports a
dict of arrays, which :class:`_EventLogView` converts here, in Python, without touching the
driver.

Examples
--------
>>> import numpy as np
>>> from bearing_cy import Scenario
>>> from bearing_cy.static import equilibrium
>>> from solvers.integrators import make_integrator
>>> s = Scenario()
>>> integ = make_integrator("cvode", s.kernel(), 0.0, equilibrium(s))
>>> integ.advance(np.array([1e-3])).shape, type(integ.events).__name__
((1, 20), 'EventLog')
"""
from __future__ import annotations

import importlib
from typing import Protocol, runtime_checkable

from .events import EventLog
from .options import SOLVERS, solver_options, validate_options

# name -> "module:class"; imported on first use (the compiled drivers, scikit-sundae and
# scipy.integrate stay unloaded until a run asks for them)
METHODS = {
    "cvode": "solvers._cvode:CvodeIntegrator",
    "rk4": "solvers._rk4:Rk4Integrator",
    "sksundae": "solvers.crosscheck:SksundaeIntegrator",
    "scipy": "solvers.crosscheck:ScipyIntegrator",
}
assert tuple(METHODS) == SOLVERS


@runtime_checkable
class Integrator(Protocol):
    """What :func:`solvers.simulate` needs of an integrator."""

    t: float                      # current time, s
    status: int                   # 0 while fine; the backend's (negative) flag on failure
    message: str                  # "CV_SUCCESS" / the flag's name and meaning

    @property
    def events(self) -> EventLog: ...

    def advance(self, t_out): ...   # increasing times > t -> (len(t_out), n) states (a copy)

    def stats(self) -> dict: ...


class _EventLogView:
    """An integrator whose ``events`` is a dict of arrays, seen through the protocol: ``events``
    becomes an EventLog; everything else (``advance``, ``stats``, ``t``, ``_free`` ...) is the
    wrapped integrator's."""

    __slots__ = ("_inner",)

    def __init__(self, inner):
        self._inner = inner

    @property
    def events(self):
        return EventLog.from_dict(self._inner.events)

    def __getattr__(self, name):
        return getattr(self._inner, name)

    def __repr__(self):
        return repr(self._inner)


def integrator_class(solver):
    """The class registered for ``solver`` (imported now)."""
    module, name = METHODS[solver].split(":")
    return getattr(importlib.import_module(module), name)


def make_integrator(solver, kernel, t0, y0, trusted=False, **options):
    """Build the integrator of ``solver`` (see :data:`METHODS`) with the project's defaults
    (:func:`solvers.options.solver_options`); its ``events`` is always an EventLog.

    The options are checked here (names and values, :func:`solvers.options.validate_options`)
    and the defaults added, unless ``trusted``: :func:`solvers.simulate` has done both at its
    boundary, once."""
    if not trusted:
        validate_options(solver, options, len(y0))
        options = solver_options(solver, kernel, **options)
    integ = integrator_class(solver)(kernel, t0, y0, **options)
    return integ if isinstance(integ.events, EventLog) else _EventLogView(integ)
