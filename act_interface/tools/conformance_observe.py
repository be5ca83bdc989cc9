"""What the conformance kit measures: the node's ``joint_states`` and ``status`` topics.

The kit proves effects (a speed taking effect, an accel time, the second queued motion never
running) from what the node publishes, never from the wall clock: ``joint_states`` carries
the measured positions and velocities (SI, REP 103) stamped by the node's own clock
(simulated time when the node runs faster than real time), ``status`` the measured control
point pose in ACT units.  Values here are in the kit's ACT units (mm, deg; per joint by the
kind's table, spec section 6).
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import numpy as np

__all__ = ['Samples', 'TopicRecorder', 'joint_scales', 'motion_window']

#: the joint kinds of each robot kind (spec section 6): prismatic 'P' (mm), revolute 'R' (deg)
_KINDS = {1: 'P', 2: 'PP', 3: 'PPP', 4: 'RRPR', 5: 'RRRRR', 6: 'RRRRRR', 7: 'RRRRRRR'}
_MM_PER_M = 1000.0
_DEG_PER_RAD = 180.0 / math.pi


def joint_scales(axis_num: int) -> np.ndarray:
    """ACT units per SI unit of each arm joint (1000 for mm, 57.3 for deg)."""
    return np.array([_MM_PER_M if k == 'P' else _DEG_PER_RAD for k in _KINDS[axis_num]])


@dataclass
class Samples:
    """Recorded messages as arrays: ``t`` (s, the node's stamps), ``q`` and ``v`` (ACT units
    and per second, one row per message), ``p`` (control point position in mm) and ``g``
    (gripper opening in %), status only."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    p: np.ndarray
    g: np.ndarray

    def __len__(self) -> int:
        return len(self.t)


class TopicRecorder:
    """Records one topic of the node between :meth:`start` and :meth:`stop`.

    :param node: the kit's rclpy node (spun by its client's executor).
    :param kind: ``'joint_states'`` or ``'status'``.
    :param topic: the full topic name.
    :param axis_num: the arm's axes (the first ``axis_num`` joints of joint_states).
    """

    def __init__(self, node, kind: str, topic: str, axis_num: int):
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        self.kind = kind
        self.topic = topic
        self.n = axis_num
        self.scales = joint_scales(axis_num)
        self._lock = threading.Lock()
        self._rows: list = []
        self._on = False
        self.received = 0
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        if kind == 'joint_states':
            from sensor_msgs.msg import JointState as msg_type
        else:
            from act_interface_msgs.msg import Status as msg_type
        self._sub = node.create_subscription(msg_type, topic, self._on_msg, qos)
        self._node = node

    def _on_msg(self, msg) -> None:
        self.received += 1
        if not self._on:
            return
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        if self.kind == 'joint_states':
            q = np.asarray(msg.position[:self.n], dtype=float) * self.scales
            v = (np.asarray(msg.velocity[:self.n], dtype=float) * self.scales
                 if len(msg.velocity) >= self.n else np.full(self.n, np.nan))
            row = (t, q, v, np.full(3, np.nan), math.nan)
        else:
            q = np.asarray(msg.joint_pos[:self.n], dtype=float)
            p = np.asarray(msg.car_pos.car_pos.data, dtype=float).reshape(3, 4)[:, 3]
            row = (t, q, np.full(self.n, np.nan), p, float(msg.gripper_ratio))
        with self._lock:
            self._rows.append(row)

    def start(self) -> None:
        with self._lock:
            self._rows = []
            self._on = True

    def stop(self) -> Samples:
        with self._lock:
            self._on = False
            rows, self._rows = self._rows, []
        if not rows:
            empty = np.zeros((0, self.n))
            return Samples(np.zeros(0), empty, empty, np.zeros((0, 3)), np.zeros(0))
        rows.sort(key=lambda r: r[0])
        return Samples(*(np.array([r[i] for r in rows]) for i in range(5)))

    def latest(self, count: int) -> Samples:
        """The last ``count`` messages received since :meth:`start` (recording goes on)."""
        with self._lock:
            rows = list(self._rows[-count:])
        return Samples(*(np.array([r[i] for r in rows]) for i in range(5)))

    def count(self) -> int:
        with self._lock:
            return len(self._rows)

    def close(self) -> None:
        self._node.destroy_subscription(self._sub)


def motion_window(s: Samples, q0, q1, tol: float = 1e-3) -> tuple[float, float] | None:
    """``(t_start, t_end)`` of the motion from ``q0`` to ``q1`` in joint samples: the last
    sample still at ``q0`` before it leaves, the first sample at ``q1`` after which it stays
    there (within ``tol`` ACT units on every joint); ``None`` if the samples do not show it."""
    if len(s) < 3:
        return None
    at0 = np.max(np.abs(s.q - np.asarray(q0)), axis=1) <= tol
    at1 = np.max(np.abs(s.q - np.asarray(q1)), axis=1) <= tol
    left = np.flatnonzero(~at0)
    if not len(left) or left[0] == 0:
        return None
    i0 = left[0] - 1
    not_there = np.flatnonzero(~at1)
    if not len(not_there) or not_there[-1] + 1 >= len(s):
        return None
    i1 = not_there[-1] + 1
    return float(s.t[i0]), float(s.t[i1])
