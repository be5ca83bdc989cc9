"""Geometric paths of the motion core, parametrised by ``u`` in [0, 1].

- :class:`LinePath`: the control point on a straight line, the orientation by slerp about
  one fixed axis; translation and rotation both proportional to ``u`` (so they start and end
  together under any time law on ``u``).
- :class:`ArcPath`: the circle through start, via point and target, travelled from the
  start through the via point to the target; the arc angle and the slerp of the orientation
  (start to target) are both proportional to ``u``.
- :class:`JointLine`: a straight line in joint space (PTP motions).
- :class:`JointSpline`: a C2 cubic spline through joint samples on a uniform ``u`` grid
  (the joint path of a Cartesian motion, as solved by IK at planning time).

Everything SI, numpy arrays; rotations are 3x3 matrices, positions 3-vectors.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from act_interface import geometry
from act_interface.errors import ActValueError
from act_interface.geometry import FloatArray
from act_interface.units import Units

__all__ = ['ArcPath', 'JointLine', 'JointSpline', 'LinePath', 'exp_so3_many']


def exp_so3_many(W: FloatArray) -> FloatArray:
    """Rotation matrices ``(N, 3, 3)`` of rotation vectors ``(N, 3)`` (Rodrigues)."""
    W = np.asarray(W, dtype=float)
    th = np.linalg.norm(W, axis=1)
    with np.errstate(divide='ignore', invalid='ignore'):
        k = np.where(th[:, None] > 1e-12, W / th[:, None], 0.0)
    K = np.zeros((len(W), 3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    K[:, 1, 0], K[:, 2, 0], K[:, 2, 1] = k[:, 2], -k[:, 1], k[:, 0]
    s, c = np.sin(th)[:, None, None], (1.0 - np.cos(th))[:, None, None]
    return np.eye(3) + s * K + c * (K @ K)


class LinePath:
    """Straight line from ``p0`` to ``p1``; orientation slerp from ``R0`` to ``R1``.

    :ivar length_m: translation length.
    :ivar angle_rad: rotation angle of the slerp.
    :ivar omega_in_robot: constant angular velocity per unit ``u`` (robot frame, rad).
    """

    kind = 'linear'

    def __init__(self, p0: npt.ArrayLike, R0: npt.ArrayLike, p1: npt.ArrayLike,
                 R1: npt.ArrayLike) -> None:
        self.p0 = np.asarray(p0, dtype=float).copy()
        self.p1 = np.asarray(p1, dtype=float).copy()
        self.R0 = np.asarray(R0, dtype=float).copy()
        self.R1 = np.asarray(R1, dtype=float).copy()
        self.delta = self.p1 - self.p0
        self.length_m = float(np.linalg.norm(self.delta))
        self._w_local = geometry.log_so3(self.R0.T @ self.R1)
        self.angle_rad = float(np.linalg.norm(self._w_local))
        self._sweep = geometry.RotationSweep(self.R0, self._w_local)
        # R(u) = R0 exp(u w): the world angular velocity R(u) w = R0 w is constant.
        self.omega_in_robot = self.R0 @ self._w_local

    def position(self, u: float) -> np.ndarray:
        return self.p0 + u * self.delta

    def rotation(self, u: float) -> np.ndarray:
        return self._sweep.at(u)

    def pose(self, u: float) -> np.ndarray:
        return geometry.transform(self.rotation(u), self.position(u))

    def velocity(self, u: float) -> np.ndarray:
        """Twist per unit ``u``: [dp/du; omega] in the robot frame (6,)."""
        return np.concatenate([self.delta, self.omega_in_robot])

    def positions(self, us: npt.ArrayLike) -> FloatArray:
        """Positions ``(N, 3)`` at many ``u``."""
        return self.p0 + np.asarray(us, dtype=float)[:, None] * self.delta

    def rotations(self, us: npt.ArrayLike) -> FloatArray:
        """Rotations ``(N, 3, 3)`` at many ``u``."""
        return self.R0 @ exp_so3_many(np.asarray(us, dtype=float)[:, None] * self._w_local)

    def position_extrema(self) -> tuple[np.ndarray, np.ndarray]:
        """Per-axis minimum and maximum of the position over the path."""
        return np.minimum(self.p0, self.p1), np.maximum(self.p0, self.p1)

    def transformed(self, R: FloatArray, t: FloatArray) -> LinePath:
        """The same line in another frame: points ``R p + t``, rotations ``R R_i``."""
        return LinePath(R @ self.p0 + t, R @ self.R0, R @ self.p1 + t, R @ self.R1)


class ArcPath:
    """Circular arc through ``p0``, ``pv``, ``p1`` (in that order); orientation slerp ``R0 -> R1``.

    :ivar center: circle centre. :ivar radius_m: radius. :ivar normal: unit axis; the arc runs
        counter-clockwise about it. :ivar sweep_rad: arc angle from start to target (0, 2 pi).
    :ivar via_u: the path parameter at which the arc passes the via point.
    :raises ActValueError: coincident or collinear points.
    """

    kind = 'circular'

    #: points closer than this are "coincident" (m)
    MIN_DISTANCE_M = 1e-6
    #: sine of the smallest angle of the triangle below which the points are "collinear"
    MIN_SINE = 1e-6

    def __init__(self, p0: npt.ArrayLike, pv: npt.ArrayLike, p1: npt.ArrayLike,
                 R0: npt.ArrayLike, R1: npt.ArrayLike, units: Units | None = None) -> None:
        self.p0 = np.asarray(p0, dtype=float).copy()
        self.pv = np.asarray(pv, dtype=float).copy()
        self.p1 = np.asarray(p1, dtype=float).copy()
        self.R0 = np.asarray(R0, dtype=float).copy()
        self.R1 = np.asarray(R1, dtype=float).copy()
        a = self.pv - self.p0
        b = self.p1 - self.p0
        c = self.p1 - self.pv
        la, lb, lc = (float(np.linalg.norm(x)) for x in (a, b, c))
        units = units or Units('mm_deg')        # of the messages
        length, unit = units.length, units.length_name
        if min(la, lb, lc) < self.MIN_DISTANCE_M:
            raise ActValueError(
                'circular move: start, via point and target must be three distinct points '
                f'(distances start-via {la * length:.4g} {unit}, start-target '
                f'{lb * length:.4g} {unit}, via-target {lc * length:.4g} {unit})')
        w = np.cross(a, b)
        lw = float(np.linalg.norm(w))
        # |a x b| = |a||b| sin(angle at p0); check the sine of every angle of the triangle
        # through the smallest one (opposite the shortest side) via 2*area / (product).
        if lw / max(la * lb, lb * lc, la * lc) < self.MIN_SINE:
            raise ActValueError(
                'circular move: start, via point and target are collinear, no circle passes '
                f'through them (start {units.position_text(self.p0)}, via '
                f'{units.position_text(self.pv)}, target {units.position_text(self.p1)})')
        self.normal = w / lw
        offset = np.cross(la * la * b - lb * lb * a, w) / (2.0 * lw * lw)
        self.center = self.p0 + offset
        self.radius_m = float(np.linalg.norm(offset))
        self.e1 = offset * (-1.0 / self.radius_m)   # centre -> start
        self.e2 = np.cross(self.normal, self.e1)
        self.sweep_rad = self._angle_of(self.p1)
        self.via_u = self._angle_of(self.pv) / self.sweep_rad
        self.length_m = self.radius_m * self.sweep_rad
        self._w_local = geometry.log_so3(self.R0.T @ self.R1)
        self.angle_rad = float(np.linalg.norm(self._w_local))
        self._sweep = geometry.RotationSweep(self.R0, self._w_local)
        self.omega_in_robot = self.R0 @ self._w_local

    def _angle_of(self, p) -> float:
        d = p - self.center
        ang = math.atan2(float(self.e2 @ d), float(self.e1 @ d))
        return ang if ang > 0.0 else ang + 2.0 * math.pi

    def position(self, u: float) -> np.ndarray:
        th = u * self.sweep_rad
        return self.center + self.radius_m * (math.cos(th) * self.e1 + math.sin(th) * self.e2)

    def rotation(self, u: float) -> np.ndarray:
        return self._sweep.at(u)

    def pose(self, u: float) -> np.ndarray:
        return geometry.transform(self.rotation(u), self.position(u))

    def positions(self, us: npt.ArrayLike) -> FloatArray:
        """Positions ``(N, 3)`` at many ``u``."""
        th = np.asarray(us, dtype=float)[:, None] * self.sweep_rad
        return self.center + self.radius_m * (np.cos(th) * self.e1 + np.sin(th) * self.e2)

    def rotations(self, us: npt.ArrayLike) -> FloatArray:
        """Rotations ``(N, 3, 3)`` at many ``u``."""
        return self.R0 @ exp_so3_many(np.asarray(us, dtype=float)[:, None] * self._w_local)

    def velocity(self, u: float) -> np.ndarray:
        th = u * self.sweep_rad
        dp = self.radius_m * self.sweep_rad * (-math.sin(th) * self.e1 + math.cos(th) * self.e2)
        return np.concatenate([dp, self.omega_in_robot])

    def position_extrema(self) -> tuple[np.ndarray, np.ndarray]:
        """Exact per-axis minimum and maximum of the position over the arc."""
        lo = np.minimum(self.p0, self.p1)
        hi = np.maximum(self.p0, self.p1)
        for k in range(3):
            # x_k(th) = c_k + r (cos th e1_k + sin th e2_k): extrema where tan th = e2_k / e1_k
            base = math.atan2(self.e2[k], self.e1[k])
            for th in (base, base + math.pi, base - math.pi, base + 2.0 * math.pi):
                if 0.0 < th < self.sweep_rad:
                    val = self.center[k] + self.radius_m * (
                        math.cos(th) * self.e1[k] + math.sin(th) * self.e2[k])
                    lo[k] = min(lo[k], val)
                    hi[k] = max(hi[k], val)
        return lo, hi


    def transformed(self, R: FloatArray, t: FloatArray) -> ArcPath:
        """The same arc in another frame (a rigid motion keeps the circle and its order)."""
        return ArcPath(R @ self.p0 + t, R @ self.pv + t, R @ self.p1 + t, R @ self.R0,
                       R @ self.R1)


class JointLine:
    """Straight line in joint space ``q(u) = q0 + u (q1 - q0)``."""

    def __init__(self, q0: npt.ArrayLike, q1: npt.ArrayLike) -> None:
        self.q0 = np.asarray(q0, dtype=float).copy()
        self.q1 = np.asarray(q1, dtype=float).copy()
        self.dq = self.q1 - self.q0
        self._zero = np.zeros_like(self.q0)

    def eval(self, u: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``q(u), dq/du, d2q/du2``."""
        return self.q0 + u * self.dq, self.dq, self._zero


class JointSpline:
    """C2 cubic spline through joint samples ``q[i]`` at ``u = i / (N - 1)``.

    End slopes are given (``dq/du`` at the ends, from the Jacobian), interior slopes follow
    from C2 continuity, so joint accelerations are continuous along the path.

    :param q: (N, n) joint samples, N >= 2.
    :param dq0: (n,) slope at ``u = 0``. :param dq1: slope at ``u = 1``.
    """

    def __init__(self, q: npt.ArrayLike, dq0: npt.ArrayLike, dq1: npt.ArrayLike) -> None:
        q = np.asarray(q, dtype=float)
        N = q.shape[0]
        if N < 2:
            raise ActValueError('joint spline needs at least two samples')
        self.N = N
        self.segments = N - 1
        h = 1.0 / self.segments
        self.h = h
        m = np.empty_like(q)
        m[0] = dq0
        m[-1] = dq1
        if N > 2:
            # Uniform knots: m[i-1] + 4 m[i] + m[i+1] = 3 (q[i+1] - q[i-1]) / h.
            k = N - 2
            A = np.zeros((k, k))
            idx = np.arange(k)
            A[idx, idx] = 4.0
            A[idx[:-1], idx[:-1] + 1] = 1.0
            A[idx[1:], idx[1:] - 1] = 1.0
            rhs = 3.0 * (q[2:] - q[:-2]) / h
            rhs[0] -= m[0]
            rhs[-1] -= m[-1]
            m[1:-1] = np.linalg.solve(A, rhs)
        self.slopes = m
        d = (q[1:] - q[:-1]) / h
        # q(t) = c0 + c1 t + c2 t^2 + c3 t^3 on each segment, t = u - u_i
        self.c0 = q[:-1].copy()
        self.c1 = m[:-1].copy()
        self.c2 = (3.0 * d - 2.0 * m[:-1] - m[1:]) / h
        self.c3 = (m[:-1] + m[1:] - 2.0 * d) / (h * h)
        self.q = q.copy()

    def eval(self, u: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``q(u), dq/du, d2q/du2`` (``u`` clamped to [0, 1])."""
        if u <= 0.0:
            u = 0.0
        elif u >= 1.0:
            u = 1.0
        i = int(u * self.segments)
        if i >= self.segments:
            i = self.segments - 1
        t = u - i * self.h
        c1, c2, c3 = self.c1[i], self.c2[i], self.c3[i]
        q = self.c0[i] + t * (c1 + t * (c2 + t * c3))
        dq = c1 + t * (2.0 * c2 + 3.0 * t * c3)
        ddq = 2.0 * c2 + 6.0 * t * c3
        return q, dq, ddq

    def eval_many_q(self, us: npt.ArrayLike) -> FloatArray:
        """``q(u)`` at many ``u`` at once, ``(len(us), n)``."""
        us = np.clip(np.asarray(us, dtype=float), 0.0, 1.0)
        i = np.minimum((us * self.segments).astype(int), self.segments - 1)
        t = (us - i * self.h)[:, None]
        return self.c0[i] + t * (self.c1[i] + t * (self.c2[i] + t * self.c3[i]))

    def eval_many(self, us: npt.ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``dq/du, d2q/du2, d3q/du3`` at many ``u`` at once, each (len(us), n)."""
        us = np.clip(np.asarray(us, dtype=float), 0.0, 1.0)
        i = np.minimum((us * self.segments).astype(int), self.segments - 1)
        t = (us - i * self.h)[:, None]
        c1, c2, c3 = self.c1[i], self.c2[i], self.c3[i]
        return c1 + t * (2.0 * c2 + 3.0 * t * c3), 2.0 * c2 + 6.0 * t * c3, 6.0 * c3

    def derivative_bounds(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per-joint bounds of ``|dq/du|``, ``|d2q/du2|``, ``|d3q/du3|`` over the whole path.

        ``dq/du`` is quadratic on each segment: its extremum is at a knot or at the vertex.
        ``d2q/du2`` is linear (extremes at knots), ``d3q/du3`` constant per segment.
        """
        h = self.h
        v = np.maximum(np.abs(self.slopes).max(axis=0), 0.0)
        # vertex of c1 + 2 c2 t + 3 c3 t^2 at t* = -c2 / (3 c3) inside (0, h)
        with np.errstate(divide='ignore', invalid='ignore'):
            ts = -self.c2 / (3.0 * self.c3)
        inside = np.isfinite(ts) & (ts > 0.0) & (ts < h)
        ts = np.where(inside, ts, 0.0)
        dv = np.abs(self.c1 + ts * (2.0 * self.c2 + 3.0 * ts * self.c3))
        v = np.maximum(v, dv.max(axis=0))
        a_knots = np.abs(2.0 * self.c2)
        a_ends = np.abs(2.0 * self.c2 + 6.0 * h * self.c3)
        a = np.maximum(a_knots.max(axis=0), a_ends.max(axis=0))
        jk = np.abs(6.0 * self.c3).max(axis=0)
        return v, a, jk
