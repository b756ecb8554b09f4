"""The runnable examples in the public docstrings run and give what they say."""
import doctest
import importlib

import pytest

MODULES = ["bearing_cy", "bearing_cy.geometry", "bearing_cy.hertz", "bearing_cy.defects",
           "bearing_cy.scenario", "bearing_cy.static", "bearing_cy.analysis",
           "bearing_cy.signals", "bearing_cy._model", "solvers", "solvers.api", "solvers.result",
           "solvers.sweep", "solvers.campaign", "solvers.reproduce", "solvers.backends",
           "solvers._rk4", "solvers._cvode",
           "viz.rerun_log", "viz.figures", "bearing_cy._io", "solvers.stream"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    mod = importlib.import_module(name)
    res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert res.attempted > 0 and res.failed == 0
