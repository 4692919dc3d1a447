r"""Stability maps of the switched system over (n, k_e, delta), computed in batches.

For one environment stiffness the system matrices :math:`A_i, A_a, S_{ai}` are fixed, and only
the phase durations :math:`(1-n)\delta` and :math:`n\delta` change over the grid. Each matrix is
therefore diagonalized once, :math:`A = V \operatorname{diag}(\lambda) V^{-1}`, and the
exponentials for every grid point follow by broadcasting,
:math:`e^{A\tau} = V \operatorname{diag}(e^{\lambda\tau}) V^{-1}`. When :math:`V` is badly
conditioned (near-defective matrices) that stiffness falls back to SciPy's stacked
``expm``. Spectral radii of the 2 x 2 monodromy matrices (the 1-DoF case) come from the
closed form of the characteristic polynomial.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import scipy.linalg
import scipy.optimize
from threadpoolctl import threadpool_limits

from unified_ic.analysis.hybrid_system import LinearHybridSystem
from unified_ic.exceptions import InvalidParameterError
from unified_ic.validation import FloatArray, check_fraction, check_positive

__all__ = ["StabilityMap", "monodromy_batch", "spectral_radius_batch", "stability_map"]

_CONDITION_LIMIT = 1e8


def _phase_exponentials(matrix: FloatArray, durations: FloatArray) -> np.ndarray:
    """exp(matrix * t) for every t in ``durations`` (shape (T,)), shape (T, n, n)."""
    eigenvalues, vectors = np.linalg.eig(matrix)
    if np.linalg.cond(vectors) > _CONDITION_LIMIT:
        return scipy.linalg.expm(matrix[None, :, :] * durations[:, None, None])
    inverse = np.linalg.inv(vectors)
    exponentials = np.exp(eigenvalues[None, :] * durations[:, None])
    return np.real(np.einsum("ij,tj,jk->tik", vectors, exponentials, inverse))


def monodromy_batch(
    system: LinearHybridSystem, ns: npt.ArrayLike, deltas: npt.ArrayLike
) -> np.ndarray:
    """:math:`\\Phi` of (16) for each pair ``(ns[j], deltas[j])``, shape (J, 2d, 2d)."""
    n = np.asarray(ns, dtype=float).reshape(-1)
    delta = np.asarray(deltas, dtype=float).reshape(-1)
    n, delta = np.broadcast_arrays(n, delta)
    impedance = _phase_exponentials(system.A_i, (1.0 - n) * delta)
    d = system.dimension
    a_a = system.A_a
    eigenvalues, vectors = np.linalg.eig(a_a)
    if np.linalg.cond(vectors) > _CONDITION_LIMIT:
        admittance = scipy.linalg.expm(a_a[None, :, :] * (n * delta)[:, None, None])
        reset_part = system.S_ia @ admittance @ system.S_ai
    else:
        left = system.S_ia @ vectors
        right = np.linalg.solve(vectors, system.S_ai)
        exponentials = np.exp(eigenvalues[None, :] * (n * delta)[:, None])
        reset_part = np.real(np.einsum("ij,tj,jk->tik", left, exponentials, right))
    result = reset_part @ impedance
    return result.reshape(-1, 2 * d, 2 * d)


def spectral_radius_batch(matrices: np.ndarray) -> FloatArray:
    """Spectral radius of each square matrix in a stack of shape (..., k, k)."""
    if matrices.shape[-1] == 2:
        trace = matrices[..., 0, 0] + matrices[..., 1, 1]
        det = matrices[..., 0, 0] * matrices[..., 1, 1] - matrices[..., 0, 1] * matrices[..., 1, 0]
        disc = (0.25 * trace * trace - det).astype(complex)
        root = np.sqrt(disc)
        half = 0.5 * trace
        return np.maximum(np.abs(half + root), np.abs(half - root))
    return np.max(np.abs(np.linalg.eigvals(matrices)), axis=-1)


@dataclass(frozen=True, eq=False)
class StabilityMap:
    r"""Spectral radius of the monodromy matrix on a grid.

    Attributes:
        deltas: Switching periods [s], shape (D,).
        ns: Duty cycles, shape (N,).
        stiffnesses: Environment stiffnesses [N/m], shape (K,).
        spectral_radius: :math:`\\rho(\\Phi)`, shape (D, N, K).
        admittance_limit: Stiffness [N/m] where plain admittance control (:math:`A_a`
            Hurwitz) loses stability, located between grid points by root finding on
            :math:`\max \mathrm{Re}\,\lambda(A_a)`; ``nan`` if the whole grid is stable or
            unstable.
    """

    deltas: FloatArray
    ns: FloatArray
    stiffnesses: FloatArray
    spectral_radius: FloatArray
    admittance_limit: float

    @property
    def stable(self) -> np.ndarray:
        """Boolean mask of exponentially stable grid points, shape (D, N, K)."""
        return self.spectral_radius < 1.0

    def first_unstable_stiffness(self) -> FloatArray:
        """For each (delta, n), the smallest grid stiffness that is unstable (``inf`` if none),
        shape (D, N): the stability border as Fig. 5 draws it."""
        unstable = ~self.stable
        first = np.argmax(unstable, axis=2)
        border = self.stiffnesses[first].astype(float)
        border[~unstable.any(axis=2)] = np.inf
        return border

    def to_dict(self) -> dict[str, object]:
        """JSON-ready content."""
        border = self.first_unstable_stiffness()
        return {
            "delta_s": self.deltas.tolist(),
            "n": self.ns.tolist(),
            "ke_N_per_m": self.stiffnesses.tolist(),
            "spectral_radius": self.spectral_radius.tolist(),
            "first_unstable_ke_N_per_m": [
                [None if not np.isfinite(v) else float(v) for v in row] for row in border
            ],
            "plain_admittance_limit_ke_N_per_m": None
            if not np.isfinite(self.admittance_limit)
            else self.admittance_limit,
        }


@threadpool_limits.wrap(limits=1, user_api="blas")  # small matrices: one BLAS thread
def stability_map(
    system_for: Callable[[float], LinearHybridSystem],
    stiffnesses: Sequence[float] | npt.ArrayLike,
    ns: Sequence[float] | npt.ArrayLike,
    deltas: Sequence[float] | npt.ArrayLike,
) -> StabilityMap:
    """Spectral radius over the grid ``deltas`` x ``ns`` x ``stiffnesses``.

    Args:
        system_for: Builds the switched system for one environment stiffness [N/m].
        stiffnesses: Environment stiffnesses [N/m], each >= 0.
        ns: Duty cycles, each in [0, 1].
        deltas: Switching periods [s], each > 0.
    """
    k_values = np.asarray(stiffnesses, dtype=float).reshape(-1)
    n_values = np.asarray(ns, dtype=float).reshape(-1)
    d_values = np.asarray(deltas, dtype=float).reshape(-1)
    if k_values.size == 0 or n_values.size == 0 or d_values.size == 0:
        raise InvalidParameterError(
            "grid",
            (k_values.size, n_values.size, d_values.size),
            "at least one stiffness, one n and one delta",
        )
    for value in n_values:
        check_fraction("n", value)
    for value in d_values:
        check_positive("delta", value)
    grid_n, grid_delta = np.meshgrid(n_values, d_values)  # (D, N)
    radius = np.empty((d_values.size, n_values.size, k_values.size))
    admittance_stable = np.empty(k_values.size, dtype=bool)
    for index, stiffness in enumerate(k_values):
        system = system_for(float(stiffness))
        batch = monodromy_batch(system, grid_n.ravel(), grid_delta.ravel())
        radius[:, :, index] = spectral_radius_batch(batch).reshape(grid_n.shape)
        admittance_stable[index] = system.admittance_is_stable()
    limit = admittance_limit(
        lambda k: system_for(k).admittance_margin(), k_values, admittance_stable
    )
    return StabilityMap(d_values, n_values, k_values, radius, limit)


def admittance_limit(
    margin: Callable[[float], float], stiffnesses: FloatArray, stable: np.ndarray
) -> float:
    """The first stiffness where plain admittance control goes from stable to unstable,
    located between the grid points of ``stiffnesses`` (whose verdicts are ``stable``) by
    root finding on its growth rate ``margin(k)`` (negative when stable); ``nan`` without
    such a change."""
    order = np.argsort(stiffnesses)
    k_sorted, stable_sorted = stiffnesses[order], stable[order]
    changes = np.flatnonzero(stable_sorted[:-1] & ~stable_sorted[1:])
    if changes.size == 0:
        return float("nan")
    low, high = k_sorted[changes[0]], k_sorted[changes[0] + 1]
    return float(scipy.optimize.brentq(margin, low, high, xtol=1e-9 * high))
