"""What ``render`` reads from a bag: one arm's robot model and joint motion.

An arm is a namespace holding both ``<ns>/robot_description`` (std_msgs/String, the URDF text;
recorded once, transient-local) and ``<ns>/joint_states`` (sensor_msgs/JointState).
:func:`load_run` picks it (or the one ``namespace`` names), refuses clearly when it cannot, and
returns the motion as one array over log time.
"""

from __future__ import annotations

import dataclasses
import os

import numpy as np

from act_interface.recording import bag
from act_interface.tools.render.errors import RenderError

__all__ = ['DESCRIPTION_TYPE', 'JOINT_STATE_TYPE', 'ArmRun', 'choose_arm', 'find_arms',
           'load_run', 'namespace_of']

DESCRIPTION_TYPE = 'std_msgs/msg/String'
JOINT_STATE_TYPE = bag.JOINT_STATE_TYPE
_NO_MODEL_FIX = ('record with a node that publishes robot_description (act_node of act_interface '
                 '> 0.1.0 records it into the bag with transient-local QoS); `actctl plot` '
                 'draws this bag\'s joint curves as it is')


@dataclasses.dataclass
class ArmRun:
    """One arm's model and motion, from a bag."""

    bag: str
    namespace: str                 # '/' for topics at the root
    description_topic: str
    joint_topic: str
    urdf: str                      # the first robot_description message
    joint_names: list[str]         # every name seen on joint_states, in order of appearance
    t_s: np.ndarray                # (T,) log time since the first joint_states message, s
    positions: np.ndarray          # (T, J) rad | m; a joint's last value carried forward,
    #                                NaN before its first one
    start_ns: int                  # log time of the first joint_states message

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1]) if len(self.t_s) else 0.0

    def positions_at(self, t_s: float) -> dict[str, float]:
        """Joint values of the last message at or before ``t_s`` (the first one before it)."""
        i = max(int(np.searchsorted(self.t_s, t_s, side='right')) - 1, 0)
        row = self.positions[i]
        return {n: float(v) for n, v in zip(self.joint_names, row) if not np.isnan(v)}


def namespace_of(topic: str) -> str:
    """``/a/b/robot_description`` -> ``/a/b``; ``/robot_description`` -> ``/``."""
    head = topic.rsplit('/', 1)[0]
    return head or '/'


def _normalise_namespace(ns: str) -> str:
    return '/' + ns.strip('/') if ns.strip('/') else '/'


def find_arms(topics: dict) -> tuple[dict[str, tuple[str, str]], dict[str, str]]:
    """({namespace: (description topic, joint_states topic)} of every arm in the bag,
    {namespace: description topic} of every robot_description, with joint_states or not)."""
    desc = {namespace_of(n): n for n, t in topics.items()
            if n.endswith('/robot_description') and t.type_name == DESCRIPTION_TYPE}
    joints = {namespace_of(n): n for n, t in topics.items()
              if n.endswith('/joint_states') and t.type_name == JOINT_STATE_TYPE}
    return {ns: (desc[ns], joints[ns]) for ns in sorted(desc) if ns in joints}, desc


def choose_arm(path: str, topics: dict, namespace: str | None = None) -> tuple[str, str, str]:
    """(namespace, description topic, joint_states topic) of the arm to draw.

    :raises RenderError: no robot_description in the bag, none with joint_states beside it,
        several arms and no ``namespace``, or ``namespace`` holds no arm.
    """
    arms, desc = find_arms(topics)
    name = os.path.basename(path)
    if not desc:
        raise RenderError(f'{name} has no robot_description topic ({DESCRIPTION_TYPE}), so it '
                          f'holds no model of the arm to draw', _NO_MODEL_FIX)
    if namespace is not None:
        ns = _normalise_namespace(namespace)
        if ns not in arms:
            raise RenderError(f'{name}: namespace {ns} has no arm (robot_description and '
                              f'joint_states); namespaces with both: {", ".join(arms) or "none"}',
                              'give one of those to --namespace' if arms else _NO_MODEL_FIX)
        return (ns, *arms[ns])
    if not arms:
        raise RenderError(f'{name}: robot_description on {", ".join(sorted(desc.values()))} but '
                          f'no {JOINT_STATE_TYPE} joint_states topic in the same namespace',
                          'record joint_states with the robot model')
    if len(arms) > 1:
        raise RenderError(f'{name} holds several arms, in namespaces {", ".join(arms)}',
                          'choose one with --namespace NS')
    ns = next(iter(arms))
    return (ns, *arms[ns])


def load_run(path, namespace: str | None = None) -> ArmRun:
    """Read the arm's model and motion.

    :raises BagError: not a readable bag.
    :raises RenderError: see :func:`choose_arm`; the description or joint_states topic has no
        message.
    """
    path = os.fspath(path)
    topics = bag.topics_of(path)
    ns, desc_topic, joint_topic = choose_arm(path, topics, namespace)
    name = os.path.basename(path)
    if not topics[desc_topic].count:
        raise RenderError(f'{name}: {desc_topic} holds no message (the recorder did not receive '
                          f'the description)', _NO_MODEL_FIX)
    if not topics[joint_topic].count:
        raise RenderError(f'{name}: {joint_topic} holds no message: no motion to draw',
                          'record joint_states (the node publishes them every command cycle)')
    dec = bag.Decoder(topics)
    urdf = None
    stamps, rows, names = [], [], {}
    for m in bag.read_messages(path, [desc_topic, joint_topic]):
        msg = dec.decode(m)
        if m.topic == desc_topic:
            urdf = msg.data if urdf is None else urdf
            continue
        k = min(len(msg.name), len(msg.position))
        row = {}
        for n, v in zip(msg.name[:k], msg.position[:k]):
            row[names.setdefault(n, len(names))] = float(v)
        stamps.append(m.log_time_ns)
        rows.append(row)
    if urdf is None or not rows:   # a crashed file can lose what its summary never counted
        raise RenderError(f'{name}: no readable {desc_topic if urdf is None else joint_topic} '
                          f'message', _NO_MODEL_FIX if urdf is None else 'record joint_states')
    t_ns, positions = _joint_table(stamps, rows, len(names))
    return ArmRun(path, ns, desc_topic, joint_topic, urdf, list(names), (t_ns - t_ns[0]) / 1e9,
                  positions, int(t_ns[0]))


def _joint_table(stamps: list[int], rows: list[dict], n: int) -> tuple[np.ndarray, np.ndarray]:
    """Messages sorted by log time as a (T, n) table, each joint's last value carried forward
    (a message may name only some joints)."""
    order = np.argsort(np.asarray(stamps, dtype=np.int64), kind='stable')
    table = np.full((len(rows), n), np.nan)
    for r, i in enumerate(order):
        for j, v in rows[i].items():
            table[r, j] = v
    seen = np.where(~np.isnan(table), np.arange(len(rows))[:, None], 0)
    last = np.maximum.accumulate(seen, axis=0)
    filled = table[last, np.arange(n)[None, :]]
    return np.asarray(stamps, dtype=np.int64)[order], filled
