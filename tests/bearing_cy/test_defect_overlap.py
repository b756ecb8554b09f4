"""Overlapping defects on one race: the deepest counts (MODEL.md §8, docs/model.md §5), in the
kernel's contact forces and in the static equilibrium.

A shallow narrow defect B nested inside a deeper wide one A on the same race adds nothing while
a ball is inside both: the forces, the right-hand side and the static equilibrium equal those of
A alone. A is only 3 um deep, so the ball inside it keeps both contacts closed (the default
case's 6.4 um of total approach at the load-zone centre), and a rule that summed the depths
(3 + 1 um) would move them. Nested this way (B in the central half of A, A's drop capped at its
depth there) the statement holds for a rectangular drop and for a ball path alike.
"""
import numpy as np
import pytest

from bearing_cy.defects import Defect
from bearing_cy.scenario import Options, Scenario
from bearing_cy.static import equilibrium


@pytest.mark.parametrize("race", ["outer", "inner"])
def test_the_deepest_of_overlapping_defects_counts(race):
    A = Defect(race, 1.0e-3, depth=3e-6)
    B = Defect(race, 0.5e-3, depth=1e-6)
    # the paper's kinematics (slip 0): ball 0 at theta = 0 at t = 0
    s_ab = Scenario(defects=(A, B), options=Options(slip=0.0))
    s_a = Scenario(defects=(A,), options=Options(slip=0.0))
    b = s_ab.bearing
    # ball 0 is at theta = 0 (the load-zone centre) at t = 0, where both defects are centred;
    # half-way into B's half-window it is inside both
    w_rel = s_ab.omega_c - (s_ab.speed if race == "inner" else 0.0)
    t = 0.5 * B.half_angle(b) / abs(w_rel)
    k_ab, k_a = s_ab.kernel(), s_a.kernel()
    k_ab.set_modes_from_geometry(t)
    k_a.set_modes_from_geometry(t)
    assert k_ab.modes[0].tolist() == [1, 1] and k_a.modes[0].tolist() == [1]
    y_a = equilibrium(s_a, t)
    y_ab = equilibrium(s_ab, t)
    np.testing.assert_allclose(y_ab, y_a, rtol=1e-12, atol=1e-18)
    fi_a, fo_a = k_a.forces(t, y_a)
    fi_ab, fo_ab = k_ab.forces(t, y_a)
    # the ball in the defects is loaded on both races: a different drop would change its forces
    assert fi_a[0] > 10.0 and fo_a[0] > 10.0
    np.testing.assert_allclose(fi_ab, fi_a, rtol=1e-13, atol=0)
    np.testing.assert_allclose(fo_ab, fo_a, rtol=1e-13, atol=0)
    rng = np.random.default_rng(3)
    for _ in range(5):
        y = y_a + np.concatenate([rng.normal(0, 0.3e-6, 2 + b.n_balls),
                                  rng.normal(0, 5e-3, 2 + b.n_balls)])
        np.testing.assert_allclose(k_ab.rhs(t, y), k_a.rhs(t, y), rtol=1e-13, atol=1e-9)
    # and the drop is A's: the same approach as a defect-free bearing with the ball 3 um lower
    # on that race (the kernel's forces at ball 0 against the Hertz series law by hand)
    ci, co = s_a.contacts()
    c0 = np.cos(s_a.theta0 + s_a.omega_c * t)
    d_in = (y_a[0] * c0 - y_a[2] - 0.5 * b.clearance * (1 - c0)
            - (A.depth if race == "inner" else 0.0))
    d_out = y_a[2] - y_a[1] * c0 - (A.depth if race == "outer" else 0.0)
    assert fi_a[0] == pytest.approx(ci.K * d_in ** 1.5, rel=1e-12)
    assert fo_a[0] == pytest.approx(co.K * d_out ** 1.5, rel=1e-12)
