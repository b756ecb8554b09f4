"""The validation table: one row per rule. Every bad input raises ValueError or TypeError before
any compiled code runs, and the message names the field, its unit, the value given and the
accepted range (or the accepted choices, with the close matches)."""
import math

import numpy as np
import pytest

from bearing_cy import Bearing, Defect, Lubricant, Options, Rig, Scenario, preset
from studies.cli import main as cli_main
from solvers import simulate

B = preset("shah2019")
D = 0.01                       # s: a duration that would run fast if validation let it through
NAN, INF = float("nan"), float("inf")

# (id, callable, exception, substrings the message must contain)
RULES = [
    # --- geometry: the ball fits between the races, balls fit on the pitch circle
    ("D>d", lambda: B.with_(D=0.9 * B.d), ValueError,
     ["bearing.D", "m", "0.009324", "D - d > 0", "accepted range (0.01036, 2]"]),
    ("r_i>d/2", lambda: B.with_(r_i=B.d / 2), ValueError,
     ["bearing.r_i (m)", "0.00518", "accepted range (0.00518,"]),
    ("r_o>d/2", lambda: B.with_(r_o=0.4 * B.d), ValueError,
     ["bearing.r_o (m)", "0.004144", "accepted range (0.00518,"]),
    ("clearance>=-50um", lambda: B.with_(clearance=-6e-5), ValueError,
     ["bearing.clearance (m)", "-6e-05", "accepted range [-5e-05, 0.001]"]),
    ("n_balls fit", lambda: B.with_(n_balls=20), ValueError,
     ["bearing.n_balls", "20", "accepted range 3 ... 13"]),
    ("n_balls int", lambda: B.with_(n_balls=8.0), TypeError, ["bearing.n_balls", "integer"]),
    ("nu<0.5", lambda: B.with_(nu=0.5), ValueError, ["bearing.nu", "0.5", "accepted range [0, 0.5)"]),
    ("E finite", lambda: B.with_(E=INF), ValueError, ["bearing.E (Pa)", "inf", "finite",
                                                      "accepted range"]),
    ("preset", lambda: Scenario(bearing="skf6025"), ValueError,
     ["bearing", "'skf6025'", "skf6205"]),
    # --- operating point
    ("speed>0", lambda: Scenario(speed=0.0), ValueError,
     ["speed (rad/s)", "= 0", "accepted range (0, 10000]"]),
    ("speed finite", lambda: Scenario(speed=NAN), ValueError, ["speed (rad/s)", "nan", "finite"]),
    ("speed type", lambda: Scenario(speed="1500"), TypeError, ["speed (rad/s)", "real number",
                                                              "str"]),
    ("load>=0", lambda: Scenario(load=-1.0), ValueError,
     ["load (N)", "-1", "accepted range [0, 1e+06]"]),
    ("load bool", lambda: Scenario(load=True), TypeError, ["load (N)", "bool"]),
    ("unbalance", lambda: Scenario(unbalance=-1e-6), ValueError,
     ["unbalance (kg m)", "-1e-06", "accepted range [0, 10]"]),
    ("theta0", lambda: Scenario(theta0=10.0), ValueError, ["theta0 (rad)", "10",
                                                           "accepted range"]),
    # --- defects
    ("width>0", lambda: Defect(width=0.0), ValueError,
     ["defect.width (m)", "= 0", "accepted range (0, 0.05]"]),
    ("width<d", lambda: Scenario(defects=(Defect(width=11e-3),)), ValueError,
     ["defect.width (m)", "0.011", "ball diameter", "accepted range (0, 0.01036)"]),
    ("depth>0", lambda: Defect(depth=0.0), ValueError,
     ["defect.depth (m)", "= 0", "accepted range (0, 0.05]"]),
    ("depth finite", lambda: Defect(depth=NAN), ValueError, ["defect.depth (m)", "nan",
                                                              "finite"]),
    ("race", lambda: Defect(race="outter"), ValueError,
     ["defect.race", "'outter'", "did you mean 'outer'", "inner, outer"]),
    ("<=8 defects", lambda: Scenario(defects=[Defect()] * 9), ValueError, ["defects", "8", "9"]),
    # --- rig, lubricant, modelling options
    ("K_s", lambda: Rig(K_s=0.0), ValueError, ["rig.K_s (N/m)", "= 0", "accepted range"]),
    ("eta0", lambda: Lubricant(eta0=-1.0), ValueError, ["lubricant.eta0 (Pa s)", "-1",
                                                         "accepted range"]),
    ("k_ehl pair", lambda: Lubricant(k_ehl=(1.0, 2.0, 3.0)), ValueError,
     ["lubricant.k_ehl (N/m)", "(inner, outer)"]),
    ("housing", lambda: Options(housing="ground"), ValueError,
     ["options.housing", "'ground'", "did you mean 'grounded'", "hanging, grounded"]),
    ("damping value", lambda: Options(dry_damping_value=-1.0), ValueError,
     ["options.dry_damping_value (s)", "-1", "accepted range"]),
    ("film coupling", lambda: Options(film_coupling="paperr"), ValueError,
     ["options.film_coupling", "'paperr'", "did you mean 'paper'", "series, paper"]),
    ("defect profile", lambda: Options(defect_profile="rectangle"), ValueError,
     ["options.defect_profile", "'rectangle'", "path, step"]),
    ("hanger", lambda: Options(hanger="rigd"), ValueError,
     ["options.hanger", "did you mean 'rigid'", "force, rigid"]),
    ("rig damping", lambda: Options(rig_damping="modl"), ValueError,
     ["options.rig_damping", "did you mean 'modal'", "paper, modal"]),
    ("zeta", lambda: Options(rig_damping="modal", zeta=0.8), ValueError,
     ["options.zeta", "0.8", "accepted range [0, 0.5]"]),
    ("zeta type", lambda: Options(zeta="0.02"), TypeError, ["options.zeta", "real number"]),
    ("q_reg", lambda: Lubricant(q_reg=0.0), ValueError,
     ["lubricant.q_reg (N)", "= 0", "accepted range [0.001, 100]"]),
    ("film damper", lambda: Scenario(lubricated=True, lubricant=Lubricant(c_ehl=(0.0, 1e3))),
     ValueError, ["lubricant.c_ehl (N s/m)", "film element", "accepted range (0, 1e+13]"]),
    # --- unknown names: close matches suggested
    ("field name", lambda: Scenario(sped=100.0), TypeError,
     ["Scenario", "'sped'", "did you mean 'speed'", "Accepted:"]),
    ("defect field", lambda: Defect(widht=1e-3), TypeError, ["Defect", "'widht'",
                                                              "did you mean 'width'"]),
    ("option name", lambda: simulate(duration=D, rtoll=1e-4), TypeError,
     ["cvode option", "'rtoll'", "did you mean 'rtol'", "Accepted:"]),
    ("option of other solver", lambda: simulate(duration=D, dt=1e-6), TypeError,
     ["cvode option", "'dt'", "option of rk4"]),
    ("solver name", lambda: simulate(solver="cvod", duration=D), ValueError,
     ["solver", "'cvod'", "did you mean 'cvode'", "rk4"]),
    # --- run settings
    ("duration>0", lambda: simulate(duration=0.0), ValueError,
     ["duration (s)", "= 0", "accepted range (0, 10000]"]),
    ("duration finite", lambda: simulate(duration=INF), ValueError, ["duration (s)", "inf"]),
    ("settle>=0", lambda: simulate(duration=D, settle=-0.1), ValueError,
     ["settle (s)", "-0.1", "accepted range [0, 10000]"]),
    ("output_rate finite", lambda: simulate(duration=D, output_rate=NAN), ValueError,
     ["output_rate (Hz)", "nan"]),
    ("Nyquist", lambda: simulate(duration=D, output_rate=500.0), ValueError,
     ["output_rate (Hz)", "500", "twice the highest fault frequency", "393.853",
      "accepted range [787.707,"]),
    ("samples>=2", lambda: simulate(duration=1e-4, output_rate=1e4), ValueError,
     ["duration * output_rate", "need >= 2"]),
    ("chunk", lambda: simulate(duration=D, chunk=0), ValueError, ["chunk (samples)", "0",
                                                                  "[1, 1e7]"]),
    ("keep", lambda: simulate(duration=D, keep="some"), ValueError, ["keep", "'some'",
                                                                     "all, none"]),
    ("keep none needs stream_to", lambda: simulate(duration=D, keep="none"), ValueError,
     ["keep = 'none'", "stream_to"]),
    ("observer", lambda: simulate(duration=D, observer=object()), TypeError,
     ["observer", "start, chunk and finish"]),
    # --- tolerances and solver options (checked in Python before the integrator is built)
    ("rtol>0", lambda: simulate(duration=D, rtol=0.0), ValueError, ["rtol", "0.0", "(0, 1)"]),
    ("rtol<1", lambda: simulate(duration=D, rtol=1.0), ValueError, ["rtol", "1.0", "(0, 1)"]),
    ("atol>0", lambda: simulate(duration=D, atol=-1e-9), ValueError, ["atol", "-1e-09",
                                                                      "(0, inf)"]),
    ("atol length", lambda: simulate(duration=D, atol=[1e-9] * 3), ValueError,
     ["atol", "length n = 20", "(3,)"]),
    ("max_num_steps", lambda: simulate(duration=D, max_num_steps=0), ValueError,
     ["max_num_steps", "0", "[1, 2147483647]"]),
    ("method", lambda: simulate(duration=D, method="adam"), ValueError,
     ["method", "'adam'", "did you mean 'adams'"]),
    ("max_order", lambda: simulate(duration=D, max_order=6), ValueError,
     ["max_order", "6", "[0, 5]"]),
    ("dt", lambda: simulate(solver="rk4", duration=D, dt=1e-2), ValueError,
     ["dt (s)", "0.01", "(0, 1e-3]"]),
    ("settle 0 or >= 1e-9 s", lambda: simulate(duration=D, settle=5e-324), ValueError,
     ["settle (s)", "5e-324", "0 or [1e-09, 1e+04]"]),
    ("lsetup_frequency", lambda: simulate(duration=D, lsetup_frequency=-1), ValueError,
     ["lsetup_frequency", "-1", "[0, 2147483647]"]),
    ("dgmax_lsetup", lambda: simulate(duration=D, dgmax_lsetup=-0.5), ValueError,
     ["dgmax_lsetup", "-0.5", "0.3"]),
    ("fused_ops", lambda: simulate(duration=D, fused_ops="yes"), TypeError,
     ["fused_ops", "'yes'", "True or False"]),
]


@pytest.mark.parametrize("make, exc, parts", [r[1:] for r in RULES], ids=[r[0] for r in RULES])
def test_rule(make, exc, parts, monkeypatch):
    # nothing compiled may run: the kernel and the integrators refuse to be built here
    import solvers.api as api
    monkeypatch.setattr(api, "make_integrator", _must_not_run)
    monkeypatch.setattr(Scenario, "kernel", _must_not_run)
    with pytest.raises(exc) as e:
        make()
    msg = str(e.value)
    for p in parts:
        assert p in msg, f"{p!r} not in {msg!r}"


def _must_not_run(*a, **k):
    raise AssertionError("compiled code reached before validation")


def test_every_rule_is_distinct():
    assert len({r[0] for r in RULES}) == len(RULES) >= 45


def test_defect_windows_narrower_than_the_ball_spacing_for_the_presets():
    """width < d keeps an outer defect narrower than the ball spacing on every bearing
    (2 b / (D + d) < 2 d / D < 2 pi / N_b since N_b d < pi D); on the presets an inner one too."""
    for name in ("shah2019", "skf6205", "skf6203"):
        b = preset(name)
        widest = 0.999 * b.d
        for race in ("inner", "outer"):
            window = 2 * Defect(race, widest).half_angle(b)
            assert window < 2 * math.pi / b.n_balls


def test_inner_defect_wider_than_the_ball_spacing_is_simulated_ball_by_ball():
    """Said in Defect's docstring: when the window is wider than the spacing (possible for an
    inner defect on a tightly packed bearing), two balls are inside it at once; each has its own
    mode flag, and every entry and exit is still found at its kinematic time."""
    from bearing_cy.kinematics import crossings
    b = Bearing(name="packed", n_balls=7, d=8e-3, D=20e-3, r_i=4.2e-3, r_o=4.3e-3,
                clearance=5e-6)
    d = Defect("inner", width=7.5e-3)
    assert 2 * d.half_angle(b) > 2 * math.pi / b.n_balls
    s = Scenario(bearing=b, defects=(d,), load=100.0)
    r = simulate(s, duration=0.05, settle=0.0, output_rate=1e4)
    ref = crossings(s, 0.0, r.t[-1])
    assert len(r.events) == len(ref["t"]) > 10
    assert abs(r.events.t - ref["t"]).max() < 1e-9
    # two balls inside at once: the balls inside at t = 0 plus the entries minus the exits
    k = s.kernel()
    k.set_modes_from_geometry(0.0)
    inside = int(k.modes.sum()) + np.cumsum(r.events.kind)
    assert inside.min() >= 0 and inside.max() >= 2


@pytest.mark.parametrize("argv, parts", [
    (["describe", "--rpm", "-5"], ["--rpm (rpm)", "-5", "accepted range [1, 95492.97]"]),
    (["describe", "--width-mm", "0"], ["--width-mm (mm)", "0", "accepted range"]),
    (["describe", "--load-kg", "nan"], ["--load-kg (kg)", "nan", "accepted range"]),
    (["simulate", "--duration", "0", "--no-progress"], ["duration (s)", "accepted range"]),
    (["simulate", "--rmp", "100"], ["--rmp", "did you mean --rpm"]),
    (["describe", "--width-mm", "20"], ["defect.width (m)", "0.02", "ball diameter"]),
])
def test_cli_prints_the_error_without_traceback_and_exits_2(argv, parts, capsys):
    try:
        rc = cli_main(argv)
    except SystemExit as e:          # argparse's own usage errors
        rc = e.code
    err = capsys.readouterr().err
    assert rc == 2
    assert "Traceback" not in err
    for p in parts:
        assert p in err, f"{p!r} not in {err!r}"


def test_cli_output_error_is_reported_without_traceback(tmp_path, capsys):
    # a file where the output folder should be: refused before the run (an input error, 2),
    # and the file is left as it was
    f = tmp_path / "a_file"
    f.write_text("x")
    rc = cli_main(["simulate", "--duration", "0.01", "--settle", "0", "--no-progress",
                   "--out", str(f)])
    err = capsys.readouterr().err
    assert rc == 2 and "Traceback" not in err and "a_file" in err and "is a file" in err
    assert f.read_text() == "x"
