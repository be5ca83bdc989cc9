"""Motion planning behind one facade: PTP, linear, circular, gripper, sampled trajectory ->
:class:`Motion`.

Every motion is a geometric path ``u in [0, 1] -> q`` plus a time law ``t -> u`` (a Ruckig
profile, or a sampled trajectory's own clock), so the executor can pause and stop *along the
path* and resume the same path to the same target.  One planner per motion type:
:mod:`~act_interface.motion.ptp`, :mod:`~act_interface.motion.cartesian` (linear and circular
share its pipeline), :mod:`~act_interface.motion.gripper`,
:mod:`~act_interface.motion.sampled_motion`.  All SI.  Errors are :mod:`act_interface.errors`
exceptions naming the reason and the place.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, overload

import numpy.typing as npt

from act_interface.geometry import FloatArray
from act_interface.motion.arm import ArmKinematics, IkAnswer
from act_interface.motion.cartesian import CircularPlanner, LinearPlanner
from act_interface.motion.gripper import GripperPlanner
from act_interface.motion.limits import JointLimits
from act_interface.motion.motion import Motion
from act_interface.motion.ptp import PtpPlanner
from act_interface.motion.sampled_motion import SampledPlanner
from act_interface.motion.settings import MotionSettings
from act_interface.robot import RobotConfig
from act_interface.units import Units

__all__ = ['MotionPlanner']


class MotionPlanner:
    """Plans and checks motions for one robot.

    :param kin: the robot's :class:`act_interface.kinematics.Kinematics`.
    :param cfg: its :class:`act_interface.robot.RobotConfig`.
    """

    def __init__(self, kin: ArmKinematics | None, cfg: RobotConfig) -> None:
        self.kin = kin
        self.cfg = cfg
        self.n = cfg.axis_num
        units = Units('mm_deg')        # the planner's messages are in mm and deg
        kinds = cfg.joint_kinds
        # the joints' names and units; the limit values come with each plan's settings
        joints = JointLimits(cfg.joint_soft_limits, cfg.joint_names, units.joint_scales(kinds),
                             units.joint_unit_names(kinds))
        #: the joints' names and message units (mm, deg) for every planning message
        self.joint_limits = joints
        self.ptp = PtpPlanner(kin, self.n, joints)
        self.linear = LinearPlanner(kin, cfg, joints)
        self.circular = CircularPlanner(kin, cfg, joints)
        self.gripper = GripperPlanner(cfg)
        self.sampled = SampledPlanner(kin, self.n, joints)

    def plan_ptp(self, q_start: npt.ArrayLike, q_goal: npt.ArrayLike,
                 settings: MotionSettings) -> Motion:
        """A phase-synchronised joint-space motion from ``q_start`` to ``q_goal``.

        :raises ActValueError / StatusError / JointLimitError / TrajectoryError.
        """
        return self.ptp.plan(q_start, q_goal, settings)

    def plan_linear(self, q_start: npt.ArrayLike, tcp_goal: npt.ArrayLike,
                    settings: MotionSettings, elbow: float | None = None,
                    struct_flag: int = 0, goal: IkAnswer | None = None) -> Motion:
        """The control point on a straight line to ``tcp_goal`` (robot frame), orientation by
        slerp; joint path by IK tracking.

        :param elbow: 7-axis target swivel angle (rad) or ``None`` (keep the current one).
        :param struct_flag: requested posture (0 = nearest); a linear move cannot change it.
        :param goal: the goal's :class:`~act_interface.kinematics.IkResult` if the caller
            solved it already (same frames, elbow and struct_flag); else it is solved here.
        """
        return self.linear.plan_linear(q_start, tcp_goal, settings, elbow, struct_flag, goal)

    def plan_circular(self, q_start: npt.ArrayLike, tcp_via: npt.ArrayLike,
                      tcp_goal: npt.ArrayLike, settings: MotionSettings,
                      elbow: float | None = None, struct_flag: int = 0,
                      goal: IkAnswer | None = None) -> Motion:
        """The control point on the circle through start, ``tcp_via`` and ``tcp_goal``,
        from the start through the via point to the target (the via point's orientation is
        not used); orientation by slerp from start to target (see :meth:`plan_linear`)."""
        return self.circular.plan_circular(q_start, tcp_via, tcp_goal, settings, elbow,
                                           struct_flag, goal)

    def plan_sampled(self, start: FloatArray | tuple[FloatArray, FloatArray, FloatArray],
                     times: FloatArray, positions: Sequence[FloatArray] | FloatArray,
                     velocities: Sequence[FloatArray | None],
                     accelerations: Sequence[FloatArray | None],
                     settings: MotionSettings, start_tolerance: FloatArray,
                     limit_tolerance: float,
                     settle_s: float, time_offset_s: float = 0.0) -> Motion:
        """A sampled joint trajectory through timed points from the state ``start`` (``q`` at
        rest or ``(q, qd, qdd)``), interpolated as ros2_control's joint_trajectory_controller
        does (see :meth:`SampledPlanner.plan`)."""
        return self.sampled.plan(start, times, positions, velocities, accelerations,
                                 settings, start_tolerance, limit_tolerance, settle_s,
                                 time_offset_s)

    @overload
    def plan_gripper(self, pos_start: float | None, pos_goal: float, /, *,
                     q_hold: npt.ArrayLike | None = None,
                     max_effort_n: float | None = None) -> Motion: ...
    @overload
    def plan_gripper(self, q_hold: npt.ArrayLike, pos_start: float | None, pos_goal: float, /, *,
                     max_effort_n: float | None = None) -> Motion: ...

    def plan_gripper(self, *args: Any, q_hold: npt.ArrayLike | None = None,
                     max_effort_n: float | None = None) -> Motion:
        """The gripper axis from its start to its goal position (m) at its max speed.

        Call as ``plan_gripper(pos_start, pos_goal)`` or ``plan_gripper(q_hold, pos_start,
        pos_goal)`` (``q_hold``: the arm joints held meanwhile, kept in the motion's record).
        ``max_effort_n``: the force limit of the fingers from this motion on (``None``: the
        gripper's max force).
        """
        if len(args) == 3:
            q_hold, pos_start, pos_goal = args
        elif len(args) == 2:
            pos_start, pos_goal = args
        else:
            raise TypeError('plan_gripper(pos_start, pos_goal) or (q_hold, pos_start, pos_goal)')
        return self.gripper.plan(pos_start, pos_goal, q_hold, max_effort_n)
