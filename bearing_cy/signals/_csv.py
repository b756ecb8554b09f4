"""CSV signal files read with numpy in bounded memory: only the wanted column (and the time
column, if any) is kept, as float64; the text is parsed by :func:`numpy.loadtxt` in blocks,
never held whole.

The layout is sniffed from the first lines (comments ``#`` and blank lines skipped): the
delimiter (``,`` ``;`` tab, or white space), an optional header line (any field that is not a
number), and the number of columns.
"""
from __future__ import annotations

import os

import numpy as np

__all__ = ["load_csv", "sniff_csv", "read_csv_columns", "estimated_rows", "count_rows",
           "CSV_BLOCK_BYTES"]

_TIME_NAMES = ("t", "time", "t_s", "time_s")

CSV_BLOCK_BYTES = 4 << 20      # bytes of text parsed per block
_SNIFF_BYTES = 1 << 16


def _split(line, delim):
    parts = line.split(delim) if delim is not None else line.split()
    return [p.strip().strip('"').strip("'").strip() for p in parts]


def _is_number(s):
    try:
        float(s)
    except ValueError:
        return False
    return True


def sniff_csv(path):
    """The layout of a CSV file from its first lines.

    Returns
    -------
    dict
        ``delim`` (str or None for white space), ``header`` (list of names or None), ``ncol``,
        ``skip`` (physical lines before the first data row), ``row_bytes`` (mean bytes of a
        data line, for estimates).
    """
    with open(path, "r", encoding="utf-8-sig", newline=None) as fh:
        head = fh.read(_SNIFF_BYTES)
        more = bool(fh.read(1))
    lines = head.split("\n")
    if more:
        lines = lines[:-1]                 # the last one may be cut
    phys = []                              # (physical index, stripped line) of content lines
    for i, ln in enumerate(lines):
        s = ln.strip()
        if s and not s.startswith("#"):
            phys.append((i, s))
    if not phys:
        raise ValueError(f"{path!r}: the file holds no data")
    first = phys[0][1]
    probe = phys[1][1] if len(phys) > 1 else first
    delim = next((d for d in (",", ";", "\t") if d in probe or d in first), None)
    head_fields = _split(first, delim)
    header = None if all(_is_number(h) for h in head_fields) else head_fields
    data = phys[1:] if header is not None else phys
    if not data:
        raise ValueError(f"{path!r}: the file has a header but no data rows")
    widths = {len(_split(s, delim)) for _, s in data}
    if len(widths) != 1:
        raise ValueError(f"{path!r}: rows have different numbers of columns {sorted(widths)}")
    ncol = widths.pop()
    if header is not None and len(header) != ncol:
        raise ValueError(f"{path!r}: header has {len(header)} fields but rows have {ncol}")
    nbytes = sum(len(s) + 1 for _, s in data)
    return {"delim": delim, "header": header, "ncol": ncol,
            "skip": (phys[0][0] + 1) if header is not None else phys[0][0],
            "row_bytes": max(1.0, nbytes / len(data))}


def read_csv_columns(path, cols, layout):
    """The columns ``cols`` (indices) of a CSV file as float64 arrays, parsed block by block by
    :func:`numpy.loadtxt` (a block of about ``CSV_BLOCK_BYTES`` of text at a time).

    Raises ValueError naming the file for a non-numeric value or a row of another width.
    """
    cols = sorted(set(int(c) for c in cols))
    parts = {c: [] for c in cols}
    row0 = 0
    with open(path, "r", encoding="utf-8-sig") as fh:
        for _ in range(layout["skip"]):
            fh.readline()
        while True:
            lines = fh.readlines(CSV_BLOCK_BYTES)
            if not lines:
                break
            try:
                block = np.loadtxt(lines, dtype=np.float64, delimiter=layout["delim"],
                                   comments="#", usecols=cols, ndmin=2, quotechar='"')
            except ValueError as exc:
                msg = str(exc).splitlines()[0]
                if "number of columns" in msg or "usecols" in msg or "columns" in msg:
                    raise ValueError(f"{path!r}: rows have different numbers of columns "
                                     f"(data rows from {row0 + 1}: {msg})") from None
                raise ValueError(f"{path!r}: non-numeric data row (data rows from {row0 + 1}: "
                                 f"{msg})") from None
            if block.shape[1] != len(cols):      # pragma: no cover - loadtxt guarantees it
                raise ValueError(f"{path!r}: rows have different numbers of columns")
            for k, c in enumerate(cols):
                parts[c].append(block[:, k].copy())
            row0 += block.shape[0]
    return {c: (np.concatenate(parts[c]) if parts[c] else np.empty(0)) for c in cols}


def count_rows(path, layout, max_rows=None):
    """Data rows of a CSV file, counted by streaming it (blocks of ``CSV_BLOCK_BYTES``, bounded
    memory, newlines counted in C): every line after the header, so blank and ``#`` lines
    count too (an upper bound, which is what a limit needs). Stops, returning
    ``max_rows + 1``, as soon as the count passes ``max_rows``."""
    n = 0
    last = b"\n"
    with open(path, "rb") as fh:
        for _ in range(layout["skip"]):
            fh.readline()
        while True:
            block = fh.read(CSV_BLOCK_BYTES)
            if not block:
                break
            n += block.count(b"\n")
            last = block[-1:]
            if max_rows is not None and n > max_rows:
                return int(max_rows) + 1
    return n + (last != b"\n")


def estimated_rows(path, layout):
    """Data rows of a CSV file estimated from its size (no parse)."""
    return int(os.path.getsize(path) / layout["row_bytes"]) + 1


def load_csv(path, var, fs):
    """The reader of :func:`bearing_cy.signals.load_signal` for ``.csv`` / ``.txt``: returns
    ``(x, label, fs, rpm)``. A time column named ``t``, ``time``, ``t_s`` or ``time_s`` gives the
    sample rate from its spacing; ``var`` picks a column by header name or index."""
    layout = sniff_csv(path)
    header, ncol = layout["header"], layout["ncol"]
    names = header if header is not None else [str(i) for i in range(ncol)]
    time_col = next((i for i, n in enumerate(names) if header is not None
                     and n.lower() in _TIME_NAMES), None)
    if var is None:
        candidates = [i for i in range(ncol) if i != time_col]
        if len(candidates) != 1:
            raise ValueError(f"{path!r} has {ncol} columns {names}; choose one with var "
                             f"(header name or index)")
        col = candidates[0]
    elif isinstance(var, (int, np.integer)) and not isinstance(var, bool):
        col = int(var)
        if not -ncol <= col < ncol:
            raise ValueError(f"{path!r}: column index var={var} out of range for {ncol} "
                             f"columns {names}")
        col %= ncol
    else:
        sv = str(var)
        if header is not None and sv in header:
            col = header.index(sv)
        elif header is not None and sv.lower() in [h.lower() for h in header]:
            col = [h.lower() for h in header].index(sv.lower())
        elif sv.lstrip("-").isdigit() and -ncol <= int(sv) < ncol:
            col = int(sv) % ncol
        else:
            raise ValueError(f"{path!r}: no column {var!r}; columns are {names}")
    want_time = fs is None and time_col is not None and time_col != col
    got = read_csv_columns(path, [col] + ([time_col] if want_time else []), layout)
    x = got[col]
    if want_time and x.shape[0] > 1:
        dt = np.diff(got[time_col])
        step = float(np.median(dt))
        if step > 0 and np.allclose(dt, step, rtol=1e-3, atol=0.0):
            fs = 1.0 / step
    label = names[col] if (header is not None or ncol > 1) else None
    return x, label, fs, None
