r"""The pose space's maps: the error :math:`(p - p_0, \log(R R_0^T))` and its inverse."""

from __future__ import annotations

import math

import numpy as np

from unified_ic.kernels._compile import compiled as _compile
from unified_ic.validation import FloatArray

__all__ = ["pose_difference", "pose_retract"]


@_compile
def _log3_product(first: FloatArray, second: FloatArray) -> tuple[float, float, float]:
    r"""The rotation vector :math:`\log(R_1 R_2^T)` of the rotation blocks (first three
    columns) of two poses ``[R | p]``, as three floats."""
    r = np.empty((3, 3))  # R_1 R_2^T
    for i in range(3):
        for j in range(3):
            r[i, j] = (
                first[i, 0] * second[j, 0]
                + first[i, 1] * second[j, 1]
                + (first[i, 2] * second[j, 2])
            )
    x, y, z = r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]  # 2 sin(theta) n
    cosine = 0.5 * (r[0, 0] + r[1, 1] + r[2, 2] - 1.0)
    double_sine = math.sqrt(x * x + y * y + z * z)
    angle = math.atan2(0.5 * double_sine, cosine)  # accurate at small angles, unlike acos
    if math.isnan(angle):  # nan (or inf) in a rotation: nan fails every comparison below
        return math.nan, math.nan, math.nan
    if angle < 1e-4:  # theta / (2 sin theta) by its series (error below 1e-17)
        scale = 0.5 + angle * angle / 12.0
        return scale * x, scale * y, scale * z
    if angle < 0.5 * math.pi:  # here sin(theta) > theta / 1.6: the skew part is accurate
        scale = angle / double_sine
        return scale * x, scale * y, scale * z
    # toward pi sin(theta) vanishes: the axis from the symmetric part,
    # (R + R^T)/2 - c I = (1 - c) n n^T, through its largest diagonal entry k (n_k^2 >= 1/3),
    # and the sign of n from the skew part (at pi itself n and -n give the same rotation)
    k = 0
    if r[1, 1] > r[k, k]:
        k = 1
    if r[2, 2] > r[k, k]:
        k = 2
    spread = 1.0 - cosine
    largest = math.sqrt(max((r[k, k] - cosine) / spread, 1.0 / 3.0))
    axis = np.empty(3)
    for j in range(3):
        axis[j] = largest if j == k else (r[k, j] + r[j, k]) / (2.0 * spread * largest)
    skew = (x, y, z)
    scale = -angle if skew[k] < 0.0 else angle
    return scale * axis[0], scale * axis[1], scale * axis[2]


@_compile
def pose_difference(position: FloatArray, reference: FloatArray) -> FloatArray:
    r"""The pose error :math:`(p - p_0,\; \log(R R_0^T))` of two poses ``[R | p]`` (3 x 4)."""
    if position.shape != (3, 4) or reference.shape != (3, 4):
        raise ValueError("pose_difference: expected two (3, 4) poses [R | p]")
    error = np.empty(6)
    for i in range(3):
        error[i] = position[i, 3] - reference[i, 3]
    error[3], error[4], error[5] = _log3_product(position, reference)
    return error


@_compile
def pose_retract(reference: FloatArray, error: FloatArray) -> FloatArray:
    r"""The pose :math:`[\exp(e_r) R_0 \;|\; p_0 + e_p]` for the error :math:`(e_p, e_r)`,
    the inverse of :func:`pose_difference`; :math:`\exp` by Rodrigues' formula."""
    if reference.shape != (3, 4) or error.shape != (6,):
        raise ValueError("pose_retract: expected a (3, 4) pose [R | p] and a (6,) error")
    x, y, z = error[3], error[4], error[5]
    squared = x * x + y * y + z * z
    angle = math.sqrt(squared)
    if angle < 1e-4:  # sin(t)/t and (1 - cos t)/t^2 by their series
        first = 1.0 - squared / 6.0
        second = 0.5 - squared / 24.0
    else:
        half_sine = math.sin(0.5 * angle)
        first = math.sin(angle) / angle
        second = 2.0 * half_sine * half_sine / squared  # (1 - cos t) / t^2 without cancelling
    rotation = np.empty((3, 3))  # I + a [w]x + b [w]x^2, [w]x^2 = w w^T - |w|^2 I
    rotation[0, 0] = 1.0 + second * (x * x - squared)
    rotation[1, 1] = 1.0 + second * (y * y - squared)
    rotation[2, 2] = 1.0 + second * (z * z - squared)
    rotation[0, 1] = second * x * y - first * z
    rotation[1, 0] = second * x * y + first * z
    rotation[0, 2] = second * x * z + first * y
    rotation[2, 0] = second * x * z - first * y
    rotation[1, 2] = second * y * z - first * x
    rotation[2, 1] = second * y * z + first * x
    pose = np.empty((3, 4))
    for i in range(3):
        for j in range(3):
            pose[i, j] = (
                rotation[i, 0] * reference[0, j]
                + rotation[i, 1] * reference[1, j]
                + (rotation[i, 2] * reference[2, j])
            )
        pose[i, 3] = reference[i, 3] + error[i]
    return pose
