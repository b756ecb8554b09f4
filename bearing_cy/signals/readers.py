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
from ._csv import load_csv
from bearing_cy.plumbing.limits import LIMITS, check_limit

__all__ = ["Signal", "SignalFileNotFoundError", "load_signal", "estimated_samples",
           "declared_size", "Declared", "fs_in_name", "check_declared_size",
           "ANALYSIS_BYTES_PER_SAMPLE", "SIGNAL_DTYPE_KINDS", "CONTEXT_KEY", "write_context"]

#: The variable of a .npz / .mat record that holds its context (JSON text): what a simulated
#: record was made of, so that ``analyze`` needs no flag to read it back (issue 21).
CONTEXT_KEY = "bearing_cy_context"

_FS_NAMES = ("fs", "sample_rate", "sampling_rate")

#: dtype kinds read as signal samples: signed and unsigned integers, floating point
SIGNAL_DTYPE_KINDS = "iuf"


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
    context : dict or None
        The record's context when the file carries one (:data:`CONTEXT_KEY`, written by
        ``bearing-cy simulate --record``): ``bearing`` (``name`` and ``geometry``), ``rpm``,
        ``scenario``, ``sensor``.
    """

    x: np.ndarray
    fs: Optional[float]
    rpm: Optional[float]
    source: str
    var: Optional[str]
    context: Optional[dict] = None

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
    kind = getattr(np.asarray(x[:0]) if hasattr(x, "dtype") else np.asarray(x), "dtype",
                   np.dtype(object)).kind
    if kind not in SIGNAL_DTYPE_KINDS and kind != "c":
        what = {"M": "dates (datetime64)", "m": "time spans (timedelta64)", "b": "booleans",
                "U": "text", "S": "bytes", "O": "Python objects", "V": "records"}.get(kind, kind)
        raise ValueError(f"{_where(path, var)}: the data are {what}, not samples of a "
                         f"vibration signal (integers or floating point)")
    if np.iscomplexobj(x):
        raise ValueError(f"{_where(path, var)}: the data are complex; a vibration signal is "
                         f"real (give its real part, or the magnitude, explicitly)")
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
# bearing_cy.signals._csv: parsed by numpy in blocks, only the wanted columns kept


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
    members = _npz_members(path)       # headers only: the signal is the one array loaded
    with np.load(path, allow_pickle=False) as z:
        scalars = {k: z[k] for k in z.files if k in members and _prod(members[k][0]) == 1}
        if fs is None:
            fs = _pick_named_scalar(scalars, _FS_NAMES)
        rpm = _pick_named_scalar(scalars, ("rpm",))
        if var is None:
            # Scalars are metadata (fs, rpm, ...), never the signal.
            data_vars = [k for k in z.files if k not in members or _prod(members[k][0]) > 1]
            if len(data_vars) != 1:
                raise ValueError(
                    f"{path!r} holds arrays {sorted(z.files)}; choose the signal with var=NAME"
                )
            var = data_vars[0]
        elif var not in z.files:
            raise ValueError(f"{path!r}: no array {var!r}; arrays are {sorted(z.files)}")
        x = z[var]
    return x, var, fs, rpm


# --------------------------------------------------------------------------- mat


def _mat_wanted(members, var):
    """The variables the mat reader loads: the chosen one (or, without ``var``, those ending in
    ``_DE_time``) and the scalars (fs, rpm)."""
    return [k for k, (sh, _) in members.items()
            if _prod(sh) <= 1 or k == var or (var is None and k.endswith("_DE_time"))]


def _load_mat(path: str, var, fs):
    from scipy import io as sio

    members = _mat_members(path)
    all_names = sorted(k for k in (members or {}) if not k.startswith("__"))
    try:
        mat = sio.loadmat(path, variable_names=_mat_wanted(members, var)) if members else \
            sio.loadmat(path)
    except NotImplementedError:
        raise ValueError(
            f"{path!r} is a MATLAB v7.3 (HDF5) file, which scipy.io.loadmat cannot read; "
            f"re-save it with save(..., '-v7') or read it with h5py"
        ) from None
    except (sio.matlab.MatReadError, ValueError, TypeError, IndexError, KeyError, EOFError,
            OSError) as exc:
        # a text file or a 0-byte file named .mat: scipy's MatReadError, IndexError ...
        if os.path.getsize(path) == 0:
            raise ValueError(f"{path!r} is empty (0 bytes), not a MATLAB .mat file") from None
        raise ValueError(f"{path!r} is not a MATLAB .mat file scipy can read "
                         f"({type(exc).__name__}: {exc})") from None
    variables = {k: v for k, v in mat.items() if not k.startswith("__")}
    all_names = all_names or sorted(variables)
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
                f"{path!r}: {why}; choose one with var=NAME from {all_names}"
            )
        var = de[0]
    elif var not in variables:
        raise ValueError(f"{path!r}: no variable {var!r}; variables are {all_names}")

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


def _load_csv_bounded(path: str, var, fs):
    return load_csv(path, var, fs)


_READERS = {".csv": _load_csv_bounded, ".txt": _load_csv_bounded, ".npy": _load_npy,
            ".npz": _load_npz, ".mat": _load_mat}

#: bytes of memory the envelope analysis of one sample takes (measured: 80 on 4 M samples)
ANALYSIS_BYTES_PER_SAMPLE = 96


def check_declared_size(path, var=None, *, allow_large=False):
    """Refuse a signal file by what it declares (:func:`declared_size`), before any array is
    read: the bytes its reader allocates (limit ``signal_bytes``) and the memory of the
    envelope analysis of its samples (limit ``memory``). Returns the :class:`Declared`.

    Raises
    ------
    bearing_cy.plumbing.limits.TooLargeError
    """
    # counting CSV rows stops at twice what the limit allows: enough to refuse, in bounded time
    cap = None if allow_large else 2 * int(LIMITS["memory"] // ANALYSIS_BYTES_PER_SAMPLE) + 1
    d = declared_size(path, var, max_rows=cap)
    p = os.fspath(path)
    check_limit("signal_bytes", d.bytes, f"reading {p!r} ({d.samples:.3g} samples, from its "
                f"{d.how})", allow_large=allow_large, hint="cut the record")
    check_limit("memory", d.samples * ANALYSIS_BYTES_PER_SAMPLE,
                f"the envelope analysis of {p!r} ({'more than ' if cap and d.samples > cap else ''}"
                f"{min(d.samples, cap or d.samples):.3g} samples, from its {d.how}; "
                f"{ANALYSIS_BYTES_PER_SAMPLE} bytes each)", allow_large=allow_large,
                hint="cut the record")
    return d


@dataclass(frozen=True)
class Declared:
    """What a signal file declares before any array is read: ``samples`` (elements of the
    largest array the reader may take, or the CSV's data rows), ``bytes`` (memory the reader
    allocates to read it: every array it loads, at its declared dtype, plus the float64 copy)
    and ``how`` (where it was read: header, mat header, counted rows)."""

    samples: int
    bytes: int
    how: str


def _npy_header(fh):
    version = np.lib.format.read_magic(fh)
    if version == (1, 0):
        return np.lib.format.read_array_header_1_0(fh, max_header_size=1 << 20)
    return np.lib.format.read_array_header_2_0(fh, max_header_size=1 << 20)


def _prod(shape):
    n = 1
    for d in shape:
        n *= int(d)
    return n


def _npz_members(path):
    """``{name: (shape, dtype)}`` of an ``.npz`` from each member's ``.npy`` header (the
    members are opened, decompressing only their first bytes)."""
    import zipfile
    out = {}
    try:
        with zipfile.ZipFile(path) as zf:
            for info in zf.infolist():
                if not info.filename.endswith(".npy"):
                    continue
                with zf.open(info) as fh:
                    shape, _, dtype = _npy_header(fh)
                out[info.filename[:-4]] = (tuple(shape), np.dtype(dtype))
    except (zipfile.BadZipFile, ValueError, OSError, EOFError) as exc:
        raise ValueError(f"{path!r} is not a NumPy .npz archive numpy can read "
                         f"({type(exc).__name__}: {exc})") from None
    return out


def _mat_members(path):
    """``{name: (shape, class)}`` of a MATLAB file from its variable headers
    (:func:`scipy.io.whosmat`); nothing is decompressed beyond the headers."""
    from scipy import io as sio
    try:
        return {n: (tuple(shape), cls) for n, shape, cls in sio.whosmat(path)}
    except NotImplementedError:
        return None                      # v7.3 (HDF5): the reader says so
    except Exception:                    # noqa: BLE001 - the reader gives the error naming it
        return None


_MAT_ITEMSIZE = {"double": 8, "single": 4, "int8": 1, "uint8": 1, "int16": 2, "uint16": 2,
                 "int32": 4, "uint32": 4, "int64": 8, "uint64": 8, "logical": 1, "char": 4}


def fs_in_name(path) -> Optional[float]:
    """The sampling rate a data set's file name states, Hz, or None: CWRU's records are named
    ``12k_Drive_End_...`` and ``48k_Drive_End_...`` (12 000 and 48 000 Hz)."""
    import re
    m = re.match(r"^(\d{1,3})k(?:hz)?[_\-]", os.path.basename(os.fspath(path)), re.IGNORECASE)
    return None if m is None else 1000.0 * int(m.group(1))


def declared_size(path, var=None, *, max_rows=None) -> Declared:
    """The samples and bytes a signal file declares, read from its headers, before any array
    is loaded: ``.npy`` (its header's shape and dtype, every axis counted), ``.npz`` (each
    member's ``.npy`` header), ``.mat`` (the variable headers, :func:`scipy.io.whosmat`), CSV
    (its data rows counted by streaming the file, stopping past ``max_rows``).

    Parameters
    ----------
    path : str or os.PathLike
    var : str, optional
        The variable the reader will take (else the largest one counts).
    max_rows : int, optional
        CSV: stop counting past this many rows (the count is then ``max_rows + 1``).

    Returns
    -------
    Declared

    Examples
    --------
    >>> import numpy as np, os, tempfile
    >>> p = os.path.join(tempfile.mkdtemp(), "b.npz")
    >>> np.savez_compressed(p, x=np.zeros(300_000), fs=12000.0)   # 3e5 samples, a few kB
    >>> d = declared_size(p)
    >>> d.samples, d.bytes > 8 * 300_000
    (300000, True)
    """
    p = os.fspath(path)
    ext = os.path.splitext(p)[1].lower()
    if ext in (".csv", ".txt"):
        from ._csv import count_rows, sniff_csv
        layout = sniff_csv(p)
        n = count_rows(p, layout, max_rows)
        return Declared(n, n * 8 * 2, "counted rows")
    if ext == ".npy":
        try:
            with open(p, "rb") as fh:
                shape, _, dtype = _npy_header(fh)
        except (ValueError, OSError, EOFError) as exc:
            raise ValueError(f"{p!r} is not a NumPy .npy file numpy can read "
                             f"({type(exc).__name__}: {exc})") from None
        n = _prod(shape)
        return Declared(n, n * (np.dtype(dtype).itemsize + 8), ".npy header")
    if ext == ".npz":
        members = _npz_members(p)
        sizes = {k: _prod(sh) for k, (sh, _) in members.items()}
        if var is not None and var in members:
            big = sizes[var]
            nbytes = big * (members[var][1].itemsize + 8)
        else:
            big = max(sizes.values(), default=0)
            nbytes = max((sizes[k] * (members[k][1].itemsize + 8) for k in sizes), default=0)
        return Declared(big, nbytes, ".npz member headers")
    if ext == ".mat":
        members = _mat_members(p)
        if members is None:
            n = os.path.getsize(p) // 8
            return Declared(n, os.path.getsize(p), "file size")
        sizes = {k: _prod(sh) for k, (sh, _) in members.items()}
        item = {k: _MAT_ITEMSIZE.get(c, 8) for k, (_, c) in members.items()}
        if var is not None and var in members:
            big = sizes[var]
        else:
            big = max(sizes.values(), default=0)
        # scipy.io.loadmat reads every variable it is asked for; the reader asks for the signal
        # (or the candidates for it) and the scalars (fs, rpm) only
        wanted = _mat_wanted(members, var)
        nbytes = sum(sizes[k] * item[k] for k in wanted) + 8 * big
        return Declared(big, nbytes, "mat variable headers")
    return Declared(os.path.getsize(p) // 8, os.path.getsize(p), "file size")


def estimated_samples(path) -> int:
    """Samples a signal file declares (:func:`declared_size`), without reading its arrays."""
    return declared_size(path).samples


def load_signal(path, var=None, fs=None, *, allow_large=False) -> Signal:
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
    allow_large : bool
        Read a file whose declared size (:func:`declared_size`: headers, counted CSV rows) is
        above the limits of :mod:`bearing_cy.plumbing.limits`; refused otherwise
        (:class:`~bearing_cy.plumbing.limits.TooLargeError`, a ``ValueError``).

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
    p = _signal_file(path)
    ext = os.path.splitext(p)[1].lower()
    reader = _READERS.get(ext)
    if reader is None:
        raise ValueError(f"{p!r}: unsupported extension {ext!r}; use one of {sorted(_READERS)}")
    fs = _check_fs(fs, repr(p))
    check_declared_size(p, var, allow_large=allow_large)
    try:
        x, name, fs_found, rpm = reader(p, var, fs)
    except (ValueError, EOFError, OSError) as exc:
        if isinstance(exc, FileNotFoundError) or p in str(exc):
            raise
        # every loader error names the file (numpy's and scipy's own do not)
        raise ValueError(f"{p!r} cannot be read as a {ext} signal file ({type(exc).__name__}: "
                         f"{exc})") from None
    fs_found = _check_fs(fs_found, _where(p, name)) if fs_found is not None else None
    sig = _finish(x, p, name, fs_found, rpm)
    ctx = _read_context(p, ext)
    if ctx is not None:
        from dataclasses import replace
        sig = replace(sig, context=ctx)
    return sig



def _signal_file(path):
    """``path`` as a string, refused unless it is an existing regular file."""
    p = os.fspath(path)
    if not os.path.exists(p):
        raise SignalFileNotFoundError(2, "signal file not found", p)
    if not os.path.isfile(p):
        real = os.path.realpath(p)
        what = "a folder" if os.path.isdir(p) else "not a regular file (a device, FIFO or socket)"
        raise ValueError(f"{p!r}{' -> ' + repr(real) if real != os.path.abspath(p) else ''} "
                         f"is {what}; give a signal file")
    return p

def _read_context(path: str, ext: str):
    """The record's context dict, or None (absent, or not a JSON object)."""
    import json
    text = None
    try:
        if ext == ".npz":
            with np.load(path, allow_pickle=False) as z:
                if CONTEXT_KEY in z.files:
                    text = str(z[CONTEXT_KEY])
        elif ext == ".mat":
            from scipy import io as sio
            m = sio.loadmat(path, variable_names=[CONTEXT_KEY])
            if CONTEXT_KEY in m:
                text = str(np.asarray(m[CONTEXT_KEY]).reshape(-1)[0])
    except (OSError, ValueError, KeyError, IndexError):
        return None
    if not text:
        return None
    try:
        ctx = json.loads(text)
    except ValueError:
        return None
    return ctx if isinstance(ctx, dict) else None


def write_context(path, context) -> bool:
    """Add a context (a JSON-able dict) to a .npz or .mat record, in place and atomically;
    ``False`` for a format that has no room for it (.csv).

    Examples
    --------
    >>> import numpy as np, os, tempfile
    >>> p = os.path.join(tempfile.mkdtemp(), "a.npz")
    >>> np.savez(p, acceleration=np.ones(300), fs=1000.0, rpm=600.0)
    >>> write_context(p, {"bearing": {"name": "skf6205"}})
    True
    >>> load_signal(p).context["bearing"]["name"]
    'skf6205'
    """
    import json
    p = os.fspath(path)
    ext = os.path.splitext(p)[1].lower()
    text = json.dumps(context, default=float)
    tmp = p + ".ctx-tmp"
    if ext == ".npz":
        with np.load(p, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        arrays[CONTEXT_KEY] = np.array(text)
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, **arrays)
    elif ext == ".mat":
        from scipy import io as sio
        m = {k: v for k, v in sio.loadmat(p).items() if not k.startswith("__")}
        m[CONTEXT_KEY] = text
        with open(tmp, "wb") as fh:
            sio.savemat(fh, m)
    else:
        return False
    os.replace(tmp, p)
    return True
