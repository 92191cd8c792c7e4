"""The adapter contract between the sweep framework and a model.

An adapter is a small picklable object that knows one model. The framework samples
parameters and writes shards; the adapter says which parameters exist (with units and
physical ranges, as data), reads the model-specific ``[base]``, ``[task]`` and ``[outputs]``
tables, lists the conditions each sample is run under, derives dependent parameters, fixes
the table layout, and runs one shard of samples. ``run_shard`` must never raise for a bad
sample: a failure becomes a row with ``status`` and ``reason`` (failures are data).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from trunklab.datagen.io.schema import STATUS_FAILED, STATUS_OK, STATUS_UNSTABLE, TableLayout


@dataclass(frozen=True)
class ParameterSpec:
    """A sweepable input: its column name carries its unit; ``default`` applies when the
    definition leaves it out (``None``: the adapter resolves it from the base subject)."""

    name: str
    description: str
    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False
    default: float | None = None
    choices: tuple[str, ...] | None = None  # a label parameter: one of these strings

    def contains(self, lo: float, hi: float) -> bool:
        above = lo > self.lo if self.lo_open else lo >= self.lo
        below = hi < self.hi if self.hi_open else hi <= self.hi
        return above and below

    def range_text(self) -> str:
        left = "(" if self.lo_open else "["
        right = ")" if self.hi_open else "]"
        return f"{left}{self.lo:g}, {self.hi:g}{right}"


class SimulationUnstable(RuntimeError):
    """The model ran but its state blew up (non-finite values, runaway energy)."""


def ok_row(keys: dict, outputs: dict) -> dict:
    """A finished row, or an ``unstable`` one when any output or series is not finite."""
    for name, value in outputs.items():
        if not np.all(np.isfinite(np.asarray(value, dtype=np.float64))):
            return {**keys, "status": STATUS_UNSTABLE, "reason": f"non-finite {name}"}
    return {**keys, **outputs, "status": STATUS_OK, "reason": None}


def failed_row(keys: dict, exc: BaseException) -> dict:
    status = STATUS_UNSTABLE if isinstance(exc, SimulationUnstable) else STATUS_FAILED
    message = " ".join(str(exc).split())[:300]
    return {**keys, "status": status, "reason": f"{type(exc).__name__}: {message}"}


class Adapter(ABC):
    model: ClassVar[str]

    @abstractmethod
    def parameter_specs(self) -> dict[str, ParameterSpec]:
        """Every input a definition may sweep, including ``effect_<name>`` strengths."""

    @abstractmethod
    def parse_base(self, table) -> dict:
        """Read ``[base]`` (consume every key, call ``table.done()``)."""

    @abstractmethod
    def parse_task(self, table) -> dict:
        """Read ``[task]``."""

    @abstractmethod
    def parse_outputs(self, table) -> dict:
        """Read ``[outputs]``."""

    @abstractmethod
    def conditions(self, definition) -> list[dict]:
        """One dict of condition columns per condition; every sample runs every condition."""

    @abstractmethod
    def resolve_inputs(self, definition, columns: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Fill defaults and derived inputs (e.g. mass from height and BMI) into the sampled
        columns, and raise ``InputError`` for a sampled set outside physical bounds."""

    @abstractmethod
    def layout(self, definition) -> TableLayout:
        """The fixed columns of this definition's database."""

    def run_shard(self, definition, samples, conditions) -> list[dict]:
        """Rows for every (sample, condition) of the shard, sample-major; never raises for a
        bad sample. The default runs :meth:`simulate_row` one row at a time."""
        rows = []
        for sample in samples:
            for condition_id, condition in enumerate(conditions):
                keys = {**sample, **condition, "condition_id": condition_id}
                try:
                    rows.append(ok_row(keys, self.simulate_row(definition, keys)))
                except Exception as exc:  # noqa: BLE001 - any model failure is a data row
                    rows.append(failed_row(keys, exc))
        return rows

    def simulate_row(self, definition, inputs: dict) -> dict:
        """Outputs and series of one (sample, condition); raise on failure."""
        raise NotImplementedError

    def warm(self, definition) -> None:
        """Build the per-process caches every shard of ``definition`` uses, so that a local
        pool's forked workers inherit them instead of each building its own."""

    def configuration(self, definition) -> dict:
        """Model configuration recorded in the provenance metadata."""
        return {"base": dict(definition.base), "task": dict(definition.task),
                "outputs": dict(definition.outputs)}
