"""Stream a simulation to disk in chunks: bounded memory however long the run.

:class:`ChunkWriter` is an observer of :func:`solvers.simulate` (the same protocol as
:class:`viz.RerunObserver`): every chunk is appended to one ``.npy`` file per array, nothing is
kept in memory. ``simulate(..., stream_to=path, keep="none")`` uses it and returns a
:class:`~solvers.result.Result` whose arrays are read-only memory maps of those files.

The run folder holds ``t.npy`` (m,), ``y.npy`` (m, n), ``f_in.npy``, ``f_out.npy`` (m, N_b),
``acc.npy`` (m, 2), ``events.npz`` and ``meta.json`` (scenario, solver, status, stats,
options); :meth:`Result.load(path) <solvers.result.Result.load>` reopens it. It is written in a
temporary folder next to ``path`` and renamed onto ``path`` when the run finishes (also after a
solver failure: the partial run is kept); an interrupted run (Ctrl-C, an exception) leaves
nothing behind.
"""
from __future__ import annotations

import ast
import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

ARRAYS = ("t", "y", "f_in", "f_out", "acc")
_HEADER = 256          # bytes reserved for the .npy header (rewritten with the final shape)


def _npy_header(shape) -> bytes:
    d = {"descr": "<f8", "fortran_order": False, "shape": tuple(int(s) for s in shape)}
    body = repr(d).encode("latin1")
    pre = b"\x93NUMPY\x01\x00"
    room = _HEADER - len(pre) - 2
    if len(body) + 1 > room:
        raise ValueError(f"npy header too long for shape {shape}")
    body = body + b" " * (room - len(body) - 1) + b"\n"
    return pre + len(body).to_bytes(2, "little") + body


class _NpyAppender:
    """A float64 C-order .npy file that grows along its first axis."""

    def __init__(self, path, tail):
        self.path, self.tail, self.rows = Path(path), tuple(tail), 0
        self.fh = open(self.path, "wb")
        self.fh.write(_npy_header((0, *self.tail)))

    def append(self, a):
        a = np.ascontiguousarray(a, dtype="<f8")
        if a.shape[1:] != self.tail:
            raise ValueError(f"{self.path.name}: chunk of shape {a.shape}, expected (m, "
                             f"{', '.join(map(str, self.tail))})")
        self.fh.write(a.tobytes())   # one chunk at a time: memory bounded by the chunk
        self.rows += a.shape[0]

    def close(self):
        if self.fh is None:
            return
        self.fh.seek(0)
        self.fh.write(_npy_header((self.rows, *self.tail)))
        self.fh.flush()
        os.fsync(self.fh.fileno())
        self.fh.close()
        self.fh = None

    def discard(self):
        if self.fh is not None:
            self.fh.close()
            self.fh = None


class ChunkWriter:
    """Observer that streams every chunk of a :func:`solvers.simulate` run to a folder.

    Parameters
    ----------
    path : str or Path
        The run folder to create (replaced if it exists, once the run has finished).

    Examples
    --------
    >>> import os, tempfile
    >>> from solvers import simulate, Result
    >>> from solvers.stream import ChunkWriter
    >>> d = os.path.join(tempfile.mkdtemp(), "run")
    >>> r = simulate(duration=0.02, settle=0.0, observer=ChunkWriter(d))
    >>> q = Result.load(d)                 # memory-mapped
    >>> q.t.shape == r.t.shape, bool((q.y == r.y).all())
    (True, True)
    """

    def __init__(self, path):
        self.path = Path(path)
        self._tmp = None
        self._files = None
        self._events = []
        self.rows = 0

    # ----- observer protocol -----------------------------------------------------------------
    def start(self, scenario, nb):
        self.abort()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._tmp = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.", suffix=".tmp",
                                          dir=self.path.parent))
        nb = int(nb)
        n = 2 * (2 + nb)
        tails = {"t": (), "y": (n,), "f_in": (nb,), "f_out": (nb,), "acc": (2,)}
        self._files = {k: _NpyAppender(self._tmp / f"{k}.npy", tails[k]) for k in ARRAYS}
        self._events = []
        self.rows = 0

    def chunk(self, t, y, f_in, f_out, acc_s, acc_h, events):
        if self._files is None:
            raise RuntimeError("ChunkWriter.chunk called before start (or after finish)")
        t = np.asarray(t, float)
        m = t.shape[0]
        if m:
            f = self._files
            f["t"].append(t)
            f["y"].append(np.asarray(y, float).reshape(m, -1))
            f["f_in"].append(f_in)
            f["f_out"].append(f_out)
            f["acc"].append(np.column_stack([acc_s, acc_h]))
            self.rows += m
        if events is not None and len(events):
            self._events.append(events)

    def finish(self, result):
        if self._files is None:
            return
        from bearing_cy._io import replace_dir
        from .events import EventLog
        try:
            for f in self._files.values():
                f.close()
            # the complete log (the chunks' events are the same rows; the result's is
            # authoritative, e.g. events found after the last chunk)
            ev = result.events if len(result.events) >= sum(map(len, self._events)) else \
                EventLog.concat(self._events)
            np.savez(self._tmp / "events.npz", **ev.as_dict())
            meta = result._meta()
            with open(self._tmp / "meta.json", "w") as fh:
                json.dump(meta, fh, default=float)
            replace_dir(self._tmp, self.path)
        except BaseException:
            self.abort()
            raise
        self._tmp = None
        self._files = None
        self._events = []

    def abort(self, exc=None):
        """Drop the partial run folder (called by :func:`solvers.simulate` on an exception)."""
        if self._files is not None:
            for f in self._files.values():
                f.discard()
        self._files = None
        if self._tmp is not None:
            shutil.rmtree(self._tmp, ignore_errors=True)
        self._tmp = None
        self._events = []


class Tee:
    """Hand every observer call to several observers in turn (streaming and viz together)."""

    def __init__(self, *observers):
        self.observers = [o for o in observers if o is not None]

    def start(self, scenario, nb):
        for o in self.observers:
            o.start(scenario, nb)

    def chunk(self, *args):
        for o in self.observers:
            o.chunk(*args)

    def finish(self, result):
        for o in self.observers:
            o.finish(result)

    def abort(self, exc=None):
        for o in self.observers:
            abort = getattr(o, "abort", None)
            if abort is not None:
                abort(exc)


def load_run(path):
    """The arrays (memory maps), event log and metadata of a run folder."""
    from .events import EventLog
    p = Path(path)
    arrays = {}
    for k in ARRAYS:
        shape = _read_header_shape(p / f"{k}.npy")
        # numpy cannot memory-map an empty array
        arrays[k] = np.load(p / f"{k}.npy", mmap_mode="r" if shape[0] else None)
    with np.load(p / "events.npz", allow_pickle=False) as z:
        ev = EventLog.from_dict({k: z[k] for k in z.files})
    with open(p / "meta.json") as fh:
        meta = json.load(fh)
    return arrays, ev, meta


def _read_header_shape(path):
    """Shape recorded in a .npy header (for tests)."""
    with open(path, "rb") as fh:
        fh.read(8)
        hl = int.from_bytes(fh.read(2), "little")
        return ast.literal_eval(fh.read(hl).decode("latin1"))["shape"]
