"""The node's recording: its topics and every ACT call into one rosbag2-compatible MCAP.

Thin glue between :class:`act_interface.ros.node.ActNode` and
:class:`act_interface.recording.BagRecorder`; ``write`` never blocks the control loop.
"""

from __future__ import annotations

import os
import time

from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState

from act_interface.errors import ActError
from act_interface.recording import BagRecorder, RecorderError, exact_cdr
from act_interface.ros.convert import message_to_text
from act_interface_msgs.msg import CommandLog, ReturnId, Status

TOPICS = (('joint_states', JointState, 'sensor'), ('status', Status, 'reliable'),
          ('tcp_pose', PoseStamped, 'reliable'), ('act_calls', CommandLog, 'reliable'))


class NodeRecording:
    """Records the node's topics (names resolved in its namespace) and its ACT calls."""

    def __init__(self, node, path: str):
        path = os.path.abspath(path)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        self.path = path
        self.node = node
        self.bag = BagRecorder(path)
        self._names = {}
        for name, cls, qos in TOPICS:
            full = node.resolve_topic_name(name)
            self._names[name] = full
            self.bag.add_topic(full, cls, qos)
        self.pub_calls = node.create_publisher(CommandLog, 'act_calls', 50)
        self.closed = False
        self.errors = 0  # writes refused (queue full, recorder failed or closed): counted
        self._failure_logged = False

    @property
    def failure(self) -> str:
        """Why the recording stopped ('' while it works): the status topic reports it."""
        return self.bag.failure

    def write(self, name: str, msg, stamp_ns: int) -> None:
        if self.closed:
            return
        try:
            if self.bag.write(self._names[name], msg, stamp_ns):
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

    def log_call(self, op, kind: str, stamp, request, response, duration_s: float) -> None:
        """Record one ACT call with its request and its answer (also published on act_calls)."""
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
        rid = getattr(response, 'return_id', None)
        log.return_id = rid if rid is not None else ReturnId(id=-1, comment='no return_id')
        log.duration_s = float(duration_s)
        self.pub_calls.publish(log)
        self.node.published['act_calls'] += 1
        self.write('act_calls', log, time.time_ns())

    def close(self) -> None:
        """Finalise the bag; a failed recording is logged (already), not raised: the node's
        shutdown goes on (the file stays readable up to the failure)."""
        self.closed = True
        try:
            self.bag.close()
        except RecorderError as exc:
            self.node.get_logger().error(f'closing the bag: {exc}')
