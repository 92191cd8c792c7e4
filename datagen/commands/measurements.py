"""``trunklab measurements check FILE --map MAP.toml`` and ``... convert FILE --map MAP.toml --out OUT``.

``check`` prints what the lab file holds (channels with rates and units, markers), what the
map made of it per trial (units, onset, window, rate, residuals) and anything suspicious; it
ends with the verdict of the loader the diagnosis uses. ``convert`` writes our schema (CSV or
Parquet) and, for marker data, ``--rrd FILE`` logs the markers, the fitted centres and their
ring residuals to Rerun. Bad files and maps: one line on stderr, exit code 2.
"""

from __future__ import annotations

import sys


def register(subparsers) -> None:
    parser = subparsers.add_parser("measurements", help="read a lab's C3D, TRC, MAT or CSV file through a map")
    actions = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    check = actions.add_parser("check", help="print what the file and the map say")
    convert = actions.add_parser("convert", help="write the file in our measurement schema")
    for sub in (check, convert):
        sub.add_argument("file", help="the lab's file (.c3d, .trc, .mat, .csv)")
        sub.add_argument("--map", required=True, dest="map_path", help="the TOML map")
    convert.add_argument("--out", required=True, help="our schema, .csv or .parquet")
    convert.add_argument("--rrd", default=None, help="marker data: log markers, centres and residuals here")
    check.set_defaults(func=_check)
    convert.set_defaults(func=_convert)


def _check(args) -> int:
    from pathlib import Path

    from trunklab.datagen.measurements.lab import convert_lab_file, load_mapping, read_lab_file

    lab_map = load_mapping(args.map_path)
    files = [Path(args.file)] + [Path(args.file).parent / t.file for t in lab_map.trials if t.file]
    for path in dict.fromkeys(files):
        recording = read_lab_file(path, lab_map.file)
        for line in describe(recording):
            print(line)
    converted = convert_lab_file(args.file, lab_map)
    print(f"map {lab_map.source}: model {lab_map.model}, {len(converted.notes)} trial(s)")
    for note in converted.notes:
        print(f"  {note}")
    for warning in converted.warnings:
        print(f"  suspicious: {warning}")
    print(f"ok: the {lab_map.model} loader accepts the converted data "
          f"({len(converted.frame)} rows{'' if converted.warnings else ', nothing suspicious'})")
    return 0


def _convert(args) -> int:
    from trunklab.datagen.measurements.lab import convert_lab_file, write_converted

    from trunklab.datagen.atomic_output import check_output_file

    check_output_file(args.out, "--out")  # a read-only or folder target, before the conversion
    converted = convert_lab_file(args.file, args.map_path)
    out = write_converted(converted, args.out)
    for warning in converted.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    print(f"wrote {out} ({converted.model}, {len(converted.notes)} trial(s), {len(converted.frame)} rows)")
    if args.rrd:
        if not converted.fits:
            from trunklab.datagen.errors import InputError

            raise InputError("--rrd: only marker data (model = \"elephant\") has rings to log")
        from trunklab.datagen.viz.lab_markers import write_ring_fits

        print(f"wrote {write_ring_fits(converted.fits, args.rrd)}")
    return 0


def describe(recording) -> list[str]:
    """What a file holds, one line per channel and one for its markers."""
    lines = [f"{recording.source} ({recording.format}): {len(recording.analogs)} analog channel(s)"
             + (f", {len(recording.markers.labels)} marker(s)" if recording.markers else ", no markers")]
    for channel in recording.analogs.values():
        duration = channel.values.size / channel.rate_hz
        lines.append(f"  channel {channel.label!r}: {channel.rate_hz:g} Hz, unit {channel.unit or '?'}, "
                     f"{duration:.3f} s, range {_range(channel.values)}")
    if recording.markers is not None:
        m = recording.markers
        import numpy as np

        lost = ~np.all(np.isfinite(m.positions), axis=-1)
        lines.append(f"  markers: {m.rate_hz:g} Hz, unit {m.unit or '?'}, {m.positions.shape[0]} frames "
                     f"({m.positions.shape[0] / m.rate_hz:.3f} s); {int(lost.any(axis=0).sum())} with gaps, "
                     f"{100 * lost.mean():.2f}% of samples missing")
    if recording.dropped_frames:
        lines.append(f"  suspicious: {recording.dropped_frames} dropped frame(s)")
    return lines


def _range(values) -> str:
    import numpy as np

    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return "all missing"
    return f"{finite.min():.4g} to {finite.max():.4g}"
