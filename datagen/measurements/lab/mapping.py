"""The map: a small TOML file that says what a lab file's channels mean in our schema.

Contract: :func:`load_mapping(path)` returns a checked :class:`LabMap`; an unreadable file, an
unknown key (a typo would otherwise be ignored), a missing required entry or a value of the
wrong kind raises an InputError naming the key. docs/measurements.md shows every key; in short:

- ``model = "human"`` or ``"elephant"``;
- ``[file]``: ``rate_hz``, or ``time`` and ``time_unit``, for MAT and CSV files (C3D and TRC
  carry their rates); ``marker_unit`` where the file does not say it;
- human: ``[subject]`` (``name``, ``age_y``, ``mass_kg``, ``height_cm``), ``[force]`` and
  ``[displacement]`` (``channel``, ``unit``, ``scale``, ``offset`` = a number or
  ``"baseline"``), ``[time_base]`` (``sample_rate_hz``, ``pre_onset_s``, ``duration_s``,
  ``max_gap_s``);
- elephant: ``[markers]`` (``unit``, ``axes``, ``origin``, ``max_gap_s``) and either
  ``[sections]`` (section number to its ring's marker names) or ``[centres]`` (section number to
  a marker that already is its centre);
- ``[[trials]]``: ``name``, ``force_max_N`` (human) or ``movement_class`` (elephant), and
  optionally ``file`` (relative to the measurement file's folder) and ``start_s``/``end_s``.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

from trunklab.datagen.errors import InputError
from trunklab.datagen.measurements.schemas import N_BACKBONE_SECTIONS

AXES = ("x", "y", "z", "-x", "-y", "-z")


@dataclass(frozen=True)
class FileLayout:
    rate_hz: float | None = None
    time: str | None = None
    time_unit: str = "s"
    marker_unit: str | None = None


@dataclass(frozen=True)
class ChannelMap:
    """``SI value = factor(unit) * (scale * raw + offset)``; ``offset`` "baseline" removes the
    median before the step onset."""

    role: str
    channel: str
    unit: str | None = None
    scale: float = 1.0
    offset: float | str = 0.0


@dataclass(frozen=True)
class TrialMap:
    name: str
    force_max_N: float | None = None
    movement_class: str | None = None
    file: str | None = None
    start_s: float | None = None
    end_s: float | None = None


@dataclass(frozen=True)
class Subject:
    name: str
    age_y: float
    mass_kg: float
    height_cm: float


@dataclass(frozen=True)
class TimeBase:
    sample_rate_hz: float | None = None
    pre_onset_s: float | None = None
    duration_s: float | None = None
    max_gap_s: float = 0.01


@dataclass(frozen=True)
class MarkerMap:
    unit: str | None = None
    axes: tuple[str, str, str] = ("x", "y", "z")
    origin: tuple[float, float, float] | str | None = None
    max_gap_s: float = 0.05
    sections: dict[int, tuple[str, ...]] | None = None
    centres: dict[int, str] | None = None


@dataclass(frozen=True)
class LabMap:
    model: str
    source: str
    file: FileLayout
    trials: tuple[TrialMap, ...]
    subject: Subject | None = None
    force: ChannelMap | None = None
    displacement: ChannelMap | None = None
    time_base: TimeBase = TimeBase()
    markers: MarkerMap | None = None


_TOP = {"model", "file", "subject", "force", "displacement", "time_base", "markers", "sections",
        "centres", "trials"}


def load_mapping(path: str | Path) -> LabMap:
    path = Path(path)
    if not path.is_file():
        raise InputError(f"--map: no such file {str(path)!r}")
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path.name}: not a TOML map ({str(exc).splitlines()[0]})") from None
    return mapping_from_dict(raw, path.name)


def mapping_from_dict(raw: dict, source: str = "map") -> LabMap:
    _known(raw, _TOP, source)
    model = raw.get("model")
    if model not in ("human", "elephant"):
        raise InputError(f"{source}: model must be \"human\" or \"elephant\", got {model!r}")
    layout = FileLayout(**_table(raw, "file", {"rate_hz": float, "time": str, "time_unit": str,
                                               "marker_unit": str}, source))
    trials = tuple(_trial(t, k, model, source) for k, t in enumerate(_list(raw, "trials", source)))
    if len({t.name for t in trials}) != len(trials):
        raise InputError(f"{source}: two [[trials]] share a name")
    if model == "human":
        for key in ("markers", "sections", "centres"):
            if key in raw:
                raise InputError(f"{source}: [{key}] is for model = \"elephant\"")
        subject = _table(raw, "subject", {"name": str, "age_y": float, "mass_kg": float,
                                          "height_cm": float}, source, required=True)
        time_base = TimeBase(**_table(raw, "time_base", {"sample_rate_hz": float, "pre_onset_s": float,
                                                         "duration_s": float, "max_gap_s": float}, source))
        _positive(time_base, source)
        return LabMap(model, source, layout, trials, Subject(**subject),
                      _channel(raw, "force", source), _channel(raw, "displacement", source), time_base)
    for key in ("subject", "force", "displacement", "time_base"):
        if key in raw:
            raise InputError(f"{source}: [{key}] is for model = \"human\"")
    return LabMap(model, source, layout, trials, markers=_markers(raw, source))


def _known(table: dict, allowed, where: str) -> None:
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise InputError(f"{where}: unknown key(s) {', '.join(unknown)} (known: {', '.join(sorted(allowed))})")


def _table(raw, key, fields: dict, source, required=False) -> dict:
    if key not in raw:
        if required:
            raise InputError(f"{source}: [{key}] is missing")
        return {}
    table = raw[key]
    if not isinstance(table, dict):
        raise InputError(f"{source}: {key} must be a table")
    _known(table, fields, f"{source} [{key}]")
    out = {}
    for name, kind in fields.items():
        if name in table:
            out[name] = _value(table[name], kind, f"{source} [{key}] {name}")
        elif required:
            raise InputError(f"{source}: [{key}] {name} is missing")
    return out


def _value(value, kind, where):
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f"{where}: expected a number, got {value!r}")
        return float(value)
    if not isinstance(value, str) or not value.strip():
        raise InputError(f"{where}: expected a name, got {value!r}")
    return value.strip()


def _list(raw, key, source) -> list:
    value = raw.get(key, [])
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        raise InputError(f"{source}: {key} must be [[{key}]] tables")
    return value


def _trial(table, k, model, source) -> TrialMap:
    where = f"{source} [[trials]] #{k + 1}"
    fields = {"name": str, "file": str, "start_s": float, "end_s": float,
              ("force_max_N" if model == "human" else "movement_class"):
                  float if model == "human" else str}
    _known(table, fields, where)
    values = {n: _value(table[n], kind, f"{where} {n}") for n, kind in fields.items() if n in table}
    if "name" not in values:
        raise InputError(f"{where}: name is missing")
    start, end = values.get("start_s"), values.get("end_s")
    if start is not None and end is not None and end <= start:
        raise InputError(f"{where}: end_s must come after start_s")
    if values.get("force_max_N", 1.0) <= 0:
        raise InputError(f"{where}: force_max_N must be positive")
    return TrialMap(**values)


def _channel(raw, role, source) -> ChannelMap:
    table = raw.get(role)
    if not isinstance(table, dict):
        raise InputError(f"{source}: [{role}] is missing (channel = the file's label for it)")
    _known(table, {"channel", "unit", "scale", "offset"}, f"{source} [{role}]")
    if "channel" not in table:
        raise InputError(f"{source}: [{role}] channel is missing")
    offset = table.get("offset", 0.0)
    if offset != "baseline":
        offset = _value(offset, float, f"{source} [{role}] offset (a number or \"baseline\")")
    scale = _value(table.get("scale", 1.0), float, f"{source} [{role}] scale")
    if scale == 0:
        raise InputError(f"{source}: [{role}] scale must not be 0")
    unit = _value(table["unit"], str, f"{source} [{role}] unit") if "unit" in table else None
    return ChannelMap(role, _value(table["channel"], str, f"{source} [{role}] channel"), unit, scale, offset)


def _positive(time_base: TimeBase, source) -> None:
    for name in ("sample_rate_hz", "duration_s", "max_gap_s"):
        value = getattr(time_base, name)
        if value is not None and value <= 0:
            raise InputError(f"{source}: [time_base] {name} must be positive")
    if time_base.pre_onset_s is not None and time_base.pre_onset_s < 0:
        raise InputError(f"{source}: [time_base] pre_onset_s must not be negative")


def _markers(raw, source) -> MarkerMap:
    table = raw.get("markers", {})
    if not isinstance(table, dict):
        raise InputError(f"{source}: markers must be a table")
    _known(table, {"unit", "axes", "origin", "max_gap_s"}, f"{source} [markers]")
    axes = table.get("axes", ["x", "y", "z"])
    if (not isinstance(axes, list) or len(axes) != 3 or not all(a in AXES for a in axes)
            or len({a.lstrip("-") for a in axes}) != 3):
        raise InputError(f"{source}: [markers] axes must name x, y, z once each, signed, e.g. [\"x\", \"-z\", \"y\"]")
    origin = table.get("origin")
    if origin is not None and origin != "base":
        if not (isinstance(origin, list) and len(origin) == 3):
            raise InputError(f"{source}: [markers] origin must be \"base\" or [x, y, z] in the marker unit")
        origin = tuple(_value(v, float, f"{source} [markers] origin") for v in origin)
    max_gap = _value(table.get("max_gap_s", 0.05), float, f"{source} [markers] max_gap_s")
    if max_gap < 0:
        raise InputError(f"{source}: [markers] max_gap_s must not be negative")
    unit = _value(table["unit"], str, f"{source} [markers] unit") if "unit" in table else None
    sections = _numbered(raw, "sections", source, lambda v, w: _names(v, w))
    centres = _numbered(raw, "centres", source, lambda v, w: _value(v, str, w))
    if (sections is None) == (centres is None):
        raise InputError(f"{source}: give either [sections] (ring markers) or [centres], not "
                         f"{'both' if sections else 'neither'}")
    return MarkerMap(unit, tuple(axes), origin, max_gap, sections, centres)


def _numbered(raw, key, source, parse):
    if key not in raw:
        return None
    table = raw[key]
    if not isinstance(table, dict):
        raise InputError(f"{source}: {key} must be a table of section = ...")
    out = {}
    for name, value in table.items():
        if not name.isdigit() or not 1 <= int(name) <= N_BACKBONE_SECTIONS:
            raise InputError(f"{source}: [{key}] key {name!r} must be a section 1..{N_BACKBONE_SECTIONS}")
        out[int(name)] = parse(value, f"{source} [{key}] {name}")
    missing = [s for s in range(1, N_BACKBONE_SECTIONS + 1) if s not in out]
    if missing:
        raise InputError(f"{source}: [{key}] lacks section(s) {', '.join(map(str, missing))}")
    return dict(sorted(out.items()))


def _names(value, where) -> tuple[str, ...]:
    if not isinstance(value, list) or len(value) < 5:
        raise InputError(f"{where}: expected a list of at least 5 marker names (the ellipse fit needs 5)")
    names = tuple(_value(v, str, where) for v in value)
    if len(set(names)) != len(names):
        raise InputError(f"{where}: a marker is named twice")
    return names
