"""Issue 24 (hardening, second round): every finding rebuilt as an attack of our own, each
answered by a clear refusal (exit status 2, no traceback, nothing written or followed) or a
correct, complete result.

=====================================================  ==========================================
finding                                                test
=====================================================  ==========================================
H1 planted links followed (summary.json, sweep.csv,    test_planted_links_in_an_output_folder_are_
lock file)                                             never_followed, tests/bearing_cy/plumbing/
                                                       test_output_sets.py
H2 an interrupted rerun mixes two runs                 test_an_interrupted_rerun_says_incomplete_
                                                       and_is_refused, test_a_killed_run_leaves_
                                                       an_incomplete_manifest
H3 sizes from the file's size, not its declaration     tests/bearing_cy/signals/test_declared_size
                                                       .py, test_analyze_refuses_by_declared_size
H4 low rpm / high fs (the boundary; the diagnosis      test_analyze_speed_and_rate_boundaries
itself: the diag branch)
M dataset index loses rows                             test_two_sweeps_share_a_dataset_index
M memory grows with the run                            tests/studies/test_flat_memory.py
M estimate ignores max_step                            test_the_cvode_estimate_honours_max_step
M --solver rk4 --dt 0 traceback                        test_cli_refusal[rk4 dt 0]
M --defect none --defect outer                         test_cli_refusal[none with a defect]
M leaked temporaries                                   test_a_rerun_removes_the_temporaries_a_
                                                       killed_run_left
M view --port P --grpc-port P                          test_cli_refusal[view same ports]
M --out D --stream-to D exits 1                        test_out_and_stream_to_may_be_one_folder
M journal {"case_id": X} replaces a row                test_a_journal_line_that_is_not_a_row_is_
                                                       refused
M absurd --fs accepted                                 test_analyze_speed_and_rate_boundaries
M Result.load checks shapes, not types                 test_result_load_checks_the_array_types
L tracebacks (deep TOML / journal line, empty          test_cli_refusal[...], test_scenario_from_
results.json, Scenario.from_json('[]'))                json_refuses_what_is_not_a_scenario
L silent acceptance (empty paths, --vary rpm=,,        test_cli_refusal[...]
repeated axis, --workers with --scheduler, rpm 1e12
in a file, datetime64, junk .rrd, --png x.pdf)
L misleading (closed pipe, 250-character names,        test_a_closed_pipe_exits_quietly, test_
--rrd OUT/signal.npz, --dataset = --out, loader        cli_refusal[...], tests/bearing_cy/
errors without the file)                               plumbing/test_output_sets.py, tests/
                                                       bearing_cy/signals/test_declared_size.py
=====================================================  ==========================================
"""
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from studies.cli import main

QUICK = ["--balls", "quasistatic", "--duration", "0.05", "--settle", "0.02", "--no-progress",
         "--no-figures", "--no-csv"]
SWEEP = ["sweep", "--balls", "quasistatic", "--duration", "0.03", "--settle", "0.01",
         "--workers", "1", "--no-progress"]


def _run(argv, capsys):
    try:
        rc = main(argv)
    except SystemExit as e:
        rc = e.code
    out, err = capsys.readouterr()
    assert "Traceback" not in err, err
    return rc, out, err


def _no_solver(monkeypatch):
    import solvers.api as api

    def must_not_run(*a, **k):
        raise AssertionError("the solver was reached before the input was refused")
    monkeypatch.setattr(api, "_integrate", must_not_run, raising=False)
    monkeypatch.setattr(api, "run_integrator", must_not_run, raising=False)


def _npz(path, n=24000, fs=12000.0, rpm=1797.0, **extra):
    x = np.random.default_rng(0).normal(size=n)
    np.savez(path, x=x, **({"fs": fs} if fs is not None else {}),
             **({"rpm": rpm} if rpm is not None else {}), **extra)
    return str(path)


def _rrd(tmp, head=b"RRF2"):
    (tmp / "r.rrd").write_bytes(head + b"\0" * 64)
    return "r.rrd"


# ---------------------------------------------------------------------------------- refusals
def _deep_toml(t):
    (t / "deep.toml").write_text("a = " + "[" * 3000 + "]" * 3000 + "\n")
    return ["sweep", "--config", "deep.toml", "--out", "sw"]


def _journal(t, line):
    (t / "sw").mkdir()
    (t / "sw" / ".bearing-cy").write_text('{"kind": "sweep", "version": 1}')
    (t / "sw" / "sweep.parquet.journal.jsonl").write_text(line + "\n")
    return SWEEP + ["--vary", "load_kg=10", "--out", "sw"]


def _results_json(t):
    (t / "rj").mkdir()
    (t / "rj" / "results.json").write_text('{"cases": []}')
    np.savez(t / "rj" / "spectra.npz", f=np.arange(3.0))
    return ["reproduce", "shah2019", "--report-only", "--out", "rj", "--no-progress"]


def _file_rpm(t):
    return ["analyze", _npz(t / "r.npz", rpm=1e12)]


def _datetime(t):
    np.save(t / "d.npy", np.arange(24000).astype("datetime64[s]"))
    return ["analyze", "d.npy", "--fs", "12000", "--rpm", "1797"]


CASES = [
    # (id, argv or builder, message parts)
    ("rk4 dt 0", ["simulate", "--solver", "rk4", "--dt", "0"] + QUICK, ["--dt (s) = 0",
                                                                         "accepted range"]),
    ("none with a defect", ["simulate", "--defect", "none", "--defect", "outer"] + QUICK,
     ["--defect none cannot be given with other defects"]),
    ("view same ports", lambda t: ["view", _rrd(t), "--web", "--port", "9311", "--grpc-port",
                                   "9311", "--no-browser"], ["--port and --grpc-port",
                                                             "two different ports"]),
    ("view junk rrd", lambda t: ["view", _rrd(t, b"junk")], ["not a Rerun recording"]),
    ("deep toml", _deep_toml, ["deep.toml", "nest too deeply"]),
    ("deep journal line", lambda t: _journal(t, "[" * 100000), ["journal.jsonl line 1",
                                                                "nests too deeply"]),
    ("journal case id only", lambda t: _journal(t, '{"case_id": "abc"}'),
     ["journal.jsonl line 1", "not a row", "abc"]),
    ("results.json no cases", _results_json, ["results.json", "no cases"]),
    ("empty --out", ["simulate", "--out", ""] + QUICK, ["--out is empty"]),
    ("empty --rrd", ["simulate", "--rrd", ""] + QUICK, ["--rrd is empty"]),
    ("empty --record", ["simulate", "--record", " "] + QUICK, ["--record is empty"]),
    ("empty sweep --out", SWEEP + ["--out", ""], ["--out is empty"]),
    ("vary no values", SWEEP + ["--vary", "rpm=,,", "--out", "sw"], ["--vary 'rpm=,,'",
                                                                     "no values"]),
    ("vary twice", SWEEP + ["--vary", "rpm=1000", "--vary", "rpm=1500", "--out", "sw"],
     ["--vary rpm is given twice"]),
    ("vary and legacy axis", SWEEP + ["--vary", "load_kg=1", "--loads-kg", "2", "--out", "sw"],
     ["--loads-kg and --vary load_kg"]),
    ("workers with scheduler", SWEEP + ["--scheduler", "tcp://127.0.0.1:1", "--out", "sw"],
     ["--workers is for local processes"]),
    ("dataset is out", SWEEP + ["--out", "sw", "--dataset", "sw"], ["--dataset and --out are "
                                                                    "the same folder"]),
    ("rpm 1e12 in a file", _file_rpm, ["the shaft speed stored in", "1000000000000",
                                       "accepted range [1, "]),
    ("datetime64 signal", _datetime, ["d.npy", "dates (datetime64)"]),
    ("png of another format", lambda t: ["analyze", _npz(t / "s.npz"), "--png", "x.pdf"],
     ["--png 'x.pdf'", "ending in .png"]),
    ("rrd over an output of --out", ["simulate", "--out", "o", "--rrd", "o/signal.npz"] + QUICK,
     ["--rrd 'o/signal.npz' is a file --out 'o' also writes"]),
    ("record is the manifest", ["simulate", "--out", "o", "--record", "o/run.json"] + QUICK,
     ["--record 'o/run.json' is a file --out 'o' also writes"]),
    ("rpm below what a bearing does", ["simulate", "--rpm", "0.5"] + QUICK,
     ["--rpm (rpm) = 0.5", "accepted range [1, "]),
]


@pytest.mark.parametrize("case, argv, parts", CASES, ids=[c[0] for c in CASES])
def test_cli_refusal(case, argv, parts, tmp_path, capsys, monkeypatch):
    _no_solver(monkeypatch)
    if callable(argv):
        argv = argv(tmp_path)
    before = sorted(os.listdir(tmp_path))
    rc, out, err = _run(argv, capsys)
    assert rc == 2, err
    for p in parts:
        assert p in err, f"{p!r} not in {err!r}"
    if case not in ("deep journal line", "journal case id only", "results.json no cases"):
        assert sorted(os.listdir(tmp_path)) == before, "a refused command wrote something"


def test_a_journal_line_that_is_not_a_row_is_refused_and_the_row_kept(tmp_path, capsys):
    import pyarrow.parquet as pq
    argv = SWEEP + ["--vary", "load_kg=10", "--out", "sw"]
    assert _run(argv, capsys)[0] == 0
    row = pq.read_table("sw/sweep.parquet").to_pylist()[0]
    with open("sw/sweep.parquet.journal.jsonl", "w") as fh:
        fh.write(json.dumps({"case_id": row["case_id"]}) + "\n")
    rc, _, err = _run(argv, capsys)
    assert rc == 2 and "not a row" in err
    assert json.dumps(pq.read_table("sw/sweep.parquet").to_pylist()[0]) == json.dumps(row)


def test_scenario_from_json_refuses_what_is_not_a_scenario():
    from bearing_cy.scenario import Scenario
    for text, part in (("[]", "got a list"), ("{}", "no field"), ("[" * 100000, "not valid")):
        with pytest.raises(ValueError, match=part):
            Scenario.from_json(text)
    s = Scenario()
    assert Scenario.from_json(s.to_json()) == s


def test_a_closed_pipe_exits_quietly(capsys, monkeypatch):
    class Closed:
        def write(self, s):
            raise BrokenPipeError(32, "Broken pipe")

        def flush(self):
            raise BrokenPipeError(32, "Broken pipe")

        def fileno(self):
            return os.open(os.devnull, os.O_WRONLY)
    monkeypatch.setattr(sys, "stdout", Closed())
    rc = main(["describe"])
    err = capsys.readouterr().err
    assert rc == 128 + signal.SIGPIPE and "Broken pipe" not in err and "Traceback" not in err


# ---------------------------------------------------------------------------------- H1 links
def test_planted_links_in_an_output_folder_are_never_followed(tmp_path, capsys):
    victim = tmp_path / "victim"
    victim.write_text("precious")
    assert _run(["simulate", "--out", "o"] + QUICK, capsys)[0] == 0
    os.unlink("o/summary.json")
    os.symlink("../victim", "o/summary.json")
    # (a rerun into the folder, --overwrite: the link is refused all the same)
    rc, _, err = _run(["simulate", "--out", "o", "--overwrite"] + QUICK, capsys)
    assert rc == 2 and "symbolic link" in err and "summary.json" in err
    assert victim.read_text() == "precious"
    # the sweep's table, csv and lock file
    assert _run(SWEEP + ["--vary", "load_kg=10", "--out", "sw", "--csv"], capsys)[0] == 0
    for name in ("sweep.csv", ".bearing-cy.lock"):
        if os.path.lexists(f"sw/{name}"):
            os.unlink(f"sw/{name}")
        os.symlink("../victim", f"sw/{name}")
        rc, _, err = _run(SWEEP + ["--vary", "load_kg=10,11", "--out", "sw", "--csv"], capsys)
        assert rc == 2 and "symbolic link" in err, err
        assert victim.read_text() == "precious"
        os.unlink(f"sw/{name}")


# ---------------------------------------------------------------------------------- H2 sets
def test_an_interrupted_rerun_says_incomplete_and_is_refused(tmp_path, capsys, monkeypatch):
    from bearing_cy.plumbing.output import IncompleteOutputError
    from solvers import Result
    import solvers.result as result_mod
    assert _run(["simulate", "--out", "o", "--rpm", "1500", "--rrd", "o/run.rrd"] + QUICK,
                capsys)[0] == 0
    doc = json.load(open("o/run.json"))
    assert doc["complete"] is True and {"summary.json", "signal.npz", "result.npz"} <= \
        set(doc["files"])
    real_save = result_mod.Result.save

    def stopped(self, path, *a, **k):           # Ctrl-C while result.npz is written
        raise KeyboardInterrupt
    monkeypatch.setattr(result_mod.Result, "save", stopped)
    rc, _, _ = _run(["simulate", "--out", "o", "--rpm", "1000", "--rrd", "o/run.rrd",
                     "--overwrite"] + QUICK, capsys)
    assert rc == 130
    monkeypatch.setattr(result_mod.Result, "save", real_save)
    assert json.load(open("o/run.json"))["complete"] is False
    # summary.json is at 1000 rpm, result.npz still at 1500: every reader refuses the set
    with pytest.raises(IncompleteOutputError, match="incomplete"):
        Result.load("o/result.npz")
    for argv in (["analyze", "o/signal.npz"], ["view", "o/run.rrd"]):
        rc, _, err = _run(argv, capsys)
        assert rc == 2 and "incomplete set" in err, err
    # a complete rerun makes it whole again
    assert _run(["simulate", "--out", "o", "--rpm", "1000", "--overwrite"] + QUICK,
                capsys)[0] == 0
    assert json.load(open("o/run.json"))["complete"] is True
    assert abs(Result.load("o/result.npz").scenario.speed * 60 / (2 * np.pi) - 1000) < 1e-9


def test_a_killed_run_leaves_an_incomplete_manifest(tmp_path):
    # killed at once after the set was opened: the folder says it is incomplete
    cmd = [sys.executable, "-m", "studies.cli", "simulate", "--out", "o", "--balls",
           "quasistatic", "--duration", "5", "--settle", "0", "--no-progress", "--no-figures",
           "--no-csv"]
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    try:
        while not os.path.exists("o/run.json") and p.poll() is None:
            assert time.monotonic() < deadline, "run.json never appeared"
            time.sleep(0.02)
        p.kill()
    finally:
        p.wait(60)
    assert json.load(open("o/run.json"))["complete"] is False


def test_a_rerun_removes_the_temporaries_a_killed_run_left(tmp_path, capsys):
    assert _run(["simulate", "--out", "o", "--stream-to", "s"] + QUICK, capsys)[0] == 0
    left = {"o": ".signal.npz.k1ll3d99.tmp.npz", "s": ".y.npy.k1ll3d99.tmp"}
    for d, n in left.items():
        with open(os.path.join(d, n), "wb") as fh:
            fh.write(b"\0" * 4096)
    assert _run(["simulate", "--out", "o", "--stream-to", "s", "--overwrite"] + QUICK,
                capsys)[0] == 0
    for d, n in left.items():
        assert not os.path.exists(os.path.join(d, n))
        assert not [x for x in os.listdir(d) if ".tmp" in x]


def test_out_and_stream_to_may_be_one_folder(tmp_path, capsys):
    from solvers import Result
    for again in ([], ["--overwrite"]):                   # a rerun into it too
        rc, _, err = _run(["simulate", "--out", "D", "--stream-to", "D"] + again + QUICK,
                          capsys)
        assert rc == 0, err
    doc = json.load(open("D/run.json"))
    assert doc["complete"] is True and {"t.npy", "meta.json", "summary.json"} <= set(doc["files"])
    r = Result.load("D")
    # the streamed run's whole record: 0.05 s kept at the output rate
    assert r.t.shape[0] == round(0.05 * r.fs)
    assert r.t[0] >= 0.02 and r.t[-1] == pytest.approx(0.07, abs=2.0 / r.fs)


# ---------------------------------------------------------------------------------- H3 H4
def test_analyze_refuses_by_declared_size(tmp_path, capsys):
    import io
    import zipfile
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": "<f8", "fortran_order": False,
                                               "shape": (300_000_000,)})
    with zipfile.ZipFile("b.npz", "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("x.npy", buf.getvalue())
    rc, _, err = _run(["analyze", "b.npz", "--fs", "12000", "--rpm", "1797"], capsys)
    assert rc == 2 and "3e+08 samples, from its .npz member headers" in err and \
        "--allow-large" in err


def test_analyze_speed_and_rate_boundaries(tmp_path, capsys):
    rec = _npz(tmp_path / "r12k.npz")                        # 2 s at 12 kHz, 1797 rpm
    bare = tmp_path / "bare.npy"
    np.save(bare, np.random.default_rng(0).normal(size=24000))
    rows = [
        (["analyze", rec, "--fs", "100"], ["--fs (Hz) = 100 contradicts", "12000 Hz"]),
        (["analyze", rec, "--fs", "1e7"], ["--fs (Hz) = 1e+07 contradicts"]),
        (["analyze", str(bare), "--fs", "100", "--rpm", "1797"], ["--fs (Hz) = 100 is too low",
                                                                  "1797 rpm"]),
        (["analyze", str(bare), "--fs", "1e7", "--rpm", "1797"], ["the record", "too short"]),
        (["analyze", rec, "--rpm", "2"], ["too short for --rpm = 2 rpm", "periods"]),
        (["analyze", rec, "--rpm", "1e-6"], ["--rpm (rpm) = 1e-06", "accepted range [1, "]),
    ]
    for argv, parts in rows:
        rc, _, err = _run(argv, capsys)
        assert rc == 2, (argv, err)
        for p in parts:
            assert p in err, (argv, p, err)
    # the file's own rate, stated again, is accepted; a CWRU name gives its rate
    assert _run(["analyze", rec, "--fs", "12000", "--json"], capsys)[0] == 0
    from bearing_cy.signals.readers import fs_in_name
    assert fs_in_name("12k_Drive_End_IR007_1_106.mat") == 12000.0
    assert fs_in_name("48k_Drive_End_B007_0_122.mat") == 48000.0
    assert fs_in_name("97.mat") is None


# ---------------------------------------------------------------------------------- mediums
def test_two_sweeps_share_a_dataset_index(tmp_path, capsys):
    import pyarrow.parquet as pq
    ds = ["--dataset", "ds", "--dataset-rate", "20000", "--window", "256"]
    assert _run(SWEEP + ["--vary", "load_kg=10,20,30", "--out", "a"] + ds, capsys)[0] == 0
    assert len(pq.read_table("ds/index.parquet")) == 3
    assert _run(SWEEP + ["--vary", "load_kg=40", "--out", "b"] + ds, capsys)[0] == 0
    rows = pq.read_table("ds/index.parquet").to_pylist()
    assert len(rows) == 4 and len({r["case_id"] for r in rows}) == 4
    # a sweep holding the dataset's lock keeps a second one out
    from bearing_cy.plumbing.output import OutputLock
    with OutputLock("ds", "another sweep"):
        rc, _, err = _run(SWEEP + ["--vary", "load_kg=50", "--out", "c"] + ds, capsys)
    assert rc != 0 and "in use by" in err
    assert len(pq.read_table("ds/index.parquet")) == 4


def test_the_cvode_estimate_honours_max_step(tmp_path, capsys):
    from bearing_cy import Scenario
    from solvers.cost import estimate_run
    s = Scenario()
    base = estimate_run(s, "cvode", duration=100, settle=0.2, output_rate=20000.0)
    c = estimate_run(s, "cvode", duration=100, settle=0.2, output_rate=20000.0, max_step=1e-9)
    assert base.steps == pytest.approx(1e5 * 100.2)
    assert c.steps >= 100.2 / 1e-9 * (1 - 1e-9)
    for off in (0.0, float("inf")):                        # no bound: the measured rate
        assert estimate_run(s, "cvode", duration=1, settle=0, output_rate=2e4,
                            max_step=off).steps == pytest.approx(1e5)
    t0 = time.monotonic()
    rc, out, err = _run(SWEEP + ["--vary", "max_step=1e-9", "--max-steps", "1000000000",
                                 "--duration", "100", "--out", "sw"], capsys)
    assert rc == 3 and "TooLargeError" in out
    import pyarrow.parquet as pq
    row = pq.read_table("sw/sweep.parquet").to_pylist()[0]
    assert not row["ok"] and "max_step" in row["message"] and "1e+11" in row["message"]


def test_result_load_checks_the_array_types(tmp_path):
    from solvers import Result, simulate
    from bearing_cy import Options, Scenario
    r = simulate(Scenario(options=Options(balls="quasistatic")), duration=0.01, settle=0.0)
    r.save("r.npz")
    with np.load("r.npz", allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    for k, bad in (("t", arrays["t"].astype(np.int16)), ("y", arrays["y"].astype(str))):
        np.savez("bad.npz", **{**arrays, k: bad})
        with pytest.raises(ValueError, match=f"{k} is of type"):
            Result.load("bad.npz")
    assert Result.load("r.npz").t.dtype == np.float64
