"""Atomic output: every file the project writes appears whole or not at all.

A writer gets a temporary path in the target's own folder (same file system, so
:func:`os.replace` is an atomic rename); the temporary is renamed onto the target only when the
writer finished without an exception, and removed otherwise (Ctrl-C, a full disk, a crash of the
writer). A reader never sees a half-written file, and an old file is kept until the new one is
complete.
"""
from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from pathlib import Path

__all__ = ["atomic_path", "atomic_write", "replace_dir"]


def _tmp_name(target: Path, suffix: str) -> Path:
    # keep the target's extension last: numpy, matplotlib and rerun pick formats from it
    fd, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=f".tmp{suffix}",
                                dir=target.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())   # mkstemp makes 0600; give what open() would
    finally:
        os.close(fd)
    return Path(name)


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


@contextlib.contextmanager
def atomic_path(path, *, keep_suffix=True, mkdir=True):
    """Yield a temporary path next to ``path``; rename it onto ``path`` when the block succeeds.

    Parameters
    ----------
    path : str or Path
        The final file.
    keep_suffix : bool
        The temporary name ends with ``path``'s suffix (``.npz``, ``.png`` ...), so that
        writers choosing a format from the name behave as for the target.
    mkdir : bool
        Create the parent folder if needed.

    Examples
    --------
    >>> import os, tempfile, numpy as np
    >>> from bearing_cy._io import atomic_path
    >>> d = tempfile.mkdtemp()
    >>> with atomic_path(os.path.join(d, "a.npy")) as tmp:
    ...     np.save(tmp, np.arange(3))
    >>> os.listdir(d)
    ['a.npy']
    """
    target = Path(path)
    if mkdir:
        target.parent.mkdir(parents=True, exist_ok=True)
    tmp = _tmp_name(target, target.suffix if keep_suffix else "")
    try:
        yield tmp
        os.replace(tmp, target)
        _fsync_dir(target.parent)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def atomic_write(path, mode="w", **open_kw):
    """``open(path, mode)`` that writes a temporary file and renames it onto ``path`` on success.

    Examples
    --------
    >>> import os, tempfile
    >>> from bearing_cy._io import atomic_write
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
            os.fsync(fh.fileno())


def replace_dir(src, dst) -> None:
    """Move the finished folder ``src`` onto ``dst``, replacing an old ``dst`` (two renames:
    the old folder is set aside first and removed once the new one is in place)."""
    src, dst = Path(src), Path(dst)
    old = None
    if dst.exists() or dst.is_symlink():
        old = Path(tempfile.mkdtemp(prefix=f".{dst.name}.", suffix=".old", dir=dst.parent))
        os.replace(dst, old / dst.name)
    os.replace(src, dst)
    _fsync_dir(dst.parent)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
