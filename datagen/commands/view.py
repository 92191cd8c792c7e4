"""``trunklab view FILE.rrd|DIR [--summary] [--connect ADDR] [--web]``: open recordings in Rerun.

With no option it starts the native viewer on the file (or every ``.rrd`` under DIR). Where
no viewer can start (no display, no ``rerun`` executable) it says why in one line and exits
2. ``--connect ADDR`` streams the recordings to a viewer that is already running;
``--summary`` prints each recording's entities and needs no viewer at all. ``--web`` serves
Rerun's web viewer with the recordings (``viz.web.WebViewer``), prints the URL to open in a
browser, and returns 0 when interrupted (Ctrl-C); it needs no display or GPU on this machine.
"""

from __future__ import annotations

from pathlib import Path

from trunklab.datagen.errors import InputError


def register(subparsers) -> None:
    view = subparsers.add_parser("view", help="open an .rrd recording (or a folder of them) in Rerun")
    view.add_argument("path", type=Path, help="an .rrd file, or a folder holding .rrd files")
    view.add_argument("--summary", action="store_true", help="print the entities instead of opening a viewer")
    view.add_argument("--connect", metavar="ADDR", help="send to a running viewer (HOST:PORT or rerun+http:// URL)")
    view.add_argument("--web", action="store_true",
                      help="serve the web viewer with the recordings and print its URL (until Ctrl-C)")
    view.add_argument("--web-port", type=int, default=9090, help="HTTP port of the web viewer (default 9090)")
    view.add_argument("--grpc-port", type=int, default=9876, help="port of the recordings' gRPC proxy (default 9876)")
    view.add_argument("--bind", default="127.0.0.1",
                      help="address to listen on (default 127.0.0.1; 0.0.0.0 for other machines)")
    view.set_defaults(func=_view)


def recordings_at(path: Path) -> list[Path]:
    """The ``.rrd`` files named by ``path`` (a file, or a folder searched recursively)."""
    if path.is_file():
        if path.suffix != ".rrd":
            raise InputError(f"{path}: expected an .rrd recording")
        return [path]
    if path.is_dir():
        files = sorted(path.rglob("*.rrd"))
        if not files:
            raise InputError(f"{path}: the folder holds no .rrd recording")
        return files
    raise InputError(f"{path}: no such file or folder")


def _view(args) -> int:
    files = recordings_at(args.path)
    if args.summary:
        import warnings

        from trunklab.datagen.viz.readback import summarize_rrd

        # The reader warns about a file without footer before failing on it: the failure
        # is the one line the user gets.
        warnings.filterwarnings("ignore", message="RRD file has no footer")
        try:
            for file in files:
                print(f"{file}:")
                for line in summarize_rrd(file):
                    print(f"  {line}")
        except BrokenPipeError:  # piped into `head`: the reader has all it wanted
            pass
        return 0
    if args.connect:
        return _send_to_viewer(files, args.connect)
    if args.web:
        return _serve_web(files, args)
    from trunklab.datagen.viz.recording import viewer_unavailable_reason

    reason = viewer_unavailable_reason()
    if reason is not None:
        raise InputError(f"no viewer can start: {reason} (try --summary, or --connect to a remote viewer)")
    import subprocess

    # The viewer is a long-lived desktop process: detach it, and let it report its own errors.
    subprocess.Popen(["rerun", *map(str, files)], start_new_session=True)
    print(f"opened {len(files)} recording(s) in the Rerun viewer")
    return 0


def _serve_web(files: list[Path], args) -> int:
    from trunklab.datagen.viz.web import WebViewer

    for option in ("web_port", "grpc_port"):
        if not 1 <= getattr(args, option) <= 65535:
            raise InputError(f"--{option.replace('_', '-')} {getattr(args, option)}: expected a port in 1-65535")
    viewer = WebViewer(files, web_port=args.web_port, grpc_port=args.grpc_port, bind=args.bind)
    viewer.start()
    print(f"serving {len(files)} recording(s); open in a browser:\n  {viewer.url}\n"
          f"(the browser also reaches port {args.grpc_port}; Ctrl-C stops the server)", flush=True)
    try:
        code = viewer.wait()
    except KeyboardInterrupt:
        code = 0
    finally:
        viewer.close()
    if code:
        raise InputError(f"the web viewer server stopped with exit code {code}")
    return 0


def _send_to_viewer(files: list[Path], address: str) -> int:
    import os

    # An unreachable viewer is reported in one line below; silence the SDK's own retries log.
    os.environ.setdefault("RUST_LOG", "off")
    import rerun as rr
    from rerun.chunk import RrdReader

    from trunklab.datagen.viz.recording import normalise_connect_url

    url = normalise_connect_url(address)
    for file in files:
        reader = RrdReader(str(file))
        entries = reader.recordings()
        if not entries:
            raise InputError(f"{file}: holds no recording")
        entry = entries[0]
        stream = rr.RecordingStream(entry.application_id, recording_id=entry.recording_id, send_properties=False)
        try:
            stream.connect_grpc(url)
        except RuntimeError as exc:  # an address the SDK cannot parse
            raise InputError(f"--connect {address}: {str(exc).splitlines()[0]}") from None
        rr.send_chunks(reader.stream(), recording=stream)
        try:
            stream.flush(timeout_sec=10.0)
        except RuntimeError:
            raise InputError(f"--connect: no viewer answered at {url}") from None
        finally:
            stream.disconnect()
    print(f"sent {len(files)} recording(s) to {url}")
    return 0
