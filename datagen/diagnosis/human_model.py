"""The human adapter of the diagnosis loop: T8 step responses driven by the measured force.

Baseline parameters are those calibration adjusts (``stiffness_scale``, ``mass_scale``,
``damping_ratio`` of :class:`trunklab.datagen.human.parameters.TrunkParameters`); candidates are the
registered human effects that do not opt out
(:func:`trunklab.datagen.effects.base.diagnosis_candidates`, a user's plug-in included).
Every trial of the subject, under every parameter set a step of the fit needs, is
simulated in one batched call (:mod:`trunklab.datagen.diagnosis.human_batch`) with its own
measured ``force_N`` as input (trials of unequal length are padded with their last
force value: the model is causal, so truncating the padded response is exact). Held-out
units are whole force levels: with trials sorted by force, every second one from the
second on (60/100/140 N fit, 80/120 N held out for the default five levels), so the fit
spans the full amplitude range and the held-out levels test it in between.

The measured force is low-passed before it drives the model (zero-phase 4th-order
Butterworth at :data:`FORCE_LOWPASS_HZ`, far above the trunk's 0.5-10 Hz modes): the load
cell's broadband noise would otherwise enter the dynamics as input and bias the nonlinear
effects, friction most (a dithered input keeps a Coulomb element slipping, so its fitted
strength is pushed up). The displacement is fitted as measured.
"""

from __future__ import annotations

import copy

import numpy as np

from trunklab.datagen.diagnosis.human_batch import ModalRow, modal_rows, simulate_rows
from trunklab.datagen.diagnosis.human_localise import localise_human
from trunklab.datagen.diagnosis.metrics import noise_sd_from_differences
from trunklab.datagen.effects import make_effect
from trunklab.datagen.effects.base import diagnosis_candidates
from trunklab.datagen.errors import InputError
from trunklab.datagen.measurements.human_series import HumanSeries

FORCE_LOWPASS_HZ = 40.0
STIFFNESS_RANGE = (0.05, 20.0)
MASS_RANGE = (0.05, 20.0)
DAMPING_RANGE = (0.01, 0.9)


class FiniteElementStructure:
    """The calibrated FE trunk's linear T8 dynamics, three parameters calibration adjusts."""

    name = "finite_element"
    names = ("stiffness_scale", "mass_scale", "damping_ratio")
    lower = np.array([STIFFNESS_RANGE[0], MASS_RANGE[0], DAMPING_RANGE[0]])
    upper = np.array([STIFFNESS_RANGE[1], MASS_RANGE[1], DAMPING_RANGE[1]])
    step = np.array([1e-3, 1e-3, 1e-4])

    def __init__(self, anthropometry):
        self.anthropometry = anthropometry

    def rows(self, x: np.ndarray) -> ModalRow:
        return modal_rows(self.anthropometry, x)


class HumanDiagnosisModel:
    """Diagnosis adapter for one subject's step-response trials.

    The baseline's linear T8 dynamics are ``structure``'s (the FE model's by default; the
    linear stage may swap in a fitted approximation,
    :mod:`trunklab.datagen.diagnosis.linear_stage`); its parameters are the baseline's.
    """

    model = "human"

    @property
    def base_names(self) -> tuple[str, ...]:
        """The linear structure's parameters, then the strength of each accepted effect."""
        return self.structure.names + self.accepted

    @property
    def base_lower(self) -> np.ndarray:
        return np.append(self.structure.lower, [c.allowed[0] for c in self.accepted_classes()])

    @property
    def base_upper(self) -> np.ndarray:
        return np.append(self.structure.upper, [min(c.allowed[1], 1e6) for c in self.accepted_classes()])

    @property
    def base_step(self) -> np.ndarray:
        return np.append(self.structure.step, [0.05 * c.typical for c in self.accepted_classes()])

    def accepted_classes(self) -> list[type]:
        """The classes of the accepted effects, in the order of ``accepted``."""
        return [type(make_effect(name, 0.0)) for name in self.accepted]

    def __init__(self, series: HumanSeries, candidates: tuple[str, ...] | None = None):
        from trunklab.datagen.human import Anthropometry

        subjects = series.subjects
        if len(subjects) != 1:
            raise InputError(f"human time series: one subject per file, found {', '.join(subjects)}")
        self.trials = series.trials
        if len(self.trials) < 2:
            raise InputError("human time series: at least 2 trials (force levels) are needed "
                             "to hold one out")
        dts = {round(t.dt_s, 12) for t in self.trials}
        if len(dts) != 1:
            raise InputError("human time series: all trials must share one sampling interval")
        self.dt_s = self.trials[0].dt_s
        first = self.trials[0]
        self.anthropometry = Anthropometry(age_y=first.age_y, mass_kg=first.mass_kg,
                                           height_cm=first.height_cm).validate()
        self.structure = FiniteElementStructure(self.anthropometry)
        self.candidates = tuple(candidates or diagnosis_candidates("human"))
        self.accepted: tuple[str, ...] = ()  # effects a stepwise diagnosis accepted, in order
        self.unit_labels = tuple(f"{t.trial} ({t.force_max_N:g} N)" for t in self.trials)
        self.sigma = float(np.median([noise_sd_from_differences(t.displacement_m)
                                      for t in self.trials]))
        if not self.sigma > 0:
            self.sigma = 1e-6  # noise-free synthetic data: any positive scale will do
        self.n_max = max(t.n_samples for t in self.trials)
        self.input_preprocessing = {"force_lowpass_hz": _usable_cutoff(FORCE_LOWPASS_HZ, self.dt_s)}
        self.forces = np.stack([np.pad(lowpass(t.force_N, self.input_preprocessing["force_lowpass_hz"],
                                               self.dt_s), (0, self.n_max - t.n_samples), mode="edge")
                                for t in self.trials])
        self.base_x0 = self._initial_guess()

    # --- the adapter interface -------------------------------------------------------
    def split(self):
        n = len(self.trials)
        held = list(range(1, n, 2)) if n >= 3 else [n - 1]
        fit = [i for i in range(n) if i not in held]
        return fit, held

    def data(self, units):
        return np.concatenate([self.trials[i].displacement_m for i in units])

    def predict(self, units, base_x, effect, strengths):
        base_x = np.atleast_2d(base_x)
        strengths = np.broadcast_to(np.asarray(strengths, float), (len(base_x),))
        return self.predict_many(units, [(effect, base_x, strengths)])[0]

    def predict_many(self, units, requests):
        """One batched model pass for several (effect, base rows (B, p), strengths (B,)).

        A base row is the structure's parameters, then the accepted effects' strengths: those
        are refitted with everything else at every step of a stepwise diagnosis."""
        rows, terms, sizes = [], [], []
        p = len(self.structure.names)
        accepted = self.accepted_classes()
        for effect, base_x, theta in requests:
            cls = None if effect is None else type(make_effect(effect, 0.0))
            base_x = np.atleast_2d(base_x)
            theta = np.broadcast_to(np.asarray(theta, float), (len(base_x),))
            structure_terms = getattr(self.structure, "terms", None)  # a linear element's force
            for x, strength in zip(base_x, theta):
                rows.append(self.structure.rows(x[:p]))
                candidate = () if cls is None else ((cls, float(strength)),)
                own = () if structure_terms is None else structure_terms(x[:p])
                terms.append(own + tuple(zip(accepted, map(float, x[p:]))) + candidate)
            sizes.append(len(base_x))
        with np.errstate(all="ignore"):
            disp = simulate_rows(rows, terms, self.forces[units], self.dt_s)
        flat = np.concatenate([disp[:, k, : self.trials[i].n_samples] for k, i in enumerate(units)],
                              axis=1)
        return np.split(flat, np.cumsum(sizes)[:-1])

    def with_structure(self, structure, base_x0) -> "HumanDiagnosisModel":
        """The same data and accepted effects with other linear T8 dynamics."""
        other = copy.copy(self)
        other.structure = structure
        other.base_x0 = np.asarray(base_x0, dtype=float)
        return other

    def with_accepted(self, effect: str, strength: float, base_x0=None) -> "HumanDiagnosisModel":
        """The same data with ``effect`` in the model: the next step's baseline, whose
        parameters gain the effect's strength (started at ``strength``, the others at
        ``base_x0``, e.g. the last step's fit with the effect; default this one's start) and
        whose candidates are the others."""
        step = copy.copy(self)
        base = self.base_x0 if base_x0 is None else np.asarray(base_x0, dtype=float)
        step.accepted = self.accepted + (effect,)
        step.candidates = tuple(c for c in self.candidates if c != effect)
        step.base_x0 = np.append(base, float(strength))
        return step

    def localise(self, units, residual):
        return localise_human([self.trials[i] for i in units], residual, self.sigma)

    def curves(self, units, prediction):
        curves, start = [], 0
        fit, held = self.split()
        for i in units:
            trial = self.trials[i]
            stop = start + trial.n_samples
            curves.append({
                "label": self.unit_labels[i], "t_s": trial.t_s, "measured": trial.displacement_m,
                "model": prediction[start:stop], "heldout": i in held, "signal": "T8 displacement",
                "plot_scale": 1e3, "plot_unit": "mm",
            })
            start = stop
        return curves

    # --- helpers ---------------------------------------------------------------------
    def _initial_guess(self) -> np.ndarray:
        """Scale a nominal simulation onto the measured static compliance and frequency.

        The FE model's T8 response is dominated by one mode, so its static compliance goes
        as 1/stiffness_scale and its frequency as sqrt(stiffness_scale / mass_scale): one
        simulation at nominal parameters fixes a starting point close enough for the
        trust-region fit to converge without wrapping in phase.
        """
        x = np.array([1.0, 1.0, 0.25])
        units = list(range(len(self.trials)))
        nominal = self.predict(units, x[None, :], None, np.zeros(1))[0]
        measured = self.data(units)
        # Static compliance: least-squares gain between nominal and measured responses.
        gain = float(nominal @ measured / max(nominal @ nominal, 1e-300))
        stiffness = float(np.clip(1.0 / max(gain, 1e-3), *STIFFNESS_RANGE))
        # Frequency of the ringing of the largest trial alone (concatenated records would add
        # edges): the displacement minus its least-squares quasi-static part gain * force.
        last = self.trials[-1]
        f_nom = _dominant_frequency(_ringing(nominal[-last.n_samples:], last.force_N), self.dt_s)
        f_meas = _dominant_frequency(_ringing(last.displacement_m, last.force_N), self.dt_s)
        mass = stiffness * (f_nom / f_meas) ** 2 if f_nom > 0 and f_meas > 0 else stiffness
        return np.array([stiffness, float(np.clip(mass, *MASS_RANGE)), x[2]])


def _usable_cutoff(cutoff_hz: float, dt_s: float) -> float | None:
    """The cutoff, or None where the sampling is too slow for it to remove anything."""
    return cutoff_hz if cutoff_hz < 0.4 / dt_s else None


def lowpass(signal: np.ndarray, cutoff_hz: float | None, dt_s: float) -> np.ndarray:
    """Zero-phase 4th-order Butterworth low-pass (``cutoff_hz`` None, or a record too short
    for the filter's edge padding: unchanged). Even extension at the ends, so a noisy first
    or last sample is not mirrored into a step."""
    if cutoff_hz is None or np.size(signal) < 64:
        return np.asarray(signal, float)
    from scipy.signal import butter, sosfiltfilt

    sos = butter(4, cutoff_hz, fs=1.0 / dt_s, output="sos")
    return sosfiltfilt(sos, np.asarray(signal, float), padtype="even")


def _ringing(displacement: np.ndarray, force: np.ndarray) -> np.ndarray:
    gain = float(displacement @ force / max(force @ force, 1e-300))
    return displacement - gain * force


def _dominant_frequency(signal: np.ndarray, dt_s: float) -> float:
    """Peak of the spectrum in 0.5-10 Hz (the trunk's dominant modes), refined by parabola.

    Zero padding to 16x the record and the parabola through the peak bin resolve the
    frequency far below 1 / duration; the band stops where sensor noise would dominate.
    """
    n_fft = 16 * signal.size
    spectrum = np.abs(np.fft.rfft((signal - signal.mean()) * np.hanning(signal.size), n=n_fft))
    freqs = np.fft.rfftfreq(n_fft, dt_s)
    band = np.flatnonzero((freqs > 0.5) & (freqs < 10.0))
    if band.size < 3:
        return 0.0
    k = band[np.argmax(spectrum[band])]
    if 0 < k < spectrum.size - 1:
        a, b, c = np.log(spectrum[k - 1:k + 2] + 1e-300)
        shift = 0.5 * (a - c) / (a - 2 * b + c) if a - 2 * b + c != 0 else 0.0
        return float(freqs[k] + shift * (freqs[1] - freqs[0]))
    return float(freqs[k])
