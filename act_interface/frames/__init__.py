"""The arm's frames for the ROS graph: the published robot model, frame names, TF transforms.

Free of ROS: :mod:`~act_interface.frames.names` (the frame names and the ``frame_prefix``
rules), :mod:`~act_interface.frames.description` (the description published on
``robot_description``: REP 199 frames, no prefix), :mod:`~act_interface.frames.tree` (the
static and moving transforms of one arm); the URDF is read by :mod:`act_interface.robot.urdf`.
The ROS layer (``act_interface.ros.frames``) turns them into messages.
"""

from act_interface.frames.description import AXIS_TOLERANCE, RosDescription, ros_description
from act_interface.frames.names import (
    AUTO_PREFIX,
    FRAME_ROLES,
    FrameNameError,
    FrameNames,
    default_prefix,
    frame_id_reasons,
    prefix_reasons,
)
from act_interface.frames.tree import FrameTree, Transform

__all__ = ['AUTO_PREFIX', 'AXIS_TOLERANCE', 'FRAME_ROLES', 'FrameNameError', 'FrameNames',
           'FrameTree', 'RosDescription', 'Transform', 'default_prefix', 'frame_id_reasons',
           'prefix_reasons', 'ros_description']
