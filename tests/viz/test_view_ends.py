"""``bearing-cy view --web`` ends cleanly (issue 14, finding 10; issue 13's view items): the
gRPC port is an option, a port in use is an error (exit 2) before anything starts, the URL is
printed, and SIGTERM or SIGKILL of the CLI ends the viewer child with it."""
from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

ROOT = Path(__file__).resolve().parents[2]


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _port_open(port):
    try:
        with socket.create_connection(("127.0.0.1", port), timeout=0.5):
            return True
    except OSError:
        return False


def _start_view(rrd_path):
    port, grpc = _free_port(), _free_port()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.Popen([sys.executable, "-m", "studies.cli", "view", str(rrd_path), "--web",
                          "--no-browser", "--port", str(port), "--grpc-port", str(grpc)],
                         env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    line = ""
    end = time.monotonic() + 60
    while "Rerun web viewer:" not in line:          # the URL, printed once it is served
        line = p.stderr.readline()
        if not line and p.poll() is not None or time.monotonic() > end:
            p.kill()
            pytest.fail(f"the viewer did not start (rc {p.poll()})")
    url = line.split("Rerun web viewer:", 1)[1].strip()
    assert url.startswith(f"http://127.0.0.1:{port}/") and str(grpc) in url
    kids = psutil.Process(p.pid).children(recursive=True)
    assert kids and _port_open(port) and _port_open(grpc)
    return p, kids, port, grpc


def _gone(procs, ports, timeout=20.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        alive = [k for k in procs if k.is_running() and k.status() != psutil.STATUS_ZOMBIE]
        if not alive and not any(_port_open(x) for x in ports):
            return True
        time.sleep(0.1)
    for k in procs:                                 # never leave one behind
        try:
            k.kill()
        except psutil.NoSuchProcess:
            pass
    return False


def test_sigterm_of_view_ends_the_viewer(rr, rrd_path):
    p, kids, port, grpc = _start_view(rrd_path)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 143 and "Traceback" not in err
    assert _gone(kids, (port, grpc))


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_sigkill_of_view_ends_the_viewer(rr, rrd_path):
    p, kids, port, grpc = _start_view(rrd_path)
    p.send_signal(signal.SIGKILL)
    p.wait(30)
    assert _gone(kids, (port, grpc))


@pytest.mark.parametrize("which", ["--port", "--grpc-port"])
def test_a_port_in_use_is_exit_2_before_anything_starts(rr, rrd_path, which, capsys):
    from studies.cli import main
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        busy = s.getsockname()[1]
        other = _free_port()
        ports = {"--port": busy, "--grpc-port": other} if which == "--port" else \
            {"--port": other, "--grpc-port": busy}
        before = set(psutil.Process().children(recursive=True))
        rc = main(["view", str(rrd_path), "--web", "--no-browser",
                   "--port", str(ports["--port"]), "--grpc-port", str(ports["--grpc-port"])])
    err = capsys.readouterr().err
    assert rc == 2 and f"{which} {busy} on 127.0.0.1 is in use" in err and "Traceback" not in err
    assert set(psutil.Process().children(recursive=True)) == before      # nothing started
