"""Issue 24, deliverable 1: output folders written safely.

A link planted in a folder of ours (or made by another user) is never followed, for files,
folders, the lock file and the sweep journal; a set of files carries a manifest whose
``complete`` flag is written last; a lock holder removes the temporaries a killed writer left.
"""
import errno
import json
import os

import pytest

from bearing_cy.plumbing.output import (LOCK_NAME, MANIFEST, IncompleteOutputError,
                                        LinkRefusedError, OutputLock, atomic_write, begin_set,
                                        check_set, claim_output_dir, end_set, finish_set,
                                        tmp_prefix_name)


def _victim(tmp_path):
    v = tmp_path / "victim"
    v.write_text("precious")
    return v


def test_a_link_planted_in_a_folder_of_ours_is_refused_and_its_target_untouched(tmp_path):
    v = _victim(tmp_path)
    o = claim_output_dir(tmp_path / "o", "simulate")
    (o / "summary.json").symlink_to("../victim")
    with pytest.raises(LinkRefusedError, match="symbolic link"):
        with atomic_write(o / "summary.json") as fh:
            fh.write("{}")
    assert v.read_text() == "precious" and (o / "summary.json").is_symlink()


def test_a_planted_link_to_a_folder_inside_ours_is_refused(tmp_path):
    (tmp_path / "elsewhere").mkdir()
    o = claim_output_dir(tmp_path / "o", "sweep")
    (o / "results").symlink_to(tmp_path / "elsewhere")
    with pytest.raises(LinkRefusedError, match="results"):
        with atomic_write(o / "results" / "x.npz", "wb") as fh:
            fh.write(b"x")
    assert os.listdir(tmp_path / "elsewhere") == []


def test_a_link_of_another_user_is_refused_anywhere(tmp_path):
    if os.geteuid() != 0:
        pytest.skip("lchown to another user needs root")
    v = _victim(tmp_path)
    link = tmp_path / "shared.json"          # a folder that is not ours, like /tmp
    link.symlink_to(v)
    os.lchown(link, 4242, 4242)
    with pytest.raises(LinkRefusedError, match="another user"):
        with atomic_write(link) as fh:
            fh.write("x")
    assert v.read_text() == "precious"


def test_a_users_own_link_outside_our_folders_is_still_followed(tmp_path):
    v = _victim(tmp_path)
    link = tmp_path / "mine.json"
    link.symlink_to(v)
    with atomic_write(link) as fh:
        fh.write("new")
    assert v.read_text() == "new" and link.is_symlink()


@pytest.mark.parametrize("plant", ["symlink", "hardlink", "fifo"])
def test_a_planted_lock_file_is_never_written(tmp_path, plant):
    v = _victim(tmp_path)
    o = claim_output_dir(tmp_path / "o", "sweep")
    lock = o / LOCK_NAME
    if plant == "symlink":
        lock.symlink_to(v)
    elif plant == "hardlink":
        os.link(v, lock)
    else:
        os.mkfifo(lock)
    with pytest.raises(LinkRefusedError):
        OutputLock(o).acquire()
    assert v.read_text() == "precious"


def test_the_manifest_says_incomplete_until_its_last_write(tmp_path):
    o = claim_output_dir(tmp_path / "o", "simulate")
    (o / "a.txt").write_text("old run")
    begin_set(o, {"command": "test"})
    # stopped here: the folder says it is incomplete, whatever else it holds
    doc = json.loads((o / MANIFEST).read_text())
    assert doc["complete"] is False and doc["identity"]["command"] == "test"
    assert check_set(o / "a.txt") is not None          # the writer may read its own set
    end_set(o)                                           # stopped: anyone is refused
    with pytest.raises(IncompleteOutputError, match="incomplete"):
        check_set(o / "a.txt")
    (o / "a.txt").write_text("new run")
    doc = finish_set(o, ["a.txt"])
    assert doc["complete"] is True
    assert doc["files"]["a.txt"]["size"] == len("new run")
    import hashlib
    assert doc["files"]["a.txt"]["sha256"] == hashlib.sha256(b"new run").hexdigest()
    assert check_set(o / "a.txt")["complete"] is True
    (o / "a.txt").write_text("changed afterwards")
    with pytest.raises(IncompleteOutputError, match="changed after the run"):
        check_set(o / "a.txt")


def test_an_unreadable_manifest_counts_as_incomplete(tmp_path):
    o = claim_output_dir(tmp_path / "o", "simulate")
    (o / "x.npz").write_bytes(b"x")
    (o / MANIFEST).write_text("[" * 100000)
    with pytest.raises(IncompleteOutputError):
        check_set(o / "x.npz")


def test_a_lock_holder_removes_stale_temporaries_of_our_naming_only(tmp_path):
    o = claim_output_dir(tmp_path / "o", "run")
    stale = [".t.npy.ab_cd123.tmp", ".signal.npz.zz9y8x7w.tmp.npz", ".sweep.csv.a1b2c3d4.tmp.csv"]
    for n in stale:
        (o / n).write_bytes(b"\0" * 1000)
    (o / ".x.q.d.old").mkdir()                            # not 8 characters: not ours
    keep = ["user.tmp", ".hidden", "t.npy", ".t.npy.short.tmp"]
    for n in keep:
        (o / n).write_text("mine")
    with OutputLock(o) as lk:
        assert sorted(lk.cleaned) == sorted(stale)
    assert sorted(os.listdir(o)) == sorted(keep + [".bearing-cy", ".x.q.d.old"])


def test_a_valid_long_file_name_gets_a_temporary_that_fits(tmp_path):
    name = "r" * 246 + ".json"                            # 251 bytes: a valid name
    with atomic_write(tmp_path / name) as fh:
        fh.write("{}")
    assert (tmp_path / name).read_text() == "{}"
    assert len(f".{tmp_prefix_name(name, '.json')}.abcdefgh.tmp.json".encode()) <= 255


def test_link_refusal_is_an_input_error_of_exit_status_2():
    from bearing_cy.plumbing.output import OutputExistsError
    assert issubclass(LinkRefusedError, OutputExistsError)
    assert LinkRefusedError(errno.ELOOP, "x").errno == errno.ELOOP
