"""Scenario.from_units (the units people use, one vocabulary with the CLI and the sweeps),
help(Scenario) documenting rig, lubricant and options, and the multi-line repr."""
import dataclasses
import math
import pydoc

import pytest

from bearing_cy import Bearing, Defect, Lubricant, Options, Rig, Scenario  # noqa: F401 (eval)
from bearing_cy.units import ALIASES

G0 = 9.80665         # m/s^2, standard gravity (CGPM 1901)


def test_from_units_converts_by_hand_values():
    s = Scenario.from_units(rpm=1500, load_kg=22, race="inner", width_mm=0.3, depth_mm=0.05,
                            angle_deg=90, unbalance_gmm=10, lubricated=True)
    assert s.speed == pytest.approx(2 * math.pi * 25, rel=1e-15)
    assert s.load == pytest.approx(22 * G0, rel=1e-15)
    d = s.defects[0]
    assert (d.race, d.width, d.depth) == ("inner", pytest.approx(3e-4), pytest.approx(5e-5))
    assert d.angle == pytest.approx(math.pi / 2, rel=1e-15)
    assert s.unbalance == pytest.approx(1e-5, rel=1e-12)          # 10 g mm = 1e-5 kg m
    assert s.lubricated is True
    assert Scenario.from_units(load_n=200.0).load == 200.0
    # the README's example: no 2 pi 25 needed
    assert Scenario.from_units(rpm=1500, load_kg=22) == Scenario(speed=2 * math.pi * 25,
                                                                  load=22 * G0)


def test_from_units_takes_every_alias_of_the_one_table_and_the_nested_names():
    for name in ALIASES:                      # the table of bearing_cy.units, not a copy
        v = 1.0 if name != "angle_deg" else 10.0
        Scenario.from_units(**{name: v})
    s = Scenario.from_units(housing="grounded", **{"rig.K_s": 1e7, "lubricant.eta0": 0.05,
                                                   "options.weights": False})
    assert (s.options.housing, s.options.weights, s.rig.K_s, s.lubricant.eta0) == \
        ("grounded", False, 1e7, 0.05)
    assert Scenario.from_units(race="none").defects == ()


def test_from_units_is_the_builder_of_the_case_vocabulary():
    from studies.cases import scenario_of
    params = {"rpm": 1200, "load_kg": 12, "race": "inner", "width_mm": 1.0,
              "dry_damping": "sqrt", "rig.loss_factor": 3e-4}
    assert scenario_of(params) == Scenario.from_units(**params)
    # laid over a base: the first defect changes, the second stays
    base = Scenario(defects=(Defect("outer", 0.5e-3), Defect("inner", 0.3e-3, angle=1.0)))
    s = Scenario.from_units(base, width_mm=1.0)
    assert s.defects == (Defect("outer", 1e-3), Defect("inner", 0.3e-3, angle=1.0))
    assert scenario_of({"width_mm": 1.0}, base) == s


def test_from_units_errors_name_the_field_and_the_value_given():
    with pytest.raises(TypeError, match="'rmp' is not accepted; did you mean 'rpm'"):
        Scenario.from_units(rmp=1500)
    with pytest.raises(ValueError, match="'load' given twice"):
        Scenario.from_units(load_kg=22, load_n=100.0)
    with pytest.raises(ValueError, match=r"speed \(rad/s\).*out of range.*\(from rpm = -5\)"):
        Scenario.from_units(rpm=-5)
    with pytest.raises(ValueError, match=r"defect\.width \(m\).*\(from width_mm = 80\)"):
        Scenario.from_units(width_mm=80)
    with pytest.raises(TypeError, match="rpm must be a number"):
        Scenario.from_units(rpm="fast")


def test_help_documents_rig_lubricant_and_options():
    text = pydoc.render_doc(Scenario, renderer=pydoc.plaintext)
    for prefix, cls in (("rig", Rig), ("lubricant", Lubricant), ("options", Options)):
        for f in dataclasses.fields(cls):
            assert f"{prefix}.{f.name}" in text, f"help(Scenario) lacks {prefix}.{f.name}"
    assert "Shaft + inner ring mass, kg." in text          # the text of Rig's own docstring
    assert "Dynamic viscosity at ambient pressure, Pa s." in text
    assert 'options.housing : {"hanging", "grounded"}' in text
    assert "from_units" in text


def test_repr_is_multiline_readable_and_evaluates_back():
    s = Scenario.from_units(rpm=1000, load_kg=12, race="inner", width_mm=1.0, lubricated=True,
                            housing="grounded", **{"rig.K_s": 1e7})
    text = repr(s)
    lines = text.splitlines()
    assert len(lines) == 11 and lines[0].startswith("Scenario(bearing='shah2019',")
    assert "# rad/s = 1000 rpm" in text and "applied = 12 kg" in text
    assert "inner, 1 mm wide, 0.1 mm deep at 0 deg" in text
    assert "rig=Rig(K_s=10000000.0)" in text and "options=Options(housing='grounded'))" in text
    assert eval(text) == s
    assert eval(repr(Scenario())) == Scenario()
    healthy = Scenario(defects=(), bearing="skf6205")
    assert eval(repr(healthy)) == healthy and "# healthy" in repr(healthy)


def test_from_units_refuses_names_without_their_unit():
    # load=22 would be 22 N where the command line's 22 is kg (215.7 N): refused, naming both
    with pytest.raises(TypeError, match=r"'load' does not say its unit; give 'load_kg' or "
                                        r"'load_n'"):
        Scenario.from_units(load=22)
    with pytest.raises(TypeError, match=r"'speed' does not say its unit; give 'rpm' or "
                                        r"'speed_rad_s'"):
        Scenario.from_units(speed=1500)
    # the unit-carrying names: 1500 rpm is 50 pi rad/s, 22 kg is 22 g N
    assert Scenario.from_units(speed_rad_s=50 * math.pi).speed == \
        pytest.approx(Scenario.from_units(rpm=1500).speed, rel=1e-15)
    assert Scenario.from_units(load_kg=22).load == pytest.approx(22 * 9.80665, rel=1e-15)
    # one name for the race: the command line's --defect is an alias
    assert Scenario.from_units(defect="inner").defects[0].race == "inner"
    with pytest.raises(ValueError, match="'race' given twice"):
        Scenario.from_units(defect="inner", race="outer")
    from studies.cases import scenario_of
    assert scenario_of({"defect": "inner"}).defects[0].race == "inner"
