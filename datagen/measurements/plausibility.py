"""Plausibility checks on measurements: data that pass the schema but cannot be a trunk.

A schema check says a column exists and holds finite numbers; these say the numbers could
have come from a trunk experiment. Each raises an
:class:`~trunklab.datagen.errors.InputError` whose one line names the trial, the check and
what the user most likely did (milliseconds for seconds, a flipped sign, sections numbered
from the tip). The loaders call the checks that hold for any use of a file
(:func:`check_time_units`, :func:`check_push_sign`, :func:`check_backbone_geometry`); the
diagnosis adds those that a fit needs (:func:`check_resolves_trunk`).

Why these limits:

- The trunks the kit models ring at 2-4 Hz (human: seed 000 Table 2, 2.0-3.8 Hz). Resolving a
  4 Hz oscillation's shape needs a dozen samples a period, so at least
  ``MIN_SAMPLE_RATE_HZ`` = 50 Hz, and a fit needs at least one period of the slowest, 2 Hz
  trunk: ``MIN_HUMAN_RECORD_S`` = 0.5 s of record.
- A step-response record lasts seconds. A record of more than ``MAX_RECORD_S`` (10 minutes)
  whose steps are slower than 50 Hz is time written in milliseconds.
- The push at T8 is anterior, the positive ``force_N`` of the file format; a record whose
  largest force is negative has its sign flipped.
- Seed 001's trunk is about 1.85 m long, ten section centres about 0.2 m apart. The trunk
  stretches and shortens by tens of percent, never threefold, so two neighbours more than
  ``MAX_SECTION_SPACING_M`` apart, or a centre that moves that far between two samples, is a
  wrong point (a glitch, a swapped marker, a coordinate of 1e300). The base is held by the
  head and moves far less than the tip, so a section 1 that moves more than twice as much as
  section 10 means the sections are numbered from the tip.
"""

from __future__ import annotations

import numpy as np

from trunklab.datagen.errors import InputError

TRUNK_FREQUENCY_HZ = (2.0, 4.0)
MIN_SAMPLE_RATE_HZ = 50.0
MIN_HUMAN_RECORD_S = 1.0 / TRUNK_FREQUENCY_HZ[0]
MAX_RECORD_S = 600.0
MAX_SECTION_SPACING_M = 0.6
# Below this motion (m, summed over x, y, z standard deviations) a section is "still": marker
# noise alone gives about 0.01 m, so the tip-first test needs the base to really move.
STILL_MOTION_M = 0.03


def check_time_units(t_s: np.ndarray, kind: str, label: str) -> None:
    """Refuse time that is plainly milliseconds (long record, slow steps)."""
    duration = float(t_s[-1] - t_s[0])
    rate = (t_s.size - 1) / duration if duration > 0 else np.inf
    if duration > MAX_RECORD_S and rate < MIN_SAMPLE_RATE_HZ and rate * 1e3 >= MIN_SAMPLE_RATE_HZ:
        raise InputError(
            f"{kind}: t_s in trial {label} looks like milliseconds (the record lasts "
            f"{duration:.4g} 's' in steps of {duration / (t_s.size - 1):.4g}); t_s must be seconds"
        )


def check_resolves_trunk(t_s: np.ndarray, kind: str, label: str,
                         min_record_s: float = MIN_HUMAN_RECORD_S) -> None:
    """Sampling fast enough and a record long enough to show a 2-4 Hz trunk's period."""
    check_time_units(t_s, kind, label)
    steps = t_s.size - 1
    rate = steps / float(t_s[-1] - t_s[0])
    duration = t_s.size / rate  # n samples cover n steps: 0.5 s at 2 kHz is 1000 samples
    if rate < MIN_SAMPLE_RATE_HZ:
        raise InputError(
            f"{kind}: trial {label} is sampled at {rate:.3g} Hz; a 2-4 Hz trunk needs at least "
            f"{MIN_SAMPLE_RATE_HZ:g} Hz"
        )
    if duration < min_record_s:
        raise InputError(
            f"{kind}: trial {label} lasts {duration:.3g} s ({t_s.size} samples); at least "
            f"{min_record_s:g} s is needed to show one period of a 2-4 Hz trunk"
        )


def check_push_sign(force_N: np.ndarray, kind: str, label: str) -> None:
    """The T8 push is positive: refuse a record whose largest force is negative."""
    peak = float(force_N[np.argmax(np.abs(force_N))])
    if peak < 0 and float(np.max(force_N)) < 0.5 * abs(peak):
        raise InputError(
            f"{kind}: force_N in trial {label} peaks at {peak:.4g} N; the push at T8 is "
            "positive (anterior): is the sign flipped?"
        )


def check_backbone_geometry(t_s: np.ndarray, positions_m: np.ndarray, kind: str, label: str) -> None:
    """Neighbouring sections near each other, no jumps in time, numbered base to tip.

    ``positions_m``: (n_t, n_sections, 3), section 1 first.
    """
    with np.errstate(over="ignore", invalid="ignore"):  # hypot: a coordinate of 1e300 stays 1e300
        spacing = _length(np.diff(positions_m, axis=1))  # (n_t, n_s - 1)
        step = _length(np.diff(positions_m, axis=0))  # (n_t - 1, n_s)
    if np.max(spacing) > MAX_SECTION_SPACING_M:
        i, s = np.unravel_index(np.argmax(spacing), spacing.shape)
        raise InputError(
            f"{kind}: sections {s + 1} and {s + 2} of trial {label} are {spacing[i, s]:.3g} m apart "
            f"at t_s = {t_s[i]:.4g}; neighbouring centres of a trunk are about 0.2 m apart "
            f"(at most {MAX_SECTION_SPACING_M:g} m)"
        )
    if step.size and np.max(step) > MAX_SECTION_SPACING_M:
        i, s = np.unravel_index(np.argmax(step), step.shape)
        raise InputError(
            f"{kind}: section {s + 1} of trial {label} jumps by {step[i, s]:.3g} m between t_s = "
            f"{t_s[i]:.4g} and {t_s[i + 1]:.4g}"
        )
    motion = np.sum(np.std(positions_m, axis=0), axis=-1)  # (n_sections,)
    if motion[0] > STILL_MOTION_M and motion[0] > 2.0 * motion[-1]:
        raise InputError(
            f"{kind}: in trial {label} section 1 moves {motion[0]:.3g} m and section "
            f"{positions_m.shape[1]} {motion[-1]:.3g} m; section runs 1 (base) to tip: are the "
            "sections numbered from the tip?"
        )


def _length(vectors: np.ndarray) -> np.ndarray:
    return np.hypot(np.hypot(vectors[..., 0], vectors[..., 1]), vectors[..., 2])
