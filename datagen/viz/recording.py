"""Where a recording goes: an ``.rrd`` file, a spawned viewer, or a running viewer.

Contract: ``open_recording(app_id, rrd_path, spawn=False, connect=None)`` returns
``(stream, note)``. The stream always writes ``rrd_path`` when one is given; ``spawn`` adds a
freshly started viewer and ``connect`` (a gRPC URL such as
``rerun+http://127.0.0.1:9876/proxy``) a running one. When the viewer cannot start, the
file is still written and ``note`` is a one-line message saying why; it is ``None`` when
everything asked for is in place. ``close_recording`` flushes and detaches every sink, so a
file can be read back at once; it returns a one-line note when a viewer was unreachable.
"""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

import rerun as rr

from trunklab.datagen.errors import InputError

DEFAULT_VIEWER_PORT = 9876


def viewer_unavailable_reason() -> str | None:
    """Why a native viewer cannot open here, or ``None`` when it can.

    The viewer is a desktop window: on Linux it needs a display server, and everywhere it
    needs the ``rerun`` executable that ships with rerun-sdk.
    """
    if shutil.which("rerun") is None:
        return "the 'rerun' viewer executable is not on PATH"
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        return "no display is available (DISPLAY and WAYLAND_DISPLAY are unset)"
    return None


def normalise_connect_url(address: str) -> str:
    """Accept ``host:port`` as shorthand for the viewer's gRPC proxy URL."""
    if "://" in address:
        return address
    if ":" not in address:
        raise InputError(f"--connect: expected HOST:PORT or a rerun+http:// URL, got {address!r}")
    return f"rerun+http://{address}/proxy"


def prepare_output_file(rrd_path: Path) -> Path:
    """Create the parent folder of ``rrd_path``; an unwritable place is bad input."""
    rrd_path = Path(rrd_path)
    try:
        rrd_path.parent.mkdir(parents=True, exist_ok=True)
        probe = rrd_path.parent / f".{rrd_path.name}.probe"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise InputError(f"cannot write {rrd_path}: {exc.strerror or exc}") from None
    return rrd_path


def open_recording(
    app_id: str,
    rrd_path: Path | None,
    *,
    spawn: bool = False,
    connect: str | None = None,
    blueprint=None,
    recording_id: str | None = None,
) -> tuple[rr.RecordingStream, str | None]:
    """A recording stream writing to every sink asked for (see the module docstring)."""
    stream = rr.RecordingStream(app_id, recording_id=recording_id)
    sinks = []
    note = None
    if rrd_path is not None:
        sinks.append(rr.FileSink(str(prepare_output_file(Path(rrd_path)))))
    if spawn:
        reason = viewer_unavailable_reason()
        if reason is None:
            # Start the viewer process only; the stream attaches below with the file sink,
            # so one recording feeds both.
            stream.spawn(port=DEFAULT_VIEWER_PORT, connect=False)
            sinks.append(rr.GrpcSink(f"rerun+http://127.0.0.1:{DEFAULT_VIEWER_PORT}/proxy"))
        else:
            where = f"; the recording is still written to {rrd_path}" if rrd_path else ""
            note = f"--spawn: no viewer can start: {reason}{where}"
    if connect:
        sinks.append(rr.GrpcSink(normalise_connect_url(connect)))
    if not sinks:
        raise InputError("a recording needs a sink: give an .rrd path, --spawn or --connect")
    stream.set_sinks(*sinks, default_blueprint=blueprint)
    return stream, note


def close_recording(stream: rr.RecordingStream) -> str | None:
    """Flush everything buffered and detach the sinks (the file is complete afterwards).

    Returns ``None``, or a one-line message when a viewer sink could not be reached: the
    file sink is written regardless, so an absent viewer never loses the recording.
    """
    note = None
    try:
        stream.flush(timeout_sec=10.0)
    except RuntimeError as exc:
        note = f"the viewer could not be reached ({exc}); the file sink is complete"
    stream.disconnect()
    return note
