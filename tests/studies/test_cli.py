"""`bearing-cy describe`: the derived quantities, in SI, as the issue lists them."""
import json
import subprocess
import sys

import pytest

from studies.cli import main


def _json(capsys, *args):
    assert main(["describe", "--json", *args]) == 0
    return json.loads(capsys.readouterr().out)


def test_describe_json_defaults(capsys):
    d = _json(capsys)
    f = d["frequencies_kinematic"]
    assert f["bpfo"] == pytest.approx(77.28, abs=0.01) and f["bpfi"] == pytest.approx(122.72, abs=0.01)
    assert set(f) >= {"fr", "ftf", "bpfo", "bpfi", "bsf"}
    # the model's lines, at the cage's mean speed omega_c (1 - slip) (MODEL.md D13)
    s = d["kinematics"]["slip"]
    assert s == 0.01
    m = d["frequencies"]
    assert d["kinematics"]["mean_slip"] == pytest.approx(0.3 * s)
    sm = 0.3 * s
    assert m["bpfo"] == pytest.approx(f["bpfo"] * (1 - sm), rel=1e-12)
    assert m["bpfi"] == pytest.approx(8 * (f["fr"] - f["ftf"] * (1 - sm)), rel=1e-12)
    st = d["stiffness"]
    assert st["k_in"] == pytest.approx(9.31e5 * 1e3 ** 1.5, rel=5e-3)      # N/m^1.5
    assert st["k_out"] == pytest.approx(8.68e5 * 1e3 ** 1.5, rel=5e-3)
    assert st["k_combined"] == pytest.approx(1.00e10, rel=5e-3)
    s = d["static"]
    assert s["q_max"] == pytest.approx(162.6, rel=0.01)                   # weights on (D3)
    assert s["radial_load"] == pytest.approx((22 + 0.5 + 1.82) * 9.80665, rel=1e-9)
    assert len(s["ball_loads"]) == 8 and s["x_h"] < s["x_s"] < 0
    assert d["film"] is None
    (df,) = d["defects"]
    assert df["race"] == "outer" and df["width"] == pytest.approx(0.5e-3)
    assert df["psi"] == pytest.approx(4.919e-6, rel=1e-3)          # curved outer race (MODEL.md §8)
    assert df["half_angle"] == pytest.approx(0.5 / 55.96, rel=1e-9)


def test_describe_lubricated_no_weights(capsys):
    d = _json(capsys, "--lubricated", "--no-weights", "--load-kg", "22")
    # Harris' dry distribution, MODEL.md §4; the lubricated model's own Q_max is lower (the
    # films take clearance, MODEL.md §6), and the film summary is taken there
    assert d["static"]["q_max_harris"] == pytest.approx(149.1, rel=0.01)
    q = d["static"]["q_max"]
    assert q < d["static"]["q_max_harris"] - 5.0
    fl = d["film"]
    assert fl["q_max"] == q
    assert fl["h_c_in"] < 0.6e-6 and fl["h_c_out"] < 0.75e-6
    # MODEL.md §5-6's reference values at 149.1 N, carried to q by the laws' own load
    # dependence (h ~ Q^-0.073; the regressions)
    from bearing_cy import Options, Scenario, lubrication
    from bearing_cy.units import G
    s = Scenario(lubricated=True, load=22 * G, defects=(), options=Options(weights=False))
    fi, fo = s.films()
    assert float(lubrication.h_min(fi, 149.1)) == pytest.approx(0.455e-6, rel=0.01)
    assert float(lubrication.film_lambda(fo, 149.1)) == pytest.approx(5.0, rel=0.02)
    assert float(lubrication.k_ehl(fi, 149.1)) == pytest.approx(2.1e9, rel=0.03)     # N/m
    assert float(lubrication.c_ehl(fo, 149.1)) == pytest.approx(4.9e3, rel=0.03)     # N s/m
    assert fl["h_min_in"] == pytest.approx(float(lubrication.h_min(fi, q)), rel=1e-9)
    assert fl["k_ehl_in"] == pytest.approx(float(lubrication.k_ehl(fi, q)), rel=1e-9)
    assert fl["c_ehl_out"] == pytest.approx(float(lubrication.c_ehl(fo, q)), rel=1e-9)


def test_describe_json_psi_damping_and_film(capsys):
    # psi of each defect on its own (curved) race, MODEL.md §8
    d = _json(capsys, "--defect", "outer", "--defect", "inner", "--width-mm", "1.5")
    assert [x["psi"] for x in d["defects"]] == pytest.approx([44.52e-6, 70.51e-6], abs=0.01e-6)
    # bearing-level stiffness and damping at the static equilibrium (D4): c = beta k, dry
    dm = d["damping"]
    assert set(dm) >= {"k_radial", "c_radial", "zeta_housing"}
    assert dm["c_radial"] == pytest.approx(1e-5 * dm["k_radial"], rel=1e-9)
    assert 0.02 < dm["zeta_housing"] < 0.06
    lub = _json(capsys, "--lubricated")
    fl = lub["film"]
    for tag in ("in", "out"):
        kh = 1.5 * lub["stiffness"][f"k_{tag}"] ** (2 / 3) * lub["static"]["q_max"] ** (1 / 3)
        assert fl[f"c_eff_{tag}"] == pytest.approx(
            fl[f"c_ehl_{tag}"] * (kh / (kh + fl[f"k_film_{tag}"])) ** 2, rel=1e-9)
    assert lub["damping"]["c_radial"] > 1e-5 * lub["damping"]["k_radial"]   # + the films' c_eff


def test_describe_new_options(capsys):
    d = _json(capsys, "--hanger", "rigid", "--load-kg", "12", "--rig-damping", "modal",
              "--zeta", "0.03", "--defect-profile", "step", "--film-coupling", "paper",
              "--lubricated")
    op = d["operating"]
    assert op["housing_mass"] == pytest.approx(1.82 + 0.5 + 12, rel=1e-12)
    assert (op["hanger"], op["rig_damping"], op["defect_profile"], op["film_coupling"]) == (
        "rigid", "modal", "step", "paper")
    assert d["stiffness"]["C_s"] == pytest.approx(2 * 0.03 * (2.638e7 * (1.79 + 14.32)) ** 0.5,
                                                  rel=1e-9)
    assert main(["describe", "--zeta", "0.03"]) == 2
    assert "--rig-damping modal" in capsys.readouterr().err


def test_describe_table_and_units(capsys):
    assert main(["describe", "--defect", "inner", "--width-mm", "1.0", "--rpm", "1797",
                 "--bearing", "skf6205", "--load-n", "100"]) == 0
    out = capsys.readouterr().out
    assert "inner race" in out and "BPFO" in out and "N/mm^1.5" in out


def test_several_defects_and_healthy(capsys):
    d = _json(capsys, "--defect", "inner", "--defect", "outer", "--width-mm", "1.0",
              "--width-mm", "0.3")
    assert [x["race"] for x in d["defects"]] == ["inner", "outer"]
    assert d["defects"][1]["width"] == pytest.approx(0.3e-3)
    assert _json(capsys, "--defect", "none")["defects"] == []


@pytest.mark.parametrize("args, field", [(["--load-kg", "-1"], "--load-kg (kg)"),
                                         (["--load-n", "nan"], "--load-n (N)"),
                                         (["--width-mm", "0"], "--width-mm (mm)"),
                                         (["--rpm", "-10"], "--rpm (rpm)"),
                                         (["--bearing", "6209"], "unknown preset"),
                                         (["--width-mm", "12"], "defect.width")])
def test_bad_input_exit_code_and_message(capsys, args, field):
    assert main(["describe", *args]) == 2
    assert field in capsys.readouterr().err


def test_module_entry_point():
    out = subprocess.run([sys.executable, "-m", "studies.cli", "describe", "--json"],
                         capture_output=True, text=True, check=True).stdout
    assert json.loads(out)["frequencies_kinematic"]["bpfo"] == pytest.approx(77.28, abs=0.01)


def test_help_states_the_options_tables_default_rtol():
    from solvers.options import DEFAULT_RTOL
    from studies.cli import build_parser
    sub = next(a for a in build_parser()._actions if a.choices and "sweep" in a.choices).choices
    for cmd in ("simulate", "sweep"):
        rtol = next(a for a in sub[cmd]._actions if "--rtol" in a.option_strings)
        assert f"default {DEFAULT_RTOL:g}" in rtol.help


def test_a_flag_the_solver_does_not_take_is_an_error(capsys):
    assert main(["simulate", "--solver", "rk4", "--rtol", "1e-5", "--duration", "0.01",
                 "--no-progress"]) == 2
    assert "--rtol (rtol) is not an option of rk4" in capsys.readouterr().err
