"""Long scalar series, sent as columns (one call per series, not one per sample).

Contract: ``log_scalar_series(stream, entity, t_s, values, name=..., color=...)`` writes
``values`` against the ``t`` timeline (durations in seconds) at ``entity`` with
``rr.send_columns``; ``log_indexed_series`` does the same on an integer sequence timeline
(``epoch``, ``sample_id``). Series styling (name, colour) is logged once, statically.

Measured against model is drawn alike wherever it appears: ``ROLE_STYLES`` gives each role
(``measured``, ``baseline``, ``with_effect``) one colour and one mark, measured as points
and models as lines, in colours that stay apart for colour-blind readers and on light and
dark themes. A series whose entity ends in a role's name (``.../measured``, ``.../before``,
``.../after``; a summary table's ``.../table`` and ``.../linear``) takes that style unless
a colour is given.
"""

from __future__ import annotations

import re

import numpy as np
import rerun as rr

from trunklab.datagen.errors import InputError

TIME_TIMELINE = "t"

# Okabe-Ito-like hues: grey points for the data, orange and blue lines for the two models.
ROLE_STYLES = {
    "measured": {"color": [100, 100, 100], "mark": "points"},
    "baseline": {"color": [230, 120, 20], "mark": "line"},
    "with_effect": {"color": [0, 114, 178], "mark": "line"},
}
_ROLE_OF_LEAF = {"measured": "measured", "table": "measured", "before": "baseline", "linear": "baseline",
                 "after": "with_effect"}


def role_of(entity: str) -> str | None:
    """The measured/model role an entity path's last part names, or ``None``."""
    return _ROLE_OF_LEAF.get(entity.rstrip("/").rsplit("/", 1)[-1])


def entity_name(label: str) -> str:
    """A label made safe as one entity-path part (no slashes or spaces)."""
    cleaned = re.sub(r"[^A-Za-z0-9_.-]+", "_", str(label)).strip("_")
    return cleaned or "unnamed"


def _style(stream, entity: str, name: str | None, color) -> None:
    role = role_of(entity)
    if role is not None and color is None:
        color = ROLE_STYLES[role]["color"]
        if ROLE_STYLES[role]["mark"] == "points":
            stream.log(entity, rr.SeriesPoints(names=name, colors=[color], marker_sizes=[1.5]), static=True)
            return
    if name is None and color is None:
        return
    stream.log(
        entity,
        rr.SeriesLines(names=name, colors=None if color is None else [color]),
        static=True,
    )


def _checked(index: np.ndarray, values: np.ndarray, entity: str) -> tuple[np.ndarray, np.ndarray]:
    index = np.asarray(index).reshape(-1)
    values = np.asarray(values, dtype=float).reshape(-1)
    if index.shape != values.shape:
        raise InputError(f"{entity}: {index.size} index values but {values.size} samples")
    return index, values


def log_scalar_series(stream, entity: str, t_s, values, *, name=None, color=None) -> None:
    """``values`` (n,) against simulation time ``t_s`` (n,) in seconds."""
    t_s, values = _checked(t_s, values, entity)
    _style(stream, entity, name, color)
    stream.send_columns(
        entity,
        indexes=[rr.TimeColumn(TIME_TIMELINE, duration=t_s.astype(float))],
        columns=rr.Scalars.columns(scalars=values),
    )


def log_indexed_series(stream, entity: str, timeline: str, index, values, *, name=None, color=None) -> None:
    """``values`` (n,) against an integer sequence timeline such as ``epoch``."""
    index, values = _checked(index, values, entity)
    _style(stream, entity, name, color)
    stream.send_columns(
        entity,
        indexes=[rr.TimeColumn(timeline, sequence=index.astype(np.int64))],
        columns=rr.Scalars.columns(scalars=values),
    )
