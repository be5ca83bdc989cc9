"""The ACT operations on plain values, free of ROS.

:class:`ActCore` composes one part per responsibility: settings (a frozen value and its
operations), motion operations with their Cartesian targets, the motion queue, the safety
monitor, the standard ROS goals (FollowJointTrajectory, GripperCommand); it holds the state
machine, the control loop and the dispatch by IDL name.
"""

from act_interface.core.actcore import ActCore
from act_interface.core.trajectory_goal import (
    JointTolerance,
    TrajectoryDefaults,
    TrajectoryGoal,
    TrajectoryPoint,
)
from act_interface.core.trajectory_monitor import TrajectoryRun
from act_interface.core.types import (
    AlarmInfo,
    Answer,
    CarPos,
    CartSpeed,
    Limit,
    ManipInfoData,
    MotionRecord,
    Snapshot,
)

__all__ = ['ActCore', 'AlarmInfo', 'Answer', 'CarPos', 'CartSpeed', 'Limit', 'ManipInfoData',
           'MotionRecord', 'Snapshot']
__all__ += ['JointTolerance', 'TrajectoryDefaults', 'TrajectoryGoal', 'TrajectoryPoint',
            'TrajectoryRun']
