"""Reading a TOML table key by key, so every error names the file and the key path.

A :class:`Table` wraps one TOML table. Each ``take_*`` call consumes a key and checks its
type; :meth:`Table.done` then rejects every key nobody consumed. Nothing is evaluated: values
are only ever compared and converted as plain TOML numbers, strings, booleans and arrays.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from trunklab.datagen.errors import InputError

_MISSING = object()


class Table:
    def __init__(self, data: dict, file: Path | str, path: str = "") -> None:
        if not isinstance(data, dict):
            raise InputError(f"{file}: {path or 'top level'}: expected a table")
        self.data, self.file, self.path = data, str(file), path
        self._seen: set[str] = set()

    def where(self, key: str | None = None) -> str:
        full = ".".join(p for p in (self.path, key) if p)
        return f"{self.file}: {full or 'top level'}"

    def error(self, key: str | None, message: str) -> InputError:
        return InputError(f"{self.where(key)}: {message}")

    def has(self, key: str) -> bool:
        return key in self.data

    def keys(self) -> list[str]:
        return list(self.data)

    def _take(self, key: str, default: Any) -> Any:
        self._seen.add(key)
        if key in self.data:
            return self.data[key]
        if default is _MISSING:
            raise self.error(key, "required key is missing")
        return default

    def take_any(self, key: str, default: Any = _MISSING) -> Any:
        """The raw TOML value, for keys that accept more than one type."""
        return self._take(key, default)

    def take_str(self, key: str, default: Any = _MISSING, choices: tuple[str, ...] | None = None):
        value = self._take(key, default)
        if value is None and default is None:
            return None
        if not isinstance(value, str):
            raise self.error(key, f"expected a string, got {value!r}")
        if choices is not None and value not in choices:
            raise self.error(key, f"{value!r} is not one of {', '.join(choices)}")
        return value

    def take_int(self, key: str, default: Any = _MISSING, minimum: int | None = None,
                 maximum: int | None = None):
        value = self._take(key, default)
        if value is None and default is None:
            return None
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(key, f"expected an integer, got {value!r}")
        if minimum is not None and value < minimum:
            raise self.error(key, f"must be >= {minimum}, got {value}")
        if maximum is not None and value > maximum:
            raise self.error(key, f"must be <= {maximum:,}, got {value:,}")
        return value

    def take_float(self, key: str, default: Any = _MISSING):
        value = self._take(key, default)
        if value is None and default is None:
            return None
        return self.as_float(key, value)

    def as_float(self, key: str, value: Any) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(key, f"expected a number, got {value!r}")
        if not math.isfinite(value):
            raise self.error(key, f"expected a finite number, got {value!r}")
        return float(value)

    def take_bool(self, key: str, default: Any = _MISSING) -> bool:
        value = self._take(key, default)
        if not isinstance(value, bool):
            raise self.error(key, f"expected true or false, got {value!r}")
        return value

    def take_floats(self, key: str, default: Any = _MISSING, length: int | None = None):
        value = self._take(key, default)
        if value is None and default is None:
            return None
        if not isinstance(value, list) or not value:
            raise self.error(key, f"expected a non-empty array of numbers, got {value!r}")
        if length is not None and len(value) != length:
            raise self.error(key, f"expected {length} numbers, got {len(value)}")
        return tuple(self.as_float(key, v) for v in value)

    def take_strs(self, key: str, default: Any = _MISSING) -> tuple[str, ...]:
        value = self._take(key, default)
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise self.error(key, f"expected an array of strings, got {value!r}")
        return tuple(value)

    def take_table(self, key: str, required: bool = False) -> "Table":
        value = self._take(key, _MISSING if required else {})
        return Table(value, self.file, ".".join(p for p in (self.path, key) if p))

    def take_tables(self, key: str) -> list["Table"]:
        value = self._take(key, [])
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise self.error(key, "expected an array of tables ([[...]])")
        base = ".".join(p for p in (self.path, key) if p)
        return [Table(v, self.file, f"{base}[{i}]") for i, v in enumerate(value)]

    def done(self) -> None:
        unknown = sorted(set(self.data) - self._seen)
        if unknown:
            raise self.error(unknown[0], "unknown key")
