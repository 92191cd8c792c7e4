"""Sweep definitions: TOML files validated on load into a frozen :class:`Definition`.

``load_definition(path)`` parses with ``tomllib``, rejects unknown keys, checks every value's
type and physical range, and raises :class:`~trunklab.datagen.errors.InputError` whose message names
the file and the key path (``quickstart.toml: parameters.damping_ratio.hi: ...``). Nothing in
a definition is ever evaluated as code. The format is documented key by key in
docs/sweeps.md; the model-specific tables ``[base]``, ``[task]`` and ``[outputs]`` are read by
the model's adapter (``sweeps/adapters``). ``[plugins] modules = [...]`` names the modules or
Python files (relative to the definition's folder) that define the user's own effects; only
those are imported, before ``[parameters]`` and ``[effects]`` are read, and the sweep's
workers import the same list before their first shard.

A definition is bounded before anything is allocated: at most :data:`MAX_SAMPLE_POINTS`
sampled points (after the ``saltelli`` expansion), :data:`MAX_ROWS` rows (points ×
conditions) and :data:`MAX_SHARDS` shards; the seed lies in [0, 2**63 - 1].
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from trunklab.datagen.errors import InputError
from trunklab.datagen.io.provenance import sha256_bytes
from trunklab.sweeps.adapters import MODELS, Adapter, get_adapter
from trunklab.sweeps.correlation import correlation_matrix, is_positive_definite
from trunklab.sweeps.distributions import Distribution, Fixed, parse_distribution
from trunklab.sweeps.keys import Table
from trunklab.sweeps.samplers import SAMPLERS

DEFAULT_SEED = 0
DEFAULT_SAMPLER = "sobol"
DEFAULT_SHARD_SIZE = 16
#: A sweep plans every sample's inputs in memory (about 1 kB each) before it runs, and the
#: fastest engine computes about 150 samples/s: a million is some 2 hours on 2 cores.
MAX_SAMPLE_POINTS = 1_000_000
MAX_ROWS = 10_000_000
MAX_SHARDS = 100_000
MAX_SEED = 2**63 - 1


@dataclass(frozen=True)
class Definition:
    path: str
    sha256: str  # of the file's bytes
    name: str
    description: str
    model: str
    n_samples: int
    seed: int
    sampler: str
    shard_size: int
    parameters: tuple[tuple[str, Distribution], ...]
    correlations: tuple[tuple[str, str, float], ...]
    effects: tuple[tuple[str, float], ...]  # fixed strengths from [effects]
    plugins: tuple[str, ...] = ()  # effect modules and files (absolute) that workers import
    base: dict = field(default_factory=dict)
    task: dict = field(default_factory=dict)
    outputs: dict = field(default_factory=dict)

    @property
    def labels(self) -> list[str]:
        """Parameters whose values are strings (a ``choice`` over names)."""
        return [n for n, d in self.parameters if getattr(d, "is_label", False)]

    @property
    def swept(self) -> list[str]:
        """Parameters that vary, in definition order: the sampler's dimensions."""
        return [n for n, d in self.parameters if not isinstance(d, Fixed)]

    @property
    def n_points(self) -> int:
        """Samples the sweep draws: ``n_samples``, or N·(d + 2) for ``saltelli``."""
        from trunklab.sweeps.samplers import n_points

        return n_points(self.sampler, self.n_samples, len(self.swept))

    def distribution(self, name: str) -> Distribution:
        return dict(self.parameters)[name]


def load_definition(path: str | Path, adapter: Adapter | None = None) -> Definition:
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise InputError(f"{path}: cannot read the definition ({exc.strerror})") from None
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not valid TOML: {exc}") from None
    return parse_definition(data, path, sha256_bytes(raw), adapter)


def parse_definition(data: dict, path: Path, sha256: str, adapter: Adapter | None = None):
    top = Table(data, path.name)
    sweep = top.take_table("sweep", required=True)
    model = sweep.take_str("model", choices=MODELS)
    adapter = adapter or get_adapter(model)
    name = sweep.take_str("name", default=path.stem)
    description = sweep.take_str("description", default="")
    n_samples = sweep.take_int("n_samples", minimum=1, maximum=MAX_SAMPLE_POINTS)
    seed = sweep.take_int("seed", default=DEFAULT_SEED, minimum=0, maximum=MAX_SEED)
    sampler = sweep.take_str("sampler", default=DEFAULT_SAMPLER, choices=SAMPLERS)
    shard_size = sweep.take_int("shard_size", default=DEFAULT_SHARD_SIZE, minimum=1,
                                maximum=MAX_SAMPLE_POINTS)
    sweep.done()
    plugins = _load_plugins(top.take_table("plugins"), path)

    specs = adapter.parameter_specs()
    parameters = _parse_parameters(top.take_table("parameters"), specs)
    correlations = _parse_correlations(top, parameters)
    effects = _parse_effects(top.take_table("effects"), model, parameters)
    if sampler == "saltelli":
        if correlations:
            raise top.error("correlations", "Sobol' indices need independent inputs; "
                            "remove correlations or use another sampler")
        if n_samples & (n_samples - 1):
            raise sweep.error("n_samples", f"the saltelli sampler needs a power of 2, got {n_samples}")
    base = adapter.parse_base(top.take_table("base"))
    task = adapter.parse_task(top.take_table("task"))
    outputs = adapter.parse_outputs(top.take_table("outputs"))
    top.done()
    definition = Definition(
        path=str(path), sha256=sha256, name=name, description=description, model=model,
        n_samples=n_samples, seed=seed, sampler=sampler, shard_size=shard_size,
        parameters=parameters, correlations=correlations, effects=effects, plugins=plugins,
        base=base, task=task, outputs=outputs,
    )
    _check_size(definition, adapter, sweep)
    return definition


def _check_size(definition: Definition, adapter: Adapter, sweep: Table) -> None:
    """The sweep's size from its counts alone, before a single sample is drawn."""
    points = definition.n_points
    if points > MAX_SAMPLE_POINTS:
        raise sweep.error("n_samples", f"{points:,} sampled points (with {len(definition.swept)} "
                          f"swept parameters) exceed the limit of {MAX_SAMPLE_POINTS:,}")
    rows = points * len(adapter.conditions(definition))
    if rows > MAX_ROWS:
        raise sweep.error("n_samples", f"{rows:,} rows (samples × conditions) exceed the limit "
                          f"of {MAX_ROWS:,}")
    shards = -(-points // definition.shard_size)
    if shards > MAX_SHARDS:
        raise sweep.error("shard_size", f"{shards:,} shards exceed the limit of {MAX_SHARDS:,}; "
                          "use a larger shard_size")


def _load_plugins(table: Table, path: Path) -> tuple[str, ...]:
    from trunklab.datagen.effects.plugins import is_file_spec, load_plugins, loaded_plugins

    modules = table.take_strs("modules", default=[])
    table.done()
    # A file is named relative to the definition, so the definition can travel with it.
    specs = [str((path.parent / m).resolve()) if is_file_spec(m) else m for m in modules]
    try:
        load_plugins(specs)
    except InputError as exc:
        raise table.error("modules", str(exc)) from None
    # Every plug-in this process has loaded (those given with --effects too) goes to workers.
    return tuple(dict.fromkeys(specs + loaded_plugins()))


def _parse_parameters(table: Table, specs: dict) -> tuple:
    parameters = []
    for name in table.keys():
        sub = table.take_table(name)
        if name not in specs:
            raise table.error(name, f"unknown parameter; known: {', '.join(sorted(specs))}")
        dist = parse_distribution(sub)
        spec = specs[name]
        if spec.choices is not None or getattr(dist, "is_label", False):
            _check_label(table, name, dist, spec)
            parameters.append((name, dist))
            continue
        lo, hi = dist.support()
        if not spec.contains(lo, hi):
            reach = f"{lo:g}" if lo == hi else f"[{lo:g}, {hi:g}]"
            raise table.error(name, f"values reach {reach}, outside the physical range "
                              f"{spec.range_text()} of {name} ({spec.description})")
        parameters.append((name, dist))
    table.done()
    return tuple(parameters)


def _check_label(table: Table, name: str, dist, spec) -> None:
    if spec.choices is None:
        raise table.error(name, "expects numbers, got strings")
    if not getattr(dist, "is_label", False):
        raise table.error(name, f'expects dist = "choice" over {list(spec.choices)}')
    unknown = [v for v in dist.values if v not in spec.choices]
    if unknown:
        raise table.error(name, f"unknown value {unknown[0]!r}; known: {', '.join(spec.choices)}")


def _parse_correlations(top: Table, parameters: tuple) -> tuple:
    swept = [n for n, d in parameters if not isinstance(d, Fixed)]
    pairs = []
    for entry in top.take_tables("correlations"):
        between = entry.take_strs("between")
        rho = entry.take_float("rho")
        entry.done()
        if len(between) != 2 or between[0] == between[1]:
            raise entry.error("between", "expected two different parameter names")
        for name in between:
            if name not in swept:
                raise entry.error("between", f"{name!r} is not a swept (non-fixed) parameter")
        if not -1.0 < rho < 1.0:
            raise entry.error("rho", f"must lie in (-1, 1), got {rho}")
        pairs.append((between[0], between[1], rho))
    if pairs and not is_positive_definite(correlation_matrix(swept, pairs)):
        raise top.error("correlations", "the correlation matrix is not positive definite")
    return tuple(pairs)


def _parse_effects(table: Table, model: str, parameters: tuple) -> tuple:
    from trunklab.datagen.effects import make_effect

    swept_names = {n for n, _ in parameters}
    effects = []
    for name in table.keys():
        strength = table.take_float(name)
        if f"effect_{name}" in swept_names:
            raise table.error(name, f"also given as parameter effect_{name}; give it once")
        try:
            make_effect(name, strength, model=model)
        except InputError as exc:
            raise table.error(name, str(exc)) from None
        effects.append((name, strength))
    table.done()
    return tuple(effects)
