"""CLI command families: each module exposes ``register(subparsers)``.

:func:`add_effects_option` and :func:`load_effects_option` give the commands that run a model
(``synth``, ``diagnose``, ``sweep run``) the same ``--effects MODULE_OR_FILE`` option.
:func:`add_map_option` and :func:`load_measurements_option` give the commands that read
measurements the same ``--map MAP.toml`` option: a lab file (C3D, TRC, MAT, a lab's CSV) is
converted to our schema beside the command's output and read from there by the usual loader.
"""


def add_effects_option(parser) -> None:
    parser.add_argument("--effects", action="append", default=[], metavar="MODULE_OR_FILE",
                        help="import this module or Python file first, so that the effects it "
                             "defines can be used (repeatable)")


def load_effects_option(args) -> list[str]:
    from trunklab.datagen.effects.plugins import load_plugins

    return load_plugins(getattr(args, "effects", None) or [])


def add_map_option(parser) -> None:
    parser.add_argument("--map", default=None, dest="map_path", metavar="MAP.toml",
                        help="the measurements are a lab's C3D, TRC, MAT or CSV file; this map says "
                             "what its channels are (docs/measurements.md)")


def load_measurements_option(args, measurements, out_dir, model: str | None = None,
                             log_rings: bool = True):
    """The path the loaders read: ``measurements`` itself, or with ``--map`` its conversion
    written into ``out_dir`` (with ``log_rings``, the ring fits of marker data logged to
    ``lab_markers.rrd`` there too); lab warnings go to stderr."""
    map_path = getattr(args, "map_path", None)
    if not map_path:
        return measurements
    import sys

    from trunklab.datagen.measurements.lab.convert import (
        convert_lab_file,
        converted_path,
        write_converted,
    )

    from trunklab.datagen.errors import InputError
    from trunklab.datagen.measurements.lab.mapping import load_mapping

    lab_map = load_mapping(map_path)
    if model is not None and lab_map.model != model:
        raise InputError(f"--map {lab_map.source} is for model = \"{lab_map.model}\", not {model}")
    converted = convert_lab_file(measurements, lab_map)
    path = write_converted(converted, converted_path(out_dir, measurements))
    for warning in converted.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    if converted.fits and log_rings:
        from pathlib import Path

        from trunklab.datagen.viz.lab_markers import write_ring_fits

        write_ring_fits(converted.fits, Path(out_dir) / "lab_markers.rrd")
    return path
