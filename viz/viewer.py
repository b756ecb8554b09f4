"""The Rerun viewer process: open a recording in the native viewer or serve the web viewer on
127.0.0.1, as a child process that ends with its parent (``bearing-cy view``).

Needs the ``rerun`` executable of rerun-sdk (the ``viz`` extra); nothing else of Rerun is
imported.
"""
from __future__ import annotations

import atexit
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import webbrowser
from pathlib import Path
from bearing_cy.plumbing.proc import die_with_parent
from bearing_cy.plumbing.output import check_set


def rerun_executable():
    """The ``rerun`` command: next to the running Python first, then on PATH."""
    here = Path(sys.executable).parent
    for name in ("rerun", "rerun.exe"):
        p = here / name
        if p.is_file() and os.access(p, os.X_OK):
            return str(p)
    p = shutil.which("rerun")
    if p is None:
        raise FileNotFoundError("the `rerun` executable was not found next to "
                                f"{sys.executable} nor on PATH; pip install 'rerun-sdk==0.41.*'")
    return p


def rerun_binary():
    """The viewer binary itself (rerun-sdk's ``rerun_cli/rerun``) when it can be found, else the
    ``rerun`` command. The command is a Python script that runs the binary as *its* child; a
    parent-death signal set for the script would not reach the binary, so the binary is started
    directly when possible."""
    import importlib.util
    spec = importlib.util.find_spec("rerun_cli")
    if spec is not None and spec.origin:
        p = Path(spec.origin).parent / ("rerun.exe" if os.name == "nt" else "rerun")
        if p.is_file() and os.access(p, os.X_OK):
            return str(p)
    return rerun_executable()


def check_port_free(port, flag="port"):
    """ValueError naming ``flag`` if 127.0.0.1:``port`` is taken (or not a port)."""
    if isinstance(port, bool) or not isinstance(port, int) or not 1 <= port <= 65535:
        raise ValueError(f"{flag} = {port!r} is out of range; accepted range [1, 65535]")
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError as e:
            raise ValueError(f"{flag} {port} on 127.0.0.1 is in use ({e.strerror}); give "
                             f"another") from None
    return port


def _child_setup():
    """In the viewer child, before exec: end with us, however we end."""
    die_with_parent(signal.SIGTERM)


def _free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _port_open(port, host="127.0.0.1"):
    try:
        with socket.create_connection((host, port), timeout=0.5):
            return True
    except OSError:
        return False


class ViewerProcess:
    """A running Rerun viewer child (native or web). ``close()`` ends it and its children (the
    ``rerun`` script starts the native binary as a child); also called at interpreter exit."""

    def __init__(self, proc, web, port, grpc_port, url):
        self.proc, self.web, self.port, self.grpc_port, self.url = proc, web, port, grpc_port, url
        atexit.register(self.close)

    @property
    def pid(self):
        return self.proc.pid

    def alive(self):
        return self.proc.poll() is None

    def wait(self, timeout=None):
        return self.proc.wait(timeout)

    def close(self, timeout=5.0):
        p = self.proc
        if p is None:
            return
        self.proc = None
        atexit.unregister(self.close)
        _kill_tree(p, timeout)
        self.proc = p  # keep returncode readable

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def __repr__(self):
        return (f"ViewerProcess(pid={self.proc.pid if self.proc else None}, web={self.web}, "
                f"url={self.url!r})")


def _kill_tree(p, timeout):
    """End the child's process group (it was started in a new session), then reap it."""
    if os.name == "posix":
        try:
            os.killpg(p.pid, signal.SIGTERM)
        except ProcessLookupError:
            pass
        deadline = time.monotonic() + timeout
        while True:
            p.poll()  # reap the leader, so that the group test below can turn false
            try:
                os.killpg(p.pid, 0)  # anyone of the group left?
            except ProcessLookupError:
                break
            if time.monotonic() > deadline:
                try:
                    os.killpg(p.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                break
            time.sleep(0.05)
    else:  # pragma: no cover
        p.terminate()
    try:
        p.wait(timeout)
    except subprocess.TimeoutExpired:  # pragma: no cover
        p.kill()
        p.wait(timeout)


#: the first bytes of a Rerun recording (RRF0 of old releases, RRF2 of current ones)
RRD_MAGICS = (b"RRF0", b"RRF1", b"RRF2")


def check_recording(path):
    """Refuse what is not a Rerun recording before a viewer starts: a missing file
    (FileNotFoundError), a file without the ``.rrd`` magic bytes, or a recording of a set whose
    manifest says it is incomplete (ValueError naming it)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no recording at {path}")
    with open(path, "rb") as fh:
        head = fh.read(4)
    if head not in RRD_MAGICS:
        raise ValueError(f"{str(path)!r} is not a Rerun recording (it starts with {head!r}, "
                         f"not {RRD_MAGICS[-1]!r}); give a .rrd file written by bearing-cy "
                         f"simulate --rrd")
    check_set(path, what="the recording")
    return path


def view(path, web=False, port=9090, open_browser=True, *, grpc_port=9876, block=True,
         renderer=None, startup_timeout=30.0):
    """Open a recording in the Rerun viewer, bound to 127.0.0.1 only.

    Parameters
    ----------
    path : str or Path
        The ``.rrd`` file.
    web : bool
        False: the native viewer (``rerun FILE --bind 127.0.0.1 --port GRPC``). True: serve the
        web viewer (``rerun FILE --web-viewer --bind 127.0.0.1 --web-viewer-port PORT --port
        GRPC``): the page on ``port``, the recording over gRPC-web on ``grpc_port``.
    port : int or None
        Web viewer HTTP port (None: a free one).
    open_browser : bool
        Web: open the page in the default browser once it is served.
    grpc_port : int or None
        The viewer's gRPC port (None: a free one).
    block : bool
        True: wait until the viewer exits (Ctrl-C ends it) and return its exit code.
        False: return a :class:`ViewerProcess` at once (a context manager; ``close()`` ends it).
    renderer : str, optional
        ``webgl`` or ``webgpu`` for the web viewer, added to the page URL.
    startup_timeout : float
        Seconds to wait for the web viewer's ports.

    Returns
    -------
    int or ViewerProcess
    """
    path = Path(path)
    check_recording(path)
    if web and port is not None and grpc_port is not None and int(port) == int(grpc_port):
        raise ValueError(f"port = grpc_port = {port}: the web viewer's page and its gRPC "
                         f"server need two different ports")
    port = _free_port() if (web and port is None) else port
    grpc_port = _free_port() if grpc_port is None else grpc_port
    check_port_free(grpc_port, "grpc_port")
    if web:
        check_port_free(port, "port")
    cmd, env, url = _viewer_command(path, web, port, grpc_port, renderer)
    proc = subprocess.Popen(cmd, env=env, stdin=subprocess.DEVNULL,
                            start_new_session=(os.name == "posix"),
                            preexec_fn=_child_setup if sys.platform.startswith("linux") else None)
    vp = ViewerProcess(proc, web, port, grpc_port, url)
    try:
        if web:
            _wait_serving(proc, port, grpc_port, startup_timeout)
            print(f"Rerun web viewer: {url}", file=sys.stderr, flush=True)
            if open_browser:
                webbrowser.open(url)
        if not block:
            return vp
        try:
            return proc.wait()
        except KeyboardInterrupt as e:
            from bearing_cy.plumbing.proc import Terminated
            if isinstance(e, Terminated):
                raise                  # SIGTERM: the caller reports it (the child ends below)
            return 130
    except BaseException:
        vp.close()
        raise
    finally:
        if block:
            vp.close()


def _viewer_command(path, web, port, grpc_port, renderer):
    """``(command, environment, URL)`` of the rerun viewer on ``path`` (the URL: the web
    viewer's page, None for the native viewer)."""
    cmd = [rerun_binary(), str(path), "--bind", "127.0.0.1", "--port", str(grpc_port)]
    env = dict(os.environ)
    url = None
    if web:
        cmd += ["--web-viewer", "--web-viewer-port", str(port)]
        if renderer:
            cmd += ["--renderer", renderer]
        # rerun would open a browser itself; we open it (or not) ourselves, with a known URL
        env["BROWSER"] = shutil.which("true") or "true"
        from urllib.parse import quote
        url = (f"http://127.0.0.1:{port}/?url="
               + quote(f"rerun+http://127.0.0.1:{grpc_port}/proxy", safe=""))
        if renderer:
            url += f"&renderer={renderer}"
    return cmd, env, url


def _wait_serving(proc, port, grpc_port, startup_timeout):
    """Wait until the web viewer serves both ports (an error if it exits or times out)."""
    deadline = time.monotonic() + startup_timeout
    while not (_port_open(port) and _port_open(grpc_port)):
        if proc.poll() is not None:
            raise RuntimeError(f"the rerun viewer exited with code {proc.returncode} "
                               f"before serving (ports {port}, {grpc_port} in use?)")
        if time.monotonic() > deadline:
            raise TimeoutError(f"the web viewer did not serve on 127.0.0.1:{port} "
                               f"within {startup_timeout:g} s")
        time.sleep(0.1)
