"""Headless Chromium driven through the Chrome DevTools protocol, for screenshots of a page.

Contract: ``HeadlessBrowser(width, height)`` is a context manager that starts Chromium with
a fresh, empty profile and software rendering (SwiftShader, so no GPU is needed);
``open(url)`` loads a page, ``screenshot() -> PIL.Image`` captures the viewport at exactly
``width`` x ``height`` CSS pixels, ``wait_until_settled(...)`` returns the first screenshot
that stopped changing. Leaving the context stops the browser and removes the profile.

``find_chromium()`` names the executable or raises ``BrowserUnavailable`` saying how to
install one (Debian: ``apt-get install -y chromium``). The protocol client is
``websocket-client``; a missing one is ``BrowserUnavailable`` too, never a silent skip.
"""

from __future__ import annotations

import base64
import io
import json
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time
import urllib.request

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")

# A closed network refuses Chromium's background fetches and the browser then stalls:
# switch every one of them off. SwiftShader is Chromium's CPU rasteriser for WebGL.
_FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--disable-extensions", "--disable-default-apps", "--mute-audio", "--hide-scrollbars",
    "--enable-unsafe-swiftshader",
)


class BrowserUnavailable(RuntimeError):
    """No Chromium (or no protocol client) on this machine; the message says what to install."""


def find_chromium() -> str:
    """The Chromium executable: ``$TRUNKLAB_CHROMIUM`` or the first of the usual names on PATH."""
    named = os.environ.get("TRUNKLAB_CHROMIUM")
    candidates = [named] if named else list(CHROMIUM_NAMES)
    for name in candidates:
        path = shutil.which(name)
        if path:
            return path
    raise BrowserUnavailable(
        "no Chromium found (looked for " + ", ".join(candidates) + "); install Debian's "
        "`apt-get install -y chromium`, or set TRUNKLAB_CHROMIUM to a Chromium executable"
    )


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class HeadlessBrowser:
    """One headless Chromium page (see the module docstring)."""

    def __init__(self, width: int = 1280, height: int = 720, *, timeout_s: float = 60.0):
        self.width, self.height, self.timeout_s = int(width), int(height), float(timeout_s)
        self._process = None
        self._socket = None
        self._profile = None
        self._next_id = 0

    def __enter__(self) -> HeadlessBrowser:
        try:
            import websocket
        except ImportError:
            raise BrowserUnavailable("the screenshots need the `websocket-client` package "
                                     "(pip install websocket-client)") from None
        executable = find_chromium()
        self._profile = tempfile.mkdtemp(prefix="trunklab-chromium-")
        port = free_port()
        self._process = subprocess.Popen(
            [executable, *_FLAGS, f"--user-data-dir={self._profile}", f"--remote-debugging-port={port}",
             f"--window-size={self.width},{self.height}", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
        )
        try:
            page = self._first_page(port)
            self._socket = websocket.create_connection(page, timeout=self.timeout_s, suppress_origin=True)
            self.call("Page.enable")
            # The window's own chrome eats into the viewport; fix the page size exactly.
            self.call("Emulation.setDeviceMetricsOverride", width=self.width, height=self.height,
                      deviceScaleFactor=1, mobile=False)
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def _first_page(self, port: int) -> str:
        deadline = time.monotonic() + self.timeout_s
        while time.monotonic() < deadline:
            if self._process.poll() is not None:
                raise BrowserUnavailable(f"Chromium exited at start (code {self._process.returncode})")
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/json", timeout=2) as answer:
                    pages = [t for t in json.load(answer) if t.get("type") == "page"]
                if pages:
                    return pages[0]["webSocketDebuggerUrl"]
            except OSError:
                pass
            time.sleep(0.2)
        raise BrowserUnavailable(f"Chromium's DevTools port did not open within {self.timeout_s:.0f} s")

    def __exit__(self, *exc) -> None:
        if self._socket is not None:
            try:
                self._socket.close()
            except OSError:
                pass
            self._socket = None
        if self._process is not None:
            # Chromium forks renderer and GPU processes into its session: stop them all.
            for sig, wait_s in ((signal.SIGTERM, 10), (signal.SIGKILL, None)):
                try:
                    os.killpg(self._process.pid, sig)
                except ProcessLookupError:
                    break
                try:
                    self._process.wait(timeout=wait_s)
                    break
                except subprocess.TimeoutExpired:
                    continue
            self._process = None
        if self._profile is not None:
            shutil.rmtree(self._profile, ignore_errors=True)
            self._profile = None

    def call(self, method: str, **params) -> dict:
        """Send one protocol command and return its result (events in between are dropped)."""
        self._next_id += 1
        self._socket.send(json.dumps({"id": self._next_id, "method": method, "params": params}))
        while True:
            message = json.loads(self._socket.recv())
            if message.get("id") == self._next_id:
                if "error" in message:
                    raise RuntimeError(f"{method}: {message['error'].get('message', message['error'])}")
                return message.get("result", {})

    def open(self, url: str) -> None:
        self.call("Page.navigate", url=url)

    def screenshot(self):
        """The viewport as an RGB ``PIL.Image``."""
        from PIL import Image

        deadline = time.monotonic() + self.timeout_s
        while True:
            try:
                data = self.call("Page.captureScreenshot", format="png")["data"]
                break
            except RuntimeError as exc:
                # Right after a navigation the page is swapped for a new one for a moment.
                if "Not attached" not in str(exc) or time.monotonic() > deadline:
                    raise
                time.sleep(0.5)
        return Image.open(io.BytesIO(base64.b64decode(data))).convert("RGB")

    def wait_until_settled(self, *, timeout_s: float, interval_s: float = 1.5, ready=None):
        """Screenshots every ``interval_s`` until two in a row are equal and ``ready(image)`` holds.

        Returns the last screenshot; on timeout it returns the last one taken too, and the
        caller judges it (a test then fails on its content, with the image saved).
        """
        import numpy as np

        deadline = time.monotonic() + timeout_s
        previous = None
        image = self.screenshot()
        while time.monotonic() < deadline:
            time.sleep(interval_s)
            image = self.screenshot()
            pixels = np.asarray(image)
            if previous is not None and np.array_equal(pixels, previous) and (ready is None or ready(image)):
                return image
            previous = pixels
        return image
