"""bench/numpy_model.py (an independent NumPy implementation of MODEL.md) against Kernel.rhs.

The NumPy model derives its parameters from the scenario's inputs (bench/numpy_model.py,
``model_params``), not from ``Scenario.kernel_params``: each case below exercises one term of
the equations of motion, so a wrong factor on it, in the parameters or in the kernel, fails here.
"""
import math
import os
import sys

import numpy as np
import pytest

from bearing_cy.defects import Defect
from bearing_cy.scenario import Lubricant, Options, Rig, Scenario
from bearing_cy.static import equilibrium

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "bench"))
from numpy_model import NumpyModel, model_params  # noqa: E402

CASES = {
    "dry_outer": Scenario(),
    "dry_inner_hc": Scenario(defects=(Defect("inner", 1.0e-3),),
                             options=Options(dry_damping="hunt_crossley")),
    "lub_outer": Scenario(lubricated=True),
    "lub_frozen_inner": Scenario(lubricated=True, defects=(Defect("inner", 0.5e-3),),
                                 options=Options(ehl="frozen")),
    "lub_paper": Scenario(lubricated=True, options=Options(film_coupling="paper")),
    "lub_override": Scenario(lubricated=True, lubricant=Lubricant(k_ehl=(2e9, 1.5e9),
                                                                  c_ehl=3e3)),
    # overlapping defects: the deepest counts (MODEL.md §8). Shallow (1-2 um) so that the ball
    # inside both keeps its contacts closed and a sum of the depths would change the force
    "overlap_outer": Scenario(defects=(Defect("outer", 0.5e-3, depth=2e-6),
                                       Defect("outer", 1.0e-3, depth=1e-6, angle=0.005),
                                       Defect("outer", 0.3e-3, depth=0.5e-6, angle=-0.002))),
    "overlap_inner": Scenario(defects=(Defect("inner", 0.5e-3, depth=1e-6, angle=0.3),
                                       Defect("inner", 1.0e-3, depth=2e-6, angle=0.305),
                                       Defect("outer", 0.5e-3, depth=1.5e-6))),
    "unbalance": Scenario(unbalance=2e-4, unbalance_phase=1.0),
    "centrifugal_fast": Scenario(speed=2 * math.pi * 100.0, options=Options(centrifugal=True)),
    "grounded": Scenario(options=Options(housing="grounded")),
    "no_weights": Scenario(options=Options(weights=False), theta0=0.3),
    "dry_sqrt": Scenario(options=Options(dry_damping="sqrt")),
    "dry_none": Scenario(options=Options(dry_damping="none")),
    "tangent_beta": Scenario(options=Options(dry_damping_value=3e-5),
                             rig=Rig(loss_factor=2e-4, K_s=3e7)),
    "skf6205": Scenario(bearing="skf6205", defects=(Defect("inner", 0.5e-3),)),
    "skf6203": Scenario(bearing="skf6203", defects=(Defect("outer", 0.5e-3, angle=0.2),),
                        lubricated=True),
}


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)


def _in_defect_time(s, rng, t_max=0.2):
    """A time when some ball is inside defect k (random k, ball and place in the window)."""
    b = s.bearing
    k = rng.integers(len(s.defects))
    d = s.defects[k]
    h = d.half_angle(b)
    w = s.omega_c - (s.speed if d.race == "inner" else 0.0)     # ball relative to the defect
    i = rng.integers(b.n_balls)
    phi = d.angle + rng.uniform(-h, h) - s.theta0 - 2 * np.pi * i / b.n_balls
    period = 2 * np.pi / abs(w)
    t = (phi / w) % period
    return t + period * rng.integers(max(1, int(t_max / period)))


def test_parameters_are_derived_independently():
    """The keys the kernel gets and the NumPy model's own values agree on the default case
    (a sanity check of model_params; the rhs comparison below is the real test)."""
    s = Scenario(unbalance=1e-4, options=Options(centrifugal=True))
    p, q = model_params(s), s.kernel_params()
    for key in ("Ms", "Mh", "Mb", "Ks", "Cs", "K_in", "K_out", "Pd", "Fr", "g_shaft", "g_ball",
                "f_centrifugal", "unb_force", "omega_c", "cdry_in", "cdry_out"):
        assert p[key] == pytest.approx(q[key], rel=1e-12), key
    # the documented numbers: C_s = 0.101 N s/mm at 1500 rpm, F_r = 22 kg + hanger + housing
    assert p["Cs"] == pytest.approx(100.8, abs=0.1)
    assert p["Fr"] == pytest.approx(238.5, abs=0.05)
    assert p["cdry_in"] / (1.5 * p["K_in"]) == pytest.approx(1e-5)


@pytest.mark.parametrize("name", sorted(CASES))
def test_numpy_rhs_equals_compiled_kernel(name):
    s = CASES[name]
    k = s.kernel()
    m = NumpyModel(s)
    nb = k.nb
    y_eq = equilibrium(s, 0.0, k)
    rng = np.random.default_rng(1)
    n_contact = n_inside = n_overlap = 0
    for trial in range(40):
        if s.defects and trial % 2:
            # inside a defect, from that instant's equilibrium (the ball sits in the defect)
            t = _in_defect_time(s, rng)
            y_c = equilibrium(s, t, k)
        else:
            t = rng.uniform(0.0, 0.2)
            y_c = y_eq
        # states around the equilibrium: +-2 um, +-5 mm/s, so contacts open, close and move
        # (+-0.5 um inside a defect: the ball in it keeps a contact or two)
        sd = 0.5e-6 if y_c is not y_eq else 2e-6
        y = y_c + np.concatenate([rng.normal(0, sd, 2 + nb), rng.normal(0, 5e-3, 2 + nb)])
        k.set_modes_from_geometry(t)
        # the two implementations test the window differently (sin^2 root vs wrapped angle)
        modes = k.modes.astype(bool)
        np.testing.assert_array_equal(m.modes_from_geometry(t), modes)
        n_inside += int(modes.any())
        n_overlap += int((modes.sum(axis=1) > 1).any())
        a, b = k.rhs(t, y), m.rhs(t, y)
        fi, fo = k.forces(t, y)
        n_contact += int(np.sum(fi > 0) + np.sum(fo > 0))
        # each block relative to its own size (positions' derivatives, shaft/housing/ball acc)
        for sl in (slice(0, 2 + nb), slice(2 + nb, 4 + nb), slice(4 + nb, None)):
            scale = np.max(np.abs(a[sl]))
            np.testing.assert_allclose(b[sl], a[sl], rtol=1e-10, atol=1e-10 * scale)
    assert n_contact > 40 * nb // 2       # the states did load many contacts
    if s.defects:
        assert n_inside >= 15             # and put balls inside the defects
    if name.startswith("overlap"):
        assert n_overlap >= 5             # inside two at once
