"""The signal files of ``bearing-cy simulate --out``, written block by block.

``signal.npz`` and ``signal.csv`` hold the housing signals at the output rate (and, in the npz,
at the instrument rate). A streamed run (``--stream-to``) can be far larger than memory, so
both are written from blocks of rows read from the run's files (:mod:`solvers.npyfile`), never
from whole arrays: the ``.npz`` entries are NumPy ``.npy`` streams (NumPy's own header writer)
inside a deflated zip, the CSV is appended block by block. An in-memory Result goes through the
same code with views of its arrays.
"""
from __future__ import annotations

import zipfile

import numpy as np
from numpy.lib import format as npf

from bearing_cy.plumbing.output import atomic_path
from solvers.npyfile import npy_info, read_rows

__all__ = ["signal_blocks", "write_signal_npz", "write_signal_csv", "BLOCK_ROWS"]

BLOCK_ROWS = 8192
COLUMNS = ("t", "x_h", "v_h", "a_h")
CSV_HEADER = "t_s,x_h_m,v_h_m_s,a_h_m_s2"


def _file_of(a):
    return getattr(a, "filename", None) if isinstance(a, np.memmap) else None


def signal_blocks(result, rows=BLOCK_ROWS):
    """Yield ``(t, x_h, v_h, a_h)`` blocks of about ``rows`` output rows (s, m, m/s, m/s^2)."""
    m = len(result.t)
    nb = result.nb
    files = {k: _file_of(getattr(result, k)) for k in ("t", "y", "acc")}
    info = {k: npy_info(f) for k, f in files.items() if f}

    def rows_of(k, a, b):
        if files[k]:
            return read_rows(files[k], a, b, info=info[k])
        return np.asarray(getattr(result, k)[a:b])

    for a in range(0, m, rows):
        b = min(m, a + rows)
        t, y, acc = rows_of("t", a, b), rows_of("y", a, b), rows_of("acc", a, b)
        yield t, y[:, 1], y[:, 3 + nb], acc[:, 1]


def _npy_entry(zf, name, shape, blocks):
    with zf.open(f"{name}.npy", "w", force_zip64=True) as fh:
        npf.write_array_header_1_0(fh, {"descr": npf.dtype_to_descr(np.dtype("<f8")),
                                        "fortran_order": False, "shape": tuple(shape)})
        for blk in blocks:
            fh.write(np.ascontiguousarray(blk, dtype="<f8").tobytes())


def write_signal_npz(result, path, fs_instrument=1000.0):
    """``signal.npz``: ``t, x_h, v_h, a_h`` at the output rate, ``fs`` (Hz), and the instrument's
    ``t_1k, v_1k, x_1k, a_1k`` (``Result.sensor`` at ``fs_instrument``). Loads with ``np.load``
    as before; written atomically."""
    m = len(result.t)
    with atomic_path(path) as tmp:
        with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED,
                             allowZip64=True) as zf:
            for j, name in enumerate(COLUMNS):
                _npy_entry(zf, name, (m,), (blk[j] for blk in signal_blocks(result)))
            _npy_entry(zf, "fs", (), [np.array(result.fs)])
            t1k = None
            for q, name in (("velocity", "v_1k"), ("displacement", "x_1k"),
                            ("acceleration", "a_1k")):
                t1k, x = result.sensor(q, fs_instrument)
                _npy_entry(zf, name, x.shape, [x])
            _npy_entry(zf, "t_1k", t1k.shape, [t1k])
    return path


def write_signal_csv(result, path):
    """``signal.csv``: ``t_s,x_h_m,v_h_m_s,a_h_m_s2`` at the output rate, block by block;
    pandas writes the shortest repr of each float (an exact round trip), in C."""
    import pandas as pd
    names = CSV_HEADER.split(",")
    with atomic_path(path) as tmp:
        with open(tmp, "w", newline="") as fh:
            for i, blk in enumerate(signal_blocks(result)):
                df = pd.DataFrame(dict(zip(names[1:], blk[1:])),
                                  index=pd.Index(blk[0], name=names[0]))
                df.to_csv(fh, header=(i == 0))
            if len(result.t) == 0:
                fh.write(CSV_HEADER + "\n")
    return path
