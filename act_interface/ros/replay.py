"""Replay of a recorded bag into the ROS graph, with the original timing (the ROS layer).

Messages are published as the recorded CDR bytes (rclpy ``Publisher.publish(bytes)``), in
log-time order, each at ``start + (log_time - first_log_time) / rate``; publishers offer the
recorded QoS (``offered_qos_profiles``).  Reading the bag is :mod:`act_interface.recording`'s.
"""

from __future__ import annotations

import dataclasses
import os
import threading
import time
from collections.abc import Callable, Iterable

import rclpy
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from act_interface.errors import ActValueError
from act_interface.recording import QosSpec, bag, message_class, parse_qos_profiles
from act_interface.ros import env as ros_env

__all__ = ['ReplayResult', 'qos_from_profiles', 'replay']

# The publisher sees the match before the subscriber side has finished it; a best-effort
# sample sent in between is lost.  A short settle time after the match avoids that.
SETTLE_AFTER_MATCH_S = 0.25


@dataclasses.dataclass
class ReplayResult:
    """What :func:`replay` did."""

    published: int
    per_topic: dict[str, int]
    skipped_topics: dict[str, str]     # topic -> why (type not installed...)
    loops: int
    wall_s: float
    bag_s: float
    max_lateness_s: float              # worst delay of a publish behind its scheduled time


def qos_from_profiles(text: str) -> QoSProfile:
    """An rclpy ``QoSProfile`` from an ``offered_qos_profiles`` string (first profile)."""
    profiles = parse_qos_profiles(text) if text else []
    if not profiles:
        return QoSProfile(depth=10)
    spec = QosSpec.from_offered(profiles[0])
    history = HistoryPolicy.KEEP_ALL if spec.history == 'keep_all' else HistoryPolicy.KEEP_LAST
    reliability = (ReliabilityPolicy.BEST_EFFORT if spec.reliability == 'best_effort'
                   else ReliabilityPolicy.RELIABLE)
    durability = (DurabilityPolicy.TRANSIENT_LOCAL if spec.durability == 'transient_local'
                  else DurabilityPolicy.VOLATILE)
    return QoSProfile(history=history, depth=spec.depth, reliability=reliability,
                      durability=durability)


def replay(path, rate: float = 1.0, loop: bool = False, topics: Iterable[str] | None = None,
           progress: Callable[[int, int, float, float], None] | None = None,
           node=None, remap: dict[str, str] | None = None,
           wait_for_subscribers_s: float = 0.0, stop: threading.Event | None = None,
           max_loops: int | None = None) -> ReplayResult:
    """Publish the recorded topics into the ROS graph with the original timing.

    The bag is read into memory first.

    :param rate: playback speed factor (2.0 = twice as fast).
    :param loop: start again at the end (until ``stop`` is set, ``max_loops``, or Ctrl-C).
    :param topics: only these topics (names as recorded).
    :param progress: ``progress(index, total, bag_time_s, bag_duration_s)``, called about 20
        times per second and after the last message.
    :param node: an rclpy node to publish with; default: a private node (rclpy is initialised
        and shut down here if it was not initialised).
    :param remap: recorded topic -> topic to publish on.
    :param wait_for_subscribers_s: before starting, wait up to this long until every publisher
        has a subscriber (lets late-discovered subscribers see the first messages).
    :param stop: set it from another thread to end the replay early.
    :returns: a :class:`ReplayResult`.
    :raises ActValueError: ``rate`` is not positive.
    :raises BagError: nothing to replay.
    """
    if not rate > 0:
        raise ActValueError(f'replay rate {rate} must be > 0 (1.0 = recorded speed)')
    all_topics = bag.topics_of(path)
    wanted = None if topics is None else set(bag.normalise_topics(topics))
    msgs = list(bag.read_messages(path, wanted))
    msgs.sort(key=lambda m: m.log_time_ns)     # stable: file order within equal times
    if not msgs:
        raise bag.BagError(f'{path}: no messages to replay' +
                           (f' on {", ".join(sorted(wanted))}' if wanted else ''))
    own_init = False
    own_node = None
    if node is None:
        if not rclpy.ok():
            ros_env.configure()  # discovery: loopback unless the user chose otherwise
            rclpy.init()
            own_init = True
        own_node = rclpy.create_node(f'act_bag_replay_{os.getpid()}')
        node = own_node
    publishers, skipped = {}, {}
    try:
        _create_publishers(node, all_topics, {m.topic for m in msgs}, dict(remap or {}),
                           publishers, skipped)
        msgs = [m for m in msgs if m.topic in publishers]
        if not msgs:
            raise bag.BagError(f'{path}: no topic can be replayed: ' +
                               '; '.join(f'{k}: {v}' for k, v in skipped.items()))
        if wait_for_subscribers_s > 0:
            _wait_for_subscribers(publishers, wait_for_subscribers_s)
        result = _play(msgs, publishers, rate, loop, progress, stop, max_loops, skipped)
        _linger(publishers)
        return result
    finally:
        for p in publishers.values():
            node.destroy_publisher(p)
        if own_node is not None:
            own_node.destroy_node()
        if own_init:
            rclpy.shutdown()


def _create_publishers(node, all_topics, names, remap, publishers, skipped) -> None:
    """One publisher per recorded topic with the recorded QoS, into ``publishers``; a topic
    whose type is not installed goes into ``skipped`` with the reason."""
    for name in sorted(names):
        t = all_topics[name]
        try:
            cls = message_class(t.type_name)
        except ActValueError as exc:
            skipped[name] = str(exc)
            continue
        publishers[name] = node.create_publisher(cls, remap.get(name, name),
                                                 qos_from_profiles(t.qos_profiles))


def _wait_for_subscribers(publishers, timeout_s: float) -> None:
    """Until every publisher has a subscriber (or ``timeout_s``), then a settle time."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and \
            any(p.get_subscription_count() == 0 for p in publishers.values()):
        time.sleep(0.01)
    time.sleep(min(SETTLE_AFTER_MATCH_S, max(0.0, deadline - time.monotonic())))


def _linger(publishers, timeout_s: float = 1.0) -> None:
    """Let the last samples leave before the publishers go (a publisher destroyed right after
    ``publish`` can take its last sample with it): wait for the acknowledgements of reliable
    publishers, and a moment for best-effort ones."""
    for p in publishers.values():
        if p.qos_profile.reliability == ReliabilityPolicy.RELIABLE:
            try:
                p.wait_for_all_acked(Duration(seconds=timeout_s))
            except Exception:  # noqa: BLE001 (not supported by every RMW: fall back to sleep)
                pass
    time.sleep(0.1)


def _play(msgs, publishers, rate, loop, progress, stop, max_loops, skipped) -> ReplayResult:
    first = msgs[0].log_time_ns
    bag_s = (msgs[-1].log_time_ns - first) / 1e9
    total = len(msgs)
    per_topic = {n: 0 for n in publishers}
    published = loops = 0
    worst = 0.0
    wall0 = time.monotonic()
    last_report = 0.0
    while True:
        start = time.monotonic()
        for i, m in enumerate(msgs):
            due = start + (m.log_time_ns - first) / 1e9 / rate
            if not _sleep_until(due, stop):
                break
            publishers[m.topic].publish(m.data)
            worst = max(worst, time.monotonic() - due)
            published += 1
            per_topic[m.topic] += 1
            if progress is not None:
                now = time.monotonic()
                if now - last_report >= 0.05 or i == total - 1:
                    last_report = now
                    progress(i + 1, total, (m.log_time_ns - first) / 1e9, bag_s)
        loops += 1
        if stop is not None and stop.is_set():
            break
        if not loop or (max_loops is not None and loops >= max_loops):
            break
    return ReplayResult(published, per_topic, skipped, loops, time.monotonic() - wall0, bag_s,
                        worst)


def _sleep_until(due: float, stop: threading.Event | None) -> bool:
    """Wait until the monotonic time ``due``; False if ``stop`` was set meanwhile."""
    while not (stop is not None and stop.is_set()):
        wait = due - time.monotonic()
        if wait <= 0:
            break
        # Sleep most of the wait, then spin the last half millisecond for accuracy.
        time.sleep(min(wait - 0.0005, 0.05) if wait > 0.001 else 0)
    return not (stop is not None and stop.is_set())
