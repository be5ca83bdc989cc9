"""Backends: what the ACT core commands and reads (ROS-free).

:class:`Backend` is the one interface (:mod:`~act_interface.backend.interface`); the PyBullet
simulation (:class:`act_interface.sim.Simulation`) implements it, and so does
:class:`RemoteArm`, a ros2_control arm whose ROS side (subscriptions, publisher, action
clients) lives in ``act_interface/ros/ros2_control.py``.  :class:`JointFeedback` matches
joint_states messages by name and watches their age (the feedback watchdog).
"""

from act_interface.backend.interface import (
    Backend,
    Feedback,
    GripperOutcome,
    JointCommand,
    Segment,
)
from act_interface.backend.remote import (
    COMMAND_MODES,
    CONNECT_GRACE_S,
    HOLD_CYCLES,
    REST_TAIL_S,
    STREAM_POINTS,
    TAIL_CYCLES,
    RemoteArm,
    Transport,
)
from act_interface.backend.watchdog import JointFeedback

__all__ = ['COMMAND_MODES', 'CONNECT_GRACE_S', 'HOLD_CYCLES', 'REST_TAIL_S', 'STREAM_POINTS',
           'TAIL_CYCLES', 'Backend',
           'Feedback', 'GripperOutcome', 'JointCommand', 'JointFeedback', 'RemoteArm', 'Segment',
           'Transport']
