"""The runnable examples in the public docstrings run and give what they say."""
import doctest
import importlib

import pytest

MODULES = ["bearing_cy", "bearing_cy.geometry", "bearing_cy.hertz", "bearing_cy.defects",
           "bearing_cy.scenario", "bearing_cy.static", "bearing_cy.signals.spectra",
           "bearing_cy.signals.readers", "bearing_cy._model", "bearing_cy.plumbing.output", "bearing_cy.plumbing.validate",
           "bearing_cy.units", "bearing_cy.rigs.cwru", "bearing_cy.rigs.sensor",
           "solvers", "solvers.api", "solvers.result", "solvers.events", "solvers.options",
           "solvers.integrators", "solvers.crosscheck", "solvers.stream", "solvers._rk4",
           "solvers._cvode",
           "viz.rerun_log", "viz.figures",
           "studies.cases", "studies.metrics", "studies.jobs", "studies.sweep",
           "studies.shah2019", "studies.shah2019.report"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    mod = importlib.import_module(name)
    res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert res.attempted > 0 and res.failed == 0
