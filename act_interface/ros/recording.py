"""The node's recording: its topics and every ACT call into one rosbag2-compatible MCAP.

Thin glue between :class:`act_interface.ros.node.ActNode` and
:class:`act_interface.recording.BagRecorder`; ``write`` never blocks the control loop.
Each topic is registered from its live publisher (:meth:`NodeRecording.add`): the bag names
the topic as the graph does (``/arm/joint_states``, ``/tf``) and records the QoS the publisher
offers (``robot_description`` and ``tf_static`` transient local, so a player latches them).
A bag so holds the robot model, the TF tree and the joint states: a viewer shows the moving
arm from the bag alone.
"""

from __future__ import annotations

import os
import time

from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy

from act_interface.errors import ActError
from act_interface.recording import BagRecorder, QosSpec, RecorderError, exact_cdr
from act_interface.ros.convert import message_to_text
from act_interface_msgs.msg import CommandLog, ReturnId

__all__ = ['NodeRecording', 'qos_spec_of']


def qos_spec_of(profile) -> QosSpec:
    """The recorder's :class:`QosSpec` of an rclpy ``QoSProfile`` (what a publisher offers)."""
    return QosSpec(
        history='keep_all' if profile.history == HistoryPolicy.KEEP_ALL else 'keep_last',
        depth=int(profile.depth),
        reliability=('best_effort' if profile.reliability == ReliabilityPolicy.BEST_EFFORT
                     else 'reliable'),
        durability=('transient_local' if profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                    else 'volatile'))


class NodeRecording:
    """Records the node's topics (names resolved as published) and its ACT calls."""

    def __init__(self, node, path: str):
        path = os.path.abspath(path)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        self.path = path
        self.node = node
        self.bag = BagRecorder(path)
        #: ``{key: topic}`` of every recorded topic (``'tf'`` -> ``'/tf'``).
        self.topics = {}
        self.pub_calls = node.create_publisher(CommandLog, 'act_calls', 50)
        self.add('act_calls', self.pub_calls, keep=True)   # a record, never dropped first
        self.closed = False
        self.errors = 0  # writes refused (queue full, recorder failed or closed): counted
        self._failure_logged = False

    @property
    def failure(self) -> str:
        """Why the recording stopped ('' while it works): the status topic reports it."""
        return self.bag.failure

    def add(self, key: str, publisher, keep: bool = False) -> None:
        """Record what ``publisher`` sends (its topic, type and offered QoS) under ``key``
        (``keep``: a record, see :meth:`BagRecorder.add_topic`)."""
        self.topics[key] = publisher.topic_name
        self.bag.add_topic(publisher.topic_name, publisher.msg_type,
                           qos_spec_of(publisher.qos_profile), keep=keep)

    def write(self, name: str, msg, stamp_ns: int) -> None:
        if self.closed:
            return
        topic = self.topics.get(name)
        if topic is None:
            return  # a topic the recording does not hold (e.g. /clock)
        try:
            if self.bag.write(topic, msg, stamp_ns):
                return
        except ActError:
            pass
        # A failing disk must not take the control loop or a service down with it.
        self.errors += 1
        if not self._failure_logged and self.bag.failure:
            self._failure_logged = True
            self.node.get_logger().error(
                f'recording to {self.path} failed: {self.bag.failure}; the node goes on, the '
                f'bag keeps every chunk written before')

    def log_call(self, op, kind: str, stamp, request, response, duration_s: float,
                 return_id=None) -> None:
        """Record one ACT call with its request and its answer (also published on act_calls).

        ``op``: an ACT operation, or any object with ``idl``, ``action_type``, ``srv_type``
        (the standard actions); ``return_id``: the ReturnId logged when the answer has none.
        """
        log = CommandLog()
        log.stamp = stamp
        log.operation = op.idl
        log.interface_type = op.action_type if kind == 'action' else op.srv_type
        log.kind = kind
        log.request_cdr = exact_cdr(request)
        log.response_cdr = exact_cdr(response)
        log.request_text = message_to_text(request)
        log.response_text = message_to_text(response)
        if self.closed:
            return
        rid = getattr(response, 'return_id', None) or return_id
        log.return_id = rid if rid is not None else ReturnId(id=-1, comment='no return_id')
        log.duration_s = float(duration_s)
        self.node.send('act_calls', self.pub_calls, log, time.time_ns())

    def close(self) -> None:
        """Finalise the bag; a failed recording is logged (already), not raised: the node's
        shutdown goes on (the file stays readable up to the failure)."""
        self.closed = True
        try:
            self.bag.close()
        except RecorderError as exc:
            self.node.get_logger().error(f'closing the bag: {exc}')
