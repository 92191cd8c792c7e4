"""``trunklab view``: summaries anywhere, a one-line refusal where no viewer can start."""

from __future__ import annotations

import numpy as np

from trunklab.datagen.cli import main
from trunklab.datagen.viz.human import log_t8_signals
from trunklab.datagen.viz.recording import close_recording, open_recording


def _write(path):
    stream, _ = open_recording("trunklab_test", path)
    log_t8_signals(stream, np.linspace(0, 1, 5), np.zeros(5), np.ones(5))
    close_recording(stream)


def test_summary_lists_entities_of_every_file_in_a_folder(tmp_path, capsys):
    _write(tmp_path / "a.rrd")
    _write(tmp_path / "nested" / "b.rrd")
    assert main(["view", str(tmp_path), "--summary"]) == 0
    out = capsys.readouterr().out
    assert "a.rrd" in out and "b.rrd" in out and "/human/signals/t8_displacement_mm  rows=5" in out


def test_no_viewer_is_exit_2_with_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    _write(tmp_path / "a.rrd")
    assert main(["view", str(tmp_path / "a.rrd")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no viewer can start" in err[0]


def test_missing_or_empty_paths_are_exit_2(tmp_path, capsys):
    assert main(["view", str(tmp_path / "nope.rrd")]) == 2
    assert main(["view", str(tmp_path)]) == 2  # a folder without recordings
    (tmp_path / "x.txt").write_text("hello")
    assert main(["view", str(tmp_path / "x.txt")]) == 2
    (tmp_path / "broken.rrd").write_bytes(b"not a recording")
    assert main(["view", str(tmp_path / "broken.rrd"), "--summary"]) == 2


def test_web_serves_the_viewer_and_stops_on_interrupt(tmp_path):
    import signal
    import socket
    import subprocess
    import sys
    import urllib.request

    from trunklab.datagen.viz.browser import free_port

    _write(tmp_path / "a.rrd")
    web_port, grpc_port = free_port(), free_port()
    process = subprocess.Popen(
        [sys.executable, "-m", "trunklab.datagen.cli", "view", str(tmp_path / "a.rrd"), "--web",
         "--web-port", str(web_port), "--grpc-port", str(grpc_port)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        lines = [process.stdout.readline() for _ in range(2)]
        url = lines[1].strip()
        assert url.startswith(f"http://localhost:{web_port}/?url=rerun%2Bhttp%3A%2F%2Flocalhost%3A{grpc_port}")
        with urllib.request.urlopen(url, timeout=20) as page:
            assert page.status == 200 and "Rerun" in page.read().decode()
        # The proxy holds the recording for the page: its gRPC port is open too.
        with socket.create_connection(("127.0.0.1", grpc_port), timeout=5):
            pass
        process.send_signal(signal.SIGINT)
        assert process.wait(timeout=30) == 0
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    with socket.socket() as probe:  # the server is gone with the command
        assert probe.connect_ex(("127.0.0.1", web_port)) != 0


def test_web_port_in_use_is_exit_2(tmp_path, capsys):
    import socket

    _write(tmp_path / "a.rrd")
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        assert main(["view", str(tmp_path / "a.rrd"), "--web", "--web-port", str(port)]) == 2
    assert "in use" in capsys.readouterr().err
