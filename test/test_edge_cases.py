"""The spec's edge cases through the node (spec section 8).

- the 2-axis robot's circle against the Cartesian box with a base offset (refused before
  anything moves, no alarm 0x5 mid-path), a PTP joint line leaving the box;
- setBaseOffset / setControlPointOffset refused when the standing arm would leave the box, in
  the message form of setSoftLimitCartesian;
- relative rotations: the ignored components change nothing (SCARA, 5-axis, Cartesian robots);
- ignored fields are ignored whatever they hold (NaN, inf, any struct_flag bits);
- the arm-frame helper of ActClient on the 2-axis robot.
"""

import math

import numpy as np
import pytest
from ros_helpers import NodeUnderTest, carpos, hg, limits, rpy_deg

from act_interface import geometry
from act_interface.ros.client import arm_frame_pose
from act_interface_msgs.msg import CarPosWithElbow, HgMatrix, ReturnId

pytestmark = pytest.mark.ros
OK, VALUE_ERR = ReturnId.OK, ReturnId.VALUE_ERR


def node(robot, ns):
    @pytest.fixture(scope='module')
    def fixture():
        n = NodeUnderTest(robot, ns, time_scale=5.0)
        yield n
        n.close()
    return fixture


two = node('cartesian_2axis', '/e2')
three = node('cartesian_3axis', '/e3')
scara = node('scara_4axis', '/e4')
five = node('articulated_5axis', '/e5')
six = node('articulated_6axis', '/e6')


def ready(n):
    n.reset()
    return n


def raw_carpos(values, elbow=0.0, flag=0):
    return CarPosWithElbow(car_pos=HgMatrix(data=[float(v) for v in values]),
                           elbow=float(elbow), struct_flag=int(flag))


def rel(xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)):
    return carpos(xyz, rpy)


def box_of(n):
    r = n.ok('getSoftLimitCartesian')
    return [(lv.lower, lv.upper) for lv in (r.x_limit, r.y_limit, r.z_limit)]


def set_box(n, box):
    xl, yl, zl = limits(box)
    return n.code('setSoftLimitCartesian', x_limit=xl, y_limit=yl, z_limit=zl)


def yaw_deg(R):
    return math.degrees(math.atan2(R[1, 0], R[0, 0]))


# ----------------------------------------------------------------- the box

def test_2axis_circle_with_a_base_offset_is_checked_against_the_box(two):
    n = ready(two)
    n.ok('setBaseOffset', offset=hg([-100.0, 0.0, 0.0]))
    p, _ = n.pose()                       # robot frame: x = arm x + 100
    box = box_of(n)
    box[0] = (box[0][0], p[0] + 40.0)     # the arm stands inside, the circle's far side not
    assert set_box(n, box)[0] == OK
    q0 = n.joints()
    # arm frame: via (+60, +60), target (0, +120): the circle reaches x + 60 at the via point
    code, comment = n.code('moveCircularCartesianRel', car_point_r=rel((60.0, 60.0, 0.0)),
                           car_point_t=rel((0.0, 120.0, 0.0)))
    assert code == VALUE_ERR and 'circular path at' in comment and 'x =' in comment, comment
    assert not n.ok('getState').state & 0x06 and not n.ok('getActiveAlarm').alarms
    np.testing.assert_allclose(n.joints(), q0, atol=1e-3)
    # inside the box the same circle runs, and ends where the arm frame says
    box[0] = (box[0][0], p[0] + 70.0)
    assert set_box(n, box)[0] == OK
    a0, _ = n.client.arm_frame_pose()
    n.ok('moveCircularCartesianRel', car_point_r=rel((60.0, 60.0, 0.0)),
         car_point_t=rel((0.0, 120.0, 0.0)))
    n.wait_idle()
    a1, _ = n.client.arm_frame_pose()
    np.testing.assert_allclose(a1[:2] - a0[:2], [0.0, 120.0], atol=0.05)
    assert not n.ok('getActiveAlarm').alarms


def test_ptp_joint_line_leaving_the_box_is_refused(six):
    n = ready(six)
    p, _ = n.pose()
    box = box_of(n)
    box[0] = (p[0] - 50.0, p[0] + 50.0)
    assert set_box(n, box)[0] == OK
    q = n.joints()
    code, comment = n.code('movePTPJointRel', joint_points=[60.0, 0, 0, 0, 0, 0])
    assert code == VALUE_ERR and 'ptp path at' in comment and 'x =' in comment, comment
    np.testing.assert_allclose(n.joints(), q, atol=1e-3)
    n.ok('movePTPJointRel', joint_points=[2.0, 0, 0, 0, 0, 0])   # staying inside is fine
    n.wait_idle()


@pytest.mark.parametrize('which', ['6-axis base', '6-axis tool', '2-axis base'])
def test_offsets_that_put_the_standing_arm_outside_the_box_are_refused(which, two, six):
    n = ready(six if which.startswith('6') else two)
    before = list(n.ok('getBaseOffset').offset.data)
    if which == '6-axis base':
        code, comment = n.code('setBaseOffset', offset=hg([2000.0, 0.0, 0.0]))
        what = 'base offset'
    elif which == '6-axis tool':
        code, comment = n.code('setControlPointOffset', offset=hg([0.0, 0.0, 3000.0]))
        what = 'control point offset'
    else:
        code, comment = n.code('setBaseOffset', offset=hg([50.0, 20.0, 0.0], (0, 0, 90)))
        what = 'base offset'
    assert code == VALUE_ERR, comment
    assert comment.startswith('the control point is at ') and f'with this {what}' in comment
    assert 'move it inside first' in comment and 'setSoftLimitCartesian' in comment
    assert list(n.ok('getBaseOffset').offset.data) == before
    assert not n.ok('getActiveAlarm').alarms
    # the same form as setSoftLimitCartesian's refusal
    p, _ = n.pose()
    box = box_of(n)
    box[0] = (p[0] + 10.0, p[0] + 20.0)
    code, comment2 = set_box(n, box)
    assert code == VALUE_ERR and comment2.startswith('the control point is at x = ')
    assert 'move it inside first' in comment2


# ----------------------------------------------------------------- relative rotations

def test_scara_relative_rotations_about_x_and_y_change_nothing(scara):
    n = ready(scara)
    p0, R0 = n.pose()
    for name, kw in (('moveLinearCartesianRel', {'car_point': rel((0, 10.0, 0), (20, 0, 0))}),
                     ('movePTPCartesianRel', {'car_point': rel((0, -10.0, 0), (0, 30, 0))}),
                     ('moveCircularCartesianRel', {'car_point_r': rel((5.0, 5.0, 0), (0, 30, 0)),
                                                   'car_point_t': rel((0, 10.0, 0), (0, 30, 0))})):
        n.ok(name, **kw)
        n.wait_idle()
        _, R = n.pose()
        assert abs(yaw_deg(R) - yaw_deg(R0)) < 1e-3, (name, yaw_deg(R), yaw_deg(R0))
    # with a yaw: the twist about Z of the whole rotation (spec sec. 9, swing-twist): roll and
    # pitch together turn about Z by -2 atan(tan(b/2) tan(a/2))
    n.ok('moveLinearCartesianRel', car_point=rel((0, 0, 0), (20, 10, 15)))
    n.wait_idle()
    _, R = n.pose()
    twist = 15.0 - 2 * math.degrees(math.atan(math.tan(math.radians(5)) *
                                              math.tan(math.radians(10))))
    assert yaw_deg(R) - yaw_deg(R0) == pytest.approx(twist, abs=1e-3)
    p, _ = n.pose()
    np.testing.assert_allclose(p, p0 + [0, 10.0, 0], atol=1e-3)


def test_5axis_relative_roll_changes_nothing_pitch_and_yaw_do(five):
    n = ready(five)
    p0, R0 = n.pose()
    n.ok('moveLinearCartesianRel', car_point=rel((0, 0, 0), (25, 0, 0)))
    n.wait_idle()
    p, R = n.pose()
    np.testing.assert_allclose(R[:, 0], R0[:, 0], atol=1e-4)   # measured: 0.006 deg
    np.testing.assert_allclose(p, p0, atol=1e-3)
    # the decomposition R_rel = Rz Ry Rx: the tool X goes where Rz Ry send it
    n.ok('moveLinearCartesianRel', car_point=rel((0, 0, 0), (25, 10, -15)))
    n.wait_idle()
    _, R = n.pose()
    want = geometry.rot_z(math.radians(-15)) @ geometry.rot_y(math.radians(10)) @ R0[:, 0]
    np.testing.assert_allclose(R[:, 0], want, atol=1e-4)


def test_5axis_worked_example_of_the_ignored_roll(five):
    """README's worked example: at home the tool points down, X along -X (rpy (180, 0, 180));
    rpy (150, 0, 180) has the same tool X: the arm stands; rpy (180, 20, 180) tilts X by
    20 deg: X = Rz(180 deg) Ry(20 deg) e_x."""
    n = ready(five)
    p0, R0 = n.pose()
    np.testing.assert_allclose(R0[:, 0], [-1.0, 0.0, 0.0], atol=1e-4)
    np.testing.assert_allclose(R0[:, 2], [0.0, 0.0, -1.0], atol=1e-4)
    q0 = n.joints()
    n.ok('movePTPCartesianAbs', car_point=carpos(p0, (150.0, 0.0, 180.0)))
    n.wait_idle()
    np.testing.assert_allclose(n.joints(), q0, atol=0.01)     # the 30 deg roll: not applied
    n.ok('movePTPCartesianAbs', car_point=carpos(p0, (180.0, 20.0, 180.0)))
    n.wait_idle()
    p, R = n.pose()
    want = geometry.rot_z(math.pi) @ geometry.rot_y(math.radians(20.0)) @ [1.0, 0.0, 0.0]
    np.testing.assert_allclose(R[:, 0], want, atol=1e-4)
    assert math.degrees(math.asin(abs(R[2, 0]))) == pytest.approx(20.0, abs=0.01)
    np.testing.assert_allclose(p, p0, atol=1e-3)


@pytest.mark.parametrize('robot', ['2', '3'])
def test_cartesian_robots_ignore_relative_rotations(robot, two, three):
    n = ready(two if robot == '2' else three)
    p0, R0 = n.pose()
    n.ok('moveCircularCartesianRel', car_point_r=rel((5.0, 5.0, 0), (30, 20, 10)),
         car_point_t=rel((0, 10.0, 0), (30, 20, 10)))
    n.wait_idle()
    p, R = n.pose()
    np.testing.assert_allclose(R, R0, atol=1e-9)
    np.testing.assert_allclose(p, p0 + [0, 10.0, 0], atol=0.05)


# ----------------------------------------------------------------- ignored fields

@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf])
def test_ignored_fields_are_ignored_whatever_they_hold(bad, two, three, five, six):
    # elbow on 5- and 6-axis arms
    for n in (ready(five), ready(six)):
        p, R = n.pose()
        cp = carpos((0, 5.0, 0))
        cp.elbow = bad
        n.ok('moveLinearCartesianRel', car_point=cp)
        n.wait_idle()
        cp = carpos(p, rpy_deg(R))
        cp.elbow = bad
        n.ok('movePTPCartesianAbs', car_point=cp)
        n.wait_idle()
    # z and rotations of 2-axis circles, rotations on the 3-axis robot, any struct_flag bits
    for n, ignored in ((ready(two), (0, 1, 2, 4, 5, 6, 8, 9, 10, 11)),
                       (ready(three), (0, 1, 2, 4, 5, 6, 8, 9, 10))):
        q0 = n.joints()
        via, tgt = list(rel((5.0, 5.0, 0)).car_pos.data), list(rel((0, 10.0, 0)).car_pos.data)
        for i in ignored:
            via[i] = tgt[i] = bad
        n.ok('moveCircularCartesianRel', car_point_r=raw_carpos(via, bad, 0xFFFFFFFF),
             car_point_t=raw_carpos(tgt, bad, 0xFFFFFFFF))
        n.wait_idle()
        np.testing.assert_allclose(n.joints()[:2] - q0[:2], [0.0, 10.0], atol=0.05)
    # a used field is not ignored
    n = ready(three)
    via = list(rel((5.0, 5.0, 0)).car_pos.data)
    via[3] = bad
    code, comment = n.code('moveCircularCartesianRel', car_point_r=raw_carpos(via),
                           car_point_t=rel((0, 10.0, 0)))
    assert code == VALUE_ERR and 'car_point_r' in comment


def test_arm_frame_helper_of_the_2axis_robot(two):
    n = ready(two)
    n.ok('setBaseOffset', offset=hg([-100.0, 30.0, 0.0]))
    p_robot, R_robot = n.pose()
    a, Ra = n.client.arm_frame_pose()
    np.testing.assert_allclose(a, p_robot + [-100.0, 30.0, 0.0], atol=1e-3)
    # J1 = X, J2 = Y of the arm frame: the joints are the arm-frame x, y less the home offset
    q = n.joints()
    n.ok('movePTPJointRel', joint_points=[10.0, -20.0])
    n.wait_idle()
    a2, _ = n.client.arm_frame_pose()
    np.testing.assert_allclose(a2 - a, [10.0, -20.0, 0.0], atol=0.05)
    np.testing.assert_allclose(n.joints() - q, [10.0, -20.0], atol=0.05)
    # the pure function with a tool offset: robot_in_base @ feedback @ inv(tool)
    tool = geometry.transform(geometry.rot_x(0.3), [0.0, 0.0, 40.0])
    T = geometry.transform(R_robot, p_robot)
    rib = geometry.transform(np.eye(3), [-100.0, 30.0, 0.0])
    np.testing.assert_allclose(arm_frame_pose(T, rib, tool) @ tool, rib @ T, atol=1e-9)
