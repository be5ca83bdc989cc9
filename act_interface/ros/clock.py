"""One clock for every stamp of the node: wall clock, or simulated time published on /clock.

With ``realtime`` and ``time_scale`` 1 the simulation keeps pace with the wall clock and every
stamp is wall-clock time, as before.  Otherwise (``time_scale`` != 1, or ``realtime:=false``)
the simulated time and the wall clock part: the node publishes ``/clock``
(rosgraph_msgs/Clock, every command cycle) and stamps everything it publishes with simulated
time.  Simulated time starts at the wall-clock time of the node's start (stamps read as dates)
and advances one command cycle per control cycle.  A client that wants the arm's time sets
``use_sim_time:=true``: its clock then follows /clock.  Bag log times stay wall-clock (the
time a message was written), as a recorder's receive times are.
"""

from __future__ import annotations

import time

from builtin_interfaces.msg import Time as TimeMsg
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

__all__ = ['CLOCK_QOS', 'StampClock', 'stamp_msg']

#: Reliable, depth 1: matches rclpy's and rclcpp's /clock subscriptions (best effort) too.
CLOCK_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)


def stamp_msg(ns: int) -> TimeMsg:
    """A ``builtin_interfaces/Time`` of nanoseconds since the epoch."""
    return TimeMsg(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


class StampClock:
    """The time of the node's stamps.

    :param node: the node (publishes /clock when simulated).
    :param simulated: stamp with simulated time and publish /clock.
    :param cycle_ns: the command cycle.
    """

    def __init__(self, node, simulated: bool, cycle_ns: int):
        self.simulated = bool(simulated)
        self.cycle_ns = int(cycle_ns)
        self.start_ns = time.time_ns()
        self._cycle = 0
        self.published = 0
        self.pub_clock = (node.create_publisher(Clock, '/clock', CLOCK_QOS)
                          if self.simulated else None)

    def of_cycle(self, cycle: int) -> int:
        """Simulated time (ns) at the end of control cycle ``cycle``."""
        return self.start_ns + cycle * self.cycle_ns

    def stamp_ns(self, snap) -> int:
        """The stamp of a snapshot: its wall-clock time or its simulated time."""
        return self.of_cycle(snap.cycle) if self.simulated else snap.stamp_ns

    def now_ns(self) -> int:
        """Now: wall clock, or the simulated time of the last cycle."""
        return self.of_cycle(self._cycle) if self.simulated else time.time_ns()

    def now_msg(self) -> TimeMsg:
        return stamp_msg(self.now_ns())

    def tick(self, snap) -> None:
        """After each control cycle: advance simulated time and publish it."""
        self._cycle = snap.cycle
        if self.pub_clock is not None:
            self.pub_clock.publish(Clock(clock=stamp_msg(self.of_cycle(snap.cycle))))
            self.published += 1
