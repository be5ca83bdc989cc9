"""Motion: paths, limits, settings, the time laws (``timing/``: Ruckig, the path laws), one
planner per motion type behind one facade (``planners/``: :class:`MotionPlanner`; sampled joint
trajectories too).  Running the planned motions is ``act_interface.executor``'s."""

from act_interface.motion.limits import CartesianBox, JointLimits
from act_interface.motion.motion import GripperPath, Motion
from act_interface.motion.path import ArcPath, JointLine, JointSpline, LinePath
from act_interface.motion.planners.gripper import GRIPPER_ACCEL_TIME, GRIPPER_JERK_TIME
from act_interface.motion.planners.planner import MotionPlanner
from act_interface.motion.planners.sampled_motion import (
    SampledChecks,
    SampledMotion,
    SampledPlanner,
    TimedPoints,
)
from act_interface.motion.sampled import Knot, SampledPath, points_ahead
from act_interface.motion.settings import MotionSettings
from act_interface.motion.timing.timelaw import TimeLaw, joint_peaks
from act_interface.motion.tracker import PathTracker

__all__ = ['GRIPPER_ACCEL_TIME', 'GRIPPER_JERK_TIME', 'ArcPath', 'CartesianBox',
           'GripperPath', 'JointLimits', 'JointLine', 'JointSpline', 'LinePath', 'Motion',
           'MotionPlanner', 'MotionSettings', 'PathTracker',
           'TimeLaw', 'joint_peaks']
__all__ += ['Knot', 'SampledChecks', 'SampledMotion', 'SampledPath', 'SampledPlanner',
            'TimedPoints', 'points_ahead']
