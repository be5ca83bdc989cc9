"""Helpers for tests that run ActNode in-process and talk to it over real DDS (loopback)."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
import rclpy
from rclpy.parameter import Parameter

from act_interface.geometry import matrix_to_rpy
from act_interface.ros.client import ActClient, carpos, hg, limits, pose_of
from act_interface.ros.node import ActNode
from act_interface_msgs.msg import CartesianSpeed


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
        if not self.client.wait_for_node(timeout=30.0):
            raise RuntimeError('node did not come up')
        self.namespace = namespace
        self.cfg = self.node.cfg

    # convenience --------------------------------------------------------------------------

    def call(self, name, **kw):
        return self.client.call(name, **kw)

    def ok(self, name, **kw):
        res = self.client.call(name, **kw)
        assert res.return_id.id == 0, f'{name}: {res.return_id.id} {res.return_id.comment}'
        return res

    def code(self, name, **kw):
        res = self.client.call(name, **kw)
        return res.return_id.id, res.return_id.comment

    def wait_idle(self, timeout=60.0):
        return self.client.wait_idle(timeout=timeout)

    def joints(self):
        return np.array(self.ok('getFeedbackPosJoint').pos[:self.cfg.axis_num])

    def pose(self):
        return pose_of(self.ok('getFeedbackPosCartesian').pos)

    def reset(self):
        """Back to a known state: no alarm, servo on, default settings, at home, idle."""
        node = self.node
        node.core.release_estop()
        time.sleep(0.05)
        self.call('stop')
        self.call('clearAlarms')
        self.call('servoON')
        self.wait_idle()
        cfg = self.cfg
        s = node.units
        self.ok('setMaxSpeedJoint',
                speed=node.core.joints_from_si([j.max_speed for j in cfg.joints]))
        t_j = max(j.min_accel_time for j in cfg.joints)
        self.ok('setMinAccelTimeJoint', acl_time=t_j)
        self.ok('setAccelTimeJoint', acl_time=t_j)
        v, w = cfg.max_speed_cartesian
        self.ok('setMaxSpeedCartesian', speed=CartesianSpeed(translation=v * s.length,
                                                             rotation=w * s.angle))
        self.ok('setMinAccelTimeCartesian', acl_time=cfg.min_accel_time_cartesian)
        self.ok('setAccelTimeCartesian', acl_time=cfg.min_accel_time_cartesian)
        # offsets may not put the standing arm outside the box (spec sec. 8): open the box
        # while the offsets go back to identity (whatever a test left), then set it
        wide = limits([(-1e6, 1e6)] * 3)
        self.call('setSoftLimitCartesian', x_limit=wide[0], y_limit=wide[1], z_limit=wide[2])
        self.ok('setBaseOffset', offset=hg([0, 0, 0]))
        self.ok('setControlPointOffset', offset=hg([0, 0, 0]))
        lim = np.array([[j.soft_lower, j.soft_upper] for j in cfg.joints])
        act = lim * np.array(s.joint_scales([j.kind for j in cfg.joints]))[:, None]
        self.ok('setSoftLimitJoint', soft_limit=limits(act))
        box = np.asarray(cfg.cartesian_soft_limits) * s.length
        xl, yl, zl = limits(box)
        self.ok('setSoftLimitCartesian', x_limit=xl, y_limit=yl, z_limit=zl)
        self.ok('setHome', joint_point=node.core.joints_from_si(cfg.home))
        self.ok('setSpeedJoint', spd_ratio=60)
        self.ok('setSpeedCartesian', spd_ratio=60)
        self.ok('goHome')
        self.wait_idle()

    def close(self):
        self.client.close()
        self.node.stop_control_loop()
        self.spinner.stop(timeout=5.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


def arm_fixture(robot: str, namespace: str, **params):
    """A module-scoped fixture: one :class:`NodeUnderTest` for the module's tests.

    ``arm = arm_fixture('articulated_6axis', '/t6', time_scale=4.0)`` in a test module; the
    ``a`` fixture of conftest.py gives it to a test reset to a known state.
    """
    @pytest.fixture(scope='module')
    def arm():
        n = NodeUnderTest(robot, namespace, **params)
        yield n
        n.close()
    return arm


def wait_future(future, timeout: float = 30.0):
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


__all__ = ['NodeUnderTest', 'arm_fixture', 'carpos', 'hg', 'limits', 'pose_of', 'rpy_deg',
           'wait_future']
