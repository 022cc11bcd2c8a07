"""Open a page in headless Chromium and read what a user would see (the report's browser check).

Drives Debian's ``chromium`` (or ``chromium-browser``, ``google-chrome``) through its
DevTools protocol with the ``websockets`` client: the page's console errors and uncaught
exceptions, JavaScript evaluated in the page, and a PNG screenshot. No browser is
downloaded: a missing binary is an error that names what to install.
"""

from __future__ import annotations

import base64
import contextlib
import json
import os
import shutil
import subprocess
import tempfile
import threading
import time
import urllib.request
from pathlib import Path
from typing import Any

BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
"""Binaries tried, in order (``HEV_GYM_CHROMIUM`` names another)."""


class BrowserMissing(RuntimeError):
    """No Chromium binary on PATH."""


def find_chromium() -> str:
    """Return the path of a Chromium binary, or raise :class:`BrowserMissing` naming them."""
    explicit = os.environ.get("HEV_GYM_CHROMIUM")
    for name in ([explicit] if explicit else []) + list(BROWSERS):
        path = shutil.which(name)
        if path:
            return path
    raise BrowserMissing(
        f"no Chromium binary found (tried {', '.join(BROWSERS)}); install Debian's package with "
        "'apt-get install -y chromium' (.ci/run does), or set HEV_GYM_CHROMIUM to the binary"
    )


class Page:
    """A page open in a headless Chromium, driven over the DevTools protocol.

    Use as a context manager: ``with Page(url) as page: page.evaluate("1 + 1")``.
    """

    def __init__(self, url: str, width: int = 1200, height: int = 900, timeout_s: float = 60.0) -> None:
        self.url = url
        self.width, self.height = width, height
        self.timeout_s = timeout_s
        self.console_errors: list[str] = []
        self.exceptions: list[str] = []
        self._id = 0

    def __enter__(self) -> Page:
        try:
            return self._open()
        except BaseException:
            self.__exit__(None, None, None)
            raise

    def _open(self) -> Page:
        from websockets.sync.client import connect

        binary = find_chromium()
        self._stack = contextlib.ExitStack()
        self._profile = tempfile.TemporaryDirectory(prefix="hev-gym-chromium-")
        self._proc = subprocess.Popen(
            [binary, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
             "--disable-extensions", "--remote-debugging-port=0", "--remote-allow-origins=*",
             f"--user-data-dir={self._profile.name}", f"--window-size={self.width},{self.height}",
             "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        )
        port = self._read_port()
        deadline = time.monotonic() + self.timeout_s
        ws_url = None
        while ws_url is None and time.monotonic() < deadline:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=5) as r:
                pages = [t for t in json.load(r) if t.get("type") == "page"]
            if pages:
                ws_url = pages[0]["webSocketDebuggerUrl"]
            else:
                time.sleep(0.1)
        if ws_url is None:
            raise RuntimeError("Chromium opened no page")
        self._ws = self._stack.enter_context(connect(ws_url, max_size=None, open_timeout=self.timeout_s))
        for method in ("Runtime.enable", "Log.enable", "Page.enable"):
            self.send(method)
        self.send("Emulation.setDeviceMetricsOverride",
                  {"width": self.width, "height": self.height, "deviceScaleFactor": 1, "mobile": False})
        self.send("Page.navigate", {"url": self.url})
        self._wait_event("Page.loadEventFired")
        return self

    def _read_port(self) -> int:
        deadline = time.monotonic() + self.timeout_s
        assert self._proc.stderr is not None
        while time.monotonic() < deadline:
            line = self._proc.stderr.readline()
            if not line:
                if self._proc.poll() is not None:
                    raise RuntimeError(f"Chromium exited with code {self._proc.returncode} before it listened")
                continue
            if "DevTools listening on ws://" in line:
                # keep draining its log, or a full pipe would stall the browser
                threading.Thread(target=self._drain, args=(self._proc.stderr,), daemon=True).start()
                return int(line.split("ws://", 1)[1].split("/", 1)[0].rsplit(":", 1)[1])
        raise RuntimeError("Chromium did not open its DevTools port in time")

    @staticmethod
    def _drain(stream: Any) -> None:
        try:
            for _ in stream:
                pass
        except (OSError, ValueError):  # closed when the page is
            pass

    def _record(self, msg: dict[str, Any]) -> None:
        method = msg.get("method")
        params = msg.get("params", {})
        if method == "Runtime.exceptionThrown":
            d = params.get("exceptionDetails", {})
            self.exceptions.append(str(d.get("exception", {}).get("description") or d.get("text")))
        elif method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
            self.console_errors.append(" ".join(str(a.get("value", a.get("description", "")))
                                                for a in params.get("args", [])))
        elif method == "Log.entryAdded" and params.get("entry", {}).get("level") == "error":
            entry = params["entry"]
            self.console_errors.append(f"{entry.get('source')}: {entry.get('text')} ({entry.get('url', '')})")

    def _receive(self) -> dict[str, Any]:
        msg = json.loads(self._ws.recv(timeout=self.timeout_s))
        self._record(msg)
        return msg

    def _wait_event(self, name: str) -> dict[str, Any]:
        while True:
            msg = self._receive()
            if msg.get("method") == name:
                return msg

    def send(self, method: str, params: dict[str, Any] | None = None) -> dict[str, Any]:
        """Send a DevTools command; return its result (raise RuntimeError on its error)."""
        self._id += 1
        my_id = self._id
        self._ws.send(json.dumps({"id": my_id, "method": method, "params": params or {}}))
        while True:
            msg = self._receive()
            if msg.get("id") == my_id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})

    def evaluate(self, expression: str) -> Any:
        """Return the value of a JavaScript expression evaluated in the page (awaits promises)."""
        r = self.send("Runtime.evaluate", {"expression": expression, "returnByValue": True, "awaitPromise": True})
        if "exceptionDetails" in r:
            raise RuntimeError(f"page script failed: {r['exceptionDetails'].get('text')}")
        return r.get("result", {}).get("value")

    def screenshot(self, path: str | Path, full_page: bool = True) -> Path:
        """Write a PNG screenshot of the page (the whole page by default); return the path."""
        params: dict[str, Any] = {"format": "png"}
        if full_page:
            size = self.send("Page.getLayoutMetrics")["cssContentSize"]
            params["clip"] = {"x": 0, "y": 0, "width": self.width,
                              "height": min(float(size["height"]), 16000.0), "scale": 1}
            params["captureBeyondViewport"] = True
        data = self.send("Page.captureScreenshot", params)["data"]
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(base64.b64decode(data))
        return p

    def __exit__(self, *exc: object) -> None:
        stack = getattr(self, "_stack", None)
        if stack is not None:
            try:
                stack.close()
            except Exception:  # noqa: BLE001 - the browser may already have closed the socket
                pass
        proc = getattr(self, "_proc", None)
        if proc is not None:
            proc.terminate()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        profile = getattr(self, "_profile", None)
        if profile is not None:
            # Chromium's helper processes (crashpad, GPU, renderers) can still write into the
            # profile for a moment after the browser exits ("Directory not empty"): retry for
            # up to 2 s, then leave the temporary folder rather than fail the caller
            for _ in range(20):
                try:
                    profile.cleanup()
                    break
                except OSError:
                    time.sleep(0.1)
            else:
                shutil.rmtree(profile.name, ignore_errors=True)
