"""The arm's frames for the ROS graph: the published robot model, frame names, TF transforms.

Free of ROS: :mod:`~act_interface.frames.names` (the frame names and the ``frame_prefix``
rules), :mod:`~act_interface.frames.urdf` (URDF joints, the description published on
``robot_description``), :mod:`~act_interface.frames.tree` (the static and moving transforms
of one arm).  The ROS layer (``act_interface.ros.frames``) turns them into messages.
"""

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
from act_interface.frames.urdf import UrdfJoint, parse_joints, published_description

__all__ = ['AUTO_PREFIX', 'FRAME_ROLES', 'FrameNameError', 'FrameNames', 'FrameTree', 'Transform',
           'UrdfJoint', 'default_prefix', 'frame_id_reasons', 'parse_joints', 'prefix_reasons',
           'published_description']
