"""Screenshots of a live page (one with a websocket) in headless Chromium, in real time.

``--virtual-time-budget`` (what the recorded-file tests use) hung on live meshcat pages
in 1 of 6 runs of Drake's own page and most runs of a proxied one: virtual time waits for
the open connection. Here Chromium is driven over its DevTools pipe (``--remote-debugging-pipe``:
JSON messages ending in a NUL byte on file descriptors 3 and 4), so no websocket client
is needed, and the screenshot is taken once the page stops changing.
"""

from __future__ import annotations

import base64
import fcntl
import json
import os
import select
import shutil
import subprocess
import tempfile
import time

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync"]
#: Seconds between screenshots while waiting for the page to settle, and the longest wait.
SETTLE_STEP = 0.3
SETTLE_LIMIT = 30.0


class _DevTools:
    """One headless Chromium and its DevTools pipe."""

    def __init__(self, chromium: str, size: tuple[int, int]):
        self.profile = tempfile.mkdtemp()
        to_read, self.to_browser = os.pipe()
        self.from_browser, from_write = os.pipe()

        def child():  # the pipe's ends where Chromium looks for them, inheritable
            # Copied above 9 first: a pipe end may itself be fd 3 or 4 (dup2 onto itself would
            # leave it close-on-exec, and the second dup2 could overwrite the first's source).
            high_read, high_write = fcntl.fcntl(to_read, fcntl.F_DUPFD, 10), fcntl.fcntl(from_write, fcntl.F_DUPFD, 10)
            os.dup2(high_read, 3)
            os.dup2(high_write, 4)

        self.process = subprocess.Popen(
            [chromium, *FLAGS, f"--user-data-dir={self.profile}", "--remote-debugging-pipe",
             f"--window-size={size[0]},{size[1]}"],
            preexec_fn=child, close_fds=False, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(to_read)
        os.close(from_write)
        self.buffer, self.last_id = b"", 0
        #: The page's uncaught exceptions and console errors (with Runtime enabled), as text.
        self.errors: list[str] = []
        #: Its console warnings, as text.
        self.warnings: list[str] = []

    def call(self, method: str, session: str | None = None, timeout: float = 60.0, **params) -> dict:
        self.last_id += 1
        message = {"id": self.last_id, "method": method, "params": params}
        if session:
            message["sessionId"] = session
        os.write(self.to_browser, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            while b"\0" in self.buffer:
                raw, self.buffer = self.buffer.split(b"\0", 1)
                reply = json.loads(raw)
                self._note(reply)
                if reply.get("id") == self.last_id:
                    if "error" in reply:
                        raise RuntimeError(f"{method}: {reply['error']}")
                    return reply["result"]
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(method)
            if select.select([self.from_browser], [], [], left)[0]:
                data = os.read(self.from_browser, 1 << 20)
                if not data:
                    raise RuntimeError("Chromium closed its DevTools pipe")
                self.buffer += data

    def _note(self, message: dict) -> None:
        params = message.get("params", {})
        if message.get("method") == "Runtime.exceptionThrown":
            self.errors.append(json.dumps(params.get("exceptionDetails", {}))[:500])
        elif message.get("method") == "Runtime.consoleAPICalled" and params.get("type") == "error":
            self.errors.append(json.dumps(params.get("args", []))[:500])
        elif message.get("method") == "Runtime.consoleAPICalled" and params.get("type") == "warning":
            self.warnings.append(json.dumps(params.get("args", []))[:500])

    def close(self) -> None:
        self.process.kill()
        self.process.wait()
        os.close(self.to_browser)
        os.close(self.from_browser)
        shutil.rmtree(self.profile, ignore_errors=True)


class LivePage:
    """``url`` open in a headless Chromium at ``size`` until ``close()`` (or the ``with`` block ends).

    Args:
        chromium: the browser's executable.
        url: the page.
        size: (width, height) of the window [px].
        ready: a JavaScript expression; screenshots wait until it is true (at most SETTLE_LIMIT s).
    """

    def __init__(self, chromium: str, url: str, size: tuple[int, int], ready: str = "true"):
        self._browser = _DevTools(chromium, size)
        try:
            target = self._browser.call("Target.createTarget", url="about:blank")["targetId"]
            self._session = self._browser.call("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
            self.resize(size)
            self._browser.call("Runtime.enable", self._session)
            self._browser.call("Page.navigate", self._session, url=url)
            deadline = time.monotonic() + SETTLE_LIMIT
            while time.monotonic() < deadline and not self._evaluate(ready):
                time.sleep(SETTLE_STEP)
        except BaseException:
            self._browser.close()
            raise

    def _evaluate(self, expression: str):
        return self.evaluate(f"!!({expression})")

    def evaluate(self, expression: str):
        """The value of a JavaScript expression on the page (JSON-like values)."""
        reply = self._browser.call("Runtime.evaluate", self._session, expression=expression, returnByValue=True)
        return reply["result"].get("value")

    def resize(self, size: tuple[int, int]) -> None:
        """Gives the page a viewport of ``size`` (the page sees a window resize)."""
        self._browser.call("Emulation.setDeviceMetricsOverride", self._session, width=size[0], height=size[1],
                           deviceScaleFactor=1, mobile=False)

    def screenshot(self, path) -> None:
        """Writes a PNG once two screenshots SETTLE_STEP apart are the same (or after SETTLE_LIMIT s)."""
        previous, deadline = None, time.monotonic() + SETTLE_LIMIT
        while True:
            time.sleep(SETTLE_STEP)
            shot = self._browser.call("Page.captureScreenshot", self._session, format="png")["data"]
            if shot == previous or time.monotonic() > deadline:
                break
            previous = shot
        with open(path, "wb") as f:
            f.write(base64.b64decode(shot))

    @property
    def errors(self) -> list[str]:
        """The page's uncaught exceptions and console errors so far."""
        return self._browser.errors

    @property
    def warnings(self) -> list[str]:
        """The page's console warnings so far."""
        return self._browser.warnings

    def close(self) -> None:
        self._browser.close()

    def __enter__(self) -> LivePage:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
