"""Defect geometry (MODEL.md §8)."""
import math

import numpy as np
import pytest

from bearing_cy.defects import Defect, crossing_times
from bearing_cy.geometry import preset


@pytest.mark.parametrize("b_mm, psi_um", [(0.3, 2.17), (0.5, 6.03), (1.0, 24.1), (1.5, 54.2)])
def test_psi(b_mm, psi_um):
    d = Defect("outer", width=b_mm * 1e-3, depth=0.1e-3)
    assert d.psi(preset("shah2019")) * 1e6 == pytest.approx(psi_um, rel=5e-3)


def test_psi_capped_at_depth():
    b = preset("shah2019")
    d = Defect("outer", width=1.5e-3, depth=20e-6)
    assert d.psi_geometric(b) > 50e-6 and d.psi(b) == 20e-6


def test_half_angles():
    b = preset("shah2019")
    assert Defect("outer", 0.5e-3).half_angle(b) == pytest.approx(0.5 / 55.96, rel=1e-12)
    assert Defect("inner", 0.5e-3).half_angle(b) == pytest.approx(0.5 / 35.24, rel=1e-12)


def test_crossings_outer_are_periodic_at_ftf():
    b = preset("shah2019")
    ws = 2 * math.pi * 25
    wc = b.cage_speed(ws)
    ev = crossing_times([Defect("outer", 0.5e-3, angle=0.3)], b, ws, wc, 0.0, 1.0)
    ent = ev["t"][ev["kind"] == 1]
    # entries of all balls together repeat at BPFO
    bpfo = b.frequencies(ws)["bpfo"]
    assert np.allclose(np.diff(ent), 1 / bpfo, rtol=1e-9)
    # each entry is followed by the same ball's exit after 2h / omega_c
    h = 0.5 / 55.96
    ex = ev["t"][ev["kind"] == -1]
    assert np.allclose(ex[ex > ent[0]][: len(ent) - 1] - ent[: len(ent) - 1], 2 * h / wc, rtol=1e-9)


def test_inner_crossings_at_bpfi():
    b = preset("shah2019")
    ws = 2 * math.pi * 25
    ev = crossing_times([Defect("inner", 0.5e-3)], b, ws, b.cage_speed(ws), 0.0, 1.0)
    ent = ev["t"][ev["kind"] == 1]
    assert np.allclose(np.diff(ent), 1 / b.frequencies(ws)["bpfi"], rtol=1e-9)


@pytest.mark.parametrize("kw, field", [(dict(width=0.0), "defect.width"),
                                       (dict(width=-1e-3), "defect.width"),
                                       (dict(depth=float("nan")), "defect.depth"),
                                       (dict(race="middle"), "defect.race")])
def test_bad_defects(kw, field):
    with pytest.raises(ValueError, match=field):
        Defect(**kw)
