"""The node through real ROS 2 services and actions (DDS on loopback, client in the test).

For each of the 44 operations: a test of its effect and one of its error answers (for the
pure getters, which have no failure mode in the contract, the "error" test checks that they
keep answering OK with correct values while the robot is alarmed and servo-off).
"""

import math
import re

import numpy as np
import pytest
from ros_helpers import WAIT_S, arm_fixture, carpos, hg, rpy_deg, wait_future, wait_until

from act_interface.ros.operations import OPERATIONS
from act_interface_msgs.msg import CartesianSpeed, LimitValue, ReturnId, Status

pytestmark = pytest.mark.ros

OK, NG, STATUS_ERR, VALUE_ERR = (ReturnId.OK, ReturnId.NG, ReturnId.STATUS_ERR,
                                 ReturnId.VALUE_ERR)
NOT_SV_ON_ERR = ReturnId.NOT_SV_ON_ERR

arm = arm_fixture('articulated_6axis', '/t6', time_scale=4.0)


def _duration(comment: str) -> float:
    m = re.search(r'([0-9.]+) s\)', comment)
    assert m, comment
    return float(m.group(1))


# --- presence and types --------------------------------------------------------------------

def test_all_services_and_actions_present(a):
    def seen():  # discovery of every service (the graph of the client's node)
        names = dict(a.client.node.get_service_names_and_types())
        return names if all(f'{a.namespace}/{op.service}' in names for op in OPERATIONS) else {}
    names = wait_until(seen, what='every service in the graph')
    for op in OPERATIONS:
        full = f'{a.namespace}/{op.service}'
        assert names.get(full) == [op.srv_type], full
        if op.motion:
            assert f'{full}/_action/send_goal' in names, full


# --- common (9) ------------------------------------------------------------------------------

def test_servo_on_off(a):
    assert a.ok('getState').state & 0x01
    a.ok('servoOFF')
    assert not a.ok('getState').state & 0x01
    assert 'ignored' in a.ok('servoOFF').return_id.comment  # error path: already off
    code, comment = a.code('movePTPJointRel', joint_points=[5.0] + [0.0] * 5)
    assert code == NOT_SV_ON_ERR
    a.ok('servoON')


def test_servo_on_refused_while_alarmed_and_clear_alarms(a):
    a.node.core.emergency_stop()
    a.wait_sim(0.01)  # the control loop applies the press (a release before it is lost: core)
    alarms = a.ok('getActiveAlarm').alarms
    assert [al.code for al in alarms] == [0x1] and alarms[0].type == 0
    st = a.ok('getState').state
    assert st & 0x04 and not st & 0x01
    code, comment = a.code('servoON')
    assert code == STATUS_ERR and 'clearAlarms' in comment
    code, comment = a.code('clearAlarms')
    assert code == STATUS_ERR and 'release' in comment
    a.node.core.release_estop()  # at once
    a.ok('clearAlarms')
    assert list(a.ok('getActiveAlarm').alarms) == []
    a.ok('servoON')


def test_getters_answer_while_alarmed_and_servo_off(a):
    a.node.core.emergency_stop()
    a.wait_sim(0.01)
    for op in OPERATIONS:
        if op.idl.startswith('get'):
            res = a.call(op.idl)
            assert res.return_id.id == OK, (op.idl, res.return_id.comment)
    info = a.ok('getManipInfo').m_info
    assert (info.axis_num, info.is_gripper, info.cmd_cycle) == (6, True, a.cfg.cmd_cycle_ms)
    assert info.manufactur == a.cfg.manufacturer and info.type == a.cfg.type_name
    assert len(a.ok('getFeedbackPosJoint').pos) == 7  # 6 joints + the gripper
    a.node.core.release_estop()


def test_feedback_pos_joint_is_measured(a):
    target = [20.0, -10.0, 10.0, 0.0, 70.0, 15.0]
    a.ok('movePTPJointAbs', joint_points=target)
    a.wait_idle()
    a.wait_sim(0.4)  # settled (0.1 s of wall time at time_scale 4 before)
    pos = a.ok('getFeedbackPosJoint').pos
    np.testing.assert_allclose(pos[:6], target, atol=0.01)
    # The same measured values on joint_states, in rad.
    np.testing.assert_allclose(a.node.core.snapshot().q, np.radians(target), atol=2e-4)


def test_soft_limit_joint(a):
    lim = a.ok('getSoftLimitJoint').soft_limit
    assert len(lim) == 6
    new = [LimitValue(lower=lv.lower, upper=lv.upper) for lv in lim]
    new[1] = LimitValue(lower=-30.0, upper=30.0)
    a.ok('setSoftLimitJoint', soft_limit=new)
    assert a.ok('getSoftLimitJoint').soft_limit[1].upper == pytest.approx(30.0)
    code, comment = a.code('movePTPJointAbs', joint_points=[0, 40, 0, 0, 90, 0])
    assert code == VALUE_ERR and 'J2' in comment and '30' in comment
    code, comment = a.code('setSoftLimitJoint', soft_limit=new[:3])
    assert code == VALUE_ERR and '6 axes' in comment


def test_get_state_bits(a):
    a.ok('setSpeedJoint', spd_ratio=20)
    a.ok('movePTPJointRel', joint_points=[40.0, 0, 0, 0, 0, 0])
    a.wait_progress(0.01)
    assert a.ok('getState').state & 0x03 == 0x03
    a.ok('pause')
    a.wait_held()
    assert a.ok('getState').state & 0x10
    a.ok('stop')
    a.wait_idle()
    assert a.ok('getState').state == 0x01


# --- settings ---------------------------------------------------------------------------------

def test_base_offset(a):
    p0, _ = a.pose()
    a.ok('setBaseOffset', offset=hg([100.0, -50.0, 0.0]))
    np.testing.assert_allclose(a.ok('getBaseOffset').offset.data[3], 100.0)
    p1, _ = a.pose()
    np.testing.assert_allclose(p1, p0 - [100.0, -50.0, 0.0], atol=0.05)
    bad = hg([0, 0, 0])
    bad.data[0] = 2.0
    code, comment = a.code('setBaseOffset', offset=bad)
    assert code == VALUE_ERR and 'orthonormal' in comment


def test_control_point_offset(a):
    p0, R0 = a.pose()
    a.ok('setControlPointOffset', offset=hg([0.0, 0.0, 100.0]))
    p1, _ = a.pose()
    np.testing.assert_allclose(p1, p0 + 100.0 * R0[:, 2], atol=0.05)
    bad = hg([0, 0, 0])
    bad.data[3] = math.nan
    code, comment = a.code('setControlPointOffset', offset=bad)
    assert code == VALUE_ERR and 'finite' in comment


def test_max_speed_joint(a):
    v = list(a.ok('getMaxSpeedJoint').speed)
    assert len(v) == 6
    base = _duration(a.ok('movePTPJointRel', joint_points=[30.0, 0, 0, 0, 0, 0]).return_id.comment)
    a.wait_idle()
    a.ok('setMaxSpeedJoint', speed=[s / 4 for s in v])
    slow = _duration(a.ok('movePTPJointRel', joint_points=[-30.0, 0, 0, 0, 0, 0]).return_id.comment)
    assert slow > base * 1.5
    code, comment = a.code('setMaxSpeedJoint', speed=v[:2])
    assert code == VALUE_ERR
    code, comment = a.code('setMaxSpeedJoint', speed=[-1.0] * 6)
    assert code == VALUE_ERR and 'greater than 0' in comment


def test_max_speed_cartesian(a):
    sp = a.ok('getMaxSpeedCartesian').speed
    assert sp.translation > 0 and sp.rotation > 0
    a.ok('setSpeedCartesian', spd_ratio=100)
    base = _duration(a.ok('moveLinearCartesianRel',
                          car_point=carpos((0, 0, -150))).return_id.comment)
    a.wait_idle()
    a.ok('setMaxSpeedCartesian', speed=CartesianSpeed(translation=sp.translation / 5,
                                                      rotation=sp.rotation))
    slow = _duration(a.ok('moveLinearCartesianRel',
                          car_point=carpos((0, 0, 150))).return_id.comment)
    assert slow > base * 1.5
    code, comment = a.code('setMaxSpeedCartesian', speed=CartesianSpeed(translation=-5.0,
                                                                        rotation=10.0))
    assert code == VALUE_ERR


@pytest.mark.parametrize('which', ['Joint', 'Cartesian'])
def test_accel_times(a, which):
    t_min = a.ok(f'getMinAccelTime{which}').acl_time
    assert t_min > 0
    move = (('movePTPJointRel', {'joint_points': [20.0, 0, 0, 0, 0, 0]}) if which == 'Joint' else
            ('moveLinearCartesianRel', {'car_point': carpos((0, 0, -100))}))
    base = _duration(a.ok(move[0], **move[1]).return_id.comment)
    a.wait_idle()
    a.ok(f'setAccelTime{which}', acl_time=t_min * 4)
    slow = _duration(a.ok(move[0], **move[1]).return_id.comment)
    assert slow > base * 1.2
    code, comment = a.code(f'setAccelTime{which}', acl_time=t_min / 2)
    assert code == VALUE_ERR and f'setMinAccelTime{which}' in comment
    a.ok(f'setMinAccelTime{which}', acl_time=t_min * 2)
    assert a.ok(f'getMinAccelTime{which}').acl_time == pytest.approx(t_min * 2)
    code, comment = a.code(f'setMinAccelTime{which}', acl_time=t_min / 2)
    assert code == VALUE_ERR and 'minimum' in comment


@pytest.mark.parametrize('which', ['Joint', 'Cartesian'])
def test_speed_ratio(a, which):
    move = (('movePTPJointRel', {'joint_points': [20.0, 0, 0, 0, 0, 0]}) if which == 'Joint' else
            ('moveLinearCartesianRel', {'car_point': carpos((0, 0, -100))}))
    a.ok(f'setSpeed{which}', spd_ratio=100)
    fast = _duration(a.ok(move[0], **move[1]).return_id.comment)
    a.wait_idle()
    a.ok(f'setSpeed{which}', spd_ratio=10)
    slow = _duration(a.ok(move[0], **move[1]).return_id.comment)
    assert slow > fast * 2
    code, comment = a.code(f'setSpeed{which}', spd_ratio=101)
    assert code == VALUE_ERR and '100' in comment
    a.stop_all = a.call('stop')
    a.wait_idle()
    a.ok(f'setSpeed{which}', spd_ratio=0)
    code, comment = a.code(move[0], **move[1])
    assert code == STATUS_ERR and f'setSpeed{which}' in comment


def test_soft_limit_cartesian(a):
    p0, _ = a.pose()
    box = a.ok('getSoftLimitCartesian')
    a.ok('setSoftLimitCartesian', x_limit=box.x_limit, y_limit=box.y_limit,
         z_limit=LimitValue(lower=p0[2] - 30.0, upper=box.z_limit.upper))
    assert a.ok('getSoftLimitCartesian').z_limit.lower == pytest.approx(p0[2] - 30.0)
    code, comment = a.code('moveLinearCartesianRel', car_point=carpos((0, 0, -60)))
    assert code == VALUE_ERR and 'z' in comment
    a.ok('moveLinearCartesianRel', car_point=carpos((0, 0, -20)))
    code, comment = a.code('setSoftLimitCartesian', x_limit=LimitValue(lower=10.0, upper=-10.0),
                           y_limit=box.y_limit, z_limit=box.z_limit)
    assert code == VALUE_ERR


def test_home(a):
    home = list(a.ok('getHome').joint_point)
    assert len(home) == 6
    new = [15.0] + home[1:]
    a.ok('setHome', joint_point=new)
    np.testing.assert_allclose(a.ok('getHome').joint_point, new)
    a.ok('goHome')
    a.wait_idle()
    np.testing.assert_allclose(a.joints(), new, atol=0.01)
    code, comment = a.code('setHome', joint_point=[0, 0, 0, 0, 500, 0])
    assert code == VALUE_ERR and 'J5' in comment
    a.ok('servoOFF')
    code, _ = a.code('goHome')
    assert code == NOT_SV_ON_ERR


# --- motions -----------------------------------------------------------------------------------

def test_ptp_joint(a):
    target = [-20.0, 10.0, -10.0, 20.0, 80.0, -30.0]
    a.ok('movePTPJointAbs', joint_points=target)
    a.wait_idle()
    np.testing.assert_allclose(a.joints(), target, atol=0.01)
    a.ok('movePTPJointRel', joint_points=[5.0, 0, 0, 0, 0, 5.0])
    a.wait_idle()
    np.testing.assert_allclose(a.joints(), np.add(target, [5, 0, 0, 0, 0, 5]), atol=0.01)
    code, comment = a.code('movePTPJointAbs', joint_points=[0.0] * 5)
    assert code == VALUE_ERR and '6 axes' in comment
    code, comment = a.code('movePTPJointRel', joint_points=[0, 0, 0, 0, 400, 0])
    assert code == VALUE_ERR and 'soft limit' in comment


def test_ptp_cartesian(a):
    p0, R0 = a.pose()
    target = p0 + [40.0, 60.0, -80.0]
    a.ok('movePTPCartesianAbs', car_point=carpos(target, rpy_deg(R0)))
    a.wait_idle()
    p, R = a.pose()
    assert np.linalg.norm(p - target) < 0.5
    a.ok('movePTPCartesianRel', car_point=carpos((0, -60, 0)))
    a.wait_idle()
    p, R = a.pose()
    assert np.linalg.norm(p - (target + [0, -60, 0])) < 0.5
    bad = carpos(target, rpy_deg(R0))
    bad.car_pos.data[1] = 0.5
    code, comment = a.code('movePTPCartesianAbs', car_point=bad)
    assert code == VALUE_ERR and 'orthonormal' in comment
    code, comment = a.code('movePTPCartesianAbs', car_point=carpos((5000, 0, 300), rpy_deg(R0)))
    assert code == VALUE_ERR
    a.ok('setSpeedJoint', spd_ratio=0)
    code, comment = a.code('movePTPCartesianRel', car_point=carpos((0, 0, -10)))
    assert code == STATUS_ERR


def test_linear(a):
    p0, R0 = a.pose()
    target = p0 + [30.0, -100.0, -50.0]
    a.ok('moveLinearCartesianAbs', car_point=carpos(target, rpy_deg(R0)))
    a.wait_idle()
    p, R = a.pose()
    assert np.linalg.norm(p - target) < 0.5
    a.ok('moveLinearCartesianRel', car_point=carpos((0, 100, 0)))
    a.wait_idle()
    p, _ = a.pose()
    assert np.linalg.norm(p - (target + [0, 100, 0])) < 0.5
    code, comment = a.code('moveLinearCartesianAbs', car_point=carpos((3000, 0, 200), rpy_deg(R0)))
    assert code == VALUE_ERR
    nan = carpos((0, 0, 10))
    nan.car_pos.data[11] = math.nan
    code, comment = a.code('moveLinearCartesianRel', car_point=nan)
    assert code == VALUE_ERR and 'finite' in comment


def test_circular(a):
    p0, R0 = a.pose()
    a.ok('moveCircularCartesianRel', car_point_r=carpos((50, 50, 0)),
         car_point_t=carpos((0, 100, 0)))
    a.wait_idle()
    p, _ = a.pose()
    assert np.linalg.norm(p - (p0 + [0, 100, 0])) < 0.5
    via, tgt = p + [60.0, -50.0, 0.0], p + [0.0, -100.0, 0.0]
    a.ok('moveCircularCartesianAbs', car_point_r=carpos(via, rpy_deg(R0)),
         car_point_t=carpos(tgt, rpy_deg(R0)))
    a.wait_idle()
    p2, _ = a.pose()
    assert np.linalg.norm(p2 - tgt) < 0.5
    code, comment = a.code('moveCircularCartesianRel', car_point_r=carpos((0, 50, 0)),
                           car_point_t=carpos((0, 100, 0)))  # collinear
    assert code == VALUE_ERR
    code, comment = a.code('moveCircularCartesianAbs', car_point_r=carpos(p2, rpy_deg(R0)),
                           car_point_t=carpos(p2, rpy_deg(R0)))  # coincident
    assert code == VALUE_ERR


def test_gripper(a):
    a.ok('closeGripper')
    a.wait_idle()
    assert a.ok('getFeedbackPosJoint').pos[-1] == pytest.approx(a.cfg.gripper.closed * 1000,
                                                                abs=0.2)
    a.ok('moveGripper', angle_ratio=50)
    a.wait_idle()
    half = 0.5 * (a.cfg.gripper.open + a.cfg.gripper.closed) * 1000
    assert a.ok('getFeedbackPosJoint').pos[-1] == pytest.approx(half, abs=0.2)
    a.ok('openGripper')
    a.wait_idle()
    assert a.ok('getFeedbackPosJoint').pos[-1] == pytest.approx(a.cfg.gripper.open * 1000,
                                                                abs=0.2)
    code, comment = a.code('moveGripper', angle_ratio=101)
    assert code == VALUE_ERR
    a.ok('servoOFF')
    for name in ('openGripper', 'closeGripper'):
        assert a.code(name)[0] == NOT_SV_ON_ERR


def test_pause_resume_stop_services(a):
    p0, R0 = a.pose()
    target = p0 + [0.0, -150.0, -100.0]
    a.ok('setSpeedCartesian', spd_ratio=10)
    assert 'ignored' in a.ok('pause').return_id.comment   # idle: ignored
    assert 'ignored' in a.ok('resume').return_id.comment  # not paused: ignored
    a.ok('moveLinearCartesianAbs', car_point=carpos(target, rpy_deg(R0)))
    a.ok('moveLinearCartesianRel', car_point=carpos((0, 0, 50)))
    a.wait_progress(0.05)
    a.ok('pause')
    a.wait_held()
    assert a.ok('getState').state & 0x10
    pa, _ = a.pose()
    a.wait_sim(1.2)  # held for 1.2 s of simulated time
    pb, _ = a.pose()
    assert np.linalg.norm(pb - pa) < 0.05  # holds
    # On the line from p0 to the target.
    d = (target - p0) / np.linalg.norm(target - p0)
    off = (pa - p0) - np.dot(pa - p0, d) * d
    assert np.linalg.norm(off) < 0.5
    a.ok('resume')
    a.wait_idle()
    p, _ = a.pose()
    assert np.linalg.norm(p - (target + [0, 0, 50])) < 0.5
    # stop: decelerates and discards the queue.
    a.ok('moveLinearCartesianRel', car_point=carpos((0, 150, 0)))
    a.ok('moveLinearCartesianRel', car_point=carpos((0, 0, 50)))
    a.wait_progress(0.05)  # part-way along the first line (150 mm)
    a.ok('stop')
    a.wait_idle()
    st = a.ok('getState')
    assert st.state == 0x01
    p_stop, _ = a.pose()
    assert 1.0 < p_stop[1] - (target[1]) < 149.0
    a.ok('servoOFF')
    assert 'ignored' in a.ok('stop').return_id.comment  # servo off: ignored


# --- actions ---------------------------------------------------------------------------------

def test_action_feedback_and_result(a):
    progress = []
    res = a.client.move('movePTPJointAbs', joint_points=[30.0, 0, 0, 0, 90, 0],
                        feedback=lambda m: progress.append(m.feedback.progress))
    assert res.return_id.id == OK
    assert progress and progress[-1] > 0.5 and progress == sorted(progress)
    res = a.client.move('movePTPJointAbs', joint_points=[0.0] * 3)
    assert res.return_id.id == VALUE_ERR


def test_action_cancel_stops_with_deceleration(a):
    a.ok('setSpeedJoint', spd_ratio=5)
    gh = a.client.send_motion('movePTPJointAbs', joint_points=[90.0, 0, 0, 0, 90, 0])
    assert gh.accepted
    wait_until(lambda: a.node.core.snapshot().q[0] > math.radians(3.0), what='J1 past 3 deg')
    wait_future(gh.cancel_goal_async())
    res = a.client.result(gh, WAIT_S)
    from action_msgs.msg import GoalStatus
    assert res.status == GoalStatus.STATUS_CANCELED
    assert 'cancel' in res.result.return_id.comment
    a.wait_idle()
    q = a.joints()
    assert 2.0 < q[0] < 88.0


# --- topics ------------------------------------------------------------------------------------

def test_topics_joint_states_status_pose(a):
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import JointState
    got = {'js': [], 'st': [], 'ps': []}
    node = a.client.node
    subs = [node.create_subscription(JointState, f'{a.namespace}/joint_states',
                                     lambda m: got['js'].append(m), 100),
            node.create_subscription(Status, f'{a.namespace}/status',
                                     lambda m: got['st'].append(m), 10),
            node.create_subscription(PoseStamped, f'{a.namespace}/tcp_pose',
                                     lambda m: got['ps'].append(m), 10)]
    # Until each topic has delivered (discovery of the new subscriptions comes first).
    wait_until(lambda: all(len(v) >= 3 for v in got.values()),
               what=lambda: f'3 messages on each topic (got {[len(v) for v in got.values()]})')
    # The subscriptions stay until the client closes: destroying them while the client's
    # executor spins races in rclpy (InvalidHandle in the spin thread).
    assert subs and got['js'] and got['st'] and got['ps']
    js = got['js'][-1]
    assert len(js.name) == 7 and len(js.position) == 7 and len(js.effort) == 7
    np.testing.assert_allclose(js.position[:6], np.radians(a.joints()), atol=1e-3)
    st = got['st'][-1]
    assert st.state & 0x01 and st.units == 'mm_deg' and len(st.joint_pos) == 6
    p, _ = a.pose()
    ps = got['ps'][-1].pose.position
    np.testing.assert_allclose([ps.x, ps.y, ps.z], p / 1000.0, atol=1e-4)  # SI on the topic


def test_parameters_read_only_and_bounds(a):
    from rclpy.parameter import Parameter
    res = a.node.set_parameters([Parameter('robot', value='scara_4axis')])
    assert not res[0].successful
    res = a.node.set_parameters([Parameter('status_rate_hz', value=-5.0)])
    assert not res[0].successful
    res = a.node.set_parameters([Parameter('status_rate_hz', value=10.0)])
    assert res[0].successful
