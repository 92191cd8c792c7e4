"""Modal Newmark responses as FFT convolutions with cached discrete impulse responses.

Contract: :func:`modal_kernels` precomputes, for given modes, time step and length, the
spectra of each mode's discrete Newmark impulse response and each mode's response to a
unit force held from t = 0; :func:`convolve_modes` then returns the same modal (or weighted
T8) displacements as ``newmark.modal_newmark_filter`` to round-off, for any force history
and any batch, at the cost of one real FFT pair.

Why it is exact: the linear Newmark recursion is a causal LTI filter, so its zero-history
output is the discrete convolution of the input with its impulse response. Newmark from rest
differs from zero history only through the initial force F[0] (a0 = F[0]/m); by linearity
the response to F is the convolution for F − F[0] (which starts at zero) plus F[0] times the
cached response to a unit force held from t = 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import lfilter

from datagen.human.newmark import bilinear_mode_filter, modal_newmark_filter


@dataclass(frozen=True)
class ModalKernels:
    impulse_spectra: np.ndarray  # (n_modes, n_fft // 2 + 1), rfft of each impulse response
    unit_from_rest: np.ndarray  # (n_modes, n_t), response to F ≡ 1 from rest
    n_t: int
    n_fft: int


def modal_kernels(omega_rad_s, damping_ratio, dt_s: float, n_t: int) -> ModalKernels:
    omega = np.asarray(omega_rad_s, float)
    zeta = np.broadcast_to(np.asarray(damping_ratio, float), omega.shape)
    n_fft = 1 << int(np.ceil(np.log2(2 * n_t - 1)))
    impulse = np.zeros(n_t)
    impulse[0] = 1.0
    responses = np.stack([lfilter(*bilinear_mode_filter(w, z, dt_s), impulse) for w, z in zip(omega, zeta)])
    unit = modal_newmark_filter(omega, zeta, np.ones(n_t), dt_s)
    return ModalKernels(np.fft.rfft(responses, n_fft, axis=-1), unit, n_t, n_fft)


def convolve_modes(kernels: ModalKernels, force, weights=None) -> np.ndarray:
    """Modal displacements (..., n_modes, n_t), or with ``weights`` (n_modes,) their weighted sum (..., n_t)."""
    f = np.asarray(force, float)
    if f.shape[-1] != kernels.n_t:
        raise ValueError("force length differs from the kernels' length")
    initial = f[..., :1]
    spectrum = np.fft.rfft(f - initial, kernels.n_fft, axis=-1)
    if weights is None:
        out = np.fft.irfft(spectrum[..., None, :] * kernels.impulse_spectra, kernels.n_fft, axis=-1)
        return out[..., : kernels.n_t] + initial[..., None, :] * kernels.unit_from_rest
    w = np.asarray(weights, float)
    combined = w @ kernels.impulse_spectra
    out = np.fft.irfft(spectrum * combined, kernels.n_fft, axis=-1)[..., : kernels.n_t]
    return out + initial * (w @ kernels.unit_from_rest)
