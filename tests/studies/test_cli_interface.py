"""The command line as a user meets it: --version, one progress bar over the whole job (quiet
when stderr is not a terminal), --no-figures / --no-csv, the CSV written exactly."""
import os
import pty
import re
import subprocess
import sys
import tomllib

import numpy as np
import pytest

from studies.cli import main

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_version_is_the_package_version_and_says_which_checkout():
    import bearing_cy
    p = subprocess.run([sys.executable, "-m", "studies.cli", "--version"], capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 0
    m = re.fullmatch(r"bearing-cy (\S+) \(Python (\S+), (.+)\)\n", p.stdout)
    assert m, p.stdout
    assert m.group(1) == bearing_cy.__version__
    assert re.fullmatch(r"\d+\.\d+\.\d+", m.group(1))
    assert m.group(2) == ".".join(map(str, sys.version_info[:3]))
    assert m.group(3) == os.path.dirname(bearing_cy.__file__)
    # the version is stated once: pyproject reads it from bearing_cy.__version__
    with open(os.path.join(ROOT, "pyproject.toml"), "rb") as fh:
        proj = tomllib.load(fh)
    assert "version" in proj["project"]["dynamic"] and "version" not in proj["project"]
    assert proj["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "bearing_cy.__version__"}


def test_no_figures_and_no_csv(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", "--duration", "0.05", "--settle", "0", "--out", str(out),
                 "--no-figures", "--no-csv", "--no-progress"]) == 0
    # (the folder's .bearing-cy marker aside: it says the folder is ours)
    assert sorted(n for n in os.listdir(out) if n[0] != ".") == [
        "result.npz", "run.json", "run.toml", "signal.npz", "summary.json"]
    assert "wrote summary.json, run.toml, signal.npz, result.npz to" in capsys.readouterr().out
    out2 = tmp_path / "run2"
    assert main(["simulate", "--duration", "0.05", "--settle", "0", "--out", str(out2),
                 "--no-figures", "--no-progress"]) == 0
    assert sorted(n for n in os.listdir(out2) if n[0] != ".") == [
        "result.npz", "run.json", "run.toml", "signal.csv", "signal.npz", "summary.json"]


def test_signal_csv_round_trips_exactly(tmp_path):
    from solvers import Result
    out = tmp_path / "run"
    assert main(["simulate", "--duration", "0.05", "--settle", "0.01", "--out", str(out),
                 "--no-figures", "--no-progress"]) == 0
    with open(out / "signal.csv") as fh:
        assert fh.readline().strip() == "t_s,x_h_m,v_h_m_s,a_h_m_s2"
    csv = np.loadtxt(out / "signal.csv", delimiter=",", skiprows=1)
    r = Result.load(out / "result.npz")
    np.testing.assert_array_equal(csv, np.column_stack([r.t, r.x_h, r.v_h, r.a_h]))


def test_one_bar_covers_the_run_the_files_and_the_figures(tmp_path, monkeypatch, capsys):
    import solvers.progress as P
    seen = []
    stage = P.Progress.stage

    def record(self, label):
        seen.append((label, self.n / self.total))
        return stage(self, label)

    monkeypatch.setattr(P.Progress, "stage", record)
    monkeypatch.setattr(P, "wanted", lambda progress: True if progress is None else progress)
    assert main(["simulate", "--duration", "0.05", "--settle", "0.01",
                 "--out", str(tmp_path / "run")]) == 0
    labels = [s for s, _ in seen]
    files = ["summary.json", "run.toml", "signal.npz", "signal.csv", "result.npz", "velocity_spectrum.png",
             "envelope_spectrum.png", "housing_velocity.png", "ball_load_polar.png",
             "diagnosis.png"]
    assert labels[0] == "cvode" and labels[-1] == "done"
    assert [s for s in labels if s.startswith("writing ")] == [f"writing {f}" for f in files]
    frac = dict(seen)
    # the run fills its share, then each file moves the bar on; full only when all are written
    assert 0 < frac["writing summary.json"] < frac["writing velocity_spectrum.png"] \
        < frac["writing diagnosis.png"] < 1.0
    assert frac["done"] == pytest.approx(1.0)
    err = capsys.readouterr().err
    assert "done: 100.0%" in err


def _run_with_tty_stderr(args, timeout=300):
    """Run the CLI with stderr on a pseudo-terminal; return (returncode, what the terminal
    received)."""
    master, slave = pty.openpty()
    try:
        p = subprocess.Popen([sys.executable, "-m", "studies.cli", *args], stdin=subprocess.DEVNULL,
                             stdout=subprocess.PIPE, stderr=slave)
    finally:
        os.close(slave)
    chunks = []
    try:
        while True:
            try:
                data = os.read(master, 65536)
            except OSError:          # EIO: the child closed the terminal
                break
            if not data:
                break
            chunks.append(data)
        p.wait(timeout=timeout)
    finally:
        os.close(master)
        if p.poll() is None:
            p.kill()
            p.wait()
    p.stdout.close()
    return p.returncode, b"".join(chunks).decode(errors="replace")


def test_bar_on_a_terminal_and_quiet_otherwise_or_when_asked(tmp_path):
    args = ["simulate", "--duration", "0.05", "--settle", "0.01", "--no-figures"]
    rc, tty = _run_with_tty_stderr(args + ["--out", str(tmp_path / "a")])
    assert rc == 0 and "done: 100.0%" in tty, tty
    rc, tty = _run_with_tty_stderr(args + ["--out", str(tmp_path / "b"), "--no-progress"])
    assert rc == 0 and "%|" not in tty, tty
    p = subprocess.run([sys.executable, "-m", "studies.cli", *args, "--out", str(tmp_path / "c")],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0 and p.stderr == "", p.stderr     # stderr not a terminal: quiet
