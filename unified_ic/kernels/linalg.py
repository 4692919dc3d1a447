r"""Small dense linear algebra for the kernels: Cholesky, its inverse, products, checks."""

from __future__ import annotations

import math

import numpy as np

from unified_ic.kernels._compile import compiled as _compile
from unified_ic.kernels._compile import inlined as _inline
from unified_ic.validation import FloatArray


@_compile
def _cholesky(matrix: FloatArray, factor: FloatArray) -> bool:
    """Lower Cholesky factor of the symmetric ``matrix`` (lower triangle read) into the lower
    triangle of ``factor``; False (``factor`` partly written) if not positive definite."""
    size = matrix.shape[0]
    for j in range(size):
        total = matrix[j, j]
        for k in range(j):
            total -= factor[j, k] * factor[j, k]
        if not total > 0.0:  # also catches nan
            return False
        pivot = math.sqrt(total)
        factor[j, j] = pivot
        for i in range(j + 1, size):
            total = matrix[i, j]
            for k in range(j):
                total -= factor[i, k] * factor[j, k]
            factor[i, j] = total / pivot
    return True


@_compile
def _cholesky_inverse(factor: FloatArray) -> FloatArray:
    """:math:`(L L^T)^{-1} = L^{-T} L^{-1}` for the lower factor L, symmetric."""
    size = factor.shape[0]
    inverse_factor = np.zeros((size, size))
    for i in range(size):
        inverse_factor[i, i] = 1.0 / factor[i, i]
        for j in range(i):
            total = 0.0
            for k in range(j, i):
                total -= factor[i, k] * inverse_factor[k, j]
            inverse_factor[i, j] = total / factor[i, i]
    result = np.empty((size, size))
    for i in range(size):
        for j in range(i, size):
            total = 0.0
            for k in range(j, size):
                total += inverse_factor[k, i] * inverse_factor[k, j]
            result[i, j] = total
            result[j, i] = total
    return result


@_inline
def _matvec(matrix: FloatArray, vector: FloatArray) -> FloatArray:
    rows, cols = matrix.shape
    out = np.empty(rows)
    for i in range(rows):
        total = 0.0
        for k in range(cols):
            total += matrix[i, k] * vector[k]
        out[i] = total
    return out


@_inline
def _transposed_matvec(matrix: FloatArray, vector: FloatArray) -> FloatArray:
    rows, cols = matrix.shape
    out = np.zeros(cols)
    for k in range(rows):
        value = vector[k]
        for i in range(cols):
            out[i] += matrix[k, i] * value
    return out


@_inline
def _square(name: str, size: int, a: FloatArray, b: FloatArray, c: FloatArray) -> None:
    if a.shape != (size, size) or b.shape != (size, size) or c.shape != (size, size):
        raise ValueError(name)


@_inline
def _vectors(name: str, size: int, a: FloatArray, b: FloatArray, c: FloatArray) -> None:
    if a.shape != (size,) or b.shape != (size,) or c.shape != (size,):
        raise ValueError(name)


@_inline
def _scaled(matrix: FloatArray, factor: float) -> FloatArray:
    r"""``factor * matrix`` (the inertia-shaped gains: :math:`K_p = \omega^2 \Lambda`, ...)."""
    out = np.empty(matrix.shape)
    for i in range(matrix.shape[0]):
        for j in range(matrix.shape[1]):
            out[i, j] = factor * matrix[i, j]
    return out


@_compile
def _copy_into(destination: FloatArray, source: FloatArray) -> None:
    """``destination[...] = source`` for vectors or matrices of one shape, by a loop (Numba's
    slice assignment compiles a formatted error message of its own, slow to compile)."""
    if destination.shape != source.shape:
        raise ValueError("copy: the arrays' shapes differ")
    if destination.ndim == 1:
        for i in range(destination.shape[0]):
            destination[i] = source[i]
    else:
        for i in range(destination.shape[0]):
            for j in range(destination.shape[1]):
                destination[i, j] = source[i, j]


@_inline
def _minus(a: FloatArray, b: FloatArray) -> FloatArray:
    """``a - b`` of two vectors."""
    size = a.size
    if a.shape != (size,) or b.shape != (size,):
        raise ValueError("minus: expected two (d,) vectors")
    out = np.empty(size)
    for i in range(size):
        out[i] = a[i] - b[i]
    return out


@_inline
def _plus(a: FloatArray, b: FloatArray) -> FloatArray:
    """``a + b`` of two vectors."""
    size = a.size
    if a.shape != (size,) or b.shape != (size,):
        raise ValueError("plus: expected two (d,) vectors")
    out = np.empty(size)
    for i in range(size):
        out[i] = a[i] + b[i]
    return out


@_compile
def _lu_solve(matrix: FloatArray, rhs: FloatArray) -> FloatArray:
    """The solution of ``matrix x = rhs`` by Gaussian elimination with partial pivoting (a
    singular matrix gives inf or nan, as a diverged input should)."""
    size = rhs.size
    if matrix.shape != (size, size):
        raise ValueError("lu_solve: expected a (d, d) matrix and a (d,) vector")
    a = np.empty((size, size))
    x = np.empty(size)
    for i in range(size):
        x[i] = rhs[i]
        for j in range(size):
            a[i, j] = matrix[i, j]
    for k in range(size):
        pivot = k
        for i in range(k + 1, size):
            if abs(a[i, k]) > abs(a[pivot, k]):
                pivot = i
        if pivot != k:
            for j in range(size):
                a[k, j], a[pivot, j] = a[pivot, j], a[k, j]
            x[k], x[pivot] = x[pivot], x[k]
        for i in range(k + 1, size):
            factor = a[i, k] / a[k, k]
            for j in range(k, size):
                a[i, j] -= factor * a[k, j]
            x[i] -= factor * x[k]
    for i in range(size - 1, -1, -1):
        total = x[i]
        for j in range(i + 1, size):
            total -= a[i, j] * x[j]
        x[i] = total / a[i, i]
    return x
