"""Motion: paths, limits, settings, the Ruckig time law, one planner per motion type behind
one facade (:class:`MotionPlanner`; sampled joint trajectories too), the executor."""

from act_interface.motion.executor import EndState, MotionExecutor, Setpoint, Takeover
from act_interface.motion.gripper import GRIPPER_ACCEL_TIME, GRIPPER_JERK_TIME
from act_interface.motion.limits import CartesianBox, JointLimits
from act_interface.motion.motion import GripperPath, Motion
from act_interface.motion.path import ArcPath, JointLine, JointSpline, LinePath
from act_interface.motion.planner import MotionPlanner
from act_interface.motion.sampled import Knot, SampledPath, points_ahead
from act_interface.motion.sampled_motion import SampledMotion, SampledPlanner
from act_interface.motion.settings import MotionSettings
from act_interface.motion.timelaw import TimeLaw, joint_peaks
from act_interface.motion.tracker import PathTracker

__all__ = ['GRIPPER_ACCEL_TIME', 'GRIPPER_JERK_TIME', 'ArcPath', 'CartesianBox', 'EndState',
           'GripperPath', 'JointLimits', 'JointLine', 'JointSpline', 'LinePath', 'Motion',
           'MotionExecutor', 'MotionPlanner', 'MotionSettings', 'PathTracker', 'Setpoint',
           'TimeLaw', 'joint_peaks']
__all__ += ['Knot', 'SampledMotion', 'SampledPath', 'SampledPlanner', 'Takeover', 'points_ahead']
