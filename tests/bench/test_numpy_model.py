"""bench/numpy_model.py (an independent NumPy implementation of MODEL.md) against Kernel.rhs."""
import os
import sys

import numpy as np
import pytest

from bearing_cy.defects import Defect
from bearing_cy.scenario import Options, Scenario
from bearing_cy.static import equilibrium

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "bench"))
from numpy_model import NumpyModel  # noqa: E402

CASES = {
    "dry_outer": Scenario(),
    "dry_inner_hc": Scenario(defects=(Defect("inner", 1.0e-3),),
                             options=Options(dry_damping="hunt_crossley")),
    "lub_outer": Scenario(lubricated=True),
    "lub_frozen_inner": Scenario(lubricated=True, defects=(Defect("inner", 0.5e-3),),
                                 options=Options(ehl="frozen")),
    "lub_paper": Scenario(lubricated=True, options=Options(film_coupling="paper")),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_numpy_rhs_equals_compiled_kernel(name):
    s = CASES[name]
    k = s.kernel()
    m = NumpyModel(s)
    nb = k.nb
    y_eq = equilibrium(s, 0.0, k)
    rng = np.random.default_rng(1)
    n_contact = 0
    for trial in range(40):
        t = rng.uniform(0.0, 0.2)
        # states around the equilibrium: +-2 um, +-5 mm/s, so contacts open, close and move
        y = y_eq + np.concatenate([rng.normal(0, 2e-6, 2 + nb), rng.normal(0, 5e-3, 2 + nb)])
        k.set_modes_from_geometry(t)
        # the two implementations test the window differently (sin^2 root vs wrapped angle)
        np.testing.assert_array_equal(m.modes_from_geometry(t), k.modes.astype(bool))
        a, b = k.rhs(t, y), m.rhs(t, y)
        fi, fo = k.forces(t, y)
        n_contact += int(np.sum(fi > 0) + np.sum(fo > 0))
        # each block relative to its own size (positions' derivatives, shaft/housing/ball acc)
        for sl in (slice(0, 2 + nb), slice(2 + nb, 4 + nb), slice(4 + nb, None)):
            scale = np.max(np.abs(a[sl]))
            np.testing.assert_allclose(b[sl], a[sl], rtol=1e-10, atol=1e-10 * scale)
    assert n_contact > 40 * nb // 2       # the states did load many contacts
