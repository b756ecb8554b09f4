"""Every output says what made it (bearing_cy.plumbing.provenance): summary.json, result.npz,
sweep.parquet, the dataset files and the .rrd recording; ``simulate --config`` repeats a run
from the run.toml its ``--out`` wrote; ``--out`` refuses another run's folder (issue 23)."""
import datetime
import json
import math

import numpy as np
import pytest

from bearing_cy import Scenario, __version__
from bearing_cy.plumbing.provenance import provenance
from solvers import Result
from studies.cli import main

FAST = ["--duration", "0.03", "--settle", "0.02", "--no-progress", "--no-figures", "--no-csv"]


def _fresh(rec):
    """created_utc is an ISO time within the last hour (UTC)."""
    t = datetime.datetime.strptime(rec["created_utc"], "%Y-%m-%dT%H:%M:%SZ")
    now = datetime.datetime.now(datetime.timezone.utc).replace(tzinfo=None)
    return abs((now - t).total_seconds()) < 3600


def test_summary_json_and_result_npz_say_what_made_them(tmp_path, capsys):
    out = tmp_path / "run"
    argv = ["simulate", "--race", "inner", "--load-kg", "12", "--rtol", "1e-6",
            "--out", str(out)] + FAST
    assert main(argv) == 0
    doc = json.loads((out / "summary.json").read_text())
    # the scenario as given: inner race, 12 kg = 117.68 N, the default 1500 rpm = 50 pi rad/s
    assert doc["scenario"]["defects"][0]["race"] == "inner"
    assert doc["scenario"]["load"] == pytest.approx(12 * 9.80665, rel=1e-12)
    assert doc["scenario"]["speed"] == pytest.approx(50 * math.pi, rel=1e-12)
    assert doc["options"] == doc["scenario"]["options"]
    assert doc["solver"] == "cvode" and doc["tolerances"]["rtol"] == 1e-6
    assert doc["version"] == __version__
    assert doc["command"].startswith("bearing-cy simulate --race inner --load-kg 12")
    assert _fresh(doc)
    rec = Result.load(out / "result.npz")           # loads as before, the record beside it
    with np.load(out / "result.npz") as z:
        meta = json.loads(str(z["meta"]))
    pv = meta["provenance"]
    assert pv["scenario"] == rec.scenario.to_dict() and pv["command"] == doc["command"]
    assert pv["run"]["duration"] == 0.03 and pv["version"] == __version__


def test_git_commit_when_run_from_a_checkout():
    import os
    import subprocess
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    rec = provenance(Scenario())
    if not os.path.exists(os.path.join(root, ".git")):
        assert rec["git_commit"] is None
        return
    head = subprocess.run(["git", "-C", root, "rev-parse", "HEAD"], capture_output=True,
                          text=True).stdout.strip()
    assert rec["git_commit"] == head and len(head) == 40


def test_run_toml_repeats_the_run(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["simulate", "--race", "inner", "--load-n", "150", "--width-mm", "0.3",
                 "--housing", "grounded", "--rtol", "1e-5", "--out", str(a)] + FAST) == 0
    toml = (a / "run.toml").read_text()
    assert "load_n = 150.0" in toml and 'race = "inner"' in toml and "rtol = 1e-05" in toml
    assert main(["simulate", "--config", str(a / "run.toml"), "--out", str(b)] + FAST[4:]) == 0
    da, db = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    assert db["scenario"] == da["scenario"] and db["run"] == da["run"]
    # the same case, the same solver, the same numbers (deterministic integration)
    assert db["velocity_rms_mm_s"] == da["velocity_rms_mm_s"]
    assert db["stats"]["steps"] == da["stats"]["steps"]
    # the file is a sweep case: the sweep's reader builds the same scenario from it
    import tomllib

    from studies.cases import build_case
    with open(a / "run.toml", "rb") as fh:
        s, run = build_case(tomllib.load(fh))
    assert s == Result.load(a / "result.npz").scenario and run["rtol"] == 1e-5


def test_config_refuses_scenario_flags_and_takes_run_flags(tmp_path, capsys):
    cfg = tmp_path / "run.toml"
    cfg.write_text('rpm = 1200\nload_kg = 10\nrace = "outer"\nduration = 0.5\nsettle = 0.02\n')
    assert main(["simulate", "--config", str(cfg), "--rpm", "900", "--no-progress"]) == 2
    assert "--rpm cannot be combined" in capsys.readouterr().err
    out = tmp_path / "o"
    assert main(["simulate", "--config", str(cfg), "--duration", "0.03", "--out", str(out)]
                + FAST[4:]) == 0
    doc = json.loads((out / "summary.json").read_text())
    assert doc["run"]["duration"] == 0.03 and doc["run"]["settle"] == 0.02     # flag wins
    assert doc["scenario"]["speed"] == pytest.approx(1200 * math.pi / 30, rel=1e-12)
    many = tmp_path / "many.toml"
    many.write_text("[grid]\nload_kg = [10, 20]\n")
    assert main(["simulate", "--config", str(many), "--no-progress"]) == 2
    assert "makes 2 cases" in capsys.readouterr().err


def test_out_refuses_another_runs_folder_unless_overwrite(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", "--race", "inner", "--out", str(out)] + FAST) == 0
    before = (out / "summary.json").read_text()
    capsys.readouterr()
    assert main(["simulate", "--race", "outer", "--out", str(out)] + FAST) == 2
    err = capsys.readouterr().err
    assert "holds another run's files" in err and "--overwrite" in err
    assert (out / "summary.json").read_text() == before             # untouched
    assert main(["simulate", "--race", "outer", "--out", str(out), "--overwrite"] + FAST) == 0
    doc = json.loads((out / "summary.json").read_text())
    assert doc["scenario"]["defects"][0]["race"] == "outer"


def test_sweep_table_and_dataset_carry_the_record(tmp_path):
    import pyarrow.parquet as pq

    from bearing_cy.plumbing.provenance import PARQUET_KEY
    cfg = tmp_path / "s.toml"
    cfg.write_text("[base]\nduration = 0.03\nsettle = 0.02\n[grid]\nload_kg = [12, 32]\n")
    out, ds = tmp_path / "sw", tmp_path / "ds"
    assert main(["sweep", "--config", str(cfg), "--out", str(out), "--workers", "1",
                 "--dataset", str(ds), "--window", "256", "--no-progress"]) == 0
    for f in (out / "sweep.parquet", ds / "index.parquet"):
        rec = json.loads(pq.read_schema(f).metadata[PARQUET_KEY])
        assert rec["version"] == __version__ and rec["command"].startswith("bearing-cy sweep")
        assert rec["cases"] == 2 and _fresh(rec)
    loads = []
    for f in sorted(ds.glob("*.npz")):
        with np.load(f) as z:
            rec = json.loads(str(z["provenance"]))
        assert rec["solver"] == "cvode" and rec["dataset"]["window"] == 256
        loads.append(rec["scenario"]["load"] / 9.80665)
    assert sorted(loads) == pytest.approx([12, 32], rel=1e-12)


def test_rrd_recording_carries_the_record(tmp_path):
    rr = pytest.importorskip("rerun")
    pytest.importorskip("datafusion")
    rrd = tmp_path / "r.rrd"
    assert main(["simulate", "--rrd", str(rrd)] + FAST) == 0
    store = rr.chunk.RrdReader(str(rrd)).stream().collect()
    tb = store.reader(index=None, contents="/info/provenance").to_arrow_table()
    rec = json.loads(tb.column("/info/provenance:TextDocument:text").to_pylist()[0][0])
    assert rec["solver"] == "cvode" and rec["version"] == __version__
    assert rec["command"].startswith("bearing-cy simulate --rrd ")
    assert rec["scenario"] == json.loads(json.dumps(Scenario().to_dict(), default=float))
