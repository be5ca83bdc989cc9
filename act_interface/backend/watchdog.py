"""The feedback of a remote arm: joint_states messages matched by name, and how old each is.

ros2_control's ``joint_state_broadcaster`` (and most drivers) publish ``sensor_msgs/JointState``
with the joints in any order, often with joints of other devices on the same topic, sometimes
split over several publishers (a gripper's own broadcaster).  :class:`JointFeedback` keeps, per
joint of the robot config, the latest position / velocity / effort and the node time at which
it arrived; extra joints are ignored.  The feedback is *fresh* while every joint it needs
arrived within ``timeout_s``; otherwise :meth:`JointFeedback.stale_reason` says why, naming
the joints that are missing and the topic.  Ages are measured on the node's clock at receipt
(the stamps of another machine's clock are not compared with ours).
"""

from __future__ import annotations

import math
import threading

import numpy as np

__all__ = ['JointFeedback']

#: names shown in an error before "..."
_NAMES_SHOWN = 12


def _listing(names) -> str:
    names = list(names)
    more = f', ... ({len(names)} in all)' if len(names) > _NAMES_SHOWN else ''
    return ', '.join(names[:_NAMES_SHOWN]) + more if names else '(none)'


class JointFeedback:
    """The latest state of the joints a robot needs, from messages that name their joints.

    Thread-safe: :meth:`update` runs in the subscriber's thread, the readers in the control
    loop's.

    :param joint_names: the arm's joints, in the robot config's order.
    :param gripper_joint: the gripper axis' joint (its first finger joint), or ``None`` when
        the gripper is not fed from this topic.
    :param timeout_s: a joint whose latest value is older than this (node time) is stale.
    :param topic: the topic's name, for the reasons.
    """

    def __init__(self, joint_names, gripper_joint: str | None, timeout_s: float, topic: str):
        self.names = list(joint_names) + ([gripper_joint] if gripper_joint else [])
        self.n_arm = len(joint_names)
        self.timeout_ns = int(round(float(timeout_s) * 1e9))
        self.timeout_s = float(timeout_s)
        self.topic = topic
        self._index = {name: i for i, name in enumerate(self.names)}
        size = len(self.names)
        self._pos = np.zeros(size)
        self._vel = np.zeros(size)
        self._eff = np.zeros(size)
        self._at_ns = np.full(size, -1, dtype=np.int64)   # node time of each joint's value
        self._maps: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
        self._lock = threading.Lock()
        self.messages = 0            # messages taken
        self.refused = 0             # messages dropped (bad lengths, non-finite positions)
        self.last_ns = -1            # node time of the latest message (any joints)
        self.last_names: tuple = ()  # the names of the latest message
        self.last_refusal = ''

    # ------------------------------------------------------------------ input

    def _map(self, names: tuple) -> tuple[np.ndarray, np.ndarray]:
        """(indices in the message, indices in ours) of the joints both name (cached per
        name list: a broadcaster sends the same list every time)."""
        m = self._maps.get(names)
        if m is None:
            pairs = [(k, self._index[name]) for k, name in enumerate(names)
                     if name in self._index]
            m = (np.array([p[0] for p in pairs], dtype=int),
                 np.array([p[1] for p in pairs], dtype=int))
            if len(self._maps) < 64:
                self._maps[names] = m
        return m

    def update(self, names, positions, velocities, efforts, now_ns: int) -> str:
        """Take one message received at node time ``now_ns``; '' or why it was dropped.

        Velocities and efforts may be empty (a driver that reports none): they read 0.
        """
        names = tuple(names)
        n = len(names)
        reason = ''
        if len(positions) != n:
            reason = f'{n} joint names but {len(positions)} positions'
        elif len(velocities) not in (0, n) or len(efforts) not in (0, n):
            reason = (f'{n} joint names but {len(velocities)} velocities and {len(efforts)} '
                      f'efforts (each must be {n} or empty)')
        src, dst = self._map(names) if not reason else (None, None)
        if not reason and len(src):
            pos = np.asarray(positions, dtype=float)[src]
            if not np.all(np.isfinite(pos)):
                bad = [self.names[d] for d, p in zip(dst, pos) if not math.isfinite(p)]
                reason = f'non-finite position of {_listing(bad)}'
        with self._lock:
            self.last_ns = int(now_ns)
            self.last_names = names
            if reason:
                self.refused += 1
                self.last_refusal = reason
                return reason
            self.messages += 1
            if len(src):
                self._pos[dst] = pos
                self._vel[dst] = (np.asarray(velocities, dtype=float)[src] if len(velocities)
                                  else 0.0)
                self._eff[dst] = (np.asarray(efforts, dtype=float)[src] if len(efforts)
                                  else 0.0)
                self._vel[dst] = np.where(np.isfinite(self._vel[dst]), self._vel[dst], 0.0)
                self._eff[dst] = np.where(np.isfinite(self._eff[dst]), self._eff[dst], 0.0)
                self._at_ns[dst] = int(now_ns)
        return ''

    def seed(self, values) -> None:
        """Placeholder positions until the first message (they count as never received)."""
        with self._lock:
            self._pos[:] = np.asarray(values, dtype=float)[:len(self._pos)]

    # ------------------------------------------------------------------ reading

    @property
    def ever(self) -> bool:
        """Every joint has had a value once."""
        with self._lock:
            return bool(np.all(self._at_ns >= 0))

    def state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        """``(positions, velocities, efforts, oldest joint's node time ns)`` (copies; the
        gripper joint last when it is fed from here)."""
        with self._lock:
            return (self._pos.copy(), self._vel.copy(), self._eff.copy(),
                    int(self._at_ns.min()))

    def age_s(self, now_ns: int) -> float:
        """Age of the oldest joint value (s; inf before every joint had one)."""
        with self._lock:
            oldest = int(self._at_ns.min())
        return math.inf if oldest < 0 else (int(now_ns) - oldest) / 1e9

    def stale_reason(self, now_ns: int) -> str:
        """'' while every joint is fresh; else why not, naming the topic and the joints."""
        with self._lock:
            at = self._at_ns.copy()
            last_ns, last_names, refusal = self.last_ns, self.last_names, self.last_refusal
            refused = self.refused
        now_ns = int(now_ns)
        old = (at < 0) | (now_ns - at > self.timeout_ns)
        if not np.any(old):
            return ''
        missing = [self.names[i] for i in np.flatnonzero(old)]
        if last_ns < 0:
            return f'no joint_states received on {self.topic} yet'
        recent = now_ns - last_ns <= self.timeout_ns
        if recent and refused and refusal and all(name in last_names for name in missing):
            return f'joint_states on {self.topic} are refused: {refusal}'
        if recent:
            return (f'joint_states on {self.topic} lack joint(s) {_listing(missing)} (they '
                    f'name {_listing(last_names)}): the robot config names the joints '
                    f'{_listing(self.names)}; make them match (the URDF of the config) or '
                    f'publish the missing joint')
        age = (now_ns - last_ns) / 1e9
        return (f'no joint_states on {self.topic} for {age:.3f} s (feedback_timeout_s '
                f'{self.timeout_s:g}): the arm\'s driver or joint_state_broadcaster stopped')
