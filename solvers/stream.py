"""Stream a simulation to disk in chunks: bounded memory however long the run.

:class:`ChunkWriter` is an observer of :func:`solvers.simulate` (the same protocol as
:class:`viz.RerunObserver`): every chunk is appended to one ``.npy`` file per array, nothing is
kept in memory. ``simulate(..., stream_to=path, keep="none")`` uses it and returns a
:class:`~solvers.result.Result` whose arrays are read-only memory maps of those files.

The run folder holds ``t.npy`` (m,), ``y.npy`` (m, n), ``f_in.npy``, ``f_out.npy`` (m, N_b),
``acc.npy`` (m, 2), ``events.npz``, ``meta.json`` (scenario, solver, status, stats, options)
and the marker ``.bearing-cy`` (:func:`bearing_cy.plumbing.output.claim_output_dir`);
:meth:`Result.load(path) <solvers.result.Result.load>` reopens it. The ``.npy`` files are
NumPy's own format, made by :func:`numpy.lib.format.open_memmap` (:mod:`solvers.npyfile`).

Nothing a user owns is touched: the folder is claimed before the run starts (a new or empty
folder, or a run folder of ours; anything else is refused unless ``overwrite=True``, which adds
our files next to the user's and deletes nothing; a regular file is never turned into a
folder), and the folder's permission bits are left alone. The arrays are written under
temporary names inside the folder and renamed onto their names when the run finishes (also
after a solver failure: the partial run is kept), ``meta.json`` last; an interrupted run
(Ctrl-C, an exception) removes its temporaries, and the folder too if the run created it.
"""
from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path

import numpy as np

from .npyfile import NpyAppender, npy_info
from bearing_cy.plumbing.output import (tmp_prefix_name, claim_output_dir, atomic_path,
                                        atomic_write, remove_if_unused)
from .events import EventLog

ARRAYS = ("t", "y", "f_in", "f_out", "acc")
RUN_FILES = tuple(f"{k}.npy" for k in ARRAYS) + ("events.npz", "meta.json")


def _tmp_in(folder, name):
    fd, p = tempfile.mkstemp(prefix=f".{tmp_prefix_name(name)}.", suffix=".tmp", dir=folder)
    os.close(fd)
    return Path(p)


class ChunkWriter:
    """Observer that streams every chunk of a :func:`solvers.simulate` run to a folder.

    Parameters
    ----------
    path : str or Path
        The run folder: created, or an empty folder, or a run folder of ours (its run files are
        replaced when the new run has finished).
    overwrite : bool
        Also accept a non-empty folder that is not ours: the run's files are added to it and
        nothing else there is touched.
    rows : int
        Output rows the run will produce, if known (the files are made at that size at once).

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

    def __init__(self, path, *, overwrite=False, rows=0):
        self.path = Path(os.fspath(path))
        self.overwrite = bool(overwrite)
        self.capacity = int(rows)
        self._files = None
        self._tmps = {}
        self._events = []
        self._created = False
        self.rows = 0

    # ----- observer protocol -----------------------------------------------------------------
    def start(self, scenario, nb):
        self.abort()
        self._created = not os.path.lexists(self.path)
        claim_output_dir(self.path, "run", overwrite=self.overwrite, flag="stream_to")
        self._nb = int(nb)
        self._files = {}
        self._tmps = {}
        self._events = []
        self.rows = 0

    def _open(self, k, tail):
        tmp = _tmp_in(self.path, f"{k}.npy")
        self._tmps[k] = tmp
        self._files[k] = NpyAppender(tmp, tail, capacity=self.capacity)
        return self._files[k]

    def _file(self, k, tail):
        f = self._files.get(k)
        return f if f is not None else self._open(k, tail)

    def chunk(self, t, y, f_in, f_out, acc_s, acc_h, events):
        if self._files is None:
            raise RuntimeError("ChunkWriter.chunk called before start (or after finish)")
        t = np.asarray(t, float)
        m = t.shape[0]
        if m:
            y = np.asarray(y, float).reshape(m, -1)
            f_in, f_out = np.asarray(f_in, float), np.asarray(f_out, float)
            self._file("t", ()).append(t)
            self._file("y", y.shape[1:]).append(y)     # the state's width as the kernel has it
            self._file("f_in", f_in.shape[1:]).append(f_in)
            self._file("f_out", f_out.shape[1:]).append(f_out)
            self._file("acc", (2,)).append(np.column_stack([acc_s, acc_h]))
            self.rows += m
        if events is not None and len(events):
            self._events.append(events)

    def finish(self, result):
        if self._files is None:
            return
        try:
            tails = {"t": (), "y": tuple(np.shape(result.y)[1:]), "f_in": (self._nb,),
                     "f_out": (self._nb,), "acc": (2,)}
            for k in ARRAYS:               # a run that stopped before its first output row
                self._file(k, tails[k]).close()
            # the complete log (the chunks' events are the same rows; the result's is
            # authoritative, e.g. events found after the last chunk)
            ev = result.events if len(result.events) >= sum(map(len, self._events)) else \
                EventLog.concat(self._events)
            with contextlib.suppress(FileNotFoundError):
                os.unlink(self.path / "meta.json")          # ours: the old run is incomplete now
            for k in ARRAYS:
                os.replace(self._tmps.pop(k), self.path / f"{k}.npy")
            with atomic_path(self.path / "events.npz") as tmp:
                np.savez(tmp, **ev.as_dict())
            with atomic_write(self.path / "meta.json") as fh:
                json.dump(result._meta(), fh, default=float)
        except BaseException:
            self.abort()
            raise
        self._files = None
        self._events = []

    def abort(self, exc=None):
        """Drop the partial run (called by :func:`solvers.simulate` on an exception): the
        temporaries, and the folder if this run created it and nothing else is in it."""
        if self._files is not None:
            for f in self._files.values():
                f.discard()
        for tmp in self._tmps.values():
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        if self._files is not None and self._created:
            remove_if_unused(self.path)
        self._files = None
        self._tmps = {}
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
    """The arrays (read-only memory maps), event log and metadata of a run folder.

    Raises ValueError naming the folder when it is not a complete run folder.
    """
    from numpy.lib.format import open_memmap

    p = Path(path)
    missing = [n for n in RUN_FILES if not (p / n).is_file()]
    if missing:
        raise ValueError(f"{str(p)!r} is not a complete run folder of solvers.simulate("
                         f"stream_to=...): {', '.join(missing)} missing")
    arrays = {}
    for k in ARRAYS:
        shape, _, _ = npy_info(p / f"{k}.npy")
        # numpy cannot memory-map an empty array
        arrays[k] = open_memmap(p / f"{k}.npy", mode="r") if shape[0] else \
            np.load(p / f"{k}.npy")
    with np.load(p / "events.npz", allow_pickle=False) as z:
        ev = EventLog.from_dict({k: z[k] for k in z.files})
    with open(p / "meta.json") as fh:
        meta = json.load(fh)
    return arrays, ev, meta
