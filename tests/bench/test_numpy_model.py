"""bench/numpy_model.py (an independent NumPy implementation of MODEL.md) against Kernel.rhs.

The NumPy model derives its parameters from the scenario's inputs (bench/numpy_model.py,
``model_params``), not from ``Scenario.kernel_params``: each case below exercises one term of
the equations of motion, so a wrong factor on it, in the parameters or in the kernel, fails here.
"""
from dataclasses import asdict
import math
import os
import sys

import numpy as np
import pytest

from bearing_cy.defects import Defect
from bearing_cy.kinematics import crossings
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
    # issue 11: the film element, the ball path (default everywhere above) and the rectangle,
    # a shallow path capped at its depth, the rigid hanger, modal damping
    "lub_inner_path": Scenario(lubricated=True, defects=(Defect("inner", 1.0e-3, angle=0.3),)),
    "lub_sqrt": Scenario(lubricated=True, options=Options(dry_damping="sqrt")),
    "step_outer": Scenario(defects=(Defect("outer", 1.0e-3),), options=Options(
        defect_profile="step")),
    "path_capped": Scenario(defects=(Defect("outer", 1.5e-3, depth=10e-6),)),
    "rigid_modal": Scenario(load=12 * 9.80665, options=Options(hanger="rigid",
                                                                rig_damping="modal", zeta=0.03)),
    "grounded_modal": Scenario(options=Options(housing="grounded", rig_damping="modal")),
    # D13, D14: slip is on in every case above (the default); without it, stronger, and a
    # pitted ball (its windows at both races), with the rectangle too
    "no_slip": Scenario(options=Options(slip=0.0)),
    "slip_strong_inner": Scenario(defects=(Defect("inner", 1.0e-3, angle=0.3),),
                                  options=Options(slip=0.04, seed=5)),
    "ball_defect": Scenario(defects=(Defect("ball", 1.0e-3, ball=2, angle=0.4),)),
    "ball_defect_lub": Scenario(lubricated=True, defects=(Defect("ball", 0.5e-3, ball=0),)),
    "ball_and_outer_step": Scenario(defects=(Defect("ball", 1.0e-3, ball=5),
                                             Defect("outer", 0.5e-3, angle=0.1)),
                                    options=Options(defect_profile="step")),
}


def _in_defect_time(s, rng, t_max=0.2):
    """A time when some ball is inside defect k (random k, ball, passage and place in the
    window), from the root solve on the ball angles (bearing_cy.kinematics.crossings)."""
    b = s.bearing
    k = rng.integers(len(s.defects))
    d = s.defects[k]
    h = d.half_angle(b)
    i = rng.integers(b.n_balls)
    if d.race == "ball":
        i = d.ball
    u = (rng.uniform(-h, h) + h) / (2 * h)          # the place in the window, 0 .. 1
    c = crossings(s, 0.0, t_max + 0.1, profile="step")
    mine = (c["ball"] == i) & (c["defect"] == k)
    t_in, t_out = c["t"][mine & (c["kind"] == 1)], c["t"][mine & (c["kind"] == -1)]
    if len(t_out) and (not len(t_in) or t_out[0] < t_in[0]):
        t_out = t_out[1:]                           # inside at t = 0: skip that exit
    n = min(len(t_in), len(t_out))
    j = rng.integers(max(1, n))
    return t_in[j] + u * (t_out[j] - t_in[j])


def test_parameters_are_derived_independently():
    """The keys the kernel gets and the NumPy model's own values agree on the default case
    (a sanity check of model_params; the rhs comparison below is the real test)."""
    s = Scenario(unbalance=1e-4, options=Options(centrifugal=True))
    p, q = model_params(s), asdict(s.kernel_params())
    for key in ("Ms", "Mh", "Mb", "Ks", "Cs", "K_in", "K_out", "Pd", "Fr", "g_shaft", "g_ball",
                "f_centrifugal", "unb_force", "omega_c", "cdry_in", "cdry_out", "rb"):
        assert p[key] == pytest.approx(q[key], rel=1e-12), key
    for key in ("half_angle", "psi", "depth", "R"):
        assert p["defects"][0][key] == pytest.approx(q["defects"][0][key], rel=1e-12), key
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
        y = y_c + np.concatenate([rng.normal(0, sd, 2 + nb), rng.normal(0, 5e-3, 2 + nb),
                                  np.zeros(k.nz)])
        if k.nz:
            # film forces off their rest values (loaded films +-30 %, unloaded ones relaxing)
            P = y_c[4 + 2 * nb:]
            y[4 + 2 * nb:] = np.where(P > 1.0, P * rng.uniform(0.7, 1.3, k.nz),
                                      rng.uniform(0.0, 2.0, k.nz))
        assert m.n == k.n
        k.set_modes_from_geometry(t)
        # the two implementations test the window differently (sin^2 root vs wrapped angle)
        modes = k.modes.astype(bool)
        np.testing.assert_array_equal(m.modes_from_geometry(t), modes)
        n_inside += int(modes.any())
        n_overlap += int((modes.sum(axis=1) > 1).any())
        a, b = k.rhs(t, y), m.rhs(t, y)
        fi, fo = k.forces(t, y)
        n_contact += int(np.sum(fi > 0) + np.sum(fo > 0))
        # each block relative to its own size (positions' derivatives, shaft/housing/ball acc,
        # film forces' rates). With the film element the kernel's film law is a table (z(P) to
        # ~1e-7, its slope 1/k_EHL to ~2e-5, test_kernel.py): the film rows agree to 3e-5, the
        # accelerations to 1e-5 of their block (the D4 damper's series tangent takes the table's
        # slope: 2e-5 of a ~3 N damping force at 5 mm/s, the largest difference measured)
        film = k.nz > 0
        for sl, tol in ((slice(0, 2 + nb), 1e-10), (slice(2 + nb, 4 + nb), 1e-5 if film else 1e-10),
                        (slice(4 + nb, 4 + 2 * nb), 1e-5 if film else 1e-10),
                        (slice(4 + 2 * nb, None), 3e-5)):
            if sl.start >= len(a):
                continue
            scale = np.max(np.abs(a[sl]))
            np.testing.assert_allclose(b[sl], a[sl], rtol=tol, atol=tol * scale)
    # the states did load many contacts (the grounded housing, whose bearing carries only the
    # balls' weight, closes the fewest: 163 of 640 on 5db7bce, 160 with the default slip)
    assert n_contact > 40 * nb // 3
    if s.defects:
        assert n_inside >= 15             # and put balls inside the defects
    if name.startswith("overlap"):
        assert n_overlap >= 5             # inside two at once


Q = "quasistatic"
REDUCED_CASES = {
    "dry_outer": Scenario(options=Options(balls=Q)),
    "lub_outer": Scenario(lubricated=True, options=Options(balls=Q)),
    "lub_inner_frozen": Scenario(lubricated=True, defects=(Defect("inner", 1.0e-3, angle=0.3),),
                                 options=Options(balls=Q, ehl="frozen")),
    "no_weights_none": Scenario(unbalance=1e-4, options=Options(balls=Q, weights=False,
                                                                dry_damping="none")),
    "centrifugal_grounded": Scenario(speed=2 * math.pi * 100.0, options=Options(
        balls=Q, centrifugal=True, housing="grounded", rig_damping="modal")),
    "skf6205_inner": Scenario(bearing="skf6205", defects=(Defect("inner", 0.5e-3),),
                              options=Options(balls=Q, hanger="rigid")),
    "ball_defect": Scenario(defects=(Defect("ball", 1.0e-3, ball=3),),
                            options=Options(balls=Q, slip=0.02, seed=1)),
}


@pytest.mark.parametrize("name", sorted(REDUCED_CASES))
def test_numpy_reduced_rhs_equals_compiled_kernel(name):
    """The reduced model (docs/model.md §5b): the NumPy variant solves each ball's balance by
    Brent's method on the contact force, the kernel by Newton on the lighter contact's
    S^(1/3) (and on the Hertz approach with films): the accelerations and the per-ball forces
    agree (with films to the kernel's table of z(P), ~1e-6; dry to rounding)."""
    s = REDUCED_CASES[name]
    k = s.kernel()
    m = NumpyModel(s)
    assert m.n == k.n == 4
    y_eq = equilibrium(s, 0.0, k)
    rng = np.random.default_rng(3)
    film = s.film_element
    tol = 5e-6 if film else 1e-10
    n_closed = 0
    for trial in range(20):
        t = _in_defect_time(s, rng) if s.defects and trial % 2 else rng.uniform(0.0, 0.2)
        y = y_eq + np.concatenate([rng.normal(0, 2e-6, 2), rng.normal(0, 5e-3, 2)])
        k.set_modes_from_geometry(t)
        a, b = k.rhs(t, y), m.rhs(t, y)
        np.testing.assert_allclose(b[:2], a[:2], rtol=1e-14)
        np.testing.assert_allclose(b[2:], a[2:], rtol=tol, atol=tol * np.abs(a[2:]).max())
        fi, fo = k.forces(t, y)
        gi, go = m.forces(t, y)
        scale = max(fi.max(), fo.max(), 1.0)
        np.testing.assert_allclose(gi, fi, rtol=0, atol=tol * scale)
        np.testing.assert_allclose(go, fo, rtol=0, atol=tol * scale)
        n_closed += int(np.sum((fi > 1.0) | (fo > 1.0)))
    assert n_closed > 20
