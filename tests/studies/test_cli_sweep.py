"""bearing-cy sweep: cases from a TOML file and CLI lists, the table it writes (Parquet, CSV)."""
import csv
import math

import pyarrow.parquet as pq
import pytest

from studies.cli import build_parser, main, sweep_cases_from_args

G = 9.80665
TOML = """
[base]
duration = 0.1
settle = 0.05
rpm = 1200

[grid]
load_kg = [12, 32]
race = ["outer", "inner"]

[[case]]
race = "none"
load_kg = 22
"""


def _cases(argv):
    return sweep_cases_from_args(build_parser().parse_args(["sweep", *argv]))


def test_toml_and_cli_lists_give_the_expected_grid(tmp_path):
    cfg = tmp_path / "s.toml"
    cfg.write_text(TOML)
    cases = _cases(["--config", str(cfg)])
    assert [(c["load_kg"], c["race"]) for c in cases] == [
        (12, "outer"), (12, "inner"), (32, "outer"), (32, "inner"), (22, "none")]
    assert all(c["rpm"] == 1200 and c["duration"] == 0.1 for c in cases)
    # CLI lists multiply the file's cases; run options on the command line override the file
    cases = _cases(["--config", str(cfg), "--vary", "dry_damping=tangent,sqrt", "--duration",
                    "0.2"])
    assert len(cases) == 10 and {c["dry_damping"] for c in cases} == {"tangent", "sqrt"}
    assert all(c["duration"] == 0.2 for c in cases)
    cases = _cases(["--vary", "rpm=1000,1500", "--vary", "lubricated=false,true",
                    "--widths-mm", "0.5", "1"])
    assert [(c["rpm"], c["lubricated"], c["width_mm"]) for c in cases] == [
        (1000, False, 0.5), (1000, False, 1.0), (1000, True, 0.5), (1000, True, 1.0),
        (1500, False, 0.5), (1500, False, 1.0), (1500, True, 0.5), (1500, True, 1.0)]
    # no grid at all: the paper's 4 loads x 4 widths x dry / lubricated
    assert len(_cases([])) == 32
    # the issue 11 options are case parameters like the others
    from studies.cases import scenario_of
    cases = _cases(["--vary", "defect_profile=path,step", "--vary", "hanger=force,rigid",
                    "--vary", "rig_damping=modal", "--vary", "zeta=0.01,0.03"])
    assert len(cases) == 8
    s = scenario_of({k: v for k, v in cases[-1].items() if k not in ("duration", "settle")})
    o = s.options
    assert (o.defect_profile, o.hanger, o.rig_damping, o.zeta) == ("step", "rigid", "modal", 0.03)
    with pytest.raises(ValueError, match="options.defect_profile"):
        scenario_of({"defect_profile": "rectangle"})


def test_cli_sweep_writes_parquet_and_csv(tmp_path, capsys):
    cfg = tmp_path / "s.toml"
    cfg.write_text(TOML)
    out = tmp_path / "sw"
    rc = main(["sweep", "--config", str(cfg), "--workers", "2", "--out", str(out), "--csv",
               "--no-progress", "--keep-results"])
    assert rc == 0
    rows = pq.read_table(out / "sweep.parquet").to_pylist()
    assert [(round(r["load_kg"], 9), r["race"]) for r in rows] == [
        (12, "outer"), (12, "inner"), (32, "outer"), (32, "inner"), (22, "none")]
    assert all(r["ok"] and r["rpm"] == pytest.approx(1200) for r in rows)
    assert all(r["speed"] == pytest.approx(1200 * 2 * math.pi / 60, rel=1e-15) for r in rows)
    assert [r["fault"] for r in rows] == ["BPFO", "BPFI", "BPFO", "BPFI", "VC"]
    assert rows[0]["shaft_hz"] == pytest.approx(20.0)
    with open(out / "sweep.csv") as fh:
        table = list(csv.DictReader(fh))
    assert [t["case_id"] for t in table] == [r["case_id"] for r in rows]
    assert [float(t["amp_1x_mm_s"]) for t in table] == pytest.approx(
        [r["amp_1x_mm_s"] for r in rows], rel=1e-12)
    assert all((out / "results" / f"{r['case_id']}.npz").exists() for r in rows)
    text = capsys.readouterr().out
    assert "5 computed, 0 already in the table, 0 failed" in text
    # again: everything is in the table already
    assert main(["sweep", "--config", str(cfg), "--workers", "1", "--out", str(out),
                 "--no-progress"]) == 0
    assert "0 computed, 5 already in the table" in capsys.readouterr().out


def test_cli_sweep_legacy_axes_png_and_failures(tmp_path, capsys):
    out = tmp_path / "sw"
    assert main(["sweep", "--loads-kg", "22", "--widths-mm", "0.5", "1.0", "--contacts", "dry",
                 "--duration", "0.1", "--settle", "0.05", "--workers", "1", "--out", str(out),
                 "--no-progress", "--png"]) == 0
    rows = pq.read_table(out / "sweep.parquet").to_pylist()
    assert [r["width_mm"] for r in rows] == pytest.approx([0.5, 1.0])
    assert rows[1]["amp_1x_mm_s"] > rows[0]["amp_1x_mm_s"]    # a wider spall, more vibration
    assert (out / "sweep.png").stat().st_size > 10000
    # a failing case: recorded, exit status 3, the others finish
    rc = main(["sweep", "--vary", "max_num_steps=10,100000", "--duration", "0.1", "--settle",
               "0.05", "--workers", "1", "--out", str(out), "--no-progress"])
    assert rc == 3
    text = capsys.readouterr().out
    assert "2 computed, 0 already in the table, 1 failed" in text
    assert "CV_TOO_MUCH_WORK" in text


def test_cli_sweep_bad_input(capsys, tmp_path):
    out = tmp_path / "never"
    assert main(["sweep", "--vary", "rpm", "--out", str(out)]) == 2
    assert "NAME=V1,V2" in capsys.readouterr().err
    assert main(["sweep", "--vary", "spede=1,2", "--out", str(out)]) == 2
    assert "'spede' is not known; did you mean 'speed'" in capsys.readouterr().err
    assert not out.exists()


def test_cli_dataset_export(tmp_path):
    import numpy as np
    out, ds = tmp_path / "sw", tmp_path / "ds"
    assert main(["sweep", "--loads-kg", "22", "--contacts", "dry", "--duration", "0.1",
                 "--settle", "0.05", "--workers", "1", "--out", str(out), "--no-progress",
                 "--dataset", str(ds), "--dataset-rate", "12000", "--window", "512",
                 "--channels", "acceleration", "velocity"]) == 0
    (row,) = pq.read_table(out / "sweep.parquet").to_pylist()
    (idx,) = pq.read_table(ds / "index.parquet").to_pylist()
    assert idx["case_id"] == row["case_id"] and idx["rate"] == 12000.0
    with np.load(ds / idx["file"]) as z:
        assert z["x"].shape == (2, 2, 512) == (idx["n_windows"], 2, idx["window"])
        assert list(z["channels"]) == ["acceleration", "velocity"]
