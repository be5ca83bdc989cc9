"""Task spaces: what a robot kind keeps of a control point target, as error + Jacobian.

One task object per kind (as pink's tasks), chosen by :func:`task_for` from the kind's
``keeps`` (:mod:`act_interface.robot.kinds`).  The IK (Levenberg-Marquardt, Newton) and the
Cartesian path tracker (planner and executor) both use it:

- :meth:`Task.error`: the kept components of ``target - current``;
- :meth:`Task.jacobian`: the rows of the control point Jacobian that move them;
- :meth:`Task.miss`: the position miss (m) and the kept rotation miss (rad) of a pose.

Poses and Jacobians are in one working frame (the arm base frame); ``frame`` is the robot
coordinate system in it (4x4, ``robot_in_base``) for the task that is defined in the robot frame
(the SCARA yaw), ``None`` when the working frame is the robot frame.
"""

from __future__ import annotations

import math

import numpy as np

from act_interface import geometry as geo
from act_interface.errors import ActValueError
from act_interface.geometry import FloatArray
from act_interface.kinematics.analytic import cross
from act_interface.robot.kinds import (
    KEEP_NONE,
    KEEP_POSE,
    KEEP_POSITION,
    KEEP_XDIR,
    KEEP_XY,
    KEEP_YAW,
    KindSpec,
)

__all__ = ['PoseTask', 'PositionTask', 'Task', 'XDirectionTask', 'XYTask', 'YawTask',
           'task_for', 'wrap_angle']

TWO_PI = 2.0 * math.pi
_EYE3 = np.eye(3)


def wrap_angle(a: float) -> float:
    """An angle wrapped into [-pi, pi]."""
    return math.remainder(a, TWO_PI)


class Task:
    """The kept components of a control point target (base class: the position)."""

    keeps = KEEP_POSITION
    keeps_rotation = False

    def error(self, T: FloatArray, T_target: FloatArray,
              frame: FloatArray | None = None) -> FloatArray:
        """Kept components of ``T_target - T`` (position in m, rotation in rad)."""
        return T_target[:3, 3] - T[:3, 3]

    def jacobian(self, T: FloatArray, Jv: FloatArray, Jw: FloatArray,
                 frame: FloatArray | None = None) -> FloatArray:
        """Rows of the Jacobian ``[Jv; Jw]`` (at the pose ``T``) that move the kept error."""
        return Jv

    def residual(self, T: FloatArray, T_target: FloatArray, Jv: FloatArray, Jw: FloatArray,
                 frame: FloatArray | None = None) -> tuple[FloatArray, FloatArray]:
        """``(error, jacobian)`` at once."""
        return self.error(T, T_target, frame), self.jacobian(T, Jv, Jw, frame)

    def miss(self, T: FloatArray, T_target: FloatArray,
             frame: FloatArray | None = None) -> tuple[float, float]:
        """``(position_error_m, rotation_error_rad)`` of the kept components."""
        dp = T_target[:3, 3] - T[:3, 3]
        return float(math.sqrt(dp @ dp)), 0.0

    def norms(self, e: FloatArray) -> tuple[float, float]:
        """Position and rotation parts of an :meth:`error` vector (their norms)."""
        return float(np.linalg.norm(e[:3])), (float(np.linalg.norm(e[3:]))
                                              if e.shape[0] > 3 else 0.0)


class PositionTask(Task):
    """Position only (3-axis Cartesian robot): rotations are ignored."""


class XYTask(Task):
    """x, y of the control point (2-axis Cartesian robot, in its arm frame)."""

    keeps = KEEP_XY

    def error(self, T: FloatArray, T_target: FloatArray,
              frame: FloatArray | None = None) -> FloatArray:
        return T_target[:2, 3] - T[:2, 3]

    def jacobian(self, T: FloatArray, Jv: FloatArray, Jw: FloatArray,
                 frame: FloatArray | None = None) -> FloatArray:
        return Jv[:2]

    def miss(self, T: FloatArray, T_target: FloatArray,
             frame: FloatArray | None = None) -> tuple[float, float]:
        dp = T_target[:3, 3] - T[:3, 3]
        return float(math.hypot(dp[0], dp[1])), 0.0

    def norms(self, e: FloatArray) -> tuple[float, float]:
        return float(np.linalg.norm(e)), 0.0


class PoseTask(Task):
    """The full pose (6-, 7-axis): rotation error as the rotation vector ``log(R_t R^T)``."""

    keeps = KEEP_POSE
    keeps_rotation = True

    def error(self, T: FloatArray, T_target: FloatArray,
              frame: FloatArray | None = None) -> FloatArray:
        # on Python floats (Newton steps of the IK and the path tracker): the position
        # difference and the rotation vector of R_t R^T
        a0, a1, a2 = T.tolist()[:3]
        t0, t1, t2 = T_target.tolist()[:3]
        rel = [[ti[0] * aj[0] + ti[1] * aj[1] + ti[2] * aj[2] for aj in (a0, a1, a2)]
               for ti in (t0, t1, t2)]
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rel
        v = [r21 - r12, r02 - r20, r10 - r01]               # 2 sin(angle) axis
        nv = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        th = math.atan2(nv, r00 + r11 + r22 - 1.0)
        if math.pi - th < 1e-6:
            w = geo.log_so3(np.array(rel)).tolist()       # near pi: the axis from R + I
        else:
            k = 0.5 if th < 1e-9 else th / nv
            w = [v[0] * k, v[1] * k, v[2] * k]
        return np.array([t0[3] - a0[3], t1[3] - a1[3], t2[3] - a2[3], *w])

    def jacobian(self, T: FloatArray, Jv: FloatArray, Jw: FloatArray,
                 frame: FloatArray | None = None) -> FloatArray:
        return np.concatenate((Jv, Jw))  # = vstack, half the overhead

    def norms(self, e: FloatArray) -> tuple[float, float]:
        x0, x1, x2, y0, y1, y2 = e.tolist()
        return (math.sqrt(x0 * x0 + x1 * x1 + x2 * x2), math.sqrt(y0 * y0 + y1 * y1 + y2 * y2))

    def miss(self, T: FloatArray, T_target: FloatArray,
             frame: FloatArray | None = None) -> tuple[float, float]:
        # on Python floats (it checks every IK answer): the angle of R_t R^T from its
        # antisymmetric part and trace, atan2(|v|, tr - 1) (accurate near 0 and pi alike)
        a0, a1, a2 = T.tolist()[:3]
        t0, t1, t2 = T_target.tolist()[:3]
        dx, dy, dz = t0[3] - a0[3], t1[3] - a1[3], t2[3] - a2[3]
        r01 = t0[0] * a1[0] + t0[1] * a1[1] + t0[2] * a1[2]
        r02 = t0[0] * a2[0] + t0[1] * a2[1] + t0[2] * a2[2]
        r10 = t1[0] * a0[0] + t1[1] * a0[1] + t1[2] * a0[2]
        r12 = t1[0] * a2[0] + t1[1] * a2[1] + t1[2] * a2[2]
        r20 = t2[0] * a0[0] + t2[1] * a0[1] + t2[2] * a0[2]
        r21 = t2[0] * a1[0] + t2[1] * a1[1] + t2[2] * a1[2]
        trace = (t0[0] * a0[0] + t0[1] * a0[1] + t0[2] * a0[2] + t1[0] * a1[0]
                 + t1[1] * a1[1] + t1[2] * a1[2] + t2[0] * a2[0] + t2[1] * a2[1] + t2[2] * a2[2])
        v = math.sqrt((r21 - r12) ** 2 + (r02 - r20) ** 2 + (r10 - r01) ** 2)
        return math.sqrt(dx * dx + dy * dy + dz * dz), math.atan2(v, trace - 1.0)


class XDirectionTask(Task):
    """Position + direction of the tool X axis (5-axis); the roll about X is free.

    The rotation error is the rotation vector turning X onto the target's X (angle exact).
    """

    keeps = KEEP_XDIR
    keeps_rotation = True

    def error(self, T: FloatArray, T_target: FloatArray,
              frame: FloatArray | None = None) -> FloatArray:
        x, xt = T[:3, 0], T_target[:3, 0]
        c = cross(x, xt)
        s = float(np.linalg.norm(c))
        ang = math.atan2(s, float(x @ xt))
        w = c * (ang / s) if s > 1e-15 else np.zeros(3)
        return np.concatenate([T_target[:3, 3] - T[:3, 3], w])

    def jacobian(self, T: FloatArray, Jv: FloatArray, Jw: FloatArray,
                 frame: FloatArray | None = None) -> FloatArray:
        x = T[:3, 0]
        return np.concatenate((Jv, (_EYE3 - np.outer(x, x)) @ Jw))

    def miss(self, T: FloatArray, T_target: FloatArray,
             frame: FloatArray | None = None) -> tuple[float, float]:
        pe = Task.miss(self, T, T_target)[0]
        x, xt = T[:3, 0], T_target[:3, 0]
        return pe, float(math.atan2(np.linalg.norm(cross(x, xt)), x @ xt))


class YawTask(Task):
    """Position + yaw ``atan2(R[1,0], R[0,0])`` of the control point in the robot frame
    (SCARA); roll and pitch are free."""

    keeps = KEEP_YAW
    keeps_rotation = True

    @staticmethod
    def _x_in_robot(T, T_target, frame):
        if frame is None:
            return T[:3, 0], T_target[:3, 0]
        Rr = frame[:3, :3].T
        return Rr @ T[:3, 0], Rr @ T_target[:3, 0]

    def error(self, T: FloatArray, T_target: FloatArray,
              frame: FloatArray | None = None) -> FloatArray:
        x, xt = self._x_in_robot(T, T_target, frame)
        return np.append(T_target[:3, 3] - T[:3, 3],
                         wrap_angle(math.atan2(xt[1], xt[0]) - math.atan2(x[1], x[0])))

    def jacobian(self, T: FloatArray, Jv: FloatArray, Jw: FloatArray,
                 frame: FloatArray | None = None) -> FloatArray:
        if frame is None:
            x, Jwr = T[:3, 0], Jw
        else:
            Rr = frame[:3, :3].T
            x, Jwr = Rr @ T[:3, 0], Rr @ Jw
        h = x[0] * x[0] + x[1] * x[1]
        if h < 1e-12:
            raise ActValueError('the tool X axis is vertical: the yaw of a SCARA is undefined '
                                '(check the control point offset)')
        row = Jwr[2] - x[2] * (x[0] * Jwr[0] + x[1] * Jwr[1]) / h
        return np.vstack([Jv, row])

    def miss(self, T: FloatArray, T_target: FloatArray,
             frame: FloatArray | None = None) -> tuple[float, float]:
        pe = Task.miss(self, T, T_target)[0]
        x, xt = self._x_in_robot(T, T_target, frame)
        return pe, abs(wrap_angle(math.atan2(xt[1], xt[0]) - math.atan2(x[1], x[0])))


_TASKS = {KEEP_XY: XYTask, KEEP_POSITION: PositionTask, KEEP_YAW: YawTask,
          KEEP_XDIR: XDirectionTask, KEEP_POSE: PoseTask}


def task_for(spec: KindSpec) -> Task | None:
    """The task of a robot kind; ``None`` for a kind without Cartesian motion."""
    if spec.keeps == KEEP_NONE:
        return None
    return _TASKS[spec.keeps]()
