"""Safe output: every file the project writes appears whole or not at all, nothing a user owns
is deleted or replaced, and one writer at a time owns an output folder.

Files
-----
A writer gets a temporary path in the target's own folder (same file system, so
:func:`os.replace` is an atomic rename); the temporary is renamed onto the target only when the
writer finished without an exception, and removed otherwise (Ctrl-C, a full disk, a crash of the
writer). A reader never sees a half-written file, and an old file is kept until the new one is
complete. The target decides how:

* a regular file, or nothing yet: the atomic rename above (an existing file keeps its
  permission bits);
* a symbolic link: refused (:class:`LinkRefusedError`, exit status 2) when it lies inside a
  folder of ours (a link planted in an output folder is never followed) or is owned by another
  user (a link planted in a shared folder such as ``/tmp``, as the kernel's
  ``fs.protected_symlinks`` does); a link the user made elsewhere is followed, as ``open()``
  follows it: the link's final target is written atomically as above (the temporary is made
  next to the target, not next to the link), and the link stays a link. A dangling link is
  refused (``FileNotFoundError`` naming both ends). The same rule holds for the folder a file
  is written into;
* a device, a FIFO or a socket (``/dev/null``, ``/dev/full``, a named pipe): written in place,
  as ``open(path, "w")`` would; it is never renamed over. ``/dev/full`` therefore gives
  ``OSError(ENOSPC)``, which the CLI reports with exit status 1;
* a folder: ``IsADirectoryError``.

Folders
-------
:func:`claim_output_dir` decides whether a folder may receive a run's files. A folder is *ours*
when it holds the marker file ``.bearing-cy`` (JSON: ``{"kind": ..., "version": 1}``), which
every folder the project creates or adopts gets. An absent or empty folder is created or adopted;
an existing folder of ours of the same kind is reused; anything else (a non-empty folder of
someone else, a regular file, a device) is refused with :class:`OutputExistsError` unless
``overwrite=True``, which writes our files into the folder next to the user's and deletes
nothing. A folder's permission bits are never changed.

Sets
----
A command that writes several files into one folder keeps a manifest ``run.json`` there
(:func:`begin_set`, :func:`finish_set`): written first with ``"complete": false`` and the run's
identity, rewritten last with every file's size and SHA-256 and ``"complete": true``. A run
stopped at any point (SIGKILL included) therefore leaves a folder that says it is incomplete;
:func:`check_set` refuses (:class:`IncompleteOutputError`) a file of an incomplete set, or one
whose size differs from the manifest's.

Temporaries
-----------
Every temporary this module names is ``.<name>.<8 characters>.tmp[<suffix>]``; a holder of a
folder's lock removes those it finds there (:func:`clean_stale_temporaries`: a writer killed
with SIGKILL leaves them, and only a lock holder may write there).

Locks
-----
:class:`OutputLock` is an exclusive ``fcntl.flock`` on ``<folder>/.bearing-cy.lock`` holding the
holder's pid, host, start time and command; released, the file is removed. The lock file is opened with ``O_NOFOLLOW`` and must be a regular file with one
link (a planted symbolic or hard link is refused, never truncated). A second holder gets
:class:`OutputLockedError` naming the first. The kernel drops a flock when its holder dies, so a
lock file left by a killed process is stale by construction: the next holder takes it and
reports the dead one (:attr:`OutputLock.stale`). Forked children (sweep workers) close their copy of the lock at fork,
so an orphaned worker can never keep a folder locked.
"""
from __future__ import annotations

import contextlib
import errno
import json
import os
import socket
import stat
import sys
import tempfile
import time
from pathlib import Path

__all__ = ["atomic_path", "atomic_write", "AtomicTarget", "claim_output_dir", "check_output_dir",
           "is_ours", "remove_if_unused", "LinkRefusedError", "check_no_link",
           "OutputExistsError", "OutputLock", "OutputLockedError", "MARKER", "LOCK_NAME",
           "MANIFEST", "IncompleteOutputError", "begin_set", "finish_set", "end_set", "check_set",
           "read_manifest", "clean_stale_temporaries", "replace_dir"]

MARKER = ".bearing-cy"            # marks a folder the project created or adopted
LOCK_NAME = ".bearing-cy.lock"    # the exclusive lock of an output folder
MANIFEST = "run.json"             # the manifest of a set of files written together

_TMP_RE = None


def _tmp_pattern():
    global _TMP_RE
    if _TMP_RE is None:
        import re
        # tempfile's names: 8 characters of [a-z0-9_]
        _TMP_RE = re.compile(r"^\..+\.[a-z0-9_]{8}\.(tmp|old)(\.[A-Za-z0-9]+)?$")
    return _TMP_RE


class OutputExistsError(FileExistsError):
    """An output folder that is not ours (or not a folder at all) would be written into; the
    message names it, what is there and how to go on (``--overwrite``, another folder)."""

class LinkRefusedError(OutputExistsError):
    """A symbolic link where bearing-cy would write (inside a folder of ours, or made by
    another user): it is never followed. A ``ValueError``-like input refusal: exit status 2."""


def _may_follow(link: Path) -> bool:
    """A link is followed only when the user made it, outside a folder of ours."""
    try:
        st = os.lstat(link)
    except OSError:
        return False
    if st.st_uid != os.geteuid():
        return False
    return not is_ours(link.parent)


def check_no_link(path, what="the output") -> Path:
    """Refuse ``path`` when it is a symbolic link that may not be followed (:func:`_may_follow`),
    or lies in a folder that is such a link; return it as a Path."""
    p = Path(os.fspath(path))
    for q in (p, p.parent):
        if q.is_symlink() and not _may_follow(q):
            try:
                to = os.readlink(q)
            except OSError:
                to = "?"
            why = ("inside a folder bearing-cy writes" if is_ours(q.parent) else
                   "owned by another user")
            raise LinkRefusedError(errno.ELOOP, f"{what} {str(q)!r} is a symbolic link (to "
                                   f"{to!r}) {why}; bearing-cy never writes through such a link: "
                                   f"remove it, or give another path", str(q))
    return p


# ----------------------------------------------------------------------------------- files

def _tmp_name(target: Path, suffix: str) -> Path:
    # keep the target's extension last: numpy, matplotlib and rerun pick formats from it
    fd, name = tempfile.mkstemp(prefix=f".{_short(target.name, suffix)}.",
                                suffix=f".tmp{suffix}", dir=target.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())   # mkstemp makes 0600; give what open() would
    finally:
        os.close(fd)
    return Path(name)


def tmp_prefix_name(name: str, suffix: str = "") -> str:
    """``name`` cut so that ``.<name>.<8 chars>.tmp<suffix>`` fits a file name (255 bytes): a
    target whose own name is valid always gets a valid temporary."""
    room = 255 - len(f"..{'x' * 8}.tmp{suffix}".encode())
    b = name.encode()
    if len(b) <= room:
        return name
    return b[:room].decode("utf-8", "ignore")


_short = tmp_prefix_name


def _umask() -> int:
    m = os.umask(0)
    os.umask(m)
    return m


def _fsync_dir(d: Path) -> None:
    try:
        fd = os.open(d, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _resolve_link(target: Path) -> Path:
    """The final target of a symbolic link (followed as open() follows it)."""
    real = Path(os.path.realpath(target))
    if not real.exists() and not real.is_symlink():
        if not real.parent.is_dir():
            raise FileNotFoundError(errno.ENOENT, f"{target} is a symbolic link to {real}, "
                                    f"whose folder does not exist", str(target))
    return real


class AtomicTarget:
    """Where to write ``path`` and how to finish: the one decision behind :func:`atomic_path`
    (see the module docstring), for writers that finish on their own schedule (a recording
    closed later).

    Attributes
    ----------
    target : Path
        The file that receives the data (a symbolic link's final target).
    write_path : Path
        The path the writer writes: a temporary next to ``target``, or ``target`` itself when it
        is a device, FIFO or socket (``in_place``).

    Examples
    --------
    >>> import os, tempfile
    >>> from bearing_cy.plumbing.output import AtomicTarget
    >>> d = tempfile.mkdtemp()
    >>> a = AtomicTarget(os.path.join(d, "x.txt"))
    >>> _ = open(a.write_path, "w").write("hi")
    >>> a.commit()
    >>> os.listdir(d), open(os.path.join(d, "x.txt")).read()
    (['x.txt'], 'hi')
    """

    def __init__(self, path, *, keep_suffix=True, mkdir=True):
        target = check_no_link(path)
        if target.is_symlink():
            target = _resolve_link(target)
        self.requested = Path(os.fspath(path))
        self.target = target
        self.in_place = False
        self._mode = None
        try:
            st = os.stat(target)
        except FileNotFoundError:
            st = None
        if st is not None:
            if stat.S_ISDIR(st.st_mode):
                raise IsADirectoryError(errno.EISDIR, "is a folder, not a file", str(path))
            if not stat.S_ISREG(st.st_mode):
                # a device, FIFO or socket is written, never renamed over (/dev/null, /dev/full)
                self.in_place = True
            else:
                self._mode = stat.S_IMODE(st.st_mode)
        if mkdir and not self.in_place:
            target.parent.mkdir(parents=True, exist_ok=True)
        self.write_path = target if self.in_place else _tmp_name(
            target, target.suffix if keep_suffix else "")
        if self._mode is not None:
            with contextlib.suppress(OSError):
                os.chmod(self.write_path, self._mode)     # an existing file keeps its mode
        self.done = False

    def commit(self):
        """Rename the finished temporary onto the target (nothing to do when in place)."""
        if self.done:
            return
        self.done = True
        if not self.in_place:
            os.replace(self.write_path, self.target)
            _fsync_dir(self.target.parent)

    def discard(self):
        """Remove the temporary (an interrupted or failed writer); a device is left alone."""
        if self.done:
            return
        self.done = True
        if not self.in_place:
            with contextlib.suppress(OSError):
                os.unlink(self.write_path)


@contextlib.contextmanager
def atomic_path(path, *, keep_suffix=True, mkdir=True):
    """Yield a path to write ``path`` through; it becomes ``path`` when the block succeeds.

    Parameters
    ----------
    path : str or Path
        The final file. A symbolic link is followed; a device, FIFO or socket is written in
        place (module docstring).
    keep_suffix : bool
        The temporary name ends with ``path``'s suffix (``.npz``, ``.png`` ...), so that
        writers choosing a format from the name behave as for the target.
    mkdir : bool
        Create the parent folder if needed.

    Examples
    --------
    >>> import os, tempfile, numpy as np
    >>> from bearing_cy.plumbing.output import atomic_path
    >>> d = tempfile.mkdtemp()
    >>> with atomic_path(os.path.join(d, "a.npy")) as tmp:
    ...     np.save(tmp, np.arange(3))
    >>> os.listdir(d)
    ['a.npy']
    """
    a = AtomicTarget(path, keep_suffix=keep_suffix, mkdir=mkdir)
    try:
        yield a.write_path
        a.commit()
    except BaseException:
        a.discard()
        raise


@contextlib.contextmanager
def atomic_write(path, mode="w", **open_kw):
    """``open(path, mode)`` that writes a temporary file and renames it onto ``path`` on success
    (a device or FIFO is written in place: :func:`atomic_path`).

    Examples
    --------
    >>> import os, tempfile
    >>> from bearing_cy.plumbing.output import atomic_write
    >>> p = os.path.join(tempfile.mkdtemp(), "x.json")
    >>> with atomic_write(p) as fh:
    ...     _ = fh.write("{}")
    >>> open(p).read()
    '{}'
    """
    if not any(c in mode for c in "wx"):
        raise ValueError(f"atomic_write: mode must write ('w', 'wb'), got {mode!r}")
    with atomic_path(path) as tmp:
        with open(tmp, mode.replace("x", "w"), **open_kw) as fh:
            yield fh
            fh.flush()
            with contextlib.suppress(OSError):     # a pipe or a character device cannot fsync
                os.fsync(fh.fileno())


def replace_dir(src, dst) -> None:
    """Move the finished folder ``src`` onto ``dst`` (the streamed run folder of the old
    ChunkWriter). Superseded by :func:`claim_output_dir`; kept until the stream writer has moved
    to it. Refuses, rather than deletes, a ``dst`` that is not ours."""
    import shutil
    src, dst = Path(src), Path(dst)
    if os.path.lexists(dst):
        if not dst.is_dir() or dst.is_symlink() or (os.listdir(dst) and not is_ours(dst, "run")
                                                    and not (dst / "meta.json").is_file()):
            raise OutputExistsError(errno.EEXIST, f"{str(dst)!r} exists and is not a run "
                                    f"folder of ours; nothing was replaced", str(dst))
    old = None
    if os.path.lexists(dst):
        old = Path(tempfile.mkdtemp(prefix=f".{dst.name}.", suffix=".old", dir=dst.parent))
        os.replace(dst, old / dst.name)
    os.replace(src, dst)
    _fsync_dir(dst.parent)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


# ----------------------------------------------------------------------------------- folders


def is_ours(path, kind=None) -> bool:
    """True if ``path`` is a folder holding our marker (of ``kind``, when given)."""
    try:
        with open(Path(path) / MARKER) as fh:
            doc = json.load(fh)
    except (OSError, ValueError):
        return False
    return isinstance(doc, dict) and (kind is None or doc.get("kind") == kind)


def _write_marker(path: Path, kind: str):
    with atomic_write(path / MARKER) as fh:
        json.dump({"kind": kind, "version": 1, "by": "bearing_cy"}, fh)


def check_output_dir(path, kind, *, overwrite=False, flag="the output folder"):
    """What :func:`claim_output_dir` would refuse, without creating or writing anything (so
    that a command can refuse before it validates the rest of its inputs and runs)."""
    p = Path(os.fspath(path))
    if os.path.lexists(p) and not p.is_dir():
        what = ("a symbolic link to nothing" if p.is_symlink() and not p.exists() else
                "a file" if p.is_file() else "not a folder (a device, FIFO or socket)")
        raise OutputExistsError(errno.EEXIST, f"{flag} {str(p)!r} is {what}; give a folder "
                                f"(it is never replaced)", str(p))
    if not p.exists():
        return p
    entries = [e for e in os.listdir(p) if e not in (MARKER, LOCK_NAME)]
    if entries and not is_ours(p, kind) and not overwrite:
        other = is_ours(p)
        why = (f"it holds another bearing-cy output ({_marker_kind(p)})" if other else
               f"it holds {len(entries)} entr{'y' if len(entries) == 1 else 'ies'} that "
               f"bearing-cy did not write ({', '.join(sorted(entries)[:3])}"
               f"{', ...' if len(entries) > 3 else ''})")
        raise OutputExistsError(errno.ENOTEMPTY,
                                f"{flag} {str(p)!r} is not empty and {why}; nothing was "
                                f"written. Give a new or empty folder, or --overwrite to write "
                                f"into it (nothing there is deleted)", str(p))
    return p


def claim_output_dir(path, kind, *, overwrite=False, flag="the output folder"):
    """Make ``path`` a folder of ours that may receive the files of a ``kind`` output.

    Parameters
    ----------
    path : str or Path
        The folder (created with its parents if absent; ``.`` is a folder like any other).
    kind : str
        What the folder holds (``"run"``, ``"simulate"``, ``"sweep"``, ``"dataset"``,
        ``"report"``); recorded in the marker.
    overwrite : bool
        Accept an existing non-empty folder that is not ours (or is ours for another kind):
        our files are written into it, next to the user's, and nothing is deleted.
    flag : str
        How the caller names the folder in messages (``"--stream-to"``).

    Returns
    -------
    Path
        The folder. Its permission bits are never touched.

    Raises
    ------
    OutputExistsError
        ``path`` is not a folder (a file, a device), or is a non-empty folder that is not ours
        and ``overwrite`` is False.

    Examples
    --------
    >>> import os, tempfile
    >>> from bearing_cy.plumbing.output import claim_output_dir, OutputExistsError
    >>> d = tempfile.mkdtemp()
    >>> _ = open(os.path.join(d, "thesis.txt"), "w").write("mine")
    >>> try:
    ...     claim_output_dir(d, "run")
    ... except OutputExistsError as e:
    ...     print("refused")
    refused
    >>> p = claim_output_dir(os.path.join(d, "new"), "run")      # created, marked ours
    >>> sorted(os.listdir(p))
    ['.bearing-cy']
    """
    p = check_output_dir(path, kind, overwrite=overwrite, flag=flag)
    if not p.exists():
        p.mkdir(parents=True, exist_ok=True)
    if not is_ours(p, kind):
        _write_marker(p, kind)
    return p


def remove_if_unused(path):
    """Remove a folder of ours that holds nothing but our marker, lock and the manifest of a
    set that was begun and never written (a folder a command made and then did not use);
    anything else is left as it is. True if removed."""
    p = Path(os.fspath(path))
    try:
        left = set(os.listdir(p))
    except OSError:
        return False
    if MANIFEST in left:
        doc = read_manifest(p)
        if doc is None or doc.get("complete") is True or doc.get("files"):
            return False               # a finished set, or one that lists files: not unused
    if not left <= {MARKER, LOCK_NAME, MANIFEST} or (MARKER in left and not is_ours(p)):
        return False
    try:
        for name in left:
            os.unlink(p / name)
        os.rmdir(p)
    except OSError:
        return False
    return True


def _marker_kind(p):
    try:
        with open(Path(p) / MARKER) as fh:
            return json.load(fh).get("kind", "?")
    except (OSError, ValueError, AttributeError):
        return "?"


# ----------------------------------------------------------------------------------- locks

class OutputLockedError(BlockingIOError):
    """Another live process holds the output folder's lock; ``holder`` is its record."""

    def __init__(self, message, holder=None):
        super().__init__(errno.EWOULDBLOCK, message)
        self.holder = holder or {}

    def __str__(self):
        return self.strerror


_HELD_FDS = set()           # lock fds of this process, closed in forked children


def _close_held_in_child():
    for fd in list(_HELD_FDS):
        with contextlib.suppress(OSError):
            os.close(fd)    # close only: LOCK_UN here would unlock the parent's lock too
    _HELD_FDS.clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_close_held_in_child)


def _pid_alive(pid) -> bool:
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    except (OverflowError, ValueError, TypeError):
        return False
    return True


class OutputLock:
    """An exclusive lock on an output folder (``fcntl.flock`` on ``<folder>/.bearing-cy.lock``).

    Parameters
    ----------
    folder : str or Path
        The output folder (created if needed).
    what : str
        Who takes it, for the messages (``"bearing-cy sweep"``).

    Attributes
    ----------
    stale : dict or None
        The record of a previous holder that died without releasing (its pid is gone), when
        this lock took over from it.

    Examples
    --------
    >>> import tempfile
    >>> from bearing_cy.plumbing.output import OutputLock, OutputLockedError
    >>> d = tempfile.mkdtemp()
    >>> with OutputLock(d):
    ...     try:
    ...         OutputLock(d).acquire()
    ...     except OutputLockedError:
    ...         print("held")
    held
    """

    def __init__(self, folder, what=None):
        self.folder = Path(os.fspath(folder))
        self.path = self.folder / LOCK_NAME
        self.what = what or os.path.basename(sys.argv[0] or "python")
        self.fd = None
        self.stale = None

    def _record(self):
        return {"pid": os.getpid(), "host": socket.gethostname(),
                "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "what": self.what,
                "argv": sys.argv[:8]}

    def _read(self, fd):
        try:
            os.lseek(fd, 0, os.SEEK_SET)
            raw = os.read(fd, 65536)
            doc = json.loads(raw.decode() or "{}")
            return doc if isinstance(doc, dict) else {}
        except (OSError, ValueError):
            return {}

    def acquire(self):
        import fcntl
        check_no_link(self.folder, "the output folder")
        self.folder.mkdir(parents=True, exist_ok=True)
        if not self.folder.is_dir():
            raise OutputExistsError(errno.ENOTDIR, f"{str(self.folder)!r} is not a folder",
                                    str(self.folder))
        flags = os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | \
            getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_NONBLOCK", 0)
        for _ in range(20):
            try:
                fd = os.open(self.path, flags, 0o666 & ~_umask())
            except OSError as e:
                if e.errno == errno.ELOOP:
                    raise LinkRefusedError(errno.ELOOP, f"the lock file {str(self.path)!r} is a "
                                           f"symbolic link; it is never followed: remove it",
                                           str(self.path)) from None
                raise
            try:
                st = os.fstat(fd)
                if not stat.S_ISREG(st.st_mode) or st.st_nlink != 1:
                    what = ("not a regular file" if not stat.S_ISREG(st.st_mode) else
                            f"a file with {st.st_nlink} hard links")
                    raise LinkRefusedError(errno.EEXIST, f"the lock file {str(self.path)!r} is "
                                           f"{what}; it is never written: remove it",
                                           str(self.path))
                self._lock(fd, fcntl)
                # a holder that released meanwhile unlinked the file we opened: lock the new one
                try:
                    same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
                except FileNotFoundError:
                    same = False
                if not same:
                    os.close(fd)
                    continue
                old = self._read(fd)
                if old.get("pid"):
                    # a record left behind (release() removes the file): its holder died
                    # without releasing (SIGKILL, a crash), and the kernel dropped its flock
                    self.stale = old
                os.ftruncate(fd, 0)
                os.lseek(fd, 0, os.SEEK_SET)
                os.write(fd, json.dumps(self._record()).encode())
                with contextlib.suppress(OSError):
                    os.fsync(fd)
            except BaseException:
                os.close(fd)
                raise
            self.fd = fd
            _HELD_FDS.add(fd)
            self.cleaned = clean_stale_temporaries(self.folder)
            return self
        raise OutputLockedError(f"{self.folder}: could not take the lock {self.path} (it kept "
                                f"changing)")

    def _lock(self, fd, fcntl):
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = self._read(fd)
            raise OutputLockedError(self._held_message(holder), holder) from None
        except OSError as e:
            if e.errno not in (errno.ENOLCK, errno.EOPNOTSUPP, errno.EINVAL):
                raise
            # no flock on this file system (some network mounts): trust the pid record
            holder = self._read(fd)
            if holder and holder.get("host") == socket.gethostname() and \
                    holder.get("pid") != os.getpid() and _pid_alive(holder.get("pid")):
                raise OutputLockedError(self._held_message(holder), holder) from None

    def _held_message(self, holder):
        who = (f"pid {holder.get('pid', '?')} on {holder.get('host', '?')}, "
               f"{holder.get('what', '?')}, since {holder.get('started', '?')}") if holder else \
            "another process"
        return (f"{self.folder} is in use by {who} (lock {self.path}); wait for it to finish, "
                f"or give another output folder")

    def release(self):
        if self.fd is None:
            return
        import fcntl
        fd, self.fd = self.fd, None
        _HELD_FDS.discard(fd)
        try:
            # remove the file while still holding it (acquire() checks that the file it locked
            # is still the one at the path), so that a released folder keeps no lock file
            with contextlib.suppress(OSError):
                os.unlink(self.path)
            fcntl.flock(fd, fcntl.LOCK_UN)
        finally:
            os.close(fd)

    def __enter__(self):
        return self.acquire()

    def __exit__(self, *exc):
        self.release()
        return False


# ----------------------------------------------------------------------------------- stale

def clean_stale_temporaries(folder):
    """Remove the temporaries of this module's naming (``.<name>.<8 chars>.tmp[.ext]``, and
    the ``.old`` folders of :func:`replace_dir`) directly in ``folder``: call it only while
    holding the folder's :class:`OutputLock` (no writer of ours is then at work there).

    Returns
    -------
    list of str
        The names removed.
    """
    import shutil
    pat = _tmp_pattern()
    gone = []
    try:
        names = os.listdir(folder)
    except OSError:
        return gone
    for name in names:
        if not pat.match(name):
            continue
        p = Path(folder) / name
        try:
            st = os.lstat(p)
            if stat.S_ISDIR(st.st_mode):
                if name.endswith(".old"):
                    shutil.rmtree(p, ignore_errors=True)
                    gone.append(name)
            elif stat.S_ISREG(st.st_mode) or stat.S_ISLNK(st.st_mode):
                os.unlink(p)
                gone.append(name)
        except OSError:
            pass
    return gone


# ----------------------------------------------------------------------------------- sets

class IncompleteOutputError(ValueError):
    """A file of a set whose manifest says it is incomplete (the run that wrote it was
    stopped) or that no longer matches the manifest."""


def _sha256(path, block=1 << 20):
    import hashlib
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        while True:
            b = fh.read(block)
            if not b:
                break
            h.update(b)
    return h.hexdigest()


def read_manifest(folder):
    """The manifest ``run.json`` of ``folder`` as a dict, None if there is none; a manifest
    that cannot be read counts as incomplete."""
    p = Path(os.fspath(folder)) / MANIFEST
    if not os.path.lexists(p):
        return None
    try:
        if p.is_symlink():
            return {"complete": False, "why": "run.json is a symbolic link"}
        with open(p, encoding="utf-8") as fh:
            doc = json.load(fh)
    except (OSError, ValueError, RecursionError):
        return {"complete": False, "why": "run.json cannot be read"}
    if not isinstance(doc, dict):
        return {"complete": False, "why": "run.json is not a JSON object"}
    return doc


_WRITING = set()            # real paths of the sets this process is writing now


def end_set(folder):
    """This process no longer writes ``folder``'s set (finished, or stopped: the manifest
    then stays incomplete)."""
    _WRITING.discard(os.path.realpath(os.fspath(folder)))


def begin_set(folder, identity):
    """Mark ``folder``'s set incomplete before anything of it is written: ``run.json`` with the
    run's ``identity`` (a dict: command, arguments, start time) and ``"complete": false``."""
    identity = {"pid": os.getpid(), "host": socket.gethostname(), **dict(identity)}
    doc = {"format": "bearing-cy run manifest", "version": 1, "identity": identity,
           "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "files": {}, "complete": False}
    with atomic_write(Path(os.fspath(folder)) / MANIFEST) as fh:
        json.dump(doc, fh, indent=1, default=str)
    _WRITING.add(os.path.realpath(os.fspath(folder)))
    return doc


def finish_set(folder, names, doc=None):
    """Record every file of the set (size and SHA-256) and ``"complete": true``, the last
    write of the set. ``names`` are file names in ``folder``."""
    folder = Path(os.fspath(folder))
    doc = dict(doc or read_manifest(folder) or {})
    files = {}
    for name in names:
        p = folder / name
        files[name] = {"size": os.path.getsize(p), "sha256": _sha256(p)}
    doc.update(files=files, finished=time.strftime("%Y-%m-%dT%H:%M:%S%z"))
    doc["complete"] = True                 # the key last, and the file renamed in last
    with atomic_write(folder / MANIFEST) as fh:
        json.dump(doc, fh, indent=1, default=str)
    end_set(folder)
    return doc


def check_set(path, *, what="the file", verify_hash=False):
    """Refuse a file whose folder holds a manifest that says the set is incomplete, or that
    lists the file with another size (or hash, with ``verify_hash``). A file in a folder
    without a manifest passes (it is not one of a set).

    Raises
    ------
    IncompleteOutputError
    """
    p = Path(os.fspath(path))
    folder = p if p.is_dir() else p.parent
    doc = read_manifest(folder)
    if doc is None:
        return None
    if doc.get("complete") is not True and os.path.realpath(folder) in _WRITING:
        return doc                 # the set this process is writing (it reads its own run)
    if doc.get("complete") is not True:
        why = doc.get("why") or ("the run that wrote it was stopped before it finished, or is "
                                 "still running")
        raise IncompleteOutputError(
            f"{what} {str(p)!r} belongs to an incomplete set of files: {folder / MANIFEST} says "
            f"complete = false ({why}); its files may mix two runs. Run the command again")
    if p.is_dir():
        return doc
    entry = (doc.get("files") or {}).get(p.name)
    if isinstance(entry, dict):
        try:
            size = os.path.getsize(p)
        except OSError:
            size = None
        if size != entry.get("size") or (verify_hash and _sha256(p) != entry.get("sha256")):
            raise IncompleteOutputError(
                f"{what} {str(p)!r} does not match its set's manifest {folder / MANIFEST} "
                f"(size {size} bytes, recorded {entry.get('size')}): it was changed after the "
                f"run. Run the command again")
    return doc
