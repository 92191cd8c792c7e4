"""Screenshots of every blueprint tab of a recording, rendered by Rerun's web viewer.

Contract: ``python -m trunklab.datagen.viz.snapshot RRD --out DIR`` (or ``snapshot_tabs``)
serves ``RRD`` with the web viewer (``web.WebViewer``), opens it once in headless Chromium
(``browser.HeadlessBrowser``; software WebGL, no GPU), and for each tab that the recording's
entities call for (``blueprint.tabs_for_entities``) sends a blueprint making that tab active
(side panels collapsed, the tab's timeline selected), waits until the tab bar shows the switch
and the page stops changing, and saves ``DIR/<nn>_<tab>.png``. The viewer handles messages in
order, so a switch that shows proves every chunk before it has been loaded. ``--scale`` shrinks the saved images and ``--colors``
quantises them to a palette, which keeps screenshots for the docs small. It returns the PNG
paths in tab order. A page that never shows the recording raises ``SnapshotError`` with the
last screenshot saved beside the others; no Chromium is ``browser.BrowserUnavailable``.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from trunklab.datagen.errors import InputError

TOP_BAR_PX = 64  # the viewer's menu and tab bars, above the views
TAB_BAR_PX = (38, 62)  # the row of tab titles (the viewer's UI is sized in points, not by window)


class SnapshotError(RuntimeError):
    """The viewer never showed the recording's tab (the last screenshot is saved)."""


@dataclass(frozen=True)
class TabShot:
    name: str
    path: Path
    seconds: float


def chromatic_fraction(pixels: np.ndarray) -> float:
    """Share of clearly coloured pixels; the viewer's own chrome is grey, our data are not."""
    pixels = np.asarray(pixels, dtype=np.int16)
    spread = pixels.max(axis=-1) - pixels.min(axis=-1)
    return float(np.mean(spread > 60))


def shows_data(image, minimum: float = 0.002) -> bool:
    """Whether the views below the viewer's top bars hold coloured data."""
    return chromatic_fraction(np.asarray(image)[TOP_BAR_PX:]) > minimum


def _slug(name: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in name.lower()).strip("_")


def _save(image, path: Path, scale: float, colors: int | None) -> Path:
    from PIL import Image

    if scale != 1.0:
        image = image.resize((round(image.width * scale), round(image.height * scale)), Image.LANCZOS)
    if colors:
        # Octree keeps the few saturated series hues that median cut merges into the greys.
        image = image.quantize(colors=colors, method=Image.Quantize.FASTOCTREE)
    image.save(path, optimize=True)
    return path


def recording_identity(rrd: Path) -> tuple[str, str]:
    """``(application_id, recording_id)`` of the first recording in ``rrd``."""
    from rerun.chunk import RrdReader

    try:
        entries = RrdReader(str(rrd)).recordings()
    except Exception as exc:  # the reader's own error types vary by file damage
        raise InputError(f"{rrd}: not a readable recording ({exc})") from None
    if not entries:
        raise InputError(f"{rrd}: holds no recording")
    return entries[0].application_id, entries[0].recording_id


def snapshot_tabs(rrd: Path | str, out_dir: Path | str, *, width: int = 1280, height: int = 720,
                  scale: float = 1.0, colors: int | None = None, load_timeout_s: float = 300.0,
                  tab_timeout_s: float = 120.0, progress=None) -> list[TabShot]:
    """One PNG per tab of ``rrd`` in ``out_dir`` (see the module docstring)."""
    from trunklab.datagen.viz.blueprint import tabs_blueprint, tabs_for_entities
    from trunklab.datagen.viz.browser import HeadlessBrowser, free_port
    from trunklab.datagen.viz.readback import read_rrd
    from trunklab.datagen.viz.web import WebViewer

    rrd, out_dir = Path(rrd), Path(out_dir)
    if not rrd.is_file():
        raise InputError(f"{rrd}: no such recording")
    app_id, recording_id = recording_identity(rrd)
    tabs = tabs_for_entities(read_rrd(rrd))
    if not tabs:
        raise InputError(f"{rrd}: no entity that a trunklab view shows")
    out_dir.mkdir(parents=True, exist_ok=True)
    say = progress or (lambda message: None)
    shots: list[TabShot] = []
    with WebViewer([rrd], web_port=free_port(), grpc_port=free_port()) as viewer, \
            HeadlessBrowser(width, height, timeout_s=max(load_timeout_s, tab_timeout_s)) as browser:
        # The proxy keeps the first blueprint, so the page opens on tab 0 with the panels shut.
        viewer.send_blueprint(app_id, recording_id, tabs_blueprint(tabs, 0, collapse_panels=True))
        browser.open(viewer.page_url(hide_welcome_screen=True, persist="false", theme="light"))
        start = time.monotonic()
        image = browser.wait_until_settled(timeout_s=load_timeout_s, ready=shows_data)
        if len(tabs) > 1:
            # The viewer handles messages in order: once a tab switch sent after the data has
            # shown, every chunk before it is in, so no screenshot catches a half-loaded file.
            image = _switch(viewer, browser, app_id, recording_id, tabs, 1, image, load_timeout_s)
        for index, tab in enumerate(tabs):
            if index or len(tabs) > 1:
                image = _switch(viewer, browser, app_id, recording_id, tabs, index, image, tab_timeout_s)
            path = out_dir / f"{index:02d}_{_slug(tab.name)}.png"
            if not shows_data(image):
                image.save(path.with_suffix(".failed.png"))
                raise SnapshotError(f"tab {tab.name!r}: the viewer showed no recording data "
                                    f"(last screenshot: {path.with_suffix('.failed.png')})")
            shots.append(TabShot(tab.name, _save(image, path, scale, colors), time.monotonic() - start))
            say(f"{path.name}: {tab.name} ({shots[-1].seconds:.1f} s)")
            start = time.monotonic()
    return shots


def tab_bar(image) -> np.ndarray:
    """The row of tab titles: it changes when the active tab does, and only then."""
    return np.asarray(image)[TAB_BAR_PX[0]:TAB_BAR_PX[1]]


def _switch(viewer, browser, app_id, recording_id, tabs, index, before, timeout_s):
    from trunklab.datagen.viz.blueprint import tabs_blueprint

    viewer.send_blueprint(app_id, recording_id, tabs_blueprint(tabs, index, collapse_panels=True))
    bar = tab_bar(before)
    image = browser.wait_until_settled(
        timeout_s=timeout_s, ready=lambda shot: shows_data(shot) and not np.array_equal(tab_bar(shot), bar))
    if np.array_equal(tab_bar(image), bar):
        raise SnapshotError(f"tab {tabs[index].name!r}: the viewer did not switch to it within {timeout_s:.0f} s")
    return image


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m trunklab.datagen.viz.snapshot",
                                     description="save one PNG per blueprint tab of a recording, "
                                                 "rendered by Rerun's web viewer in headless Chromium")
    parser.add_argument("rrd", type=Path, help="the .rrd recording")
    parser.add_argument("--out", type=Path, required=True, help="folder for the PNGs")
    parser.add_argument("--width", type=int, default=1280, help="viewport width in CSS pixels (default 1280)")
    parser.add_argument("--height", type=int, default=720, help="viewport height in CSS pixels (default 720)")
    parser.add_argument("--scale", type=float, default=1.0, help="shrink the saved PNGs by this factor")
    parser.add_argument("--colors", type=int, default=None, help="quantise the saved PNGs to this many colours")
    args = parser.parse_args(argv)
    from trunklab.datagen.viz.browser import BrowserUnavailable

    try:
        if not 0.05 <= args.scale <= 1.0:
            raise InputError(f"--scale {args.scale}: expected a factor in [0.05, 1]")
        for shot in snapshot_tabs(args.rrd, args.out, width=args.width, height=args.height, scale=args.scale,
                                  colors=args.colors, progress=lambda m: print(m, flush=True)):
            pass
    except (InputError, BrowserUnavailable, SnapshotError) as exc:
        print(f"snapshot: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
