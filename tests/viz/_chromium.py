"""Headless Chromium driven over the DevTools protocol (--remote-debugging-pipe: no port at all),
for a screenshot of the Rerun web viewer. Test helper, stdlib only.

Flags follow /work/shared/TOOLCHAIN.md: software WebGL through SwiftShader, never WebGPU, and
every request off loopback failing at once (dead proxy, host resolver rules)."""
from __future__ import annotations

import base64
import fcntl
import json
import os
import select
import shutil
import signal
import subprocess
import time


def chromium_executable():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        p = shutil.which(name)
        if p:
            return p
    return None


FLAGS = [
    "--headless", "--no-sandbox", "--use-gl=angle", "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader", "--window-size=1400,900", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--proxy-server=http://127.0.0.1:9",
    "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1, EXCLUDE localhost",
    "--remote-debugging-pipe",
]


class Chromium:
    def __init__(self, user_data_dir, exe=None):
        exe = exe or chromium_executable()
        if exe is None:
            raise FileNotFoundError("chromium is not installed")
        # our ends: write commands to w_cmd, read replies from r_rep
        r_cmd, self._w = os.pipe()
        self._r, w_rep = os.pipe()

        def child_fds():  # in the child, before exec: our pipe ends become fds 3 and 4
            a = fcntl.fcntl(r_cmd, fcntl.F_DUPFD, 10)
            b = fcntl.fcntl(w_rep, fcntl.F_DUPFD, 10)
            os.dup2(a, 3)  # dup2 clears close-on-exec
            os.dup2(b, 4)
            os.close(a)
            os.close(b)

        self.proc = subprocess.Popen(
            [exe, *FLAGS, f"--user-data-dir={user_data_dir}", "about:blank"],
            preexec_fn=child_fds, close_fds=False, start_new_session=True,
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(r_cmd)
        os.close(w_rep)
        self._buf = b""
        self._id = 0

    def send(self, method, params=None, session=None, timeout=30.0):
        self._id += 1
        msg = {"id": self._id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self._w, json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            for reply in self._messages(deadline):
                if reply.get("id") == self._id:
                    if "error" in reply:
                        raise RuntimeError(f"{method}: {reply['error']}")
                    return reply.get("result", {})

    def _messages(self, deadline):
        while b"\0" not in self._buf:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError("no reply from chromium")
            ready, _, _ = select.select([self._r], [], [], left)
            if ready:
                data = os.read(self._r, 1 << 20)
                if not data:
                    raise RuntimeError("chromium closed the DevTools pipe")
                self._buf += data
        out = []
        while b"\0" in self._buf:
            raw, self._buf = self._buf.split(b"\0", 1)
            out.append(json.loads(raw))
        return out

    def screenshot(self, url, wait_s=15.0, width=1400, height=900, ready=None, max_wait_s=None):
        """A PNG of ``url`` after ``wait_s``; with ``ready`` (PNG bytes -> bool), taken again
        every 5 s until it is ready or ``max_wait_s`` has passed (software WebGL on a loaded
        machine can take much longer than 15 s to show the data); the last one is returned."""
        tid = self.send("Target.createTarget", {"url": "about:blank"})["targetId"]
        sid = self.send("Target.attachToTarget", {"targetId": tid, "flatten": True})["sessionId"]
        self.send("Emulation.setDeviceMetricsOverride",
                  {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False},
                  session=sid)
        self.send("Page.enable", session=sid)
        self.send("Page.navigate", {"url": url}, session=sid)
        time.sleep(wait_s)
        deadline = time.monotonic() + max(0.0, (max_wait_s or wait_s) - wait_s)
        while True:
            data = self.send("Page.captureScreenshot", {"format": "png"}, session=sid,
                             timeout=60.0)["data"]
            png = base64.b64decode(data)
            if ready is None or ready(png) or time.monotonic() >= deadline:
                return png
            time.sleep(5.0)

    def close(self):
        for fd in (self._w, self._r):
            try:
                os.close(fd)
            except OSError:
                pass
        try:
            os.killpg(self.proc.pid, signal.SIGTERM)
        except ProcessLookupError:
            pass
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait(10)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
