"""The page's subscriptions: what the node of each arm publishes, kept as the newest values.

Per arm (namespace ``NS``): ``NS/robot_description`` (transient local: a late page still gets
it), ``NS/joint_states``, ``NS/tcp_pose`` (the control point in ``<prefix>robot``), ``NS/status``;
for every arm together ``/tf`` and ``/tf_static`` into one :class:`TfTree`.  The callbacks only
store (under a lock): the page's update loop reads at its own rate.
"""

from __future__ import annotations

import dataclasses
import threading
import time

import numpy as np
from geometry_msgs.msg import PoseStamped
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from act_interface.tools.view.tf_tree import TfTree, matrix_from_xyz_quat
from act_interface_msgs.msg import Status

__all__ = ['LATCHED_QOS', 'ArmFeed', 'FeedSnapshot', 'discover_arms', 'subscribe_tf', 'topic']

LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
_STREAM_QOS = QoSProfile(depth=10)


def topic(namespace: str, name: str) -> str:
    ns = namespace.rstrip('/')
    return f'{ns}/{name}' if ns else f'/{name}'


@dataclasses.dataclass
class FeedSnapshot:
    """The newest values of one arm (``None``: not received yet)."""

    description: str | None
    joints: dict[str, float]
    joint_stamp_ns: int | None          # header stamp of the newest joint_states
    joint_seq: int                      # joint_states messages received
    tcp_in_robot: np.ndarray | None     # 4x4, m
    tcp_frame: str | None               # tcp_pose's header frame (<prefix>robot)
    status: Status | None


class ArmFeed:
    """The subscriptions of one arm on ``node``.

    :param node: an rclpy node (spun elsewhere).
    :param namespace: the arm's namespace (``/demo``; ``''`` for the root).
    """

    def __init__(self, node, namespace: str):
        self.namespace = namespace
        self._lock = threading.Lock()
        self._description: str | None = None
        self._joints: dict[str, float] = {}
        self._joint_stamp_ns: int | None = None
        self._joint_seq = 0
        self._tcp: np.ndarray | None = None
        self._tcp_frame: str | None = None
        self._status: Status | None = None
        self.description_event = threading.Event()
        self._subs = [
            node.create_subscription(String, topic(namespace, 'robot_description'),
                                     self._on_description, LATCHED_QOS),
            node.create_subscription(JointState, topic(namespace, 'joint_states'),
                                     self._on_joints, _STREAM_QOS),
            node.create_subscription(PoseStamped, topic(namespace, 'tcp_pose'), self._on_tcp,
                                     _STREAM_QOS),
            node.create_subscription(Status, topic(namespace, 'status'), self._on_status,
                                     _STREAM_QOS)]

    def _on_description(self, msg: String) -> None:
        with self._lock:
            self._description = msg.data
        self.description_event.set()

    def _on_joints(self, msg: JointState) -> None:
        k = min(len(msg.name), len(msg.position))
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        with self._lock:
            for name, value in zip(msg.name[:k], msg.position[:k]):
                self._joints[name] = float(value)
            self._joint_stamp_ns = stamp
            self._joint_seq += 1

    def _on_tcp(self, msg: PoseStamped) -> None:
        p, q = msg.pose.position, msg.pose.orientation
        T = matrix_from_xyz_quat((p.x, p.y, p.z), (q.x, q.y, q.z, q.w))
        with self._lock:
            self._tcp, self._tcp_frame = T, msg.header.frame_id

    def _on_status(self, msg: Status) -> None:
        with self._lock:
            self._status = msg

    def snapshot(self) -> FeedSnapshot:
        with self._lock:
            return FeedSnapshot(self._description, dict(self._joints), self._joint_stamp_ns,
                                self._joint_seq, self._tcp, self._tcp_frame, self._status)

    def destroy(self, node) -> None:
        for sub in self._subs:
            node.destroy_subscription(sub)


def subscribe_tf(node, tree: TfTree) -> list:
    """``/tf`` and ``/tf_static`` into ``tree``; returns the subscriptions."""
    def store(msg: TFMessage) -> None:
        for t in msg.transforms:
            tr, rot = t.transform.translation, t.transform.rotation
            tree.set(t.header.frame_id, t.child_frame_id, (tr.x, tr.y, tr.z),
                     (rot.x, rot.y, rot.z, rot.w))
    return [node.create_subscription(TFMessage, '/tf_static', store, LATCHED_QOS),
            node.create_subscription(TFMessage, '/tf', store, QoSProfile(depth=100))]


def discover_arms(node, timeout_s: float) -> list[str]:
    """The namespaces of every ACT node on the graph (a ``status`` topic of the ACT type next
    to a ``robot_description``), waited for up to ``timeout_s``; sorted."""
    t_end = time.monotonic() + timeout_s
    while True:
        topics = dict(node.get_topic_names_and_types())
        found = sorted({name[:-len('/status')] for name, types in topics.items()
                        if name.endswith('/status') and 'act_interface_msgs/msg/Status' in types
                        and name[:-len('/status')] + '/robot_description' in topics})
        if found or time.monotonic() > t_end:
            return found
        time.sleep(0.2)
