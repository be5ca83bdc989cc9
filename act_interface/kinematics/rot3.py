"""3-vectors and 3x3 rotations as Python floats, for the closed-form IK's inner loops.

A closed-form solution takes a few hundred multiplications on 3-vectors and 3x3 matrices;
numpy's per-call overhead (about 1 us per operation here, more than the arithmetic of a 3x3
product) made it the IK's main cost, so these work on plain tuples and lists of rows.
Rotations about the base axes appear as "transpose times" helpers because the solvers peel
joint rotations off a target one at a time (``R_k^T ... R_1^T R``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from act_interface.geometry import FloatArray, VectorLike

__all__ = ['cross', 'dot', 'matmul', 'pose_rows', 'rot_axis', 'rot_axis_apply', 'ry_t', 'rz_t',
           'transpose_times', 'times', 'Rows']

#: a 3x3 matrix as its rows (lists, tuples or numpy rows)
Rows = Sequence[VectorLike]


def pose_rows(T: FloatArray | Sequence[Sequence[float]]
              ) -> tuple[Rows, tuple[float, float, float]]:
    """Rotation rows and translation of a 4x4 transform (ndarray or nested sequence)."""
    r0, r1, r2 = (T.tolist() if hasattr(T, 'tolist') else T)[:3]
    return [r0[:3], r1[:3], r2[:3]], (r0[3], r1[3], r2[3])


def dot(a: VectorLike, b: VectorLike) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a: VectorLike, b: VectorLike) -> tuple[float, float, float]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def times(A: Rows, v: VectorLike) -> tuple[float, float, float]:
    """``A v`` (rows of A)."""
    a0, a1, a2 = A
    return (a0[0] * v[0] + a0[1] * v[1] + a0[2] * v[2],
            a1[0] * v[0] + a1[1] * v[1] + a1[2] * v[2],
            a2[0] * v[0] + a2[1] * v[1] + a2[2] * v[2])


def transpose_times(A: Rows, v: VectorLike) -> tuple[float, float, float]:
    """``A^T v`` (rows of A)."""
    a0, a1, a2 = A
    return (a0[0] * v[0] + a1[0] * v[1] + a2[0] * v[2],
            a0[1] * v[0] + a1[1] * v[1] + a2[1] * v[2],
            a0[2] * v[0] + a1[2] * v[1] + a2[2] * v[2])


def matmul(A: Rows, B: Rows) -> list[list[float]]:
    """``A B`` of 3x3 row lists."""
    (b00, b01, b02), (b10, b11, b12), (b20, b21, b22) = B
    return [[a0 * b00 + a1 * b10 + a2 * b20, a0 * b01 + a1 * b11 + a2 * b21,
             a0 * b02 + a1 * b12 + a2 * b22] for a0, a1, a2 in A]


def rz_t(c: float, s: float, X: Rows) -> Rows:
    """``Rz(t)^T X`` with ``c, s = cos t, sin t`` (rows of X)."""
    x0, x1, x2 = X
    return ([c * x0[0] + s * x1[0], c * x0[1] + s * x1[1], c * x0[2] + s * x1[2]],
            [c * x1[0] - s * x0[0], c * x1[1] - s * x0[1], c * x1[2] - s * x0[2]], x2)


def ry_t(c: float, s: float, X: Rows) -> Rows:
    """``Ry(t)^T X`` with ``c, s = cos t, sin t`` (rows of X)."""
    x0, x1, x2 = X
    return ([c * x0[0] - s * x2[0], c * x0[1] - s * x2[1], c * x0[2] - s * x2[2]], x1,
            [s * x0[0] + c * x2[0], s * x0[1] + c * x2[1], s * x0[2] + c * x2[2]])


def rot_axis(a: VectorLike, t: float) -> list[list[float]]:
    """Rotation about the unit axis ``a`` by ``t`` rad (Rodrigues), as rows."""
    x, y, z = a
    c, s = math.cos(t), math.sin(t)
    C = 1.0 - c
    return [[c + x * x * C, x * y * C - z * s, x * z * C + y * s],
            [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
            [z * x * C - y * s, z * y * C + x * s, c + z * z * C]]


def rot_axis_apply(a: VectorLike, c: float, s: float, v: VectorLike) -> tuple[float, float, float]:
    """The vector ``v`` turned about the unit axis ``a`` (``c, s``: cosine, sine of the
    angle)."""
    k = (a[0] * v[0] + a[1] * v[1] + a[2] * v[2]) * (1.0 - c)
    w = cross(a, v)
    return (v[0] * c + w[0] * s + a[0] * k, v[1] * c + w[1] * s + a[1] * k,
            v[2] * c + w[2] * s + a[2] * k)
