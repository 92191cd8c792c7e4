"""Modal Newmark responses as FFT convolutions with cached discrete impulse responses.

Contract: :func:`modal_kernels` computes, for given modes, time step and length, each
mode's discrete Newmark impulse response (their spectra, and each mode's response to a unit
force held from t = 0, follow on first use); :func:`convolve_modes` then returns the same
modal (or weighted T8) displacements as ``newmark.modal_newmark_filter`` to round-off, for
any force history and any batch, at the cost of one real FFT pair.

Why it is exact: the linear Newmark recursion is a causal LTI filter, so its zero-history
output is the discrete convolution of the input with its impulse response. Newmark from rest
differs from zero history only through the initial force F[0] (a0 = F[0]/m); by linearity
the response to F is the convolution for F − F[0] (which starts at zero) plus F[0] times the
cached response to a unit force held from t = 0.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.signal import lfilter

from trunklab.datagen.human.newmark import bilinear_mode_filter, modal_newmark_filter


@dataclass(frozen=True)
class ModalKernels:
    impulse: np.ndarray  # (n_modes, n_t), each mode's discrete Newmark impulse response
    omega_rad_s: np.ndarray
    damping_ratio: np.ndarray
    dt_s: float
    n_t: int
    n_fft: int
    # Spectra and the unit-force responses are made on first use: a T8-only response needs
    # one combined spectrum, not one per mode, and a force that starts at zero never needs
    # the unit response, which keeps a first call with new parameters cheap.
    _cache: dict = field(default_factory=dict, compare=False, repr=False)

    def unit_from_rest(self) -> np.ndarray:
        """(n_modes, n_t): each mode's response to F ≡ 1 from rest."""
        if "unit" not in self._cache:
            self._cache["unit"] = modal_newmark_filter(self.omega_rad_s, self.damping_ratio,
                                                       np.ones(self.n_t), self.dt_s)
        return self._cache["unit"]

    def spectrum(self, weights: np.ndarray | None) -> np.ndarray:
        """rfft of the impulse responses (n_modes, ·), or of their weighted sum."""
        key = None if weights is None else np.asarray(weights, float).tobytes()
        if key not in self._cache:
            if len(self._cache) > 8:  # keep memory flat under many weight vectors
                self._cache.clear()
            source = self.impulse if weights is None else np.asarray(weights, float) @ self.impulse
            self._cache[key] = np.fft.rfft(source, self.n_fft, axis=-1)
        return self._cache[key]


def modal_kernels(omega_rad_s, damping_ratio, dt_s: float, n_t: int) -> ModalKernels:
    omega = np.asarray(omega_rad_s, float)
    zeta = np.array(np.broadcast_to(np.asarray(damping_ratio, float), omega.shape))
    n_fft = 1 << int(np.ceil(np.log2(2 * n_t - 1)))
    impulse = np.zeros(n_t)
    impulse[0] = 1.0
    responses = np.stack([lfilter(*bilinear_mode_filter(w, z, dt_s), impulse) for w, z in zip(omega, zeta)])
    return ModalKernels(responses, omega, zeta, float(dt_s), n_t, n_fft)


def convolve_modes(kernels: ModalKernels, force, weights=None) -> np.ndarray:
    """Modal displacements (..., n_modes, n_t), or with ``weights`` (n_modes,) their weighted sum (..., n_t)."""
    f = np.asarray(force, float)
    if f.shape[-1] != kernels.n_t:
        raise ValueError("force length differs from the kernels' length")
    initial = f[..., :1]
    spectrum = np.fft.rfft(f - initial, kernels.n_fft, axis=-1)
    kernel_spectrum = kernels.spectrum(weights)
    starts_at_rest = not np.any(initial)
    if weights is None:
        out = np.fft.irfft(spectrum[..., None, :] * kernel_spectrum, kernels.n_fft, axis=-1)[..., : kernels.n_t]
        return out if starts_at_rest else out + initial[..., None, :] * kernels.unit_from_rest()
    out = np.fft.irfft(spectrum * kernel_spectrum, kernels.n_fft, axis=-1)[..., : kernels.n_t]
    if starts_at_rest:
        return out
    return out + initial * (np.asarray(weights, float) @ kernels.unit_from_rest())
