"""Ball defects (MODEL.md D14): a pit on ball k meets the outer and the inner race in turn,
once each per spin relative to the cage, so its line is 2 x BSF with FTF sidebands."""
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.optimize import brentq

from bearing_cy.defects import Defect, psi_ball
from bearing_cy.kinematics import crossings
from bearing_cy.scenario import Options, Scenario
from solvers import simulate

B = Scenario().bearing


def _closed_form(sc, t1):
    """(t, race, kind) of every entry, strike and exit of the pit at slip 0: the spin
    phi(t) = phi_0 + rho omega_c t, rho = (D + d) / d, meets the outer contact at phi = 2 pi m
    and the inner at pi + 2 pi m; the window is +-b / d."""
    d = sc.defects[0]
    b = sc.bearing
    w = (b.D + b.d) / b.d * sc.omega_c
    h = d.width / b.d
    rows = []
    for race, face in ((1, 0.0), (0, math.pi)):
        for kind, edge in ((1, -h), (0, 0.0), (-1, h)):
            m0 = math.floor((d.angle - face - edge) / (2 * math.pi)) - 1
            for m in range(m0, m0 + int(w * t1 / (2 * math.pi)) + 4):
                t = (face + edge + 2 * math.pi * m - d.angle) / w
                if 0.0 < t <= t1:
                    rows.append((t, race, kind))
    return sorted(rows)


@pytest.mark.parametrize("balls", ["dynamic", "quasistatic"])
def test_events_and_frequency_are_the_closed_forms_at_slip_0(balls):
    sc = Scenario(defects=(Defect("ball", 1.0e-3, ball=3, angle=0.7),),
                  options=Options(slip=0.0, balls=balls))
    r = simulate(sc, duration=0.1, settle=0.0, output_rate=2e4)
    ref = _closed_form(sc, float(r.t[-1]))
    ev = r.events
    assert len(ev) == len(ref) >= 30
    assert np.abs(ev.t - [x[0] for x in ref]).max() < 1e-9
    np.testing.assert_array_equal(ev.race, [x[1] for x in ref])
    np.testing.assert_array_equal(ev.kind, [x[2] for x in ref])
    assert set(ev.ball) == {3} and set(ev.defect) == {0} and set(ev.race) == {0, 1}
    # the strikes alternate between the races, 1 / (2 BSF) apart: BSF = (D / 2d) f_s (1 - g^2)
    st = ev.kind == 0
    assert np.all(np.diff(ev.race[st]) != 0)
    fq = sc.bearing.frequencies(sc.speed)
    np.testing.assert_allclose(np.diff(ev.t[st]), 1.0 / (2 * fq["bsf"]), rtol=0, atol=1e-9)


def test_events_with_slip_match_an_independent_root_solve():
    sc = Scenario(defects=(Defect("ball", 0.5e-3, ball=1),), options=Options(slip=0.02))
    ref = crossings(sc, 0.0, 0.1, method="brentq")
    for solver, kw in (("cvode", {}), ("rk4", {"dt": 1e-6})):
        ev = simulate(sc, solver, duration=0.1, settle=0.0, output_rate=2e4, **kw).events
        assert len(ev) == len(ref["t"]) > 20
        assert np.abs(ev.t - ref["t"]).max() < 1e-9
        np.testing.assert_array_equal(ev.race, ref["race"])


def _drop_by_geometry(race, R, rb, phi):
    """The race circle through the pit's edge points rb (cos phi, +-sin phi), centred on the
    contact normal: its centre's distance from the ball centre by brentq on |E - C| = R,
    against the distance without the pit (R - rb outer, R + rb inner)."""
    ex, ey = rb * math.cos(phi), rb * math.sin(phi)
    if race == "outer":          # centre at (-L, 0), the ball inside the race
        L = brentq(lambda L: math.hypot(ex + L, ey) - R, 0.0, R, xtol=1e-18)
        return L - (R - rb)
    L = brentq(lambda L: math.hypot(L - ex, ey) - R, R, 2 * R + 2 * rb, xtol=1e-18)
    return (R + rb) - L


@pytest.mark.parametrize("width", [0.3e-3, 1.0e-3, 1.5e-3])
def test_pit_drop_is_the_ball_path_construction_with_the_ball_pitted(width):
    d = Defect("ball", width, depth=0.05)
    rb = 0.5 * B.d
    for race in ("outer", "inner"):
        R = d.race_radius(B, race)
        h = d.half_angle(B)
        assert h == pytest.approx(width / B.d)
        got = d.psi_geometric(B, race=race)
        assert got == pytest.approx(_drop_by_geometry(race, R, rb, h), rel=1e-9)
        # the small-pit limit: the relative curvature, as a race defect of the same width
        small = width ** 2 / 8 * (1 / rb + (1 / R if race == "inner" else -1 / R))
        assert got == pytest.approx(small, rel=0.05 if width > 1e-3 else 0.02)
        # on the path: zero at the edges, the peak at the centre
        assert psi_ball(race, R, rb, 0.0) == 0.0


def test_psi_acts_on_the_facing_contact_only():
    sc = Scenario(defects=(Defect("ball", 1.0e-3, ball=2),), options=Options(slip=0.0))
    k = sc.kernel()
    ref = _closed_form(sc, 0.2)
    for t, race, kind in ref:
        if kind != 0:
            continue
        k.set_modes_from_geometry(t + 1e-7)
        pin, pout, _, _ = k.psi(t + 1e-7)
        hit, other = (pout, pin) if race == 1 else (pin, pout)
        want = sc.defects[0].psi(sc.bearing, "outer" if race == 1 else "inner")
        assert hit[2] == pytest.approx(want, rel=1e-3)
        assert np.all(other == 0.0) and np.all(np.delete(hit, 2) == 0.0)


def test_two_bsf_with_ftf_sidebands_in_the_spectrum():
    # 1 s at slip 0 (sharp lines), 1 Hz bins: 2 x BSF = 104.36 Hz, sidebands +-9.66 Hz
    o = Options(slip=0.0)
    rb = simulate(Scenario(defects=(Defect("ball", 0.5e-3),), options=o), duration=1.0)
    rh = simulate(Scenario(defects=(), options=o), duration=1.0)
    f, A = rb.spectrum(fs=1000.0)
    _, H = rh.spectrum(fs=1000.0)
    fq = rb.scenario.frequencies()
    lines = {}
    for name, x in (("2xBSF-FTF", 2 * fq["bsf"] - fq["ftf"]), ("2xBSF", 2 * fq["bsf"]),
                    ("2xBSF+FTF", 2 * fq["bsf"] + fq["ftf"])):
        i = int(np.argmin(np.abs(f - x)))
        j = i - 1 + int(np.argmax(A[i - 1:i + 2]))
        lines[name] = A[j]
        assert A[j] > 50 * H[j]                                 # the pit's, not the bearing's
        near = np.r_[A[j - 4:j - 1], A[j + 2:j + 5]]
        assert A[j] > 3 * near.max()                            # a line, not a floor
    # the odd multiples of BSF are absent: the pit meets a race twice per spin
    i = int(np.argmin(np.abs(f - fq["bsf"])))
    assert A[i - 1:i + 2].max() < 0.2 * lines["2xBSF"]


@pytest.mark.parametrize("seed", [0, 1])
def test_a_pitted_ball_is_diagnosed_ball_with_slip(seed):
    """The record of a pitted ball at the default slip, as a 12 kHz accelerometer gives it, is
    called "ball": its 2 x BSF comb with the cage's +- FTF modulation, not a cage fault (the
    FTF lines are that modulation, demodulated)."""
    r = simulate(Scenario(defects=(Defect("ball", 0.5e-3),), options=Options(seed=seed)),
                 duration=1.0)
    d = r.diagnose(fs=12000.0)
    assert d.fault == "ball", d.reason
    assert "cage" not in [f["fault"] for f in d.to_dict()["faults"]]


def test_cli_ball_defect():
    from studies.cli import build_parser, scenario_from_args
    a = build_parser().parse_args(["simulate", "--defect", "ball", "--ball", "5",
                                   "--width-mm", "1", "--angle-deg", "30"])
    s = scenario_from_args(a)
    d = s.defects[0]
    assert (d.race, d.ball, d.width) == ("ball", 5, 1e-3)
    assert d.angle == pytest.approx(math.radians(30))
    p = subprocess.run([sys.executable, "-m", "studies.cli", "simulate", "--defect", "outer",
                        "--ball", "2", "--duration", "0.1"], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode != 0 and "--ball" in p.stderr


def test_ball_defect_is_validated():
    with pytest.raises(ValueError, match=r"defect\.ball \(ball index\) = 8: accepted range "
                                         r"\[0, 7\]"):
        Scenario(defects=(Defect("ball", ball=8),))
    with pytest.raises(ValueError, match=r"defect\.ball.*\[0, N_b - 1\]"):
        Defect("ball", ball=-1)
    with pytest.raises(TypeError, match=r"defect\.ball.*integer"):
        Defect("ball", ball=1.5)
    with pytest.raises(ValueError, match=r"defect\.width \(m\).*ball diameter"):
        Scenario(defects=(Defect("ball", 11e-3),))
    with pytest.raises(ValueError, match=r"defect\.race.*'ball'"):
        Defect("bal")
    with pytest.raises(ValueError, match=r"at most 8 defect windows.*ball defect takes two"):
        Scenario(defects=tuple(Defect("ball", ball=i) for i in range(5)))
