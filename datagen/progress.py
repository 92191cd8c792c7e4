"""Progress bars that draw only on a terminal.

Contract: :func:`progress_bar` takes tqdm's arguments and returns a tqdm bar that draws only
when standard error is a terminal and the caller asked for progress (``enabled``). Piped
into a file or a CI log, long work writes no carriage-return updates; the commands that run
several steps (``trunklab demo``) print one line per finished step instead.
"""

from __future__ import annotations

from tqdm import tqdm


def progress_bar(iterable=None, *, enabled: bool = True, **options) -> tqdm:
    # tqdm's ``disable=None`` is its own test for a terminal (disabled on a non-TTY stream).
    return tqdm(iterable, disable=None if enabled else True, **options)
