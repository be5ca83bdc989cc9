"""Small rigid-body helpers on numpy arrays (SI units, column-vector convention)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

#: the type of the project's float arrays (poses, joint vectors, paths): float64 in practice;
#: floating, as numpy's own signatures (linalg, ufuncs) return ``floating[Any]``
FloatArray = NDArray[np.floating[Any]]
#: a vector (or a row of a matrix) given as numbers in any indexable form
VectorLike = Sequence[float] | FloatArray

__all__ = ['FloatArray', 'RotationSweep', 'VectorLike', 'exp_so3', 'inv_transform', 'log_so3',
           'matrix_to_quat', 'matrix_to_rpy', 'none_if_identity', 'orthonormal_error', 'rot_x',
           'rot_y', 'rot_z', 'rpy_to_matrix', 'skew', 'slerp', 'swing_twist', 'transform']


def rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(b: float) -> np.ndarray:
    c, s = math.cos(b), math.sin(b)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(c_: float) -> np.ndarray:
    c, s = math.cos(c_), math.sin(c_)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rpy_to_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """``Rz(yaw) @ Ry(pitch) @ Rx(roll)`` (fixed robot axes X, then Y, then Z)."""
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


def matrix_to_rpy(R: np.ndarray) -> tuple[float, float, float]:
    """Inverse of :func:`rpy_to_matrix`; pitch in [-pi/2, pi/2], roll = 0 at gimbal lock."""
    R = np.asarray(R, dtype=float)
    sp = -R[2, 0]
    pitch = math.asin(max(-1.0, min(1.0, sp)))
    if abs(sp) < 1.0 - 1e-12:
        roll = math.atan2(R[2, 1], R[2, 2])
        yaw = math.atan2(R[1, 0], R[0, 0])
    else:
        roll = 0.0
        yaw = math.atan2(-R[0, 1], R[1, 1])
    return roll, pitch, yaw


def transform(R: np.ndarray | None = None, p=None) -> np.ndarray:
    """A 4x4 homogeneous transform from a rotation and a translation."""
    T = _EYE4.copy()
    if R is not None:
        T[:3, :3] = R
    if p is not None:
        T[:3, 3] = p
    return T


_EYE4 = np.eye(4)


def inv_transform(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid transform without a general matrix inverse."""
    R = T[:3, :3]
    out = np.eye(4)
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ T[:3, 3]
    return out


def none_if_identity(T: np.ndarray | None) -> np.ndarray | None:
    """``None`` for an identity offset (or none), else ``T`` as a float array: the kinematics
    skip an identity offset (the same pose in about half the FK time), and this is the one
    place that decides what counts as one (exactly the identity, no tolerance)."""
    if T is None:
        return None
    T = np.asarray(T, dtype=float)
    return None if np.array_equal(T, np.eye(4)) else T


def orthonormal_error(R: np.ndarray) -> float:
    """Largest deviation of ``R`` from a proper rotation (``|R^T R - I|`` and ``det - 1``)."""
    R = np.asarray(R, dtype=float)
    with np.errstate(all='ignore'):  # huge entries: inf, which fails any tolerance
        err = max(np.max(np.abs(R.T @ R - np.eye(3))), abs(np.linalg.det(R) - 1.0))
    return float(err) if np.isfinite(err) else math.inf


def skew(v) -> np.ndarray:
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def exp_so3(w) -> np.ndarray:
    """Rotation matrix of the rotation vector ``w`` (axis * angle, rad)."""
    w = np.asarray(w, dtype=float)
    th = float(np.linalg.norm(w))
    if th < 1e-12:
        return np.eye(3) + skew(w)
    K = skew(w / th)
    return np.eye(3) + math.sin(th) * K + (1.0 - math.cos(th)) * (K @ K)


def log_so3(R: np.ndarray) -> np.ndarray:
    """Rotation vector (axis * angle, angle in [0, pi]) of a rotation matrix."""
    R = np.asarray(R, dtype=float)
    # Plain floats: ~3x faster than numpy scalar indexing (it runs in every control cycle).
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R.tolist()
    cos_th = max(-1.0, min(1.0, (r00 + r11 + r22 - 1.0) / 2.0))
    th = math.acos(cos_th)
    if th < 1e-9:
        return np.array([r21 - r12, r02 - r20, r10 - r01]) / 2.0
    if math.pi - th < 1e-6:
        # Near pi: the axis from the symmetric part, sign from the largest diagonal.
        B = (R + np.eye(3)) / 2.0
        i = int(np.argmax(np.diag(B)))
        axis = B[:, i] / math.sqrt(max(B[i, i], 1e-300))
        axis /= np.linalg.norm(axis)
        return axis * th
    k = th / (2.0 * math.sin(th))
    return np.array([(r21 - r12) * k, (r02 - r20) * k, (r10 - r01) * k])


def slerp(R0: np.ndarray, R1: np.ndarray, s: float) -> np.ndarray:
    """Rotation a fraction ``s`` of the way from ``R0`` to ``R1`` about one fixed axis."""
    return R0 @ exp_so3(s * log_so3(R0.T @ R1))


class RotationSweep:
    """``R(s) = R0 exp(s w)`` for many ``s``: Rodrigues on products computed once.

    ``R0 exp(s w) = R0 + sin(s th) R0 K + (1 - cos(s th)) R0 K^2`` with ``K`` the unit
    axis's skew matrix: three 3x3 operations per ``s`` instead of an ``exp_so3`` and a product
    (the executor evaluates a path's rotation in every control cycle).  Equal to
    ``R0 @ exp_so3(s * w)`` to rounding.
    """

    def __init__(self, R0: np.ndarray, w):
        self.R0 = np.asarray(R0, dtype=float)
        self.w = np.asarray(w, dtype=float)
        self.angle = float(np.linalg.norm(self.w))
        if self.angle >= 1e-12:
            K = skew(self.w / self.angle)
            self._A = self.R0 @ K
            self._B = self._A @ K

    def at(self, s: float) -> np.ndarray:
        if self.angle < 1e-12:
            return self.R0 @ exp_so3(s * self.w)
        a = s * self.angle
        return self.R0 + math.sin(a) * self._A + (1.0 - math.cos(a)) * self._B


def matrix_to_quat(R: np.ndarray) -> tuple[float, float, float, float]:
    """Unit quaternion ``(x, y, z, w)`` of a rotation matrix (w >= 0)."""
    R = np.asarray(R, dtype=float)
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0.0:
        s = 2.0 * math.sqrt(tr + 1.0)
        w, x = 0.25 * s, (R[2, 1] - R[1, 2]) / s
        y, z = (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        w, x = (R[2, 1] - R[1, 2]) / s, 0.25 * s
        y, z = (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        w, x = (R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s
        y, z = 0.25 * s, (R[1, 2] + R[2, 1]) / s
    else:
        s = 2.0 * math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        w, x = (R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s
        y, z = (R[1, 2] + R[2, 1]) / s, 0.25 * s
    q = np.array([x, y, z, w])
    q /= np.linalg.norm(q)
    if q[3] < 0:
        q = -q
    return float(q[0]), float(q[1]), float(q[2]), float(q[3])


#: a swing within this of a half-turn leaves the twist undefined (taken as none)
TWIST_UNDEFINED = 1e-9


def swing_twist(R: np.ndarray, axis) -> tuple[np.ndarray, float]:
    """Swing-twist decomposition ``R = swing @ twist`` with ``twist = exp(angle * axis)``.

    The twist is the part of ``R`` about the unit ``axis`` (the quaternion's vector part
    projected on it), the swing turns about an axis perpendicular to it.  Unlike Euler angles
    it has no gimbal lock: it is undefined only when the swing is a half-turn (the twist is
    then taken as none, ``angle`` 0, swing = ``R``).

    :param R: 3x3 rotation.
    :param axis: 3 components, a unit vector (in the frame ``R`` acts in).
    :returns: ``(swing 3x3, twist angle in rad, -pi .. pi)``.
    """
    axis = np.asarray(axis, dtype=float)
    x, y, z, w = matrix_to_quat(R)
    along = float(axis @ (x, y, z))
    if math.hypot(along, w) < TWIST_UNDEFINED:
        return np.asarray(R, dtype=float).copy(), 0.0
    angle = math.remainder(2.0 * math.atan2(along, w), 2.0 * math.pi)
    return np.asarray(R, dtype=float) @ exp_so3(-angle * axis), angle
