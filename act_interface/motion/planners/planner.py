"""The planners of one robot: PTP, linear, circular, gripper, sampled trajectory -> :class:`Motion`.

Every motion is a geometric path ``u in [0, 1] -> q`` plus a time law ``t -> u`` (a Ruckig
profile, or a sampled trajectory's own clock), so the executor can pause and stop *along the
path* and resume the same path to the same target.  One planner per motion type, called
directly (``planner.ptp.plan(...)``, ``planner.linear.plan(...)``, ...):
:mod:`~act_interface.motion.planners.ptp`, :mod:`~act_interface.motion.planners.cartesian`
(linear and circular share its pipeline), :mod:`~act_interface.motion.planners.gripper`,
:mod:`~act_interface.motion.planners.sampled_motion`.  All SI; the messages name lengths and
angles in the node's ACT units.  Errors are :mod:`act_interface.errors` exceptions naming the
reason and the place.
"""

from __future__ import annotations

from act_interface.motion.arm import ArmKinematics
from act_interface.motion.limits import JointLimits
from act_interface.motion.planners.cartesian import CircularPlanner, LinearPlanner
from act_interface.motion.planners.gripper import GripperPlanner
from act_interface.motion.planners.ptp import PtpPlanner
from act_interface.motion.planners.sampled_motion import SampledPlanner
from act_interface.robot import RobotConfig
from act_interface.units import Units

__all__ = ['MotionPlanner']


class MotionPlanner:
    """The per-type planners of one robot, sharing its kinematics, joints and message units.

    :param kin: the robot's :class:`act_interface.kinematics.Kinematics` (``None``: gripper
        and joint motions only).
    :param cfg: its :class:`act_interface.robot.RobotConfig`.
    :param units: the ACT units the error messages name lengths and angles in (the node's;
        default mm and deg).
    """

    def __init__(self, kin: ArmKinematics | None, cfg: RobotConfig,
                 units: Units | None = None) -> None:
        self.units = units or Units('mm_deg')
        kinds = cfg.joint_kinds
        # the joints' names and units; the limit values come with each plan's settings
        joints = JointLimits(cfg.joint_soft_limits, cfg.joint_names,
                             self.units.joint_scales(kinds), self.units.joint_unit_names(kinds))
        #: the joints' names and message units for every planning message
        self.joint_limits = joints
        self.ptp = PtpPlanner(kin, cfg.axis_num, joints, self.units)
        self.linear = LinearPlanner(kin, cfg, joints, self.units)
        self.circular = CircularPlanner(kin, cfg, joints, self.units)
        self.gripper = GripperPlanner(cfg, self.units)
        self.sampled = SampledPlanner(kin, cfg.axis_num, joints)
