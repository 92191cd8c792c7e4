"""Correlated sampling through a Gaussian copula.

Uniform coordinates ``u`` are mapped to standard normal scores ``z = Φ⁻¹(u)``, mixed with the
Cholesky factor ``L`` of the requested correlation matrix (``z' = z Lᵀ``) and mapped back
``u' = Φ(z')``. Each marginal stays exactly what the definition says (the copula only couples
ranks); the Pearson correlation of the normal scores is the requested ``rho``, and the
Spearman rank correlation of the parameters is (6/π)·asin(rho/2), whatever the marginals.
"""

from __future__ import annotations

import numpy as np
from scipy.special import ndtr, ndtri


def correlation_matrix(names: list[str], pairs: list[tuple[str, str, float]]) -> np.ndarray:
    index = {n: i for i, n in enumerate(names)}
    matrix = np.eye(len(names))
    for a, b, rho in pairs:
        matrix[index[a], index[b]] = matrix[index[b], index[a]] = rho
    return matrix


def is_positive_definite(matrix: np.ndarray) -> bool:
    try:
        np.linalg.cholesky(matrix)
    except np.linalg.LinAlgError:
        return False
    return True


def couple(u: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """Apply the Gaussian copula with correlation ``matrix`` to points ``u`` (n, d)."""
    if u.size == 0 or np.allclose(matrix, np.eye(len(matrix))):
        return u
    lower = np.linalg.cholesky(matrix)
    z = ndtri(u) @ lower.T
    return ndtr(z)
