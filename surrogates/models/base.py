"""The surrogate family: a spec maps database columns to network inputs and outputs.

A :class:`SurrogateSpec` says which columns go in, which come out and how each is encoded
(:mod:`trunklab.surrogates.features`). Each surrogate lives in its own file in this package and
registers a builder ``build(db) -> SurrogateSpec`` that resolves its columns against the
database's declared roles, so optional columns (effect strengths, region moduli) are used
when the sweep has them. A missing required column is an :class:`InputError` naming it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

from trunklab.datagen.errors import InputError
from trunklab.surrogates.database import Database
from trunklab.surrogates.features import Block

_BUILDERS: dict[str, tuple[str, Callable[[Database], "SurrogateSpec"]]] = {}


@dataclass(frozen=True)
class SurrogateSpec:
    """What one surrogate learns: input blocks → output blocks, and its network size."""

    name: str
    model: str  # the database model it needs: "human" or "elephant"
    inputs: tuple[Block, ...]
    outputs: tuple[Block, ...]
    hidden: tuple[int, ...] = (256, 256, 256)
    # Relative weight of each output block in the loss, by column; default 1 per block so a
    # 2000-sample series does not drown six scalars.
    output_weights: dict[str, float] = field(default_factory=dict)
    # Rows are used only where these columns are 0 (e.g. effect strengths for a calibrator
    # of the baseline model).
    zero_columns: tuple[str, ...] = ()
    # Time-series outputs through a low-rank basis (:mod:`trunklab.surrogates.basis`): at most this
    # many principal components per series (0: the network outputs every sample), as few as
    # reach ``series_tolerance`` relative L2 error on the training series.
    series_rank: int = 0
    series_tolerance: float = 1e-3

    @property
    def n_inputs(self) -> int:
        return sum(b.width for b in self.inputs)

    @property
    def n_outputs(self) -> int:
        return sum(b.width for b in self.outputs)

    @property
    def columns(self) -> tuple[str, ...]:
        """Every database column the spec reads, in a stable order."""
        seen: dict[str, None] = {}
        for block in (*self.inputs, *self.outputs):
            for name in block.needs:
                seen.setdefault(name, None)
        for name in self.zero_columns:
            seen.setdefault(name, None)
        return tuple(seen)

    def to_config(self) -> dict:
        return {
            "name": self.name,
            "model": self.model,
            "inputs": [_block_config(b) for b in self.inputs],
            "outputs": [_block_config(b) for b in self.outputs],
            "hidden": list(self.hidden),
            "output_weights": dict(self.output_weights),
            "zero_columns": list(self.zero_columns),
            "series_rank": self.series_rank,
            "series_tolerance": self.series_tolerance,
        }

    @classmethod
    def from_config(cls, config: dict) -> "SurrogateSpec":
        return cls(
            name=config["name"],
            model=config["model"],
            inputs=tuple(Block(**b) for b in config["inputs"]),
            outputs=tuple(Block(**b) for b in config["outputs"]),
            hidden=tuple(config["hidden"]),
            output_weights=dict(config.get("output_weights", {})),
            zero_columns=tuple(config.get("zero_columns", ())),
            series_rank=int(config.get("series_rank", 0)),
            series_tolerance=float(config.get("series_tolerance", 1e-3)),
        )


def _block_config(block: Block) -> dict:
    return {
        "column": block.column,
        "width": block.width,
        "transform": block.transform,
        "shared_scale": block.shared_scale,
    }


def register(name: str, model: str):
    """Decorator: register ``build(db)`` as the builder of surrogate ``name``."""

    def wrap(builder):
        _BUILDERS[name] = (model, builder)
        return builder

    return wrap


def surrogate_names() -> list[str]:
    _load()
    return sorted(_BUILDERS)


def build_spec(name: str, db: Database) -> SurrogateSpec:
    """The spec of surrogate ``name`` resolved against database ``db``."""
    _load()
    if name not in _BUILDERS:
        raise InputError(f"--model {name!r}: unknown; choose one of {', '.join(surrogate_names())}")
    model, builder = _BUILDERS[name]
    if db.model != model:
        raise InputError(
            f"--db {db.path}: holds the {db.model} model, but {name} needs a {model} database"
        )
    spec = builder(db)
    check_columns(spec, db)
    return spec


def check_columns(spec: SurrogateSpec, db: Database) -> None:
    """Every column the spec reads exists with the width the spec expects."""
    for block in (*spec.inputs, *spec.outputs):
        for name in block.needs:
            if not db.has(name):
                raise InputError(f"--db {db.path}: column {name!r} is missing ({spec.name} needs it)")
        if db.width(block.column) != block.width:
            raise InputError(
                f"--db {db.path}: column {block.column!r} has width {db.width(block.column)}, "
                f"the surrogate expects {block.width}"
            )
    for name in spec.zero_columns:
        if not db.has(name):
            raise InputError(f"--db {db.path}: column {name!r} is missing ({spec.name} needs it)")


def require(db: Database, *names: str) -> None:
    for name in names:
        if not db.has(name):
            raise InputError(f"--db {db.path}: column {name!r} is missing")


def scalar(db: Database, column: str, transform: str = "") -> Block:
    require(db, column)
    return Block(column=column, width=db.width(column), transform=transform)


def series(db: Database, column: str, transform: str = "") -> Block:
    require(db, column)
    return Block(column=column, width=db.width(column), transform=transform, shared_scale=True)


def _load() -> None:
    # The four surrogates register on import.
    from trunklab.surrogates.models import elephant_forward, elephant_inverse, human_forward, human_inverse  # noqa: F401
