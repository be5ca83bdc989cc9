"""A scripted program on the 6-axis arm, two arms side by side, the per-kind table through ROS."""

import math
import threading
import time

import numpy as np
import pytest

from act_interface.demo import run_program
from act_interface.robot_config import available_configs
from act_interface_msgs.msg import ReturnId
from ros_helpers import NodeUnderTest, carpos, hg, pose_of
from sensor_msgs.msg import JointState

pytestmark = pytest.mark.ros


def test_demo_program_ends_where_it_should():
    n = NodeUnderTest('articulated_6axis', '/prog', time_scale=4.0)
    try:
        states = []
        sub = n.client.node.create_subscription(JointState, '/prog/joint_states',
                                                lambda m: states.append(m), 100)
        summary = run_program(n.client, log=lambda *_: None)
        assert summary['failures'] == []
        assert summary['moves'] >= 12
        assert summary['worst_pos_error_mm'] <= 0.5
        assert summary['worst_rot_error_deg'] <= 0.1
        # On joint_states (SI), the arm is back home.
        time.sleep(0.3)
        home = np.radians(n.ok('getHome').joint_point)
        last = states[-1]
        np.testing.assert_allclose(last.position[:6], home, atol=math.radians(0.1))
        n.client.node.destroy_subscription(sub)
    finally:
        n.close()


def test_two_arms_in_two_namespaces_at_once():
    a1 = NodeUnderTest('articulated_6axis', '/arm1', time_scale=4.0)
    a2 = NodeUnderTest('scara_4axis', '/arm2', time_scale=4.0)
    try:
        names = dict(a1.client.node.get_service_names_and_types())
        assert '/arm1/servo_on' in names and '/arm2/servo_on' in names
        results = {}

        def program(arm, key, target):
            arm.ok('servoON')
            arm.ok('setSpeedJoint', spd_ratio=50)
            res = arm.client.move('movePTPJointAbs', joint_points=target)
            results[key] = res.return_id.id

        t1 = threading.Thread(target=program, args=(a1, 1, [30.0, 10.0, 0.0, 0.0, 60.0, 0.0]))
        t2 = threading.Thread(target=program, args=(a2, 2, [20.0, 40.0, -50.0, 90.0]))
        t1.start(), t2.start()
        t1.join(60), t2.join(60)
        assert results == {1: ReturnId.OK, 2: ReturnId.OK}
        np.testing.assert_allclose(a1.joints(), [30.0, 10.0, 0.0, 0.0, 60.0, 0.0], atol=0.01)
        np.testing.assert_allclose(a2.joints(), [20.0, 40.0, -50.0, 90.0], atol=0.01)
        assert a1.ok('getManipInfo').m_info.axis_num == 6
        assert a2.ok('getManipInfo').m_info.axis_num == 4
    finally:
        a1.close()
        a2.close()


def _rpy(R):
    from act_interface.geometry import matrix_to_rpy
    return [math.degrees(v) for v in matrix_to_rpy(R)]


@pytest.mark.parametrize('robot', available_configs())
def test_per_kind_table_through_ros(robot):
    n = NodeUnderTest(robot, '/kind', time_scale=6.0)
    try:
        n.reset()
        kind, axes = n.cfg.kind, n.cfg.axis_num
        p0, R0 = n.pose()
        for op in ('moveLinearCartesianAbs', 'moveLinearCartesianRel', 'movePTPCartesianAbs',
                   'movePTPCartesianRel'):
            cp = carpos(p0, _rpy(R0)) if op.endswith('Abs') else carpos((0, 0, 0))
            code, comment = n.code(op, car_point=cp)
            expected = ReturnId.NG if kind == 'cartesian' else ReturnId.OK
            assert code == expected, (op, comment)
        n.wait_idle()
        code, comment = n.code('moveCircularCartesianRel', car_point_r=carpos((10, 10, 0)),
                               car_point_t=carpos((0, 20, 0)))
        assert code == (ReturnId.NG if (kind, axes) == ('cartesian', 1) else ReturnId.OK), comment
        n.wait_idle()
        q0 = n.joints()
        n.ok('movePTPJointRel', joint_points=[5.0] * axes)
        n.wait_idle()
        np.testing.assert_allclose(n.joints() - q0, [5.0] * axes, atol=0.02)
    finally:
        n.close()
