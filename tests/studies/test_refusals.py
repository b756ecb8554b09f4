"""Every case of issue 14's findings 9-13 (and the refusals of 4-7): a clear error naming the
input, the right exit code, no traceback, and nothing run or written before it.

One row per case, in the style of tests/bearing_cy/plumbing/test_validate.py: the CLI rows run
``studies.cli.main`` in this process with the integrators made unbuildable (a row that reaches
the solver fails), the API rows call the function directly."""
import json
import math
import os
import stat

import numpy as np
import pytest

import solvers.api as api
from bearing_cy import Options, Scenario, preset
from studies.cli import main

ABSENT = object()


def _mat_text(tmp):
    (tmp / "text.mat").write_text("hello, I am not a MATLAB file\n")
    return ["analyze", "text.mat", "--fs", "12000", "--rpm", "1797"]


def _mat_empty(tmp):
    (tmp / "empty.mat").write_bytes(b"")
    return ["analyze", "empty.mat", "--fs", "12000", "--rpm", "1797"]


def _mat_complex(tmp):
    from scipy.io import savemat
    x = np.random.default_rng(1).normal(size=4000)
    savemat(tmp / "c.mat", {"X097_DE_time": (x + 1j * x)[:, None], "X097RPM": [[1797.0]]})
    return ["analyze", "c.mat", "--fs", "12000"]


def _csv(tmp, name="s.csv"):
    np.savetxt(tmp / name, np.random.default_rng(0).normal(size=20000))
    return name


def _link_to_zero(tmp):
    os.symlink("/dev/zero", tmp / "z.csv")
    return ["analyze", "z.csv", "--fs", "12000", "--rpm", "1797"]


def _journal(tmp, text):
    (tmp / "sw").mkdir()
    (tmp / "sw" / ".bearing-cy").write_text('{"kind": "sweep", "version": 1}')
    (tmp / "sw" / "sweep.parquet.journal.jsonl").write_bytes(text)
    return ["sweep", "--vary", "load_kg=10", "--duration", "0.02", "--settle", "0", "--out",
            "sw", "--workers", "1", "--no-progress"]


def _foreign_parquet(tmp, overwrite):
    import pyarrow as pa
    import pyarrow.parquet as pq
    (tmp / "sw").mkdir()
    pq.write_table(pa.table({"x": [1, 2]}), tmp / "sw" / "sweep.parquet")
    return ["sweep", "--vary", "load_kg=10", "--duration", "0.02", "--settle", "0", "--out",
            "sw", "--workers", "1", "--no-progress"] + (["--overwrite"] if overwrite else [])


def _old_typed_table(tmp):
    """A table written before the schema: one bad case turned `speed` into strings."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    (tmp / "sw").mkdir()
    (tmp / "sw" / ".bearing-cy").write_text('{"kind": "sweep", "version": 1}')
    pq.write_table(pa.table({"case_id": ["a", "b"], "ok": [True, False],
                             "speed": ["157.07963267948966", "fast"]}),
                   tmp / "sw" / "sweep.parquet")
    return ["sweep", "--vary", "load_kg=10", "--duration", "0.02", "--settle", "0", "--out",
            "sw", "--workers", "1", "--no-progress"]


def _report(tmp):
    (tmp / "rep").mkdir()
    (tmp / "rep" / "results.json").write_text('{"cases": [\n')
    np.savez(tmp / "rep" / "spectra.npz", f=np.zeros(3))
    return ["reproduce", "shah2019", "--report-only", "--out", "rep", "--overwrite"]


def _toml(tmp):
    (tmp / "bad.toml").write_text("[grid]\nload_kg = [1, 2\n")
    return ["sweep", "--config", "bad.toml", "--out", "swt", "--no-progress"]


def _huge_toml(tmp):
    axes = "\n".join(f"a{i} = [{', '.join(str(v) for v in range(30))}]" for i in range(6))
    (tmp / "huge.toml").write_text("[grid]\n" + axes.replace("a0", "load_kg")
                                   .replace("a1", "width_mm").replace("a2", "rpm")
                                   .replace("a3", "depth_mm").replace("a4", "angle_deg")
                                   .replace("a5", "unbalance_gmm") + "\n")
    return ["sweep", "--config", "huge.toml", "--out", "swh", "--no-progress"]


def _sweep(*extra):
    return lambda tmp: ["sweep", "--vary", "load_kg=10", "--duration", "0.02", "--settle", "0",
                        "--out", "swx", "--no-progress", *extra]


def _analyze(*extra):
    return lambda tmp: ["analyze", _csv(tmp), "--rpm", "1797", *extra]


SIM = ["simulate", "--settle", "0", "--no-progress"]

# (id, argv or setup(tmp) -> argv, exit code, substrings of stderr, what must not exist after)
CLI = [
    # --- finding 11: tracebacks that are now clear errors
    ("mat text", _mat_text, 2, ["text.mat", "not a MATLAB .mat file"], None),
    ("mat 0 bytes", _mat_empty, 2, ["empty.mat", "empty (0 bytes)"], None),
    ("journal {}", lambda t: _journal(t, b"{}\n"), 2,
     ["journal.jsonl line 1", "not a row", "case_id"], "sw/sweep.parquet"),
    ("journal binary", lambda t: _journal(t, b"\xff\xfe\x00garbage\n"), 2,
     ["sweep.parquet.journal.jsonl", "not a journal"], "sw/sweep.parquet"),
    ("foreign parquet, folder", lambda t: _foreign_parquet(t, False), 2,
     ["--out", "not empty", "sweep.parquet", "--overwrite"], "sw/.bearing-cy"),
    ("foreign parquet, --overwrite", lambda t: _foreign_parquet(t, True), 2,
     ["sweep.parquet is not a bearing-cy sweep table", "no case_id"], None),
    ("report-only bad json", _report, 2, ["results.json is not valid JSON", "line 2"], None),
    # --- finding 8: a table of the old, guessed types is refused on resume
    ("old string-typed table", _old_typed_table, 2,
     ["sweep.parquet: column types differ", "speed is string, expected float64"], None),
    # --- finding 12: validation before the expensive part (the integrators cannot be built)
    ("output-rate 1e7", SIM + ["--duration", "0.01", "--output-rate", "1e7"], 2,
     ["--output-rate", "1e+07", "1000 Hz instrument cannot be decimated to"], None),
    ("duration 0.001", SIM + ["--duration", "0.001"], 2,
     ["--duration (s) = 0.001", "1 sample(s) at the 1000 Hz instrument",
      "accepted range [0.008, 10000]"], None),
    ("fs-instrument 0", _sweep("--fs-instrument", "0"), 2,
     ["--fs-instrument (Hz) = 0", "accepted range (0, 1e+07]"], "swx"),
    ("fs-instrument nan", _sweep("--fs-instrument", "nan"), 2,
     ["--fs-instrument (Hz)", "finite"], "swx"),
    ("fs-instrument 1e9", _sweep("--fs-instrument", "1e9"), 2,
     ["--fs-instrument (Hz)", "out of range", "accepted range (0, 1e+07]"], "swx"),
    # --- finding 13: poor messages and silent acceptance
    ("fs 1e300", _analyze("--fs", "1e300"), 2, ["--fs (Hz) = 1e+300", "accepted range"], None),
    ("band 1e-9..1e-8", _analyze("--fs", "12000", "--band-hz", "1e-9", "1e-8"), 2,
     ["--band-hz (Hz) = (1e-09, 1e-08)", "fs/N", "[0.6, 6000)"], None),
    ("workers 0", _sweep("--workers", "0"), 2, ["--workers (processes) = 0",
                                                  "accepted range [1, 4096]"], "swx"),
    ("workers -1", _sweep("--workers", "-1"), 2, ["--workers (processes) = -1"], "swx"),
    ("toml error names the file", _toml, 2, ["bad.toml", "not a valid TOML file"], "swt"),
    ("rpm range in rpm", ["describe", "--rpm", "1e6"], 2,
     ["--rpm (rpm) = 1e+06", "accepted range [1, 95492.97]"], None),
    ("link to /dev/zero", _link_to_zero, 2, ["z.csv", "/dev/zero", "not a regular file"], None),
    ("complex mat", _mat_complex, 2, ["c.mat", "complex"], None),
    ("harmonics 0", _sweep("--harmonics", "0"), 2, ["--harmonics = 0",
                                                     "accepted range [1, 50]"], "swx"),
    ("top -11", _analyze("--fs", "12000", "--top", "-11"), 2,
     ["--top (rows) = -11", "accepted range [0, 10000]"], None),
    ("max-cases -1", _sweep("--max-cases", "-1"), 2, ["--max-cases (cases) = -1"], "swx"),
    ("window 1e8", _sweep("--dataset", "ds", "--window", "100000000"), 2,
     ["dataset window (samples) = 100000000", "[1, 4194304]"], "ds"),
    # --- findings 4-6: refused up front with the number and the limit
    ("rpm 1e-6 is below what a bearing does", SIM + ["--rpm", "1e-6", "--duration", "0.05"],
     2, ["--rpm (rpm) = 1e-06", "accepted range [1, 95492.97]"], None),
    ("rpm 1e-6 at an explicit 20 kHz", SIM + ["--rpm", "1e-6", "--duration", "0.05",
                                             "--output-rate", "20000"], 2,
     ["--rpm (rpm) = 1e-06", "accepted range [1, "], None),
    ("1e11 samples", SIM + ["--duration", "10000", "--output-rate", "1e7"], 2,
     ["the output (--duration * --output-rate) is 1e+11 samples", "limit is 1e+09",
      "--allow-large"], None),
    ("rk4 dt 1e-15", SIM + ["--solver", "rk4", "--dt", "1e-15", "--duration", "0.05"], 2,
     ["RK4 steps", "5e+13 steps", "limit is 2e+08 steps"], None),
    ("settle 10000", ["simulate", "--settle", "10000", "--duration", "0.05", "--no-progress"],
     2, ["cvode steps", "1e+09 steps", "limit is 2e+08 steps"], None),
    ("grid of 7e8 cases", _huge_toml, 2, ["huge.toml", "7.29e+08 cases", "limit is 1e+04"],
     "swh"),
    # --- finding 7: below the output-rate floor
    ("output-rate 1500", SIM + ["--duration", "0.05", "--output-rate", "1500"], 2,
     ["--output-rate (Hz) = 1500", "alias-free floor", "16472.8"], None),
    # --- finding 1: the user's folders
    ("stream-to a file", lambda t: (t / "afile").write_text("x") and
     SIM + ["--duration", "0.01", "--stream-to", "afile"], 2, ["--stream-to", "is a file"], None),
]


def _must_not_run(*a, **k):
    raise AssertionError("the solver was reached before the input was refused")


@pytest.mark.parametrize("make, rc, parts, absent", [r[1:] for r in CLI], ids=[r[0] for r in CLI])
def test_cli_refusal(make, rc, parts, absent, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(api, "make_integrator", _must_not_run)
    argv = make(tmp_path) if callable(make) else list(make)
    try:
        got = main(argv)
    except SystemExit as e:               # argparse's own usage errors
        got = e.code
    err = capsys.readouterr().err
    assert "Traceback" not in err and "AssertionError" not in err, err
    assert got == rc, err
    for p in parts:
        assert p in err, f"{p!r} not in {err!r}"
    if absent is not None:
        assert not (tmp_path / absent).exists(), f"{absent} was written"


def _bad_ball_count(tmp):
    from solvers import simulate
    r = simulate(duration=0.01, settle=0.0)
    r.save(tmp / "r.npz")
    z = dict(np.load(tmp / "r.npz"))
    z["f_in"], z["f_out"] = z["f_in"][:, :5], z["f_out"][:, :5]
    np.savez(tmp / "bad.npz", **z)
    return tmp / "bad.npz"


def _load(path_of):
    def run(tmp):
        from solvers import Result
        return Result.load(path_of(tmp))
    return run


def _not_npz(tmp):
    (tmp / "x.npz").write_text("not a zip")
    return tmp / "x.npz"


def _incomplete_run_folder(tmp):
    (tmp / "run").mkdir()
    (tmp / "run" / "t.npy").write_bytes(b"")
    return tmp / "run"


B = preset("shah2019")

# (id, call(tmp), exception, substrings)
API = [
    # --- finding 9: a Result that does not fit its scenario is refused, not misread
    ("Result.load ball count", _load(_bad_ball_count), ValueError,
     ["bad.npz", "f_in has shape (200, 5)", "8 balls", "needs (200, 8)"]),
    ("Result.load not a zip", _load(_not_npz), ValueError, ["x.npz", "not a saved Result"]),
    ("Result.load incomplete folder", _load(_incomplete_run_folder), ValueError,
     ["not a complete run folder", "meta.json"]),
    # --- finding 13: a groove radius a hair above d/2
    ("groove radius", lambda t: Scenario(bearing=B.with_(r_i=B.d / 2 * (1 + 1e-9))).contacts(),
     ValueError, ["bearing.r_i (m)", "too close to the ball radius", "accepted range"]),
    ("max_workers", lambda t: __import__("studies.jobs").jobs.make_executor(0), ValueError,
     ["workers (processes) = 0", "accepted range [1, 4096]"]),
]


@pytest.mark.parametrize("call, exc, parts", [r[1:] for r in API], ids=[r[0] for r in API])
def test_api_refusal(call, exc, parts, tmp_path):
    with pytest.raises(exc) as e:
        call(tmp_path)
    for p in parts:
        assert p in str(e.value), f"{p!r} not in {str(e.value)!r}"


def test_numpy_booleans_are_booleans_like_numpy_floats_are_reals():
    """Finding 13: np.bool_ was refused where np.float32 was accepted."""
    o = Options(weights=np.bool_(False), centrifugal=np.bool_(True))
    assert o.weights is False or o.weights == False  # noqa: E712 - numpy's False
    assert Scenario(speed=np.float32(100.0), options=o).speed == pytest.approx(100.0)


def test_a_memory_error_is_a_clear_exit_1(monkeypatch, capsys):
    """Finding 11: a MemoryError (none is left that the limits let through) ends without a
    traceback."""
    import studies.cli as cli
    monkeypatch.setattr(cli, "_dispatch", lambda a: (_ for _ in ()).throw(MemoryError()))
    assert main(["describe"]) == 1
    err = capsys.readouterr().err
    assert "out of memory" in err and "Traceback" not in err


def test_a_recording_past_a_file_size_limit_is_a_clear_exit_1(tmp_path):
    """Finding 11: under ``ulimit -f`` rerun's writer thread dies ("File-writer thread shut
    down prematurely"); the CLI says the recording could not be written and leaves no file."""
    pytest.importorskip("rerun")
    import resource
    import subprocess
    import sys
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (200_000, 200_000))

    p = subprocess.run([sys.executable, "-m", "studies.cli", "simulate", "--duration", "0.3",
                        "--settle", "0", "--rrd", "x.rrd", "--no-progress"], cwd=tmp_path,
                       preexec_fn=limit, capture_output=True, text=True, timeout=300,
                       env={**os.environ, "PYTHONPATH": root, "MPLBACKEND": "Agg"})
    assert p.returncode == 1 and "Traceback" not in p.stderr
    assert "the recording could not be written" in p.stderr and "x.rrd" in p.stderr
    assert os.listdir(tmp_path) == []


def test_every_refusal_is_distinct():
    assert len({r[0] for r in CLI}) == len(CLI) >= 30
    assert len({r[0] for r in API}) == len(API)
