"""The 12 ACT motion operations (and the gripper's): targets -> planner -> queue.

Each operation validates its arguments first (before any state check), then hands a ``plan``
function to the :class:`~act_interface.core.queue.MotionQueue`, which calls it with the end of
the queue and the settings in force.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np

from act_interface.core.queue import MotionQueue
from act_interface.core.robot_units import RobotUnits
from act_interface.core.targets import CartesianTargets
from act_interface.core.types import Answer, CarPos
from act_interface.core.validation import joint_vector_reasons, ratio_reasons
from act_interface.errors import ActValueError, NotSupportedError
from act_interface.geometry import FloatArray, log_so3
from act_interface.motion import JointLimits, MotionPlanner, MotionSettings
from act_interface.robot import RobotConfig

if TYPE_CHECKING:
    from act_interface.kinematics import Kinematics

__all__ = ['MotionOps']

#: the speed ratio a motion family moves at (MotionSettings.check_speed_ratio)
_JOINT = 'joint_speed_ratio'
_CART = 'cart_speed_ratio'
#: a line shorter and turning less than this is no line (the planner's own null motion)
STILL_LINE_M = 1e-9
STILL_LINE_RAD = 1e-9


class MotionOps:
    """The motion operations of one robot (a component of the core).

    :param settings: ``() -> MotionSettings``: the settings in force.
    :param queue_end: ``() -> q``: where the queue ends now (SI; call without the lock held).
    """

    def __init__(self, cfg: RobotConfig, kin: Kinematics, planner: MotionPlanner,
                 queue: MotionQueue, robot_units: RobotUnits,
                 settings: Callable[[], MotionSettings],
                 queue_end: Callable[[], FloatArray]) -> None:
        self.cfg = cfg
        self.kin = kin
        self.spec = kin.spec
        self.planner = planner
        self.queue = queue
        self.robot_units = robot_units
        self.targets = CartesianTargets(cfg, kin, robot_units)
        self._settings = settings
        self._queue_end = queue_end

    # ------------------------------------------------------------------ joint targets
    def _joint_target(self, joint_points, relative: bool, q_ref, limits_si) -> np.ndarray:
        axes = self.robot_units
        ref_act = np.asarray(q_ref) * axes.scales if relative else None
        limits_act = None if limits_si is None else axes.limits_to_act(limits_si)
        reasons = joint_vector_reasons('joint_points', joint_points, axes.names, axes.unit_names,
                                       limits=limits_act, relative_to=ref_act)
        if reasons:
            raise ActValueError('; '.join(reasons))
        target = axes.joints_to_si(joint_points)
        return target + np.asarray(q_ref) if relative else target

    def _ptp_joints(self, idl: str, joint_points, relative: bool) -> Answer:
        q_end = self._queue_end()
        soft = self._settings().joint_soft_limits
        limits: FloatArray | None = soft
        if JointLimits(soft).recovering_from(q_end).configured is not None:
            limits = None   # outside a limit: the plan checks the path from its start
        self._joint_target(joint_points, relative, q_end, limits)  # validate first
        # the planner checks the target against the plan's limits (spec 9: limit recovery)
        return self.queue.queue(
            idl, lambda q0, g0, s: self.planner.ptp.plan(
                q0, self._joint_target(joint_points, relative, q0, None), s),
            _JOINT)

    def op_movePTPJointAbs(self, joint_points: Sequence[float]) -> Answer:
        return self._ptp_joints('movePTPJointAbs', joint_points, False)

    def op_movePTPJointRel(self, joint_points: Sequence[float]) -> Answer:
        return self._ptp_joints('movePTPJointRel', joint_points, True)

    def op_goHome(self) -> Answer:
        home = np.array(self._settings().home, dtype=float)
        return self.queue.queue('goHome', lambda q0, g0, s: self.planner.ptp.plan(q0, home, s),
                                _JOINT)

    # ------------------------------------------------------------------ Cartesian targets
    def _move_ptp_cartesian(self, idl: str, car_point: CarPos, relative: bool) -> Answer:
        t = self.targets
        t.require(idl, 'ptp')
        point = t.validate(car_point, 'car_point')  # once, before the state checks

        def plan(q0, g0, s):
            T_ref = t.reference_pose(q0, s, False)
            target = t.resolve(point, relative, T_ref, self.kin.elbow_angle(q0), s, False,
                               where='target')
            return self.planner.ptp.plan(q0, t.solve(target, q0, s, False).q, s)

        return self.queue.queue(idl, plan, _JOINT)

    def _move_cart_path(self, idl: str, family: str, car_points: list[CarPos],
                        relative: bool) -> Answer:
        t = self.targets
        t.require(idl, family)
        arm_frame = self.spec.arm_frame
        names = ['car_point'] if len(car_points) == 1 else ['car_point_r', 'car_point_t']
        vias = [False] if len(car_points) == 1 else [True, False]
        # once, before the state checks; the planner trusts them (no second check)
        points = [t.validate(car_point, name, via=via)
                  for car_point, name, via in zip(car_points, names, vias)]

        def plan(q0, g0, s):
            T_ref = t.reference_pose(q0, s, arm_frame)
            e_ref = self.kin.elbow_angle(q0) if self.spec.swivel else 0.0
            targets = [t.resolve(point, relative, T_ref, e_ref, s, arm_frame)
                       for point in points]
            # The goal must be reachable in the requested posture; the path keeps its branch
            # (the planner checks it arrives there) and gets this solution.
            goal = targets[-1]
            ik = t.solve(goal, q0, s, arm_frame)
            if family == 'linear':
                self._refuse_still_line(idl, q0, T_ref, goal, ik.q, s)
                return self.planner.linear.plan_checked(q0, None, goal.T, s, goal.elbow,
                                                        goal.struct_flag, goal=ik)
            return self.planner.circular.plan_checked(q0, targets[0].T, goal.T, s, goal.elbow,
                                                      goal.struct_flag, goal=ik)

        return self.queue.queue(idl, plan, _CART)

    def _refuse_still_line(self, idl: str, q0, T_ref, goal, q_goal, settings) -> None:
        """A linear move of no length is refused where one with length would be (spec sec. 9):
        another posture (a path cannot change it), or, on the 7-axis arm, another elbow (the
        line has no length to turn it along: VALUE_ERR rather than OK and nothing)."""
        T_goal = self.kin.tcp_in_robot(q_goal, settings.robot_in_base, settings.tcp_in_flange)
        length_m = float(np.linalg.norm(T_goal[:3, 3] - T_ref[:3, 3]))
        angle_rad = float(np.linalg.norm(log_so3(T_ref[:3, :3].T @ T_goal[:3, :3])))
        if length_m >= STILL_LINE_M or (self.spec.keeps_rotation and angle_rad >= STILL_LINE_RAD):
            return
        self.planner.linear.check_arrival_posture(q0, goal.struct_flag)
        if goal.elbow is None:
            return
        turn = math.remainder(goal.elbow - self.kin.elbow_angle(q0), 2 * math.pi)
        if abs(turn) >= STILL_LINE_RAD:
            units = self.robot_units.units
            raise ActValueError(
                f'{idl}: the target is the start pose and only the elbow changes (by '
                f'{turn * units.angle:.6g} {units.angle_name}); a line of no '
                f'length cannot turn the elbow: use movePTPCartesianAbs/Rel for it, or give '
                f'the line a length')

    def op_movePTPCartesianAbs(self, car_point: CarPos) -> Answer:
        return self._move_ptp_cartesian('movePTPCartesianAbs', car_point, False)

    def op_movePTPCartesianRel(self, car_point: CarPos) -> Answer:
        return self._move_ptp_cartesian('movePTPCartesianRel', car_point, True)

    def op_moveLinearCartesianAbs(self, car_point: CarPos) -> Answer:
        return self._move_cart_path('moveLinearCartesianAbs', 'linear', [car_point], False)

    def op_moveLinearCartesianRel(self, car_point: CarPos) -> Answer:
        return self._move_cart_path('moveLinearCartesianRel', 'linear', [car_point], True)

    def op_moveCircularCartesianAbs(self, car_point_r: CarPos, car_point_t: CarPos) -> Answer:
        return self._move_cart_path('moveCircularCartesianAbs', 'circular',
                                    [car_point_r, car_point_t], False)

    def op_moveCircularCartesianRel(self, car_point_r: CarPos, car_point_t: CarPos) -> Answer:
        return self._move_cart_path('moveCircularCartesianRel', 'circular',
                                    [car_point_r, car_point_t], True)

    # ------------------------------------------------------------------ gripper
    def op_moveGripper(self, angle_ratio: int) -> Answer:
        return self._gripper('moveGripper', angle_ratio)

    def op_openGripper(self) -> Answer:
        return self._gripper('openGripper', 100)

    def op_closeGripper(self) -> Answer:
        return self._gripper('closeGripper', 0)

    def _gripper(self, idl: str, ratio) -> Answer:
        if self.cfg.gripper is None:
            raise NotSupportedError(f'{idl}: this robot has no gripper')
        reasons = ratio_reasons('angle_ratio', ratio)
        if reasons:
            raise ActValueError(reasons[0])
        goal = self.cfg.gripper.position(float(ratio))
        return self.queue.queue(
            idl, lambda q0, g0, s: self.planner.gripper.plan(g0, goal, q_hold=q0), None)
