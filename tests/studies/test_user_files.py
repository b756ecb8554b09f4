"""Nothing a user owns is deleted or replaced by the CLI (issue 14, findings 1 and 2): the
attacks of the trial, run through ``studies.cli.main`` in a temporary folder. Device nodes are
private copies (mknod; skipped without the privilege), never the system's."""
import os
import stat

import numpy as np
import pytest

from solvers import Result
from studies.cli import main
from tests.conftest import char_device

RUN = ["simulate", "--duration", "0.02", "--settle", "0", "--no-progress"]


def _precious(tmp_path):
    d = tmp_path / "precious"
    (d / "sub").mkdir(parents=True)
    (d / "thesis.txt").write_text("x")
    os.chmod(d, 0o755)
    return d


@pytest.mark.parametrize("flag", ["--stream-to", "--out"])
def test_a_foreign_folder_is_refused_untouched(flag, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    d = _precious(tmp_path)
    assert main(RUN + [flag, "precious"]) == 2
    err = capsys.readouterr().err
    assert flag in err and "not empty" in err and "--overwrite" in err and "Traceback" not in err
    assert sorted(os.listdir(d)) == ["sub", "thesis.txt"] and (d / "thesis.txt").read_text() == "x"
    assert stat.S_IMODE(d.stat().st_mode) == 0o755


def test_overwrite_adds_our_files_and_keeps_the_users(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    d = _precious(tmp_path)
    assert main(RUN + ["--stream-to", "precious", "--overwrite"]) == 0
    names = set(os.listdir(d))
    assert {"sub", "thesis.txt", "t.npy", "y.npy", "meta.json"} <= names
    assert (d / "thesis.txt").read_text() == "x" and stat.S_IMODE(d.stat().st_mode) == 0o755
    assert Result.load(d).t.shape == (400,)
    # ours now: a second run replaces its own files without --overwrite, and a file the user
    # put into the run folder meanwhile stays
    (d / "notes.md").write_text("mine")
    assert main(RUN + ["--stream-to", "precious", "--duration", "0.03"]) == 0
    assert Result.load(d).t.shape == (600,) and (d / "notes.md").read_text() == "mine"
    assert not [n for n in os.listdir(d) if n.endswith((".tmp", ".old"))]


def test_stream_to_dot(tmp_path, monkeypatch, capsys):
    work = tmp_path / "work"
    work.mkdir()
    (work / "data.csv").write_text("1\n")
    monkeypatch.chdir(work)
    assert main(RUN + ["--stream-to", "."]) == 2           # not empty, not ours
    assert "'.'" in capsys.readouterr().err and os.listdir(work) == ["data.csv"]
    assert not list(tmp_path.glob("*.old"))
    empty = tmp_path / "empty"
    empty.mkdir()
    monkeypatch.chdir(empty)
    assert main(RUN + ["--stream-to", "."]) == 0           # an empty folder is adopted
    assert Result.load(".").t.shape == (400,) and not list(tmp_path.glob(".*.old"))


def test_a_file_is_never_made_a_folder(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("hello")
    for extra in ([], ["--overwrite"]):
        assert main(RUN + ["--stream-to", "afile"] + extra) == 2
        assert (tmp_path / "afile").read_text() == "hello"
    assert "is a file" in capsys.readouterr().err


def test_an_interrupted_stream_leaves_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    import solvers.stream as stream
    real = stream.ChunkWriter.chunk

    def boom(self, *a):
        real(self, *a)
        raise KeyboardInterrupt

    monkeypatch.setattr(stream.ChunkWriter, "chunk", boom)
    assert main(RUN + ["--stream-to", "new_run"]) == 130
    assert not (tmp_path / "new_run").exists()              # it made the folder: it removes it
    d = _precious(tmp_path)
    assert main(RUN + ["--stream-to", "precious", "--overwrite"]) == 130
    assert sorted(n for n in os.listdir(d) if not n.startswith(".")) == ["sub", "thesis.txt"]


def test_rrd_onto_a_device_writes_in_place(tmp_path, monkeypatch, capsys):
    pytest.importorskip("rerun")
    monkeypatch.chdir(tmp_path)
    null = char_device(tmp_path / "fakenull", 3)
    assert main(RUN + ["--rrd", str(null)]) == 0
    assert stat.S_ISCHR(os.stat(null).st_mode)
    full = char_device(tmp_path / "fakefull", 7)
    assert main(RUN + ["--rrd", str(full)]) == 1           # ENOSPC: an output not written
    err = capsys.readouterr().err
    assert "No space left on device" in err and "Traceback" not in err
    assert stat.S_ISCHR(os.stat(full).st_mode)
    assert sorted(os.listdir(tmp_path)) == ["fakefull", "fakenull"]     # no temporaries


def test_rrd_through_a_symlink_writes_its_target(tmp_path, monkeypatch):
    pytest.importorskip("rerun")
    monkeypatch.chdir(tmp_path)
    (tmp_path / "store").mkdir()
    (tmp_path / "link.rrd").symlink_to(tmp_path / "store" / "real.rrd")
    assert main(RUN + ["--rrd", "link.rrd"]) == 0
    assert (tmp_path / "link.rrd").is_symlink()
    assert (tmp_path / "store" / "real.rrd").stat().st_size > 1000


def test_png_onto_a_device_writes_in_place(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    np.savetxt(tmp_path / "s.csv", np.random.default_rng(0).normal(size=20000))
    null = char_device(tmp_path / "fakenull.png", 3)
    assert main(["analyze", "s.csv", "--fs", "12000", "--rpm", "1797", "--png", str(null)]) == 0
    assert stat.S_ISCHR(os.stat(null).st_mode)
    assert sorted(os.listdir(tmp_path)) == ["fakenull.png", "s.csv"]
