"""viz.view: the web viewer on loopback only, its page and the recording fetched over
127.0.0.1, and (if Debian's chromium is installed) a screenshot of the rendered viewer.

Every wait is bounded and every child is ended (its whole process group)."""
from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import time
import urllib.request
import warnings

import numpy as np
import psutil
import pytest

from _chromium import Chromium, chromium_executable
from _rrd import scalars


def _no_proxy_get(url, timeout=10.0):
    opener = urllib.request.build_opener(urllib.request.ProxyHandler({}))
    with opener.open(url, timeout=timeout) as resp:
        return resp.status, resp.read()


def _group_alive(pgid):
    try:
        os.killpg(pgid, 0)
        return True
    except ProcessLookupError:
        return False


def _listening(proc):
    """(ip, port) of every listening TCP socket of ``proc`` and its children."""
    out = []
    procs = [proc] + proc.children(recursive=True)
    for p in procs:
        try:
            conns = p.net_connections(kind="inet") if hasattr(p, "net_connections") \
                else p.connections(kind="inet")
        except psutil.NoSuchProcess:
            continue
        out += [c.laddr[:2] for c in conns if c.status == psutil.CONN_LISTEN]
    return out


@pytest.fixture
def web_viewer(rr, rrd_path):
    import viz
    vp = viz.view(rrd_path, web=True, port=None, grpc_port=None, open_browser=False,
                  block=False, renderer="webgl", startup_timeout=30.0)
    try:
        yield vp
    finally:
        vp.close()
        assert not _group_alive(vp.pid), "viewer process group still alive after close()"


def test_web_viewer_serves_page_and_recording_on_loopback(web_viewer, result, tmp_path):
    vp = web_viewer
    assert vp.url.startswith(f"http://127.0.0.1:{vp.port}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1")
    # bound to loopback only: every listening socket of the viewer's tree is on 127.0.0.1
    deadline = time.monotonic() + 10
    while True:
        socks = _listening(psutil.Process(vp.pid))
        ports = {p for _, p in socks}
        if {vp.port, vp.grpc_port} <= ports or time.monotonic() > deadline:
            break
        time.sleep(0.2)
    assert {vp.port, vp.grpc_port} <= ports, socks
    assert all(ip == "127.0.0.1" for ip, _ in socks), socks

    # the page
    status, body = _no_proxy_get(f"http://127.0.0.1:{vp.port}/")
    assert status == 200 and b"Rerun" in body and b"<html" in body.lower()

    # the recording, over gRPC-web on loopback: `rerun download` from the viewer's proxy (a
    # live stream that never ends: wait until the data is in, then end the downloader)
    import viz
    out = tmp_path / "dl"
    out.mkdir()
    dl = subprocess.Popen([viz.rerun_executable(), "download", "-o", str(out),
                           f"rerun+http://127.0.0.1:{vp.grpc_port}/proxy"],
                          stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                          stderr=subprocess.DEVNULL, start_new_session=True)
    got = None
    try:
        import rerun as rr
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and got is None:
            time.sleep(0.5)
            for f in out.glob("*.rrd"):
                try:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")  # no footer in a live download
                        st = rr.chunk.RrdReader(f).stream().collect()
                    t, v = scalars(st, "/forces/outer/ball_3")
                except Exception:
                    continue
                if len(v) == len(result.t):
                    got = (st, t, v)
    finally:
        os.killpg(dl.pid, signal.SIGTERM)
        try:
            dl.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(dl.pid, signal.SIGKILL)
            dl.wait(10)
    assert got is not None, "the recording did not come through the viewer's gRPC port"
    st, t, v = got
    np.testing.assert_array_equal(v, result.f_out[:, 3])
    assert "/spectra/velocity" in st.schema().entity_paths()


def test_view_ends_its_child_when_closed(rr, rrd_path):
    import viz
    vp = viz.view(rrd_path, web=True, port=None, grpc_port=None, open_browser=False,
                  block=False)
    port = vp.port
    assert vp.alive()
    vp.close()
    assert not _group_alive(vp.pid)
    with pytest.raises(OSError):
        socket.create_connection(("127.0.0.1", port), timeout=1).close()


@pytest.mark.skipif(chromium_executable() is None,
                    reason="headless chromium not installed (apt-get install -y chromium)")
def test_web_viewer_renders_in_headless_chromium(web_viewer, result, tmp_path):
    """Software WebGL (SwiftShader); the data shows some seconds after load (15 s here, more on
    a loaded machine: the screenshot is retaken until the data shows, 120 s at most). The
    viewer opens paused at the first kept sample, so the ring's balls are drawn in their load
    colours of that instant (not an empty ring at the first settling event)."""
    import io

    from PIL import Image

    from bearing_cy.static import load_distribution
    from viz.rerun_log import load_colours
    scale = 4.0 * load_distribution(result.scenario)["q_max"]      # the observer's default
    packed = load_colours(np.maximum(result.f_in[0], result.f_out[0]), scale)
    ball_rgb = np.unique(np.stack([(packed >> 24) & 255, (packed >> 16) & 255,
                                   (packed >> 8) & 255], axis=1).astype(int), axis=0)

    def counts(png):
        img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
        magenta = (np.abs(img - np.array([255, 40, 200])).max(axis=2) < 40).sum()
        near = np.zeros(img.shape[:2], bool)
        for c in ball_rgb:
            near |= np.abs(img - c).max(axis=2) <= 10
        return img, magenta, int(near.sum())

    with Chromium(tmp_path / "chromium-profile") as c:
        png = c.screenshot(web_viewer.url, timeout=180.0,
                           until=lambda p: counts(p)[1] > 50 and counts(p)[2] > 300)
    shot = tmp_path / "viewer.png"
    shot.write_bytes(png)
    keep = os.environ.get("BEARING_CY_SCREENSHOT")
    if keep:
        shutil.copy(shot, keep)
    img, magenta, balls = counts(png)
    assert img.shape[:2] == (900, 1400)
    # the recording is drawn, not the loading screen: the magenta defect marker and event
    # crosses (255, 40, 200) and many distinct colours
    colours = len(np.unique(img.reshape(-1, 3) // 8, axis=0))
    assert magenta > 50, f"{magenta} magenta pixels: recording not rendered? see {shot}"
    assert colours > 200, colours
    # the balls at the first frame: pixels of the load colours of the first sample's balls
    # (each ball a disc of the ball's radius, a few hundred pixels at this size)
    assert balls > 300, f"{balls} ball-coloured pixels: no balls at the first frame? see {shot}"


@pytest.mark.skipif(bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")),
                    reason="a display is available: the native viewer would open a window")
def test_native_viewer_without_display_fails_cleanly(rr, rrd_path):
    """No display here: the native viewer exits with an error; view() returns its code and
    leaves no child behind."""
    import viz
    before = {p.pid for p in psutil.Process().children(recursive=True)}
    rc = viz.view(rrd_path, grpc_port=None)
    assert rc != 0
    left = {p.pid for p in psutil.Process().children(recursive=True)} - before
    assert not left
