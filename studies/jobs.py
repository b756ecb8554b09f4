"""Executors for many independent jobs: in this process, a local process pool, or a Dask
cluster, behind one small interface (``submit``, ``as_completed``, ``close``), and
:func:`map_jobs` on top of them. The sweeps (:mod:`studies.sweep`) and the reproduction
(:mod:`studies.shah2019`) run their cases here.

Examples
--------
>>> from studies.jobs import map_jobs
>>> map_jobs(abs, [-1, 2, -3], workers=1, progress=False)
[1, 2, 3]
"""
from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import os
import sys

from solvers.progress import Progress
from bearing_cy.plumbing.proc import worker_init


class _LazyFuture:
    def __init__(self, fn, args):
        self.fn, self.args, self._done, self._value = fn, args, False, None

    def result(self):
        if not self._done:
            self._value, self._done = self.fn(*self.args), True
        return self._value


class InlineExecutor:
    """Runs each job in this process when its result is asked for (``workers=1``)."""

    def submit(self, fn, *args):
        return _LazyFuture(fn, args)

    def as_completed(self, futures):
        yield from futures

    def close(self, cancel=False):
        pass


class LocalExecutor:
    """A process pool on this machine (fork start on Linux: workers inherit the imported
    compiled kernels and ``sys.path``). The workers die with this process however it ends
    (:func:`bearing_cy.plumbing.proc.worker_init`: a parent-death signal on Linux), so a killed sweep
    leaves no orphans."""

    def __init__(self, workers):
        ctx = mp.get_context("fork") if sys.platform.startswith("linux") else None
        self.pool = cf.ProcessPoolExecutor(workers, mp_context=ctx, initializer=worker_init)

    def submit(self, fn, *args):
        return self.pool.submit(fn, *args)

    def as_completed(self, futures):
        return cf.as_completed(futures)

    def close(self, cancel=False):
        if cancel:
            # Ctrl-C or a callback's exception: stop the running cases too, not only the queue
            for p in list(getattr(self.pool, "_processes", {}).values()):
                p.terminate()
        self.pool.shutdown(wait=True, cancel_futures=cancel)


class DaskExecutor:
    """Jobs on a Dask distributed cluster: ``scheduler`` is an address (``tcp://host:8786``) or
    a ``distributed.Client``. dask is imported here only. The workers need bearing_cy, solvers and
    studies importable (installed, or the same ``sys.path``); results travel back to this process, so
    no shared file system is needed."""

    def __init__(self, scheduler):
        try:
            import distributed
        except ImportError as e:
            raise ImportError("a Dask scheduler needs dask.distributed: pip install "
                              "'bearing_cy[sweep]' (dask, distributed)") from e
        self._distributed = distributed
        if isinstance(scheduler, distributed.Client):
            self.client, self._own = scheduler, False
        else:
            self.client, self._own = distributed.Client(scheduler), True
        self._futures = []

    def submit(self, fn, *args):
        fut = self.client.submit(fn, *args, pure=False)
        self._futures.append(fut)
        return fut

    def as_completed(self, futures):
        return self._distributed.as_completed(futures)

    def close(self, cancel=False):
        if cancel and self._futures:
            self.client.cancel(self._futures)
        self._futures = []
        if self._own:
            self.client.close()


def make_executor(workers=None, scheduler=None, n_jobs=None):
    """The executor a sweep uses: Dask when ``scheduler`` is given, else a local process pool
    (``workers`` processes, default the CPU count) or, for one worker, this process."""
    if scheduler is not None:
        return DaskExecutor(scheduler)
    if workers is not None:
        from bearing_cy.plumbing.validate import check_int
        check_int("workers", workers, "processes", 1, 4096)   # 0 is not "all CPUs"
    workers = workers or os.cpu_count() or 1
    if n_jobs is not None:
        workers = min(workers, max(1, n_jobs))
    return InlineExecutor() if workers == 1 else LocalExecutor(workers)


def _indexed(fn, i, job):
    # the index travels with the job: results are put back in order whatever the executor
    return i, fn(job)


def map_jobs(fn, jobs, *, workers=None, scheduler=None, progress=None, label="cases"):
    """``[fn(job) for job in jobs]`` on a sweep executor (:func:`make_executor`), in job order,
    with a progress bar; Ctrl-C or an error stops the running jobs too. For callers that want
    their own per-case summary instead of the table of :func:`run_sweep`."""
    jobs = list(jobs)
    if progress is None:
        progress = sys.stderr.isatty()
    bar = Progress(len(jobs), label, enabled=bool(progress))
    ex = make_executor(workers, scheduler, n_jobs=len(jobs))
    try:
        futs = [ex.submit(_indexed, fn, i, job) for i, job in enumerate(jobs)]
        out = [None] * len(jobs)
        for done, fut in enumerate(ex.as_completed(futs), 1):
            i, value = fut.result()
            out[i] = value
            bar.update(done)
    except BaseException:
        ex.close(cancel=True)
        raise
    ex.close()
    bar.close()
    return out
