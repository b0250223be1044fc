"""Headless Chromium driven over the Chrome DevTools Protocol, standard library only.

The browser is Debian's ``chromium`` (``scripts/setup.sh`` installs it). The protocol runs over
``--remote-debugging-pipe``: JSON messages separated by NUL bytes, read by the browser from
fd 3 and written to fd 4, so no WebDriver, no WebSocket client and no port is needed.
The flags keep it off the network (this machine is offline: without them it keeps trying).
"""

from __future__ import annotations

import base64
import json
import os
import select
import shutil
import subprocess
import time
from pathlib import Path
from typing import Any

FLAGS = (
    "--headless",
    "--no-sandbox",  # runs as root in CI
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--remote-debugging-pipe",
)


class BrowserError(RuntimeError):
    """The browser died, answered with an error, or did not answer in time."""


def chromium_path() -> str | None:
    """The Chromium executable on PATH, or None."""
    return shutil.which("chromium") or shutil.which("chromium-browser")


class Chromium:
    """One headless Chromium with one page (a tab), ``width`` x ``height`` CSS pixels.

    Args:
        user_data_dir: a fresh profile directory (the browser writes into it).
        log: file for the browser's own output.
    """

    def __init__(self, user_data_dir: Path, log: Path, width: int = 1280, height: int = 800):
        """Start the browser and open a blank page."""
        exe = chromium_path()
        if exe is None:
            raise BrowserError("chromium is not installed (scripts/setup.sh installs it)")
        to_browser_r, self._to_browser = os.pipe()
        self._from_browser, from_browser_w = os.pipe()

        def _pipe_fds() -> None:  # in the child: the protocol's fds 3 and 4, inheritable
            read_end, write_end = os.dup(to_browser_r), os.dup(from_browser_w)
            os.dup2(read_end, 3)
            os.dup2(write_end, 4)

        with log.open("w") as out:
            self.proc = subprocess.Popen(
                [exe, *FLAGS, f"--user-data-dir={user_data_dir}", "about:blank"],
                stdin=subprocess.DEVNULL,
                stdout=out,
                stderr=subprocess.STDOUT,
                preexec_fn=_pipe_fds,  # dup2 after fork: the fds must be exactly 3 and 4
                close_fds=False,
            )
        os.close(to_browser_r)
        os.close(from_browser_w)
        self._buffer = b""
        self._next_id = 0
        target = self._call("Target.createTarget", url="about:blank")["targetId"]
        self._session = self._call("Target.attachToTarget", targetId=target, flatten=True)[
            "sessionId"
        ]
        self.call("Page.enable")
        self.call(
            "Emulation.setDeviceMetricsOverride",
            width=width,
            height=height,
            deviceScaleFactor=1,
            mobile=False,
        )

    def _call(self, method: str, session: str | None = None, **params: Any) -> dict[str, Any]:
        self._next_id += 1
        message: dict[str, Any] = {"id": self._next_id, "method": method, "params": params}
        if session:
            message["sessionId"] = session
        try:
            os.write(self._to_browser, json.dumps(message).encode() + b"\0")
        except BrokenPipeError:
            raise BrowserError(f"the browser exited (code {self.proc.poll()})") from None
        deadline = time.monotonic() + 30.0
        while True:  # events arrive between the answers: skipped
            while b"\0" in self._buffer:
                raw, self._buffer = self._buffer.split(b"\0", 1)
                answer = json.loads(raw)
                if answer.get("id") == self._next_id:
                    if "error" in answer:
                        raise BrowserError(f"{method}: {answer['error']}")
                    return answer["result"]
            if not select.select([self._from_browser], [], [], deadline - time.monotonic())[0]:
                raise BrowserError(f"{method}: no answer within 30 s")
            chunk = os.read(self._from_browser, 1 << 16)
            if not chunk:
                raise BrowserError(f"the browser exited (code {self.proc.poll()})")
            self._buffer += chunk

    def call(self, method: str, **params: Any) -> dict[str, Any]:
        """Send one command to the page and return its result."""
        return self._call(method, self._session, **params)

    def open(self, url: str, timeout: float = 30.0) -> None:
        """Navigate the page to ``url`` and wait until it has loaded."""
        answer = self.call("Page.navigate", url=url)
        if "errorText" in answer:
            raise BrowserError(f"cannot load {url}: {answer['errorText']}")
        loaded = f"location.href === {json.dumps(url)} && document.readyState === 'complete'"
        if not self.wait_for(loaded, timeout):
            raise BrowserError(f"{url} did not load within {timeout} s")

    def evaluate(self, expression: str) -> Any:
        """Evaluate a JavaScript expression in the page; its value (JSON-able)."""
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        if "exceptionDetails" in result:
            raise BrowserError(f"{expression}: {result['exceptionDetails']}")
        return result["result"].get("value")

    def wait_for(self, expression: str, timeout: float, poll: float = 0.05) -> Any:
        """Poll ``expression`` until it is truthy (its value) or ``timeout`` [s] passes (None)."""
        deadline = time.monotonic() + timeout
        while True:
            value = self.evaluate(expression)
            if value or time.monotonic() > deadline:
                return value or None
            time.sleep(poll)

    def screenshot(self, path: Path) -> None:
        """Save the page's viewport as a PNG."""
        data = self.call("Page.captureScreenshot", format="png")["data"]
        path.write_bytes(base64.b64decode(data))

    def close(self) -> None:
        """Quit the browser (kill it if it does not quit within 5 s)."""
        try:
            self._call("Browser.close")
        except BrowserError:
            pass  # already gone: nothing to close
        try:
            self.proc.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        os.close(self._to_browser)
        os.close(self._from_browser)
