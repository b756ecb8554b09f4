"""Clean ends for the processes we start: children die with their parent, and SIGTERM stops a
command the way Ctrl-C does.

* :func:`die_with_parent` (a pool initializer, or a ``preexec_fn``): on Linux the kernel sends
  the child ``SIGKILL`` when its parent dies, however it dies (``prctl(PR_SET_PDEATHSIG)``
  through ctypes). Elsewhere a daemon thread watches the parent's pid and ends the process.
* :func:`sigterm_as_interrupt`: while it is active, SIGTERM (and SIGHUP) raise
  :class:`Terminated`, a ``KeyboardInterrupt``, so every ``finally`` and every Ctrl-C path
  that ends children, removes partial files and flushes tables runs for them too.
"""
from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading

__all__ = ["die_with_parent", "sigterm_as_interrupt", "Terminated", "worker_init"]

_PR_SET_PDEATHSIG = 1


class Terminated(KeyboardInterrupt):
    """The process was asked to stop by a signal (``signum``: SIGTERM or SIGHUP)."""

    def __init__(self, signum):
        super().__init__(signal.Signals(signum).name)
        self.signum = int(signum)


def die_with_parent(sig=signal.SIGKILL):
    """Make this process receive ``sig`` when its parent dies (call it in the child).

    Returns True when the kernel does it (Linux), False when a watcher thread does.
    """
    parent = os.getppid()
    if sys.platform.startswith("linux"):
        try:
            import ctypes
            libc = ctypes.CDLL(None, use_errno=True)
            if libc.prctl(_PR_SET_PDEATHSIG, int(sig), 0, 0, 0) == 0:
                if os.getppid() != parent:       # the parent died before prctl took effect
                    os.kill(os.getpid(), int(sig))
                return True
        except (OSError, AttributeError):        # pragma: no cover - no libc prctl
            pass

    def watch():                                 # pragma: no cover - not Linux
        import time
        while os.getppid() == parent:
            time.sleep(0.5)
        os.kill(os.getpid(), int(sig))

    threading.Thread(target=watch, daemon=True, name="die-with-parent").start()
    return False


def worker_init():
    """Initializer of the sweep's pool workers: die with the parent; SIGTERM ends a worker at
    once (a forked worker would otherwise inherit the parent's handler and raise inside the
    case)."""
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    die_with_parent()


def _raise(signum, frame):
    raise Terminated(signum)


@contextlib.contextmanager
def sigterm_as_interrupt(signals=(signal.SIGTERM, signal.SIGHUP)):
    """Within the block, SIGTERM and SIGHUP raise :class:`Terminated` (a KeyboardInterrupt) in
    the main thread; the previous handlers come back after it. Outside the main thread this
    does nothing (Python only delivers signals there)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {}
    try:
        for s in signals:
            old[s] = signal.signal(s, _raise)
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
