"""One clock for every stamp and every time of the node: wall clock, simulated time published
on /clock, or ROS time from someone else's /clock.

With ``realtime`` and ``time_scale`` 1 the simulation keeps pace with the wall clock and every
stamp is wall-clock time.  Otherwise (``time_scale`` != 1, or ``realtime:=false``) the
simulated time and the wall clock part: the node publishes ``/clock`` (rosgraph_msgs/Clock,
every command cycle) and its time is the simulated time.  Simulated time starts at the
wall-clock time of the node's start (stamps read as dates) and advances one command cycle per
control cycle.  A client that wants the arm's time sets ``use_sim_time:=true``: its clock then
follows /clock.  A node that keeps pace with the wall clock but is told ``use_sim_time:=true``
takes ROS time from the /clock someone else publishes (a simulator, a bag), as any ROS node.

That time is the node's clock: the stamps of everything it publishes, the ``header.stamp`` of
the trajectories it is sent, the times of ``query_state``.  Bag log times stay wall-clock (the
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
    """The node's clock.

    :param node: the node (publishes /clock when simulated; its ROS clock with
        ``use_sim_time``).
    :param simulated: the simulated time, published on /clock.
    :param cycle_ns: the command cycle.
    :param cycle_source: ``() -> int``: the control loop's last cycle (the simulated time of
        "now" is that cycle's, exactly the time the motions are at); default: the last
        cycle published.
    :ivar mode: ``'simulated'``, ``'ros'`` (``use_sim_time`` without simulated time: the
        node's ROS clock) or ``'wall'``.
    """

    def __init__(self, node, simulated: bool, cycle_ns: int, cycle_source=None):
        self.simulated = bool(simulated)
        use_sim_time = node.has_parameter('use_sim_time') and \
            bool(node.get_parameter('use_sim_time').value)
        self.mode = 'simulated' if self.simulated else 'ros' if use_sim_time else 'wall'
        self._ros_clock = node.get_clock()
        self.cycle_ns = int(cycle_ns)
        self.start_ns = time.time_ns()
        self._cycle = 0
        self._cycle_source = cycle_source
        self.published = 0
        self.pub_clock = (node.create_publisher(Clock, '/clock', CLOCK_QOS)
                          if self.simulated else None)

    def of_cycle(self, cycle: int) -> int:
        """Simulated time (ns) at the end of control cycle ``cycle``."""
        return self.start_ns + cycle * self.cycle_ns

    def stamp_ns(self, snap) -> int:
        """The stamp of a snapshot: its simulated time, ROS time now, or its wall-clock time."""
        if self.mode == 'simulated':
            return self.of_cycle(snap.cycle)
        return self._ros_clock.now().nanoseconds if self.mode == 'ros' else snap.stamp_ns

    def now_ns(self) -> int:
        """Now: the simulated time of the last cycle, ROS time, or the wall clock."""
        if self.mode == 'simulated':
            cycle = self._cycle_source() if self._cycle_source is not None else self._cycle
            return self.of_cycle(cycle)
        return self._ros_clock.now().nanoseconds if self.mode == 'ros' else time.time_ns()

    def now_msg(self) -> TimeMsg:
        return stamp_msg(self.now_ns())

    def tick(self, snap) -> None:
        """After each control cycle: advance simulated time and publish it."""
        self._cycle = snap.cycle
        if self.pub_clock is not None:
            self.pub_clock.publish(Clock(clock=stamp_msg(self.of_cycle(snap.cycle))))
            self.published += 1
