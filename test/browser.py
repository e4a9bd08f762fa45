"""Headless Chromium driven over the DevTools protocol on a pipe (no port, no network): load a
page, collect its console errors, evaluate a script in it, take a screenshot.

Chromium's ``--remote-debugging-pipe`` reads commands on fd 3 and writes answers and events on
fd 4, each a JSON text ended by a NUL byte.
"""

from __future__ import annotations

import base64
import json
import os
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--remote-debugging-pipe")


def chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


@dataclass
class Page:
    errors: list[str] = field(default_factory=list)  # console errors, exceptions, failed loads
    result: Any = None  # what the script returned
    screenshot: bytes = b""


class _Pipe:
    def __init__(self, send_fd: int, recv_fd: int) -> None:
        self.send_fd, self.recv_fd = send_fd, recv_fd
        self.buffer = b""
        self.next_id = 0
        self.events: list[dict] = []

    def call(self, method: str, params: dict | None = None, session: str | None = None,
             timeout: float = 60.0) -> dict:
        self.next_id += 1
        message = {"id": self.next_id, "method": method, "params": params or {}}
        if session:
            message["sessionId"] = session
        os.write(self.send_fd, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            got = self._read(deadline)
            if got.get("id") == self.next_id:
                if "error" in got:
                    raise RuntimeError(f"{method}: {got['error']}")
                return got.get("result", {})
            self.events.append(got)
        raise TimeoutError(f"{method}: no answer in {timeout} s")

    def wait_event(self, method: str, timeout: float = 60.0) -> dict:
        deadline = time.monotonic() + timeout
        for e in self.events:
            if e.get("method") == method:
                return e
        while time.monotonic() < deadline:
            got = self._read(deadline)
            self.events.append(got)
            if got.get("method") == method:
                return got
        raise TimeoutError(f"no {method} in {timeout} s")

    def _read(self, deadline: float) -> dict:
        import select

        while b"\0" not in self.buffer:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self.recv_fd], [], [], left)[0]:
                raise TimeoutError("chromium did not answer")
            chunk = os.read(self.recv_fd, 1 << 20)
            if not chunk:
                raise RuntimeError("chromium closed the pipe")
            self.buffer += chunk
        text, self.buffer = self.buffer.split(b"\0", 1)
        return json.loads(text)


def _above(fd: int, floor: int) -> int:
    """``fd`` moved to a number above ``floor`` (the old one closed)."""
    import fcntl

    if fd > floor:
        return fd
    moved = fcntl.fcntl(fd, fcntl.F_DUPFD, floor + 1)
    os.close(fd)
    return moved


def load(html_file: Path, script: str, width: int = 1280, height: int = 1600) -> Page:
    """Open ``html_file``, wait for its load event, run ``script`` (an expression, may be a
    promise; its value comes back as JSON), screenshot the full page."""
    exe = chromium()
    if exe is None:
        raise RuntimeError("chromium is not installed")
    to_chrome_r, to_chrome_w = os.pipe()
    from_chrome_r, from_chrome_w = os.pipe()
    profile = tempfile.mkdtemp(prefix="chromium-profile-")

    # Both ends are moved above fd 4 first, so that putting them on 3 and 4 cannot overwrite one.
    to_chrome_r, from_chrome_w = _above(to_chrome_r, 4), _above(from_chrome_w, 4)

    def wire() -> None:  # in the child: fd 3 = its commands, fd 4 = its answers
        os.dup2(to_chrome_r, 3)  # inheritable, unlike every fd Python opened (those close at exec)
        os.dup2(from_chrome_w, 4)

    proc = subprocess.Popen([exe, *FLAGS, f"--user-data-dir={profile}", f"--window-size={width},{height}"],
                            close_fds=False, preexec_fn=wire,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(to_chrome_r)
    os.close(from_chrome_w)
    pipe = _Pipe(to_chrome_w, from_chrome_r)
    page = Page()
    try:
        target = pipe.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = pipe.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        for domain in ("Runtime.enable", "Log.enable", "Page.enable"):
            pipe.call(domain, session=session)
        pipe.call("Emulation.setDeviceMetricsOverride",
                  {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False}, session=session)
        pipe.call("Page.navigate", {"url": html_file.resolve().as_uri()}, session=session)
        pipe.wait_event("Page.loadEventFired")
        got = pipe.call("Runtime.evaluate", {"expression": script, "awaitPromise": True, "returnByValue": True},
                        session=session)
        if "exceptionDetails" in got:
            page.errors.append(f"the test's script failed: {got['exceptionDetails']}")
        page.result = got.get("result", {}).get("value")
        shot = pipe.call("Page.captureScreenshot", {"format": "png", "captureBeyondViewport": False},
                         session=session)
        page.screenshot = base64.b64decode(shot["data"])
        for e in pipe.events:
            method, params = e.get("method"), e.get("params", {})
            if method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
                page.errors.append("console: " + " ".join(str(a.get("value", a.get("description")))
                                                          for a in params.get("args", ())))
            elif method == "Runtime.exceptionThrown":
                page.errors.append(f"exception: {params.get('exceptionDetails', {}).get('text')}")
            elif method == "Log.entryAdded" and params.get("entry", {}).get("level") == "error":
                page.errors.append(f"log: {params['entry'].get('text')} {params['entry'].get('url', '')}")
        try:
            pipe.call("Browser.close", timeout=10)
        except (RuntimeError, TimeoutError):
            pass
    finally:
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        os.close(to_chrome_w)
        os.close(from_chrome_r)
        shutil.rmtree(profile, ignore_errors=True)
    return page
