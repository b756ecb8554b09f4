"""Defect geometry (MODEL.md §8, D11)."""
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from bearing_cy.defects import Defect, crossing_times
from bearing_cy.geometry import preset

B = preset("shah2019")


def drop_by_construction(race, b, R, rb, n=20001):
    """How far a ball of radius rb drops into a gap of width b on a race of radius R: the
    largest radial shift of the ball centre (on the gap's centre line) at which the ball disc
    still clears every point of the race surface outside the gap. A brute-force circle test
    on sampled race points, independent of the closed form in bearing_cy.defects."""
    phi = b / (2 * R)
    # race surface points near the gap (outside it), and the two edges exactly
    a = np.concatenate([np.linspace(phi, phi + 0.3, n), -np.linspace(phi, phi + 0.3, n)])
    px, py = R * np.sin(a), R * np.cos(a)
    if race == "outer":                # concave: the ball sits inside, centre at R - rb + s
        def clearance(s):
            cy = R - rb + s
            return np.min(np.hypot(px, py - cy)) - rb
    else:                              # convex: the ball sits outside, centre at R + rb - s
        def clearance(s):
            cy = R + rb - s
            return np.min(np.hypot(px, py - cy)) - rb
    return brentq(clearance, 0.0, 0.5 * rb, xtol=1e-16)


@pytest.mark.parametrize("b_mm, out_um, in_um", [(0.3, 1.770, 2.811), (0.5, 4.919, 7.809),
                                                  (1.0, 19.72, 31.28), (1.5, 44.52, 70.51)])
def test_psi_on_curved_races_matches_model_md_and_a_geometric_construction(b_mm, out_um, in_um):
    for race, ref_um in (("outer", out_um), ("inner", in_um)):
        d = Defect(race, width=b_mm * 1e-3, depth=0.1e-3)
        R = 0.5 * (B.d_outer if race == "outer" else B.d_inner)
        built = drop_by_construction(race, d.width, R, 0.5 * B.d)
        assert d.psi(B) == pytest.approx(built, rel=2e-4)        # sampling error of the test
        assert d.psi(B) * 1e6 == pytest.approx(ref_um, abs=0.006)  # MODEL.md's 4 digits
    # the flat-race value (d/2)(1 - cos(b/d)) is +-30 % off (MODEL.md): outer below, inner above
    flat = 0.5 * B.d * (1.0 - math.cos(b_mm * 1e-3 / B.d))
    assert Defect("outer", b_mm * 1e-3).psi(B) < 0.85 * flat < Defect("inner", b_mm * 1e-3).psi(B)


def test_psi_capped_at_depth():
    d = Defect("outer", width=1.5e-3, depth=20e-6)
    assert d.psi_geometric(B) > 40e-6 and d.psi(B) == 20e-6
    delta = np.linspace(-d.half_angle(B), d.half_angle(B), 101)
    assert d.psi_path(B, delta).max() == 20e-6


@pytest.mark.parametrize("race", ["outer", "inner"])
def test_ball_path_rises_from_zero_with_zero_slope_and_kinks_at_the_centre(race):
    d = Defect(race, 1.0e-3)
    h = d.half_angle(B)
    e = 1e-4 * h
    psi = lambda x: float(d.psi_path(B, x))          # noqa: E731
    assert psi(-h) == 0.0 and psi(h) == 0.0 and psi(1.01 * h) == 0.0
    # zero slope at the edges: psi ~ (distance past the edge)^2
    assert psi(-h + e) / psi(-h + 2 * e) == pytest.approx(0.25, rel=1e-3)
    # the peak at the centre is the two-edge value, and the slopes there are opposite
    assert psi(0.0) == pytest.approx(d.psi(B), rel=1e-12)
    left = (psi(0.0) - psi(-e)) / e
    right = (psi(e) - psi(0.0)) / e
    assert left > 0 and right == pytest.approx(-left, rel=1e-3)
    # symmetric and increasing towards the centre
    x = np.linspace(-h, 0, 50)
    assert np.all(np.diff(d.psi_path(B, x)) > 0)
    np.testing.assert_allclose(d.psi_path(B, x), d.psi_path(B, -x), rtol=1e-12)


def test_half_angles():
    assert Defect("outer", 0.5e-3).half_angle(B) == pytest.approx(0.5 / 55.96, rel=1e-12)
    assert Defect("inner", 0.5e-3).half_angle(B) == pytest.approx(0.5 / 35.24, rel=1e-12)


def test_crossings_outer_are_periodic_at_ftf():
    ws = 2 * math.pi * 25
    wc = B.cage_speed(ws)
    ev = crossing_times([Defect("outer", 0.5e-3, angle=0.3)], B, ws, wc, 0.0, 1.0)
    ent = ev["t"][ev["kind"] == 1]
    # entries of all balls together repeat at BPFO
    bpfo = B.frequencies(ws)["bpfo"]
    assert np.allclose(np.diff(ent), 1 / bpfo, rtol=1e-9)
    # each entry is followed by the same ball's exit after 2h / omega_c, the strike half-way
    h = 0.5 / 55.96
    ex = ev["t"][ev["kind"] == -1]
    mid = ev["t"][ev["kind"] == 0]
    k = len(ent) - 1
    assert np.allclose(ex[ex > ent[0]][:k] - ent[:k], 2 * h / wc, rtol=1e-9)
    assert np.allclose(mid[mid > ent[0]][:k] - ent[:k], h / wc, rtol=1e-9)
    # the rectangle has no centre event
    st = crossing_times([Defect("outer", 0.5e-3, angle=0.3)], B, ws, wc, 0.0, 1.0,
                        profile="step")
    assert set(st["kind"]) == {-1, 1} and len(st["t"]) == len(ent) + len(ex)


def test_inner_crossings_at_bpfi():
    ws = 2 * math.pi * 25
    ev = crossing_times([Defect("inner", 0.5e-3)], B, ws, B.cage_speed(ws), 0.0, 1.0)
    for kind in (1, 0, -1):
        t = ev["t"][ev["kind"] == kind]
        assert np.allclose(np.diff(t), 1 / B.frequencies(ws)["bpfi"], rtol=1e-9)


@pytest.mark.parametrize("kw, field", [(dict(width=0.0), "defect.width"),
                                       (dict(width=-1e-3), "defect.width"),
                                       (dict(depth=float("nan")), "defect.depth"),
                                       (dict(race="middle"), "defect.race")])
def test_bad_defects(kw, field):
    with pytest.raises(ValueError, match=field):
        Defect(**kw)
