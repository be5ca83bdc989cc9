"""Motion: paths, the Ruckig time law, the planners behind one facade, the executor."""

from act_interface.motion.executor import EndState, MotionExecutor, Setpoint
from act_interface.motion.limits import CartesianBox, JointLimits
from act_interface.motion.path import ArcPath, JointLine, JointSpline, LinePath
from act_interface.motion.planner import Motion, MotionPlanner, MotionSettings, TimeLaw

__all__ = ['ArcPath', 'CartesianBox', 'EndState', 'JointLimits', 'JointLine', 'JointSpline', 'LinePath', 'Motion',
           'MotionExecutor', 'MotionPlanner', 'MotionSettings', 'Setpoint', 'TimeLaw']
