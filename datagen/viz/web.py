"""Rerun's web viewer serving recordings over HTTP, for machines where no native viewer draws.

Contract: ``WebViewer(files, web_port=9090, grpc_port=9876, bind="127.0.0.1")`` is a context
manager that runs ``rerun FILES --serve-web`` (the viewer's wasm build over HTTP, and a
gRPC proxy holding the recordings); ``url`` is the page to open in any browser (WebGL or
WebGPU; a software rasteriser will do), ``grpc_url`` the proxy that SDKs and ``send_blueprint``
talk to. ``send_blueprint(app_id, recording_id, blueprint)`` makes a blueprint active in every
viewer connected to the proxy (under the recording's own id, so no empty recording is
added), which is how one page is switched from tab to tab. ``page_url(**options)`` adds the
viewer's URL options (``hide_welcome_screen``, ``theme``, ``persist``, ``renderer``). Leaving the
context (or ``close()``) stops the server. A port in use, or a server that does not come up,
raises ``InputError``.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import time
import urllib.parse
from pathlib import Path

from trunklab.datagen.errors import InputError

DEFAULT_WEB_PORT = 9090
DEFAULT_GRPC_PORT = 9876


def rerun_executable() -> str | None:
    """The viewer binary itself; the ``rerun`` on PATH may be a wrapper that would outlive a kill."""
    try:
        import rerun_cli

        binary = Path(rerun_cli.__file__).parent / "rerun"
        if binary.is_file() and os.access(binary, os.X_OK):
            return str(binary)
    except ImportError:
        pass
    return shutil.which("rerun")


def _port_is_free(bind: str, port: int) -> bool:
    with socket.socket() as probe:
        try:
            probe.bind((bind, port))
        except OSError:
            return False
    return True


def _listening(port: int) -> bool:
    with socket.socket() as probe:
        probe.settimeout(0.5)
        return probe.connect_ex(("127.0.0.1", port)) == 0


class WebViewer:
    """A running ``rerun --serve-web`` (see the module docstring)."""

    def __init__(self, files, *, web_port: int = DEFAULT_WEB_PORT, grpc_port: int = DEFAULT_GRPC_PORT,
                 bind: str = "127.0.0.1", host: str | None = None, start_timeout_s: float = 60.0):
        self.files = [Path(f) for f in files]
        self.web_port, self.grpc_port, self.bind = int(web_port), int(grpc_port), bind
        # The address a browser uses to reach this machine; the page passes it on to the proxy.
        if host is None:
            host = socket.gethostname() if bind in ("0.0.0.0", "::") else "localhost" if bind == "127.0.0.1" else bind
        self.host = host
        self.start_timeout_s = start_timeout_s
        self._process = None
        self._streams = []

    @property
    def grpc_url(self) -> str:
        return f"rerun+http://{self.host}:{self.grpc_port}/proxy"

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.web_port}/?url={urllib.parse.quote(self.grpc_url, safe='')}"

    def page_url(self, **options) -> str:
        """``url`` with the web viewer's query options; ``True`` gives a bare flag."""
        extra = "".join(f"&{key}" if value is True else f"&{key}={urllib.parse.quote(str(value))}"
                        for key, value in options.items() if value is not None and value is not False)
        return self.url + extra

    def __enter__(self) -> WebViewer:
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def start(self) -> None:
        executable = rerun_executable()
        if executable is None:
            raise InputError("the 'rerun' executable (shipped with rerun-sdk) is not on PATH")
        for option, port in (("web", self.web_port), ("gRPC", self.grpc_port)):
            if not _port_is_free(self.bind, port):
                raise InputError(f"the {option} port {port} is in use (choose another with --{option.lower()}-port)")
        # Analytics would try the closed network; the viewer's own log goes to the caller's stderr.
        env = {**os.environ, "RERUN_ANALYTICS": "0", "RUST_LOG": os.environ.get("RUST_LOG", "warn")}
        self._process = subprocess.Popen(
            [executable, *map(str, self.files), "--serve-web", "--bind", self.bind,
             "--port", str(self.grpc_port), "--web-viewer-port", str(self.web_port)],
            stdout=subprocess.DEVNULL, env=env, start_new_session=True,
        )
        deadline = time.monotonic() + self.start_timeout_s
        while not (_listening(self.web_port) and _listening(self.grpc_port)):
            if self._process.poll() is not None:
                raise InputError(f"the web viewer server exited at start (code {self._process.returncode})")
            if time.monotonic() > deadline:
                self.close()
                raise InputError(f"the web viewer server did not open its ports within {self.start_timeout_s:.0f} s")
            time.sleep(0.2)

    def send_blueprint(self, app_id: str, recording_id: str, blueprint) -> None:
        """Make ``blueprint`` the active layout of ``app_id`` in every connected viewer."""
        import rerun as rr

        stream = rr.RecordingStream(app_id, recording_id=recording_id, send_properties=False)
        stream.connect_grpc(f"rerun+http://127.0.0.1:{self.grpc_port}/proxy", default_blueprint=None)
        stream.send_blueprint(blueprint, make_active=True, make_default=False)
        stream.flush(timeout_sec=10.0)
        # The proxy keeps what it was sent; this stream is kept open so it is not torn down early.
        self._streams.append(stream)

    def wait(self) -> int:
        return self._process.wait()

    def close(self) -> None:
        for stream in self._streams:
            stream.disconnect()
        self._streams = []
        if self._process is not None and self._process.poll() is None:
            # The server runs in its own session: stop the whole group, helpers included.
            _signal_group(self._process, signal.SIGTERM)
            try:
                self._process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                _signal_group(self._process, signal.SIGKILL)
                self._process.wait()
        self._process = None


def _signal_group(process: subprocess.Popen, sig: int) -> None:
    try:
        os.killpg(process.pid, sig)
    except ProcessLookupError:
        pass
