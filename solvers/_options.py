"""The option checks the compiled CVODE driver imports (``solvers/_cvode.pyx``:
``from solvers._options import _atol, _choice, _integer, _real``), on top of the one validation
vocabulary (:mod:`bearing_cy._validate`, :mod:`solvers.options`).

The layout moved the checks to :mod:`solvers.options` but the .pyx still imports this name, so
every CVODE run failed with ``ModuleNotFoundError: solvers._options``. This module keeps it
working until the .pyx imports :mod:`solvers.options` itself; then delete it.
"""
from __future__ import annotations

import math

from bearing_cy._validate import check_choice, check_int, check_real

from .options import check_atol


def _real(name, value, accepted, lo=-math.inf, hi=math.inf, lo_open=False, hi_open=False,
          allow_inf=False):
    return check_real(name, value, "", lo, hi, lo_open, hi_open, allow_inf=allow_inf,
                      accepted=accepted)


def _integer(name, value, lo, hi):
    return check_int(name, value, "", lo, hi)


def _choice(name, value, choices):
    return check_choice(name, value, choices, ignore_case=True)


def _atol(value, n):
    return check_atol("atol", value, None, n)
