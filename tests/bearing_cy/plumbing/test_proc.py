"""Children die with their parent, and SIGTERM unwinds like Ctrl-C (issue 14, finding 10): the
building blocks, with SIGKILL and SIGTERM of a real parent process."""
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]

_PARENT = textwrap.dedent("""
    import os, sys, time, multiprocessing as mp
    sys.path.insert(0, {root!r})
    from bearing_cy.plumbing.proc import worker_init, sigterm_as_interrupt

    def child(init):
        if init:
            worker_init()
        time.sleep(300)

    if __name__ == "__main__":
        init = sys.argv[1] == "1"
        ctx = mp.get_context("fork")
        kids = [ctx.Process(target=child, args=(init,)) for _ in range(2)]
        for k in kids:
            k.start()
        try:
            with sigterm_as_interrupt():
                # ready only once the handler is in: a SIGTERM sent on this line is handled
                print(" ".join(str(k.pid) for k in kids), flush=True)
                time.sleep(300)
        except KeyboardInterrupt as e:
            for k in kids:
                k.terminate()
            for k in kids:
                k.join()
            print("unwound", type(e).__name__, flush=True)
            sys.exit(143)
""")


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie is dead for our purpose (its parent is gone, init reaps it)
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


def _wait_dead(pids, timeout=20.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end and any(_alive(p) for p in pids):
        time.sleep(0.05)
    return [p for p in pids if _alive(p)]


def _start(init):
    p = subprocess.Popen([sys.executable, "-c", _PARENT.format(root=str(ROOT)), init],
                         stdout=subprocess.PIPE, text=True)
    pids = [int(x) for x in p.stdout.readline().split()]
    assert len(pids) == 2 and all(_alive(k) for k in pids)
    return p, pids


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_workers_die_when_the_parent_is_killed():
    p, pids = _start("1")
    p.send_signal(signal.SIGKILL)
    p.wait(30)
    assert _wait_dead(pids) == []


def test_without_the_initializer_workers_outlive_a_killed_parent():
    """The control: the failure of finding 10 reproduced, then cleaned up."""
    p, pids = _start("0")
    p.send_signal(signal.SIGKILL)
    p.wait(30)
    try:
        time.sleep(0.3)
        assert all(_alive(k) for k in pids)
    finally:
        for k in pids:
            os.kill(k, signal.SIGKILL)


def test_sigterm_unwinds_like_ctrl_c():
    p, pids = _start("1")
    p.send_signal(signal.SIGTERM)
    out, _ = p.communicate(timeout=30)
    assert p.returncode == 143 and "unwound Terminated" in out
    assert _wait_dead(pids) == []
