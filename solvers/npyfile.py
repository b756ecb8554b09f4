"""Streamed ``.npy`` files: written chunk by chunk and read chunk by chunk, in bounded memory.

The files are plain NumPy ``.npy`` (float64, C order), created by
:func:`numpy.lib.format.open_memmap` at the size a run announces and read back with it; the
header is always NumPy's own (``numpy.lib.format`` pads it so that the first axis can be
rewritten in place, which is how a run that stops early records its true length).

Neither direction goes through a memory map of the data: a mapped page the process touched
counts in its resident set, so a run read or written through a map grows with its length. Rows
go to the file with ``write`` and come back with ``readinto`` into a buffer of one chunk.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from numpy.lib import format as npf

__all__ = ["NpyAppender", "npy_info", "read_rows", "iter_rows", "read_column"]

_DTYPE = np.dtype("<f8")
CHUNK_BYTES = 4 << 20          # one read or write buffer


class NpyAppender:
    """A float64 ``.npy`` file of rows ``tail``, appended to chunk by chunk.

    Parameters
    ----------
    path : str or Path
        The file to create.
    tail : tuple of int
        The shape of one row (``()`` for a 1-D array).
    capacity : int
        Rows announced (the file is created at that size, sparse); the file is cut to the rows
        actually written when closed.

    Examples
    --------
    >>> import os, tempfile, numpy as np
    >>> from solvers.npyfile import NpyAppender
    >>> p = os.path.join(tempfile.mkdtemp(), "y.npy")
    >>> w = NpyAppender(p, (2,), capacity=10)
    >>> w.append(np.ones((3, 2))); w.append(np.zeros((1, 2))); w.close()
    >>> np.load(p).shape
    (4, 2)
    """

    def __init__(self, path, tail, capacity=0):
        self.path, self.tail = Path(path), tuple(int(x) for x in tail)
        self.rows = 0
        self.row_bytes = _DTYPE.itemsize * int(np.prod(self.tail, dtype=np.int64))
        m = npf.open_memmap(self.path, mode="w+", dtype=_DTYPE,
                            shape=(max(0, int(capacity)), *self.tail))
        self.offset = int(m.offset)
        self.capacity = m.shape[0]
        del m                                   # only the header and the size are wanted
        self.fh = open(self.path, "r+b")
        self.fh.seek(self.offset)

    def append(self, a):
        a = np.ascontiguousarray(a, dtype=_DTYPE)
        if a.shape[1:] != self.tail:
            raise ValueError(f"{self.path.name}: chunk of shape {a.shape}, expected (m, "
                             f"{', '.join(map(str, self.tail))})")
        self.fh.write(memoryview(a).cast("B"))   # one chunk at a time: memory bounded by it
        self.rows += a.shape[0]

    def close(self):
        if self.fh is None:
            return
        fh, self.fh = self.fh, None
        try:
            if self.rows != self.capacity:
                # NumPy's header has room for the first axis to change in place
                fh.seek(0)
                npf.write_array_header_1_0(fh, {"descr": npf.dtype_to_descr(_DTYPE),
                                                "fortran_order": False,
                                                "shape": (self.rows, *self.tail)})
                if fh.tell() != self.offset:          # pragma: no cover - numpy guarantees it
                    raise RuntimeError(f"{self.path.name}: the .npy header changed length")
                fh.truncate(self.offset + self.rows * self.row_bytes)
            fh.flush()
            os.fsync(fh.fileno())
        finally:
            fh.close()

    def discard(self):
        if self.fh is not None:
            self.fh.close()
            self.fh = None


def npy_info(path):
    """``(shape, dtype, offset)`` of a ``.npy`` file, from NumPy's header reader."""
    with open(path, "rb") as fh:
        version = npf.read_magic(fh)
        if version == (1, 0):
            shape, fortran, dtype = npf.read_array_header_1_0(fh)
        else:
            shape, fortran, dtype = npf.read_array_header_2_0(fh)
        if fortran:
            raise ValueError(f"{path}: a Fortran-ordered .npy is not a streamed run file")
        return tuple(shape), np.dtype(dtype), fh.tell()


def read_rows(path, start=0, stop=None, info=None):
    """Rows ``start:stop`` of a ``.npy`` file, read (not mapped) into a new array."""
    shape, dtype, offset = info or npy_info(path)
    n = shape[0] if shape else 1
    start = max(0, min(int(start), n))
    stop = n if stop is None else max(start, min(int(stop), n))
    tail = shape[1:]
    row = dtype.itemsize * int(np.prod(tail, dtype=np.int64))
    out = np.empty((stop - start, *tail), dtype=dtype)
    with open(path, "rb") as fh:
        fh.seek(offset + start * row)
        got = fh.readinto(memoryview(out).cast("B"))
    if got != out.nbytes:
        raise ValueError(f"{path}: file shorter than its header says ({got} of {out.nbytes} "
                         f"bytes from row {start})")
    return out


def iter_rows(path, start=0, stop=None, chunk_bytes=CHUNK_BYTES):
    """Yield ``(first_row, block)`` over rows ``start:stop`` in blocks of about
    ``chunk_bytes``."""
    info = npy_info(path)
    shape, dtype, _ = info
    n = shape[0]
    stop = n if stop is None else min(int(stop), n)
    row = max(1, dtype.itemsize * int(np.prod(shape[1:], dtype=np.int64)))
    step = max(1, int(chunk_bytes) // row)
    for a in range(max(0, int(start)), stop, step):
        yield a, read_rows(path, a, min(a + step, stop), info=info)


def read_column(path, j=None, start=0, stop=None):
    """Column ``j`` (None: the 1-D array itself) of rows ``start:stop``, read block by block:
    memory is the column plus one block, however wide the rows."""
    shape, dtype, _ = npy_info(path)
    n = shape[0]
    stop = n if stop is None else max(0, min(int(stop), n))
    start = max(0, min(int(start), stop))
    out = np.empty(stop - start, dtype=dtype)
    for a, block in iter_rows(path, start, stop):
        out[a - start:a - start + block.shape[0]] = block if j is None else block[:, j]
    return out
