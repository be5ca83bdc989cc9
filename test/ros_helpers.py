"""Helpers for tests that run ActNode in-process and talk to it over real DDS (loopback)."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
import rclpy
from rclpy.parameter import Parameter

from act_interface.codes import MOVING, PAUSED
from act_interface.geometry import matrix_to_rpy
from act_interface.ros.client import ActClient, carpos, hg, limits, pose_of
from act_interface.ros.node import ActNode
from act_interface_msgs.msg import CartesianSpeed

#: The upper bound of every wait of the tests (s). Generous: on a loaded machine the node, DDS
#: and the simulation are slow; a passing test waits for its condition, never this long.
WAIT_S = 60.0
#: The bound for a node started as a process (imports, PyBullet, discovery) to answer.
START_S = 120.0


def wait_until(predicate, timeout: float = WAIT_S, what='the condition', poll: float = 0.01):
    """Poll ``predicate()`` until it returns a true value; return that value.

    :param what: names the condition in the failure (a string, or a callable giving one:
        it can then say what was seen).
    :raises AssertionError: not true within ``timeout`` s.
    """
    t_end = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > t_end:
            raise AssertionError(f'{what() if callable(what) else what}: not within '
                                 f'{timeout:g} s')
        time.sleep(poll)


class NodeUnderTest:
    """An ActNode (own context, own executor thread) and an ActClient on the same graph.

    :param robot: config name (``None``: as the ``ros_args`` say, e.g. a params file).
    :param namespace: the arm's namespace.
    :param time_scale: simulated seconds per wall-clock second.
    :param ros_args: command-line arguments after ``--ros-args`` (``--params-file F``...).
    """

    def __init__(self, robot: str | None = 'articulated_6axis', namespace: str = '/arm',
                 time_scale: float = 4.0, ros_args=(), **params):
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, args=['act_node', '--ros-args', *ros_args] if ros_args
                   else None)
        overrides = [Parameter('time_scale', value=time_scale)]
        if robot is not None:
            overrides.append(Parameter('robot', value=robot))
        overrides += [Parameter(k, value=v) for k, v in params.items()]
        try:
            self.node = ActNode(context=self.ctx, namespace=namespace,
                                parameter_overrides=overrides)
        except BaseException:
            rclpy.try_shutdown(context=self.ctx)
            raise
        # The node's executor, as act_node runs it (its `executor` parameter, default events).
        self.spinner = self.node.spin()
        self.executor = self.spinner.executor
        self.client = ActClient(namespace, node_name='test_client', context=self.ctx)
        if not self.client.wait_for_node(timeout=WAIT_S):
            # the half-started node must go: left alive, it would answer the next test's
            # client in the same namespace (seen: a 6-axis node answering a 7-axis test)
            self.close()
            raise RuntimeError(f'node did not come up within {WAIT_S:g} s')
        self.namespace = namespace
        self.cfg = self.node.cfg

    # convenience --------------------------------------------------------------------------

    def call(self, name, **kw):
        kw.setdefault('timeout', WAIT_S)
        return self.client.call(name, **kw)

    def ok(self, name, **kw):
        res = self.call(name, **kw)
        assert res.return_id.id == 0, f'{name}: {res.return_id.id} {res.return_id.comment}'
        return res

    def code(self, name, **kw):
        res = self.call(name, **kw)
        return res.return_id.id, res.return_id.comment

    def wait_idle(self, timeout=2 * WAIT_S):
        return self.client.wait_idle(timeout=timeout)

    # waits on the node's own state (instead of wall-clock sleeps) ---------------------------

    def state(self) -> int:
        return self.ok('getState').state

    def wait_state(self, test, what: str, timeout: float = WAIT_S) -> int:
        """Poll getState until ``test(state)`` holds; returns that state."""
        seen = []

        def check():
            seen[:] = [self.state()]
            return test(seen[0])
        wait_until(check, timeout, lambda: f'{what} (last state 0x{seen[0]:x})', poll=0.02)
        return seen[0]

    def wait_sim(self, sim_s: float, timeout: float = WAIT_S) -> None:
        """Wait until the control loop has run ``sim_s`` simulated seconds more.

        A wall-clock sleep lets the arm brake, settle or stand still for a time that depends
        on the machine's load; this waits for the same simulated time on any machine.
        """
        cycle_s = self.cfg.cmd_cycle_ms / 1000.0
        end = self.node.core.snapshot().cycle + max(1, math.ceil(sim_s / cycle_s))
        wait_until(lambda: self.node.core.snapshot().cycle >= end, timeout,
                   f'{sim_s:g} s of simulated time')

    def wait_progress(self, fraction: float, timeout: float = WAIT_S) -> None:
        """Wait until the running motion has covered ``fraction`` (0..1) of its path."""
        def under_way():
            alarms = self.node.core.alarms
            if alarms:    # the motion ends aborted: say why at once, never wait it out
                raise AssertionError(f'waiting for a motion past {fraction:.0%} of its path: '
                                     + '; '.join(a.description for a in alarms.values()))
            snap = self.node.core.snapshot()
            return snap.state & MOVING and snap.progress >= fraction
        wait_until(under_way, timeout, f'a motion under way past {fraction:.0%} of its path')

    def wait_held(self, timeout: float = WAIT_S) -> int:
        """Wait until a paused motion has braked and holds (PAUSED set, MOVING clear)."""
        return self.wait_state(lambda st: st & PAUSED and not st & MOVING,
                               'paused and at rest', timeout)

    def joints(self):
        return np.array(self.ok('getFeedbackPosJoint').pos[:self.cfg.axis_num])

    def pose(self):
        return pose_of(self.ok('getFeedbackPosCartesian').pos)

    def reset(self):
        """Back to a known state: no alarm, servo on, default settings, at home, idle."""
        node = self.node
        node.core.release_estop()  # at once (no control cycle needed)
        self.call('stop')
        self.call('clearAlarms')
        # servoON is refused while the arm still brakes (a test may have left it braking
        # after a servoOFF mid-motion), or after an alarm raised meanwhile (a ros2_control
        # arm's feedback late on a loaded machine): again until the arm stands and it is
        # accepted.
        def servo_on() -> bool:
            self.call('clearAlarms')
            return self.call('servoON').return_id.id == 0
        wait_until(servo_on,
                   what=lambda: f'servoON accepted (state 0x{self.state():x}, alarms '
                                f'{[hex(a.code) for a in self.ok("getActiveAlarm").alarms]})',
                   poll=0.05)
        self.wait_idle()
        cfg = self.cfg
        units = node.units
        self.ok('setMaxSpeedJoint',
                speed=node.core.joints_from_si([j.max_speed for j in cfg.joints]))
        accel_time_s = max(joint.min_accel_time for joint in cfg.joints)
        self.ok('setMinAccelTimeJoint', acl_time=accel_time_s)
        self.ok('setAccelTimeJoint', acl_time=accel_time_s)
        speed_m_s, speed_rad_s = cfg.max_speed_cartesian
        self.ok('setMaxSpeedCartesian', speed=CartesianSpeed(translation=speed_m_s * units.length,
                                                             rotation=speed_rad_s * units.angle))
        self.ok('setMinAccelTimeCartesian', acl_time=cfg.min_accel_time_cartesian)
        self.ok('setAccelTimeCartesian', acl_time=cfg.min_accel_time_cartesian)
        # offsets may not put the standing arm outside the box (spec sec. 8): open the box
        # while the offsets go back to identity (whatever a test left), then set it
        wide = limits([(-1e6, 1e6)] * 3)
        self.call('setSoftLimitCartesian', x_limit=wide[0], y_limit=wide[1], z_limit=wide[2])
        self.ok('setBaseOffset', offset=hg([0, 0, 0]))
        self.ok('setControlPointOffset', offset=hg([0, 0, 0]))
        lim = np.array([[j.soft_lower, j.soft_upper] for j in cfg.joints])
        act = lim * np.array(units.joint_scales([j.kind for j in cfg.joints]))[:, None]
        self.ok('setSoftLimitJoint', soft_limit=limits(act))
        box = np.asarray(cfg.cart_soft_limits) * units.length
        x_limit, y_limit, z_limit = limits(box)
        self.ok('setSoftLimitCartesian', x_limit=x_limit, y_limit=y_limit, z_limit=z_limit)
        self.ok('setHome', joint_point=node.core.joints_from_si(cfg.home))
        self.ok('setSpeedJoint', spd_ratio=60)
        self.ok('setSpeedCartesian', spd_ratio=60)
        # at home, not only idle: a ros2_control arm's goHome can end in an alarm (its
        # controller not yet discovered on a loaded machine), leaving the arm where it was
        home = np.asarray(cfg.home)

        def at_home() -> bool:
            if not servo_on():
                return False
            self.ok('goHome')
            self.wait_idle()
            return bool(np.allclose(node.core.joints_to_si(self.joints()), home, atol=1e-4))
        wait_until(at_home, what=lambda: f'at home {list(home)} (joints {list(self.joints())})',
                   poll=0.05)

    def close(self):
        self.node.end_goals()  # as act_node does: goals in flight answered before the executor
        self.client.close()
        self.node.stop_control_loop()
        self.spinner.stop(timeout=5.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


def arm_fixture(robot: str, namespace: str, **params):
    """A module-scoped fixture: one :class:`NodeUnderTest` for the module's tests.

    ``arm = arm_fixture('articulated_6axis', '/t6', time_scale=4.0)`` in a test module; the
    ``fresh_arm`` fixture of conftest.py gives it to a test reset to a known state.
    """
    @pytest.fixture(scope='module')
    def arm():
        n = NodeUnderTest(robot, namespace, **params)
        yield n
        n.close()
    return arm


def wait_future(future, timeout: float = WAIT_S):
    """The result of an rclpy future (service, goal, result), waiting at most ``timeout`` s."""
    t_end = time.monotonic() + timeout
    while not future.done():
        if time.monotonic() > t_end:
            raise TimeoutError(f'no answer over DDS within {timeout:g} s')
        time.sleep(0.002)
    return future.result()


def rpy_deg(R) -> list[float]:
    """Roll, pitch, yaw in degrees of a rotation matrix (as the ACT messages take them)."""
    return [math.degrees(v) for v in matrix_to_rpy(R)]


__all__ = ['START_S', 'WAIT_S', 'NodeUnderTest', 'arm_fixture', 'carpos', 'hg', 'limits',
           'pose_of', 'rpy_deg', 'wait_future', 'wait_until']
