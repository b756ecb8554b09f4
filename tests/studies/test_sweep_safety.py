"""Sweeps can't overwrite each other, their tables are typed, and they end cleanly (issue 14,
findings 3, 8 and 10): two real sweeps on one folder, a killed sweep's lock and workers, a
badly typed case, SIGTERM and SIGKILL of the parent."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import solvers.api as api
from bearing_cy.plumbing.output import LOCK_NAME
from studies.cli import main
from studies.sweep import expand, run_sweep

ROOT = Path(__file__).resolve().parents[2]


def _env():
    return {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}


def _sweep_argv(out, loads, workers=1, duration=0.3):
    return [sys.executable, "-m", "studies.cli", "sweep", "--vary",
            "load_kg=" + ",".join(str(x) for x in loads), "--duration", str(duration),
            "--settle", "0.05", "--out", str(out), "--workers", str(workers), "--no-progress"]


def _holder_pid(folder):
    try:
        return json.loads((Path(folder) / LOCK_NAME).read_text() or "{}").get("pid")
    except (OSError, ValueError):
        return None


def _wait(cond, timeout=60.0, what=""):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        v = cond()
        if v:
            return v
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def _children(pid):
    kids = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as fh:
                    fields = fh.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid and fields[0] != "Z":
                kids.append(int(d))
    return kids


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _table_loads(out):
    t = pq.read_table(Path(out) / "sweep.parquet")
    return sorted(round(x) for x in t.column("load_kg").to_pylist() if x is not None)


# ----------------------------------------------------------------------------------------------
# finding 3: one sweep per table

def test_a_second_sweep_on_the_same_folder_is_refused(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "sw"
    a = subprocess.Popen(_sweep_argv(out, [10, 11, 12, 13, 14, 15]), env=_env(), cwd=tmp_path,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        _wait(lambda: _holder_pid(out) == a.pid, what="sweep A's lock")
        rc = main(["sweep", "--vary", "load_kg=20,21", "--duration", "0.3", "--settle", "0.05",
                   "--out", str(out), "--workers", "1", "--no-progress"])
        err = capsys.readouterr().err
        assert rc == 1 and "Traceback" not in err
        assert f"is in use by pid {a.pid}" in err and "bearing-cy sweep" in err
        assert a.wait(300) == 0
    finally:
        if a.poll() is None:
            a.kill()
            a.wait()
    assert _table_loads(out) == [10, 11, 12, 13, 14, 15]      # A's rows, all of them


def test_a_killed_sweeps_lock_is_stale_and_its_rows_are_kept(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "sw"
    a = subprocess.Popen(_sweep_argv(out, [10, 11, 12, 13, 14, 15, 16, 17]), env=_env(),
                         cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    journal = out / "sweep.parquet.journal.jsonl"
    _wait(lambda: journal.exists() and journal.read_text().count("\n") >= 2, what="2 rows")
    a.send_signal(signal.SIGKILL)
    a.wait(30)
    assert _holder_pid(out) == a.pid                        # the record is left behind
    rc = main(["sweep", "--vary", "load_kg=10,11,12,13,14,15,16,17", "--duration", "0.3",
               "--settle", "0.05", "--out", str(out), "--workers", "1", "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 0, err
    assert f"took over the lock of pid {a.pid}" in err and "no longer running" in err
    assert _table_loads(out) == [10, 11, 12, 13, 14, 15, 16, 17]


# ----------------------------------------------------------------------------------------------
# finding 8: typed tables

def test_a_badly_typed_case_is_a_failed_row_not_a_column_of_strings(tmp_path, monkeypatch):
    built = []
    real = api.make_integrator
    monkeypatch.setattr(api, "make_integrator", lambda *a, **k: built.append(1) or real(*a, **k))
    out = tmp_path / "t.parquet"
    cases = expand({"duration": 0.05, "settle": 0.02}, {"load_kg": [12, 32]},
                   [{"speed": "fast"}, {"rtol": 2.0}])
    rep = run_sweep(cases, out, workers=1, progress=False)
    assert len(built) == 2                                  # the two bad cases never ran
    t = pq.read_table(out)
    types = {f.name: f.type for f in t.schema}
    assert types["speed"] == pa.float64() and types["load_kg"] == pa.float64()
    assert types["ok"] == pa.bool_() and types["status"] == pa.int64()
    bad = [r for r in t.to_pylist() if not r["ok"]]
    assert len(bad) == 2 and all(r["speed"] is None for r in bad)
    assert {json.loads(r["params_json"]).get("speed") for r in bad} >= {"fast"}
    assert any("rtol" in r["message"] and "(0, 1)" in r["message"] for r in bad)
    # a later valid sweep keeps every type
    run_sweep(expand({"duration": 0.05, "settle": 0.02}, {"load_kg": [22]}), out, workers=1,
              progress=False)
    t2 = pq.read_table(out)
    assert t2.schema.field("speed").type == pa.float64() and t2.num_rows == 5
    assert np.isfinite([v for v in t2.column("speed").to_pylist() if v is not None]).all()


# ----------------------------------------------------------------------------------------------
# finding 10: clean ends of a sweep with pool workers

def _running_sweep(tmp_path, n=8):
    out = tmp_path / "sw"
    p = subprocess.Popen(_sweep_argv(out, range(10, 10 + n), workers=2, duration=1.0),
                         env=_env(), cwd=tmp_path, stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, text=True)
    workers = _wait(lambda: len(_children(p.pid)) >= 2 and _children(p.pid), what="workers")
    return p, workers, out


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc and PR_SET_PDEATHSIG")
def test_sigterm_of_a_sweep_ends_its_workers_and_flushes_the_table(tmp_path):
    p, workers, out = _running_sweep(tmp_path)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 143 and "terminated (SIGTERM)" in err and "Traceback" not in err
    _wait(lambda: not any(_alive(w) for w in workers), 30, "the workers to end")
    assert (out / "sweep.parquet").exists()                 # flushed on the way out
    assert _holder_pid(out) is None                         # and the lock released


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc and PR_SET_PDEATHSIG")
def test_sigkill_of_a_sweep_takes_its_workers_with_it(tmp_path):
    p, workers, out = _running_sweep(tmp_path)
    p.send_signal(signal.SIGKILL)
    p.wait(30)
    _wait(lambda: not any(_alive(w) for w in workers), 30, "the workers to die with it")
