"""The robot model and its frames on the ROS graph: robot_description, tf_static, tf.

``robot_description`` (std_msgs/String, relative to the namespace) is published once at start
with the QoS of robot_state_publisher (reliable, transient local, depth 1), so a late viewer
still gets it.  ``tf_static`` holds every static transform of the arm in one message
(transient local, depth 1, as tf2's static broadcaster) and is published again whenever
setBaseOffset or setControlPointOffset changes the ``robot`` or ``tcp`` frame; ``tf`` carries
the movable joints at ``tf_rate_hz`` (QoS of tf2's broadcaster: reliable, volatile, depth 100).
The description (no frame prefix) and the transforms (every frame id prefixed, as
robot_state_publisher's ``frame_prefix`` does) are :class:`act_interface.frames.FrameTree`'s.
"""

from __future__ import annotations

from geometry_msgs.msg import TransformStamped
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

__all__ = ['DESCRIPTION_QOS', 'TF_QOS', 'TF_STATIC_QOS', 'FramePublishers']

DESCRIPTION_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
TF_STATIC_QOS = DESCRIPTION_QOS
TF_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE)


def _tf_message(transforms, stamp) -> TFMessage:
    msg = TFMessage()
    for t in transforms:
        ts = TransformStamped()
        ts.header.stamp = stamp
        ts.header.frame_id = t.parent
        ts.child_frame_id = t.child
        tr, rot = ts.transform.translation, ts.transform.rotation
        tr.x, tr.y, tr.z = t.xyz
        rot.x, rot.y, rot.z, rot.w = t.quat
        msg.transforms.append(ts)
    return msg


class FramePublishers:
    """Publishers of one arm's model and frames.

    :param node: the rclpy node.
    :param core: the :class:`~act_interface.core.ActCore` (its ``robot_in_base`` and
        ``tcp_in_flange``, replaced, never modified in place, by the set*Offset operations).
    :param tree: the arm's :class:`~act_interface.frames.FrameTree`.
    :param clock: the node's :class:`~act_interface.ros.clock.StampClock`.
    :param values: the node's parameter values (``publish_tf``, ``tf_topic``,
        ``tf_static_topic``).
    :param send: ``send(key, publisher, msg, log_time_ns)``: publish, count, record.
    """

    def __init__(self, node, core, tree, clock, values: dict, send):
        self.core = core
        self.tree = tree
        self.clock = clock
        self.send = send
        self.pub_description = node.create_publisher(String, 'robot_description',
                                                     DESCRIPTION_QOS)
        self.publish_tf = bool(values['publish_tf'])
        self.pub_tf_static = self.pub_tf = None
        if self.publish_tf:
            self.pub_tf_static = node.create_publisher(TFMessage, values['tf_static_topic'],
                                                       TF_STATIC_QOS)
            self.pub_tf = node.create_publisher(TFMessage, values['tf_topic'], TF_QOS)
        self._offsets = (None, None)

    def publishers(self) -> dict:
        """``{key: publisher}`` of what this object publishes (for the recording)."""
        out = {'robot_description': self.pub_description}
        if self.publish_tf:
            out.update(tf_static=self.pub_tf_static, tf=self.pub_tf)
        return out

    def start(self, wall_ns: int) -> None:
        """Publish the description and the static transforms (once, at start)."""
        self.send('robot_description', self.pub_description,
                  String(data=self.tree.description), wall_ns)
        self.update_static(wall_ns)

    def update_static(self, wall_ns: int) -> bool:
        """Publish tf_static again if an ACT offset changed since it was last sent."""
        settings = self.core.settings
        offsets = (settings.robot_in_base, settings.tcp_in_flange)
        if not self.publish_tf or (offsets[0] is self._offsets[0]
                                   and offsets[1] is self._offsets[1]):
            return False
        self._offsets = offsets
        msg = _tf_message(self.tree.static_transforms(*offsets), self.clock.now_msg())
        self.send('tf_static', self.pub_tf_static, msg, wall_ns)
        return True

    def publish_moving(self, snap, stamp) -> None:
        """The movable joints of a snapshot on tf."""
        if not self.publish_tf:
            return
        values = self.tree.joint_values(snap.q, snap.gripper_q)
        self.send('tf', self.pub_tf, _tf_message(self.tree.moving_transforms(values), stamp),
                  snap.stamp_ns)
