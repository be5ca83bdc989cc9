"""Batched kinematics of the path planner: FK, Jacobian and the kind's task for many joints.

The Cartesian planner solves, checks and measures dozens of path samples per motion, and one
Pinocchio call per sample, with the Python around it, costs more than all of them at once here
(docs/motion.md, "Joint path").  Here the forward
kinematics is the product of exponentials of the arm's joint screws (the axes and points at
``q = 0`` of :attr:`ArmModel.geometry <act_interface.kinematics.model.ArmModel.geometry>`), a
few numpy operations per joint for every sample at once, and the kept error of each kind's task
(:mod:`act_interface.kinematics.tasks`: the same definitions, vectorised; ``test_batch`` checks
them against the task objects) with its Jacobian rows.  All in the arm base frame, SI.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from act_interface import geometry
from act_interface.geometry import FloatArray
from act_interface.motion.arm import ArmKinematics
from act_interface.robot.kinds import KEEP_POSE, KEEP_POSITION, KEEP_XDIR, KEEP_XY, KEEP_YAW

__all__ = ['BatchKinematics', 'log_so3_many', 'solve_many']

_EYE3 = np.eye(3)


def _skew(a) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def log_so3_many(R: FloatArray) -> FloatArray:
    """Rotation vectors of ``(N, 3, 3)`` rotations (``geometry.log_so3`` row by row near pi)."""
    v = np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]],
                 axis=1)
    c = np.clip((R[:, 0, 0] + R[:, 1, 1] + R[:, 2, 2] - 1.0) * 0.5, -1.0, 1.0)
    th = np.arccos(c)
    s = np.sin(th)
    with np.errstate(divide='ignore', invalid='ignore'):
        k = np.where(th < 1e-9, 0.5, th / (2.0 * s))
    out = v * k[:, None]
    for i in np.flatnonzero(math.pi - th < 1e-6):   # the axis from the symmetric part there
        out[i] = geometry.log_so3(R[i])
    return out


def solve_many(J: FloatArray, e: FloatArray) -> FloatArray:
    """Least-squares / minimum-norm steps ``J dq = e`` of ``(N, r, n)`` / ``(N, r)`` (as
    :meth:`PathTracker.solve <act_interface.motion.tracker.PathTracker.solve>` per row)."""
    N, r, n = J.shape
    try:
        if r == n:
            return np.linalg.solve(J, e[:, :, None])[:, :, 0]
        Jt = np.transpose(J, (0, 2, 1))
        if r < n:
            return (Jt @ np.linalg.solve(J @ Jt, e[:, :, None]))[:, :, 0]
        return np.linalg.solve(Jt @ J, (Jt @ e[:, :, None]))[:, :, 0]
    except np.linalg.LinAlgError:
        return np.array([np.linalg.lstsq(J[i], e[i], rcond=1e-9)[0] for i in range(N)])


class BatchKinematics:
    """The control point of one arm for many joint vectors at once (base frame, SI).

    :param kin: the arm's :class:`~act_interface.kinematics.Kinematics` (its geometry and
        task kind).
    """

    def __init__(self, kin: ArmKinematics) -> None:
        g = kin.geometry
        self.n = g.n
        self.keeps = kin.spec.keeps
        self.revolute = np.array([k == 'R' for k in g.kinds])
        self.all_revolute = bool(self.revolute.all())
        self.F0 = np.asarray(g.F0, dtype=float)
        # per joint, applied to [R | t] (3 x 4): [K | -K p | K^2 | -K^2 p | a | p] (4 x 10),
        # so one product per joint gives both update terms, the axis and the point
        self._cols = []
        for a, p, rev in zip(g.axis, g.point, self.revolute):
            K = _skew(a) if rev else np.zeros((3, 3))
            K2 = K @ K
            C = np.zeros((4, 10))
            C[:3] = np.column_stack([K, -K @ p, K2, -K2 @ p, a, p])
            C[3, 9] = 1.0
            self._cols.append(C)

    def control_point(self, Q: npt.ArrayLike, tcp_in_flange: npt.ArrayLike | None = None
                      ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(p, R, Jv, Jw)`` of the control point at each row of ``Q`` ``(N, n)``: positions
        ``(N, 3)``, rotations ``(N, 3, 3)`` and the Jacobian rows ``(N, 3, n)``."""
        Q = np.asarray(Q, dtype=float)
        N, n = Q.shape
        T = np.zeros((N, 3, 4))
        T[:, 0, 0] = T[:, 1, 1] = T[:, 2, 2] = 1.0
        axes = np.empty((N, 3, n))
        points = np.empty((N, 3, n))
        S, C1 = np.sin(Q)[:, None, None], (1.0 - np.cos(Q))[:, None, None]
        for i in range(n):
            M = T @ self._cols[i]                        # (N, 3, 10)
            axes[:, :, i] = M[:, :, 8]
            points[:, :, i] = M[:, :, 9]
            if self.revolute[i]:
                T = T + S[:, :, :, i] * M[:, :, 0:4] + C1[:, :, :, i] * M[:, :, 4:8]
            else:
                T[:, :, 3] += Q[:, i:i + 1] * M[:, :, 8]
        Rf = T[:, :, :3] @ self.F0[:3, :3]
        p = T @ self.F0[:, 3]
        if tcp_in_flange is not None:
            tcp_in_flange = np.asarray(tcp_in_flange, dtype=float)
            p = Rf @ tcp_in_flange[:3, 3] + p
            Rf = Rf @ tcp_in_flange[:3, :3]
        d = p[:, :, None] - points
        a0, a1, a2 = axes[:, 0], axes[:, 1], axes[:, 2]
        Jv = np.stack([a1 * d[:, 2] - a2 * d[:, 1], a2 * d[:, 0] - a0 * d[:, 2],
                       a0 * d[:, 1] - a1 * d[:, 0]], axis=1)
        if not self.all_revolute:
            Jv = np.where(self.revolute[None, None, :], Jv, axes)
            axes = np.where(self.revolute[None, None, :], axes, 0.0)
        return p, Rf, Jv, axes

    def positions(self, Q: npt.ArrayLike, tcp_in_flange: npt.ArrayLike | None = None
                  ) -> FloatArray:
        """Control point positions ``(N, 3)`` (base frame)."""
        return self.control_point(Q, tcp_in_flange)[0]

    # ---------------------------------------------------------------- the kind's task
    def residual(self, p: FloatArray, R: FloatArray, Jv: FloatArray, Jw: FloatArray,
                 p_t: FloatArray, R_t: FloatArray, frame: FloatArray | None = None
                 ) -> tuple[FloatArray, FloatArray]:
        """Kept error to the base-frame targets ``(p_t (N, 3), R_t (N, 3, 3))`` and its
        Jacobian, as :meth:`Task.residual <act_interface.kinematics.tasks.Task.residual>`."""
        keeps = self.keeps
        dp = p_t - p
        if keeps == KEEP_XY:
            return dp[:, :2], Jv[:, :2]
        if keeps == KEEP_POSITION:
            return dp, Jv
        if keeps == KEEP_POSE:
            w = log_so3_many(R_t @ np.transpose(R, (0, 2, 1)))
            return np.concatenate([dp, w], axis=1), np.concatenate([Jv, Jw], axis=1)
        if keeps == KEEP_XDIR:
            x, xt = R[:, :, 0], R_t[:, :, 0]
            c = np.cross(x, xt)
            s = np.linalg.norm(c, axis=1)
            ang = np.arctan2(s, np.einsum('ij,ij->i', x, xt))
            with np.errstate(divide='ignore', invalid='ignore'):
                w = np.where((s > 1e-15)[:, None], c * (ang / s)[:, None], 0.0)
            P = _EYE3 - x[:, :, None] * x[:, None, :]
            return np.concatenate([dp, w], axis=1), np.concatenate([Jv, P @ Jw], axis=1)
        if keeps == KEEP_YAW:
            return self._yaw_residual(dp, R, Jv, Jw, R_t, frame)
        raise ValueError(f'no task for {keeps!r}')

    @staticmethod
    def _yaw_residual(dp, R, Jv, Jw, R_t, frame):
        Rr = _EYE3 if frame is None else np.asarray(frame, dtype=float)[:3, :3].T
        x, xt = R[:, :, 0] @ Rr.T, R_t[:, :, 0] @ Rr.T
        e = np.remainder(np.arctan2(xt[:, 1], xt[:, 0]) - np.arctan2(x[:, 1], x[:, 0])
                         + math.pi, 2.0 * math.pi) - math.pi
        Jwr = Rr @ Jw
        h = x[:, 0] ** 2 + x[:, 1] ** 2
        row = Jwr[:, 2] - (x[:, 2] / h)[:, None] * (x[:, 0:1] * Jwr[:, 0] + x[:, 1:2] * Jwr[:, 1])
        return np.concatenate([dp, e[:, None]], axis=1), np.concatenate([Jv, row[:, None]],
                                                                        axis=1)
