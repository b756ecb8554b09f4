"""Readers for measured vibration signals (csv, npy, npz, MATLAB mat).

One entry point, :func:`load_signal`, returns a :class:`Signal`: a 1-D float64
record with its sample rate and shaft speed when the file says so.  Pure
numpy/scipy, independent of the compiled model.

Conventions understood:

* CWRU bearing data (``.mat``): the drive-end accelerometer is the variable
  whose name ends in ``_DE_time`` (e.g. ``X097_DE_time``) and the speed the one
  ending in ``RPM`` (``X097RPM``).  The files carry no sample rate (12 kHz or
  48 kHz depending on the data set), so pass ``fs``.
* ``.npz`` / ``.mat``: a scalar variable named ``fs`` (or ``Fs``, ``FS``) is
  taken as the sample rate in Hz, one named ``rpm`` / ``RPM`` as the speed.
* ``.csv``: an optional header line; a time column named ``t``, ``time``,
  ``t_s`` or ``time_s`` gives the sample rate from its spacing.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Optional

import numpy as np

__all__ = ["Signal", "SignalFileNotFoundError", "load_signal"]

_TIME_NAMES = ("t", "time", "t_s", "time_s")
_FS_NAMES = ("fs", "sample_rate", "sampling_rate")


class SignalFileNotFoundError(FileNotFoundError, ValueError):
    """The signal file does not exist (both a ``FileNotFoundError`` and a ``ValueError``)."""


@dataclass(frozen=True, eq=False)
class Signal:
    """A measured 1-D signal.

    Attributes
    ----------
    x : ndarray
        Samples, 1-D float64, finite.
    fs : float or None
        Sample rate, Hz, if known (argument, or stored in the file).
    rpm : float or None
        Shaft speed, rev/min, if stored in the file.
    source : str
        Path the signal was read from.
    var : str or None
        Variable / column that was read (``None`` for a bare one-column file or ``.npy``).
    """

    x: np.ndarray
    fs: Optional[float]
    rpm: Optional[float]
    source: str
    var: Optional[str]

    @property
    def fr(self) -> Optional[float]:
        """Shaft rotation frequency, Hz (``rpm / 60``), or ``None``."""
        return None if self.rpm is None else self.rpm / 60.0

    @property
    def duration(self) -> Optional[float]:
        """Record length, s (``len(x) / fs``), or ``None`` without ``fs``."""
        return None if self.fs is None else self.x.size / self.fs


# --------------------------------------------------------------------------- helpers


def _where(path: str, var) -> str:
    return f"{path!r}" + ("" if var is None else f", variable {var!r}")


def _finish(x, path: str, var, fs, rpm) -> Signal:
    """Validate the samples and build the Signal (one place for the data checks)."""
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{_where(path, var)}: data are not numeric") from None
    if a.ndim > 1:
        # MATLAB stores vectors as (n, 1) or (1, n); anything wider is ambiguous.
        if sum(s > 1 for s in a.shape) > 1:
            raise ValueError(
                f"{_where(path, var)}: expected a 1-D signal, got shape {a.shape}; "
                f"pick a column with var"
            )
        a = a.reshape(-1)
    a = np.ascontiguousarray(a.reshape(-1))
    if a.size == 0:
        raise ValueError(f"{_where(path, var)}: the signal is empty")
    bad = ~np.isfinite(a)
    if bad.any():
        raise ValueError(
            f"{_where(path, var)}: {int(bad.sum())} of {a.size} samples are NaN or infinite "
            f"(first at index {int(np.argmax(bad))})"
        )
    return Signal(x=a, fs=fs, rpm=rpm, source=path, var=var)


def _check_fs(fs, where: str) -> Optional[float]:
    if fs is None:
        return None
    try:
        v = float(np.asarray(fs).reshape(-1)[0]) if np.size(fs) == 1 else float("nan")
    except (TypeError, ValueError):
        v = float("nan")
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{where}: fs must be a sample rate in Hz, a finite number > 0; got {fs!r}")
    return v


def _scalar(value) -> Optional[float]:
    """A float if ``value`` holds exactly one finite number, else None."""
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        return None
    if a.size != 1 or not np.isfinite(a).all():
        return None
    return float(a.reshape(-1)[0])


def _pick_named_scalar(mapping: dict, names) -> Optional[float]:
    lower = {k.lower(): k for k in mapping}
    for n in names:
        if n in lower:
            v = _scalar(mapping[lower[n]])
            if v is not None:
                return v
    return None


# --------------------------------------------------------------------------- csv


def _split(line: str, delim):
    parts = line.split(delim) if delim is not None else line.split()
    return [p.strip().strip('"').strip("'").strip() for p in parts]


def _is_number(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


def _load_csv(path: str, var, fs):
    with open(path, "r", encoding="utf-8-sig") as fh:
        lines = [ln.strip() for ln in fh]
    lines = [ln for ln in lines if ln and not ln.startswith("#")]
    if not lines:
        raise ValueError(f"{path!r}: the file holds no data")
    first = lines[0]
    probe = lines[1] if len(lines) > 1 else first
    delim = next((d for d in (",", ";", "\t") if d in probe or d in first), None)
    head = _split(first, delim)
    header = None if all(_is_number(h) for h in head) else head
    body = lines[1:] if header is not None else lines
    if not body:
        raise ValueError(f"{path!r}: the file has a header but no data rows")
    rows = [_split(ln, delim) for ln in body]
    widths = {len(r) for r in rows}
    if len(widths) != 1:
        raise ValueError(f"{path!r}: rows have different numbers of columns {sorted(widths)}")
    try:
        data = np.array([[float(v) for v in r] for r in rows], dtype=np.float64)
    except ValueError as exc:
        raise ValueError(f"{path!r}: non-numeric data row ({exc})") from None
    ncol = data.shape[1]
    names = header if header is not None else [str(i) for i in range(ncol)]
    if len(names) != ncol:
        raise ValueError(f"{path!r}: header has {len(names)} fields but rows have {ncol}")

    time_col = next((i for i, n in enumerate(names) if header is not None and n.lower() in _TIME_NAMES), None)
    if var is None:
        candidates = [i for i in range(ncol) if i != time_col]
        if len(candidates) != 1:
            raise ValueError(
                f"{path!r} has {ncol} columns {names}; choose one with var (header name or index)"
            )
        col = candidates[0]
    elif isinstance(var, (int, np.integer)) and not isinstance(var, bool):
        col = int(var)
        if not -ncol <= col < ncol:
            raise ValueError(f"{path!r}: column index var={var} out of range for {ncol} columns {names}")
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

    if fs is None and time_col is not None and time_col != col and data.shape[0] > 1:
        dt = np.diff(data[:, time_col])
        step = float(np.median(dt))
        if step > 0 and np.allclose(dt, step, rtol=1e-3, atol=0.0):
            fs = 1.0 / step
    label = names[col] if (header is not None or ncol > 1) else None
    return data[:, col], label, fs, None


# --------------------------------------------------------------------------- npy / npz


def _load_npy(path: str, var, fs):
    a = np.load(path, allow_pickle=False)
    if var is not None:
        if a.ndim != 2:
            raise ValueError(f"{path!r}: var={var!r} selects a column of a 2-D array; array is {a.ndim}-D")
        try:
            col = int(var)
        except (TypeError, ValueError):
            raise ValueError(f"{path!r}: var must be a column index for .npy; got {var!r}") from None
        if not -a.shape[1] <= col < a.shape[1]:
            raise ValueError(f"{path!r}: column var={col} out of range for shape {a.shape}")
        return a[:, col], str(col % a.shape[1]), fs, None
    return a, None, fs, None


def _load_npz(path: str, var, fs):
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    if fs is None:
        fs = _pick_named_scalar(arrays, _FS_NAMES)
    rpm = _pick_named_scalar(arrays, ("rpm",))
    if var is None:
        # Scalars are metadata (fs, rpm, ...), never the signal.
        data_vars = [k for k, v in arrays.items() if np.size(v) > 1]
        if len(data_vars) != 1:
            raise ValueError(
                f"{path!r} holds arrays {sorted(arrays)}; choose the signal with var=NAME"
            )
        var = data_vars[0]
    elif var not in arrays:
        raise ValueError(f"{path!r}: no array {var!r}; arrays are {sorted(arrays)}")
    return arrays[var], var, fs, rpm


# --------------------------------------------------------------------------- mat


def _load_mat(path: str, var, fs):
    from scipy import io as sio

    try:
        mat = sio.loadmat(path)
    except NotImplementedError:
        raise ValueError(
            f"{path!r} is a MATLAB v7.3 (HDF5) file, which scipy.io.loadmat cannot read; "
            f"re-save it with save(..., '-v7') or read it with h5py"
        ) from None
    variables = {k: v for k, v in mat.items() if not k.startswith("__")}
    if var is None:
        de = [k for k in variables if k.endswith("_DE_time")]
        if len(de) > 1:
            # CWRU files sometimes carry a neighbouring record too (99.mat: X098 and X099);
            # the one numbered like the file is the file's own
            stem = os.path.splitext(os.path.basename(path))[0]
            own = [k for k in de if stem.isdigit() and k[1:].split("_")[0].lstrip("0") ==
                   stem.lstrip("0")]
            if len(own) == 1:
                de = own
        if len(de) != 1:
            why = "no variable ends with '_DE_time'" if not de else f"several end with '_DE_time' {sorted(de)}"
            raise ValueError(
                f"{path!r}: {why}; choose one with var=NAME from {sorted(variables)}"
            )
        var = de[0]
    elif var not in variables:
        raise ValueError(f"{path!r}: no variable {var!r}; variables are {sorted(variables)}")

    # CWRU: 'X097RPM' belongs to 'X097_DE_time'; prefer the one sharing the prefix
    # (some files hold two records), else a unique RPM variable.
    rpm = None
    rpm_vars = [k for k in variables if k.upper().endswith("RPM") and _scalar(variables[k]) is not None]
    prefix = var.split("_")[0]
    match = [k for k in rpm_vars if k[: -3].rstrip("_") == prefix]
    if match:
        rpm = _scalar(variables[match[0]])
    elif len(rpm_vars) == 1:
        rpm = _scalar(variables[rpm_vars[0]])
    if fs is None:
        fs = _pick_named_scalar(variables, _FS_NAMES)
    return variables[var], var, fs, rpm


_READERS = {".csv": _load_csv, ".txt": _load_csv, ".npy": _load_npy, ".npz": _load_npz, ".mat": _load_mat}


def load_signal(path, var=None, fs=None) -> Signal:
    """Read a 1-D vibration signal from a .csv, .txt, .npy, .npz or MATLAB .mat file.

    Parameters
    ----------
    path : str or os.PathLike
        The file; the reader is chosen by its extension.
    var : str or int, optional
        Which signal to read:

        * ``.csv``: column by header name or by index (a header line, if any,
          is detected and skipped; ``#`` lines are comments).  Needed when there
          is more than one data column besides a time column.
        * ``.npy``: column index of a 2-D array (1-D arrays need none).
        * ``.npz``: array name; needed when there are several non-scalar arrays.
        * ``.mat``: variable name; default the unique variable ending in
          ``"_DE_time"`` (CWRU drive-end accelerometer).
    fs : float, optional
        Sample rate, Hz.  Overrides any rate found in the file (``fs`` scalar in
        .npz / .mat, time column in .csv).

    Returns
    -------
    Signal
        ``x`` (1-D float64), ``fs`` (Hz or None), ``rpm`` (from a CWRU ``...RPM``
        variable or an ``rpm`` scalar, else None), ``source``, ``var``.

    Raises
    ------
    SignalFileNotFoundError
        (a ``ValueError``) if the file does not exist.
    ValueError
        For an unknown extension, an ambiguous or missing ``var``, empty or
        non-finite data (the message names the file and the variable), or an
        invalid ``fs``.

    Examples
    --------
    >>> import numpy as np, os, tempfile
    >>> from scipy.io import savemat
    >>> d = tempfile.mkdtemp()
    >>> p = os.path.join(d, "97.mat")
    >>> savemat(p, {"X097_DE_time": np.sin(np.arange(12000) / 10.0)[:, None],
    ...             "X097RPM": np.array([[1797.0]])})
    >>> s = load_signal(p, fs=12000.0)
    >>> s.var, s.x.shape, s.fs, s.rpm
    ('X097_DE_time', (12000,), 12000.0, 1797.0)
    >>> import shutil; shutil.rmtree(d)
    """
    p = os.fspath(path)
    if not os.path.isfile(p):
        raise SignalFileNotFoundError(2, "signal file not found", p)
    ext = os.path.splitext(p)[1].lower()
    reader = _READERS.get(ext)
    if reader is None:
        raise ValueError(f"{p!r}: unsupported extension {ext!r}; use one of {sorted(_READERS)}")
    fs = _check_fs(fs, repr(p))
    x, name, fs_found, rpm = reader(p, var, fs)
    fs_found = _check_fs(fs_found, _where(p, name)) if fs_found is not None else None
    return _finish(x, p, name, fs_found, rpm)
