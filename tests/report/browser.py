"""Headless Chromium driven over the DevTools protocol on a pipe (``--remote-debugging-pipe``).

:func:`load_page` opens a file in a 1280 x 800 window and returns what the page logged as an
error, what a script measured in it and a screenshot. No Playwright or Selenium: Debian's
``chromium`` and the protocol's JSON messages (each ended by a NUL byte, fds 3 and 4).
"""

from __future__ import annotations

import base64
import fcntl
import json
import os
import select
import shutil
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

INSTALL = (
    "headless Chromium is needed for the report's browser test: install Debian's package "
    "(`apt-get install chromium`; `make pytest` does it)"
)
WINDOW = (1280, 800)
"""Window width and height [px]."""


@dataclass(frozen=True)
class PageLoad:
    """What loading a page gave.

    Attributes:
        errors: Console errors, uncaught exceptions and failed loads, as text.
        measured: The value the measuring script returned (JSON).
        screenshot: PNG bytes of the first screen.
    """

    errors: tuple[str, ...]
    measured: Any
    screenshot: bytes


def chromium() -> str | None:
    """The Chromium executable, or None."""
    return shutil.which("chromium") or shutil.which("chromium-browser")


class _Pipe:
    """One Chromium process and its DevTools pipe."""

    def __init__(self, exe: str, deadline: float) -> None:
        cmd_r, self._cmd_w = os.pipe()
        self._out_r, out_w = os.pipe()

        def fds() -> None:  # the protocol's ends as the child's fds 3 and 4, inheritable
            high = [fcntl.fcntl(fd, fcntl.F_DUPFD, 10) for fd in (cmd_r, out_w)]
            for fd, target in zip(high, (3, 4), strict=True):
                os.dup2(fd, target)

        self.proc = subprocess.Popen(
            [exe, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
             "--remote-debugging-pipe", "--no-first-run", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            preexec_fn=fds, close_fds=False,
        )  # fmt: skip
        os.close(cmd_r)
        os.close(out_w)
        self.deadline = deadline
        self.buffer = b""
        self.next_id = 0
        self.events: list[dict[str, Any]] = []

    def send(self, method: str, session: str | None = None, **params: Any) -> dict[str, Any]:
        """Send a command and wait for its answer (events seen meanwhile are kept)."""
        self.next_id += 1
        msg: dict[str, Any] = {"id": self.next_id, "method": method, "params": params}
        if session:
            msg["sessionId"] = session
        os.write(self._cmd_w, json.dumps(msg).encode() + b"\0")
        while True:
            m = self.receive()
            if m.get("id") == self.next_id:
                if "error" in m:
                    raise RuntimeError(f"{method}: {m['error']}")
                return dict(m["result"])
            self.events.append(m)

    def receive(self) -> dict[str, Any]:
        """The next message, or TimeoutError past the deadline."""
        while b"\0" not in self.buffer:
            left = self.deadline - time.monotonic()
            if left <= 0 or not select.select([self._out_r], [], [], left)[0]:
                raise TimeoutError("Chromium did not answer in time")
            chunk = os.read(self._out_r, 1 << 20)
            if not chunk:
                raise RuntimeError("Chromium closed its DevTools pipe")
            self.buffer += chunk
        raw, self.buffer = self.buffer.split(b"\0", 1)
        return dict(json.loads(raw))

    def wait_for(self, method: str) -> None:
        while not any(e.get("method") == method for e in self.events):
            self.events.append(self.receive())

    def close(self) -> None:
        self.proc.kill()
        self.proc.wait(timeout=5)
        os.close(self._cmd_w)
        os.close(self._out_r)


def load_page(page: Path, script: str, timeout: float = 20.0) -> PageLoad:
    """Open ``page`` (a file), run ``script`` (a JS expression) after it loaded, screenshot it.

    Raises:
        FileNotFoundError: Chromium is not installed (the message says how to install it).
        TimeoutError: Chromium took over ``timeout`` [s].
    """
    exe = chromium()
    if exe is None:
        raise FileNotFoundError(INSTALL)
    pipe = _Pipe(exe, time.monotonic() + timeout)
    try:
        target = pipe.send("Target.createTarget", url="about:blank")["targetId"]
        s = pipe.send("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        for domain in ("Runtime", "Log", "Page"):
            pipe.send(f"{domain}.enable", s)
        width, height = WINDOW
        pipe.send("Emulation.setDeviceMetricsOverride", s, width=width, height=height,
                  deviceScaleFactor=1, mobile=False)  # fmt: skip
        pipe.send("Page.navigate", s, url=page.resolve().as_uri())
        pipe.wait_for("Page.loadEventFired")
        value = pipe.send("Runtime.evaluate", s, expression=script, returnByValue=True)
        shot = pipe.send("Page.captureScreenshot", s, format="png")["data"]
        return PageLoad(_errors(pipe.events), value["result"].get("value"), base64.b64decode(shot))
    finally:
        pipe.close()


def _errors(events: list[dict[str, Any]]) -> tuple[str, ...]:
    """Console errors, uncaught exceptions and error log entries (failed loads) as text."""
    out = []
    for e in events:
        method, p = e.get("method"), e.get("params", {})
        if method == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
            out.append("console: " + " ".join(str(a.get("value")) for a in p.get("args", [])))
        elif method == "Runtime.exceptionThrown":
            out.append("exception: " + str(p.get("exceptionDetails", {}).get("text")))
        elif method == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
            entry = p["entry"]
            out.append(f"log: {entry.get('text')} {entry.get('url', '')}")
    return tuple(out)
