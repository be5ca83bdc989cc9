"""Cartesian targets of the ACT motion operations: from a CarPos to a solved goal.

An ACT CarPos is checked once, when the operation is called (before any state check): it
becomes a :class:`CheckedPoint` in SI, and the fields the kind ignores are neither checked
nor used (nor the via point's rotation, elbow and struct_flag).  When the motion is planned
(from the end of the queue) the point becomes a pose in the robot frame (or the 2-axis robot's
arm frame): relative targets add to the reference pose (the end of the queue), the
rotation loses the components the kind ignores by swing-twist about the kept axis
(:meth:`~act_interface.robot.KindSpec.target_rotation`, spec sec. 9), what a kind ignores
entirely is taken from the reference (:meth:`~act_interface.robot.KindSpec.with_ignored`),
the point is checked against the Cartesian soft-limit box, and the goal is solved by IK in the
requested posture and swivel.  The planner gets the pose, the swivel, the struct_flag and that
solution (no second IK of the goal), and trusts them
(:meth:`~act_interface.motion.planners.cartesian.CartesianPlanner.plan_checked`: no second
check of the kind's support, the values or the rotation).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from act_interface.core.robot_units import RobotUnits
from act_interface.core.types import CarPos
from act_interface.errors import NotSupportedError
from act_interface.geometry import FloatArray
from act_interface.motion import MotionSettings
from act_interface.robot import RobotConfig

if TYPE_CHECKING:
    from act_interface.kinematics import IkResult, Kinematics

__all__ = ['CartesianTargets', 'CheckedPoint', 'Target']


@dataclass(frozen=True)
class CheckedPoint:
    """An ACT CarPos checked and in SI (:meth:`CartesianTargets.validate`).

    :ivar name: the request field it came from (``car_point``, ``car_point_r``, ...).
    :ivar pose: 4x4 (m); the fields the kind ignores neutral (identity rotation, z 0).
    :ivar elbow_rad: the swivel asked for (rad; 0 where the field is not used).
    :ivar struct_flag: the posture asked for (0 where the kind ignores it, and on a via point).
    :ivar via: a circle's via point (only its position is used).
    """

    name: str
    pose: FloatArray
    elbow_rad: float
    struct_flag: int
    via: bool


class Target:
    """A resolved Cartesian target: ``T`` (4x4, SI) and the swivel asked for (rad or None)."""

    __slots__ = ('T', 'elbow', 'struct_flag')

    def __init__(self, T: FloatArray, elbow: float | None, struct_flag: int) -> None:
        self.T, self.elbow, self.struct_flag = T, elbow, struct_flag


class CartesianTargets:
    """Resolves the Cartesian targets of one robot (see the module docstring)."""

    def __init__(self, cfg: RobotConfig, kin: Kinematics, robot_units: RobotUnits) -> None:
        self.cfg = cfg
        self.kin = kin
        self.spec = kin.spec
        self.robot_units = robot_units
        self.units = robot_units.units

    def require(self, idl: str, family: str) -> None:
        """NG unless the kind has the Cartesian operation ``family`` (the per-kind table)."""
        spec = self.spec
        if not spec.supports(family):
            n = spec.axis_num
            raise NotSupportedError(
                f'{idl} is not available on a {n}-axis Cartesian robot (the spec answers NG); '
                f'use movePTPJointAbs/Rel with joint values in mm'
                + ('' if family == 'circular' or not spec.supports('circular') else
                   ', or moveCircularCartesianAbs/Rel'))

    def validate(self, car_point: CarPos, name: str, via: bool = False) -> CheckedPoint:
        """The CarPos checked and in SI, once (before any state check); the fields this kind
        ignores are neither checked nor used (:meth:`RobotUnits.carpos_to_si`), nor are a
        circle's via point's rotation, elbow and struct_flag (``via``: only its position is
        used).

        :param name: the request field, for the messages (``car_point``, ...).
        """
        flag = 0 if via else self.struct_flag(car_point)
        pose, elbow_rad = self.robot_units.carpos_to_si(
            car_point, name, use_rotation=self.spec.keeps_rotation and not via,
            use_z=not self.spec.arm_frame, use_elbow=not via and self.spec.uses_elbow(flag))
        return CheckedPoint(name, pose, elbow_rad, flag, via)

    def struct_flag(self, car_point: CarPos) -> int:
        """The target's struct_flag, 0 where the kind ignores it (Cartesian robots)."""
        return int(car_point.struct_flag) if self.spec.uses_struct_flag else 0

    def reference_pose(self, q_ref: FloatArray, settings: MotionSettings,
                       arm_frame: bool) -> FloatArray:
        """The pose relative targets add to: the control point at ``q_ref``."""
        if arm_frame:
            return self.kin.tcp_in_robot(q_ref)
        return self.kin.tcp_in_robot(q_ref, settings.robot_in_base, settings.tcp_in_flange)

    def resolve(self, point: CheckedPoint, relative: bool, T_ref: FloatArray, e_ref: float,
                settings: MotionSettings, arm_frame: bool, where: str | None = None) -> Target:
        """Target pose (SI, robot frame or arm frame) of a checked point, per-kind rules;
        checked against the Cartesian soft limits (``where``: the place for the message,
        default the point's field name).

        :param T_ref: the reference pose relative targets add to (4x4, m).
        :param e_ref: the reference swivel (rad) a relative elbow adds to.
        """
        T, elbow, flag, via = point.pose, point.elbow_rad, point.struct_flag, point.via
        out = np.eye(4)
        # relative: translation deltas add in the robot frame, the rotation (without its
        # ignored components, spec sec. 9) composes in it about the control point
        out[:3, 3] = T_ref[:3, 3] + T[:3, 3] if relative else T[:3, 3]
        out[:3, :3] = (T_ref[:3, :3] if via else
                       self.spec.target_rotation(T[:3, :3], T_ref[:3, :3], relative))
        # Rotations ignored (and z on the 2-axis robot): keep the reference's.
        T = self.spec.with_ignored(out, T_ref)
        if not arm_frame:
            settings.cartesian_box(self.units.length, self.units.length_name).check_point(
                T[:3, 3], where or point.name)
        el = None if via else self.spec.elbow_target(flag, elbow)
        if el is not None and relative:
            el = el + e_ref
        return Target(T, el, flag)

    def solve(self, target: Target, q_seed: FloatArray, settings: MotionSettings,
              arm_frame: bool) -> IkResult:
        """The goal's IK in the requested posture and swivel (errors as the IK raises them)."""
        el = target.elbow
        flag = self.spec.goal_flag(target.struct_flag, el)
        elbow = el if el is not None else 0.0
        if arm_frame:
            return self.kin.ik(target.T, q_seed, struct_flag=flag, elbow=elbow,
                               limits=settings.joint_soft_limits)
        return self.kin.ik(target.T, q_seed, struct_flag=flag, elbow=elbow,
                           robot_in_base=settings.robot_in_base,
                           tcp_in_flange=settings.tcp_in_flange,
                           limits=settings.joint_soft_limits)
