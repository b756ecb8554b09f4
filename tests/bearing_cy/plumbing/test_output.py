"""Nothing a user owns is deleted or replaced (issue 14, findings 1-3): the atomic writer and
its targets (regular files, symbolic links, devices, FIFOs), the output-folder guard and the
output-folder lock. Every attack runs in the test's temporary folder; device nodes are private
copies made with mknod (skipped without the privilege), never the system's."""
import errno
import json
import os
import signal
import stat
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

from bearing_cy.plumbing.output import (LOCK_NAME, MARKER, AtomicTarget, OutputExistsError, OutputLock,
                            OutputLockedError, atomic_path, atomic_write, claim_output_dir,
                            is_ours)
from tests.conftest import char_device

ROOT = Path(__file__).resolve().parents[3]


def _listing(d):
    return sorted(os.listdir(d))


# ----------------------------------------------------------------------------------------------
# the atomic writer and its targets

def test_device_is_written_in_place_not_replaced(tmp_path):
    null = char_device(tmp_path / "fakenull", 3)
    with atomic_write(null) as fh:
        fh.write("discarded")
    assert stat.S_ISCHR(os.stat(null).st_mode)               # still the device
    assert _listing(tmp_path) == ["fakenull"]                # no temporary left


def test_full_device_gives_enospc_and_stays_achar_device(tmp_path):
    full = char_device(tmp_path / "fakefull", 7)
    with pytest.raises(OSError) as e:
        with atomic_path(full) as p:
            with open(p, "wb") as fh:
                fh.write(b"x" * 100000)
                fh.flush()
    assert e.value.errno == errno.ENOSPC
    assert stat.S_ISCHR(os.stat(full).st_mode) and _listing(tmp_path) == ["fakefull"]


def test_fifo_is_written_in_place(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = {}

    def read():
        with open(fifo, "rb") as fh:
            got["data"] = fh.read()

    th = threading.Thread(target=read)
    th.start()
    with atomic_write(fifo, "wb") as fh:
        fh.write(b"through the pipe")
    th.join(10)
    assert got["data"] == b"through the pipe"
    assert stat.S_ISFIFO(os.stat(fifo).st_mode) and _listing(tmp_path) == ["pipe"]


def test_symlink_is_followed_and_stays_a_link(tmp_path):
    (tmp_path / "real").mkdir()
    target = tmp_path / "real" / "tgt.json"
    target.write_text("old")
    os.chmod(target, 0o640)
    link = tmp_path / "link.json"
    link.symlink_to(target)
    with atomic_write(link) as fh:
        fh.write("new")
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert target.read_text() == "new"
    assert stat.S_IMODE(os.stat(target).st_mode) == 0o640    # the file keeps its mode
    assert _listing(tmp_path / "real") == ["tgt.json"]
    # a link to a device: the device is written in place, the link stays
    dev = char_device(tmp_path / "real" / "null", 3)
    (tmp_path / "to_null.png").symlink_to(dev)
    with atomic_path(tmp_path / "to_null.png") as p:
        assert Path(p) == dev
        Path(p).write_bytes(b"png")
    assert (tmp_path / "to_null.png").is_symlink() and stat.S_ISCHR(os.stat(dev).st_mode)


def test_dangling_link_into_a_missing_folder_is_refused(tmp_path):
    link = tmp_path / "dangling.json"
    link.symlink_to(tmp_path / "nowhere" / "x.json")
    with pytest.raises(FileNotFoundError, match="symbolic link"):
        with atomic_write(link) as fh:
            fh.write("x")
    assert link.is_symlink() and not (tmp_path / "nowhere").exists()


def test_folder_target_is_refused(tmp_path):
    (tmp_path / "d").mkdir()
    with pytest.raises(IsADirectoryError):
        AtomicTarget(tmp_path / "d")


def test_regular_file_is_replaced_atomically_and_keeps_its_mode(tmp_path):
    p = tmp_path / "x.txt"
    p.write_text("old")
    os.chmod(p, 0o600)
    with pytest.raises(RuntimeError):
        with atomic_write(p) as fh:
            fh.write("half")
            raise RuntimeError("crash")
    assert p.read_text() == "old" and _listing(tmp_path) == ["x.txt"]
    with atomic_write(p) as fh:
        fh.write("new")
    assert p.read_text() == "new" and stat.S_IMODE(p.stat().st_mode) == 0o600


# ----------------------------------------------------------------------------------------------
# the output-folder guard

def _precious(tmp_path):
    d = tmp_path / "precious"
    (d / "sub").mkdir(parents=True)
    (d / "thesis.txt").write_text("x")
    os.chmod(d, 0o755)
    return d


def test_foreign_folder_is_refused_and_untouched(tmp_path):
    d = _precious(tmp_path)
    with pytest.raises(OutputExistsError) as e:
        claim_output_dir(d, "run", flag="--stream-to")
    msg = str(e.value)
    assert "--stream-to" in msg and "precious" in msg and "--overwrite" in msg
    assert "thesis.txt" in msg and "nothing was written" in msg
    assert _listing(d) == ["sub", "thesis.txt"] and (d / "thesis.txt").read_text() == "x"
    assert stat.S_IMODE(d.stat().st_mode) == 0o755


def test_overwrite_adopts_the_folder_and_deletes_nothing(tmp_path):
    d = _precious(tmp_path)
    claim_output_dir(d, "run", overwrite=True)
    assert _listing(d) == [MARKER, "sub", "thesis.txt"] and is_ours(d, "run")
    assert stat.S_IMODE(d.stat().st_mode) == 0o755
    claim_output_dir(d, "run")                # ours now: reused without --overwrite
    with pytest.raises(OutputExistsError, match="another bearing-cy output"):
        claim_output_dir(d, "sweep")          # ours, but for another kind of output


def test_file_device_and_dangling_link_are_never_folders(tmp_path):
    f = tmp_path / "afile"
    f.write_text("hello")
    for overwrite in (False, True):
        with pytest.raises(OutputExistsError, match="is a file"):
            claim_output_dir(f, "run", overwrite=overwrite)
    assert f.read_text() == "hello"
    dangling = tmp_path / "dangling"
    dangling.symlink_to(tmp_path / "nothing")
    with pytest.raises(OutputExistsError, match="symbolic link to nothing"):
        claim_output_dir(dangling, "run")
    dev = char_device(tmp_path / "dev", 3)
    with pytest.raises(OutputExistsError, match="not a folder"):
        claim_output_dir(dev, "run", overwrite=True)


def test_new_empty_and_dot_folders(tmp_path, monkeypatch):
    p = claim_output_dir(tmp_path / "a" / "b", "simulate")
    assert _listing(p) == [MARKER]
    e = tmp_path / "empty"
    e.mkdir(mode=0o750)
    os.chmod(e, 0o750)
    claim_output_dir(e, "simulate")
    assert stat.S_IMODE(e.stat().st_mode) == 0o750
    work = tmp_path / "work"
    work.mkdir()
    (work / "notes.txt").write_text("mine")
    monkeypatch.chdir(work)
    with pytest.raises(OutputExistsError, match="'.'"):
        claim_output_dir(".", "run")
    assert _listing(work) == ["notes.txt"]
    claim_output_dir(".", "run", overwrite=True)
    assert _listing(work) == [MARKER, "notes.txt"]


# ----------------------------------------------------------------------------------------------
# the output-folder lock

def test_second_holder_is_refused_with_the_first_named(tmp_path):
    with OutputLock(tmp_path, "bearing-cy sweep"):
        with pytest.raises(OutputLockedError) as e:
            OutputLock(tmp_path, "bearing-cy sweep").acquire()
        msg = str(e.value)
        assert f"pid {os.getpid()}" in msg and "bearing-cy sweep" in msg and str(tmp_path) in msg
        assert e.value.holder["pid"] == os.getpid() and isinstance(e.value, OSError)
    with OutputLock(tmp_path) as again:         # released: free again, and not stale
        assert again.stale is None


_HOLDER = textwrap.dedent("""
    import sys, time
    sys.path.insert(0, {root!r})
    from bearing_cy.plumbing.output import OutputLock
    lock = OutputLock(sys.argv[1], "holder").acquire()
    print("locked", flush=True)
    time.sleep(120)
""")


def _start_holder(folder):
    p = subprocess.Popen([sys.executable, "-c", _HOLDER.format(root=str(ROOT)), str(folder)],
                         stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "locked"
    return p


def test_lock_of_a_killed_process_is_detected_as_stale(tmp_path):
    p = _start_holder(tmp_path)
    try:
        with pytest.raises(OutputLockedError, match=f"pid {p.pid}"):
            OutputLock(tmp_path).acquire()
    finally:
        p.send_signal(signal.SIGKILL)
        p.wait(30)
    with OutputLock(tmp_path) as lock:
        assert lock.stale is not None and lock.stale["pid"] == p.pid
        assert json.loads((tmp_path / LOCK_NAME).read_text())["pid"] == os.getpid()


def test_forked_children_do_not_keep_the_lock(tmp_path):
    """A sweep's pool worker is a fork: it must not hold its parent's lock, or an orphaned
    worker would keep the folder locked after its parent died."""
    lock = OutputLock(tmp_path).acquire()
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:                                # the child: exits without any cleanup
        os.close(r)
        time.sleep(0.05)
        os.write(w, b"x")
        time.sleep(30)
        os._exit(0)
    os.close(w)
    try:
        assert os.read(r, 1) == b"x"
        # the parent "dies": its descriptor closes without an unlock (as the kernel does on
        # SIGKILL); the child lives on
        import bearing_cy.plumbing.output as io_
        io_._HELD_FDS.discard(lock.fd)
        os.close(lock.fd)
        lock.fd = None
        with OutputLock(tmp_path) as again:
            assert again.stale is not None and again.stale["pid"] == os.getpid()
    finally:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        os.close(r)
