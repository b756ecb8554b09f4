"""Bad input: a clear error naming the field, its unit and the accepted range, before C runs."""
import math

import pytest

from bearing_cy import Defect, Lubricant, Options, Rig, Scenario


@pytest.mark.parametrize("kw, field, unit", [
    (dict(load=-1.0), "load", "(N)"),
    (dict(load=float("nan")), "load", "(N)"),
    (dict(speed=0.0), "speed", "(rad/s)"),
    (dict(speed=-5.0), "speed", "(rad/s)"),
    (dict(defects=(Defect("outer", width=20e-3),)), "defect.width", "(m)"),
    (dict(unbalance=-1.0), "unbalance", "(kg m)"),
    (dict(bearing="6209"), "bearing", ""),
])
def test_bad_values(kw, field, unit):
    with pytest.raises(ValueError) as e:
        Scenario(**kw)
    msg = str(e.value)
    assert field in msg and unit in msg
    assert "range" in msg or "accepted" in msg


def test_types_first():
    with pytest.raises(TypeError, match="load"):
        Scenario(load="22")
    with pytest.raises(TypeError, match="options"):
        Scenario(options={"housing": "grounded"})
    with pytest.raises(ValueError, match="options.housing"):
        Options(housing="floating")
    with pytest.raises(ValueError, match=r"rig.K_s \(N/m\)"):
        Rig(K_s=0.0)
    with pytest.raises(ValueError, match=r"lubricant.eta0 \(Pa s\)"):
        Lubricant(eta0=-1)


def test_json_round_trip():
    s = Scenario(bearing="skf6205", lubricated=True, defects=(Defect("inner", 1e-3, angle=1.0),
                                                               Defect("outer", 0.3e-3)),
                 lubricant=Lubricant(k_ehl=(1e9, 2e9)), options=Options(centrifugal=True))
    assert Scenario.from_json(s.to_json()) == s


def test_several_defects_reach_the_kernel():
    s = Scenario(defects=(Defect("inner", 1e-3), Defect("outer", 0.5e-3, angle=math.pi)))
    k = s.kernel()
    assert k.nd == 2 and len(k.roots(0.0)) == 32     # window and centre roots (ball path)


def test_overrides_become_constants():
    s = Scenario(lubricated=True, lubricant=Lubricant(k_ehl=1.0e9, c_ehl=500.0))
    p = s.kernel_params()
    assert p.film_in.frozen and p.film_in.k_const == 1.0e9
    assert p.film_out.c_const == 500.0
    assert s.film_summary()["k_ehl_out"] == 1.0e9


def test_centrifugal_force_is_on_by_default_and_is_m_omega_c_squared_dm_over_2():
    """MODEL.md D7 (revised): m_b omega_c^2 d_m / 2 outward on each ball, omega_c = (omega_s / 2)
    (1 - d / D) (0.377 N at 1500 rpm, 8.6 x the ball's weight); off is the paper's choice."""
    import math
    from bearing_cy.scenario import G
    s = Scenario()
    assert s.options.centrifugal is True
    b = s.bearing
    w_c = 0.5 * (2 * math.pi * 1500 / 60) * (1 - b.d / b.D)
    ref = b.m_ball * w_c ** 2 * b.D / 2
    assert s.kernel_params().f_centrifugal == pytest.approx(ref, rel=1e-12)
    assert ref == pytest.approx(0.377, abs=0.001)
    assert 8.4 < ref / (b.m_ball * G) < 8.8
    assert Scenario(options=Options(centrifugal=False)).kernel_params().f_centrifugal == 0.0


def test_cli_no_centrifugal_is_the_paper_s_choice():
    from studies.cli import build_parser, scenario_from_args
    ap = build_parser()
    on = scenario_from_args(ap.parse_args(["describe"]))
    off = scenario_from_args(ap.parse_args(["describe", "--no-centrifugal"]))
    assert on.options.centrifugal is True and off.options.centrifugal is False
    reg = scenario_from_args(ap.parse_args(["describe", "--film-stiffness", "regression"]))
    assert reg.options.film_stiffness == "regression"
