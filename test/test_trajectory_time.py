"""One time base (the node's clock) for header.stamp, every published stamp and every time of
the trajectory controller, through real ROS 2: wall clock (time_scale 1), simulated time
(time_scale 4, the node and a client on use_sim_time), and ROS time from someone else's
/clock (the node on use_sim_time at time_scale 1, the test publishing /clock).

A goal stamped ``now + 2 s`` of the client's clock, its first point 0.5 s after the stamp:
the feedback says the trajectory's time 0 is that stamp (``header.stamp - time_from_start``
of every feedback message, on the node's clock), and the arm is at the first point when
joint_states (stamped on the same clock) says the stamp + 0.5 s has come.
"""

import threading
import time

import numpy as np
import pytest
import rclpy
from action_msgs.msg import GoalStatus
from builtin_interfaces.msg import Time as TimeMsg
from control_msgs.action import FollowJointTrajectory
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from ros_helpers import NodeUnderTest, wait_until
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectoryPoint

from act_interface.ros.actions import ReliableActionClient
from act_interface.tools.trajectory_cmd import result_of, send_goal

pytestmark = pytest.mark.ros


def _ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def _msg(ns: int) -> TimeMsg:
    return TimeMsg(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def _goal(q0, names, stamp_ns):
    """Two points: the first 0.5 s after the stamp, 0.15 rad away on J1 and J3."""
    q1 = np.array(q0) + np.array([0.15, 0.0, 0.15, 0.0, 0.0, 0.0])
    g = FollowJointTrajectory.Goal()
    g.trajectory.header.stamp = _msg(stamp_ns)
    g.trajectory.joint_names = list(names)
    for t, q in ((0.5, q1), (1.5, q1 + 0.05)):
        p = JointTrajectoryPoint(positions=[float(v) for v in q], velocities=[0.0] * 6)
        p.time_from_start.sec, p.time_from_start.nanosec = int(t), int(round(t % 1 * 1e9))
        g.trajectory.points.append(p)
    return g, q1


class Client:
    """A client node with its own clock (``use_sim_time`` or not) on the test's context."""

    def __init__(self, n: NodeUnderTest, use_sim_time: bool):
        self.node = rclpy.create_node(
            'time_client', context=n.ctx,
            parameter_overrides=[Parameter('use_sim_time', value=use_sim_time)])
        self.executor = SingleThreadedExecutor(context=n.ctx)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()
        self.fjt = ReliableActionClient(self.node, FollowJointTrajectory,
                                        f'{n.namespace}/follow_joint_trajectory')
        assert self.fjt.wait_for_server(timeout_sec=20.0)
        self.js = []
        self._lock = threading.Lock()
        self.sub = self.node.create_subscription(JointState, f'{n.namespace}/joint_states',
                                                 self._on_js, QoSProfile(depth=2000))

    def _on_js(self, msg):
        with self._lock:
            self.js.append((_ns(msg.header.stamp), np.array(msg.position[:6])))

    def now_ns(self) -> int:
        return self.node.get_clock().now().nanoseconds

    def close(self):
        self.executor.shutdown()
        self.thread.join(timeout=5.0)
        self.fjt.destroy()
        self.node.destroy_node()


def _stamped_goal_runs_on_the_node_clock(n: NodeUnderTest, client: Client, exact: bool):
    """``exact``: simulated time, where the control loop's time is the clock: the stamp must
    be the trajectory's time 0 within a cycle or so all along.  On the wall clock (or ROS time
    paced by it) the loop keeps its own pace."""
    wait_until(lambda: client.now_ns() > 0, what='the client\'s clock running')
    q0 = n.node.core.executor.end_state().q
    stamp = client.now_ns() + 2_000_000_000
    goal, q1 = _goal(q0, n.cfg.joint_names, stamp)
    origins = []

    def on_feedback(msg):
        fb = msg.feedback
        t = fb.desired.time_from_start
        origins.append(_ns(fb.header.stamp) - (t.sec * 1_000_000_000 + t.nanosec))
    gh = send_goal(client.fjt, goal, on_feedback)
    assert gh.accepted
    res = result_of(gh, 60.0)
    assert res.status == GoalStatus.STATUS_SUCCEEDED, res.result.error_string
    cycle_ns = n.cfg.cmd_cycle_ms * 1_000_000
    # the trajectory's time 0 is the stamp, on the node's clock: within a cycle or two
    # (feedback is stamped after the cycle it reports)
    off = np.array(origins) - stamp
    assert len(off) > 5, off
    if exact:
        assert np.all(np.abs(off) <= 3 * cycle_ns), off / 1e6
        # the arm at the first point when the node's clock says stamp + 0.5 s
        with client._lock:
            js = list(client.js)
        at = min(js, key=lambda r: abs(r[0] - (stamp + 500_000_000)))
        assert abs(at[0] - (stamp + 500_000_000)) <= 2 * cycle_ns
        np.testing.assert_allclose(at[1], q1, atol=2e-3)
    else:
        # the loop keeps its own pace: on a loaded machine it falls behind the clock as the
        # goal runs (an overloaded real-time loop; /diagnostics reports it), so only the
        # takeover is compared: the first feedback, within a second (a wrong clock is off by
        # the difference of two clocks: seconds at least, here decades)
        assert abs(off[0]) <= 1_000_000_000, off[:5] / 1e6
    return off


def test_wall_clock_time_scale_1():
    n = NodeUnderTest('articulated_6axis', '/fjt_wall', time_scale=1.0)
    client = None
    try:
        assert n.node.clock.mode == 'wall'
        n.reset()
        client = Client(n, use_sim_time=False)
        off = _stamped_goal_runs_on_the_node_clock(n, client, exact=False)
        print(f'\nwall clock: trajectory origin - stamp {off.mean() / 1e6:.2f} ms mean')
    finally:
        if client:
            client.close()
        n.close()


def test_scaled_time_a_client_and_the_node_on_use_sim_time():
    """time_scale 4: the node's time is its simulated time (on /clock); the client and the
    node itself on use_sim_time follow it.  The stamp now + 2 s is 0.5 s of wall clock."""
    n = NodeUnderTest('articulated_6axis', '/fjt_scaled', time_scale=4.0, use_sim_time=True)
    client = None
    try:
        assert n.node.clock.mode == 'simulated'
        n.reset()
        client = Client(n, use_sim_time=True)
        wall0 = time.monotonic()
        off = _stamped_goal_runs_on_the_node_clock(n, client, exact=True)
        wall = time.monotonic() - wall0
        print(f'\nscaled x4: trajectory origin - stamp {off.mean() / 1e6:.2f} ms mean, the '
              f'goal took {wall:.2f} s of wall clock')
        # the node's own rclpy clock (use_sim_time) follows its /clock too
        sim_now, node_now = n.node.clock.now_ns(), n.node.get_clock().now().nanoseconds
        assert abs(node_now - sim_now) < 200_000_000
    finally:
        if client:
            client.close()
        n.close()


def test_ros_time_from_someone_elses_clock():
    """The node at time_scale 1 with use_sim_time: its clock is the /clock the test
    publishes (a simulator's), here 1000 s of ROS time advancing with the wall clock."""
    n = NodeUnderTest('articulated_6axis', '/fjt_rostime', time_scale=1.0, use_sim_time=True)
    client, clock_node, stop = None, None, threading.Event()
    try:
        assert n.node.clock.mode == 'ros'
        clock_node = rclpy.create_node('sim_clock', context=n.ctx)
        pub = clock_node.create_publisher(Clock, '/clock', 10)
        base, wall0 = 1_000_000_000_000, time.monotonic_ns()

        def tick():
            while not stop.is_set():
                pub.publish(Clock(clock=_msg(base + time.monotonic_ns() - wall0)))
                time.sleep(0.002)
        threading.Thread(target=tick, daemon=True).start()
        wait_until(lambda: abs(n.node.clock.now_ns() - base) < 100_000_000_000,
                   what='the node on the test\'s /clock')
        n.reset()
        client = Client(n, use_sim_time=True)
        off = _stamped_goal_runs_on_the_node_clock(n, client, exact=False)
        print(f'\nROS time: trajectory origin - stamp {off.mean() / 1e6:.2f} ms mean')
        # every stamp on that clock: joint_states near 1000 s, not the wall clock's date
        assert abs(client.js[-1][0] - base) < 100_000_000_000
    finally:
        stop.set()
        if client:
            client.close()
        if clock_node:
            clock_node.destroy_node()
        n.close()


@pytest.mark.parametrize('catch_up_s', [30.0, 0.5])
def test_a_stall_is_caught_up_within_max_catch_up_s_else_dropped(catch_up_s):
    """On the wall clock the loop's cycles stay on the clock (as a trajectory controller samples
    by it): a 1.5 s stall (the core's lock held) is run back to back within ``max_catch_up_s``,
    and dropped beyond it (the cycles then stay that far behind the clock)."""
    n = NodeUnderTest('articulated_6axis', '/catch_up', time_scale=1.0,
                      max_catch_up_s=catch_up_s)
    try:
        core, node = n.node.core, n.node
        cycle_s = core.cycle_s

        def behind_s() -> float:    # how far the cycles run behind the wall clock since t0
            return (time.monotonic() - t0) - (core._cycle - c0) * cycle_s
        t0, c0 = time.monotonic(), core._cycle
        with core._lock:
            time.sleep(1.5)         # the stall itself (not a wait: nothing to wait for)
        if catch_up_s > 1.5:
            wait_until(lambda: behind_s() < 0.25, what=lambda: f'caught up ({behind_s():.3f} s)')
            assert node.loop_dropped_s == 0.0
        else:
            wait_until(lambda: node.loop_dropped_s >= 1.0, what='the stall dropped')
            assert behind_s() > 1.0
    finally:
        n.close()
