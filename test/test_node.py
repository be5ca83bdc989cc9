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

def test_all_services_and_actions_present(fresh_arm):
    def seen():  # discovery of every service (the graph of the client's node)
        names = dict(fresh_arm.client.node.get_service_names_and_types())
        wanted = [f'{fresh_arm.namespace}/{op.service}' for op in OPERATIONS]
        return names if all(name in names for name in wanted) else {}
    names = wait_until(seen, what='every service in the graph')
    for op in OPERATIONS:
        full = f'{fresh_arm.namespace}/{op.service}'
        assert names.get(full) == [op.srv_type], full
        if op.motion:
            assert f'{full}/_action/send_goal' in names, full


# --- common (9) ------------------------------------------------------------------------------

def test_servo_on_off(fresh_arm):
    assert fresh_arm.ok('getState').state & 0x01
    fresh_arm.ok('servoOFF')
    assert not fresh_arm.ok('getState').state & 0x01
    assert 'ignored' in fresh_arm.ok('servoOFF').return_id.comment  # error path: already off
    code, comment = fresh_arm.code('movePTPJointRel', joint_points=[5.0] + [0.0] * 5)
    assert code == NOT_SV_ON_ERR
    fresh_arm.ok('servoON')


def test_servo_on_refused_while_alarmed_and_clear_alarms(fresh_arm):
    fresh_arm.node.core.emergency_stop()
    # the control loop applies the press (a release before it is lost: core)
    fresh_arm.wait_sim(0.01)
    alarms = fresh_arm.ok('getActiveAlarm').alarms
    assert [al.code for al in alarms] == [0x1] and alarms[0].type == 0
    st = fresh_arm.ok('getState').state
    assert st & 0x04 and not st & 0x01
    code, comment = fresh_arm.code('servoON')
    assert code == STATUS_ERR and 'clearAlarms' in comment
    code, comment = fresh_arm.code('clearAlarms')
    assert code == STATUS_ERR and 'release' in comment
    fresh_arm.node.core.release_estop()  # at once
    fresh_arm.ok('clearAlarms')
    assert list(fresh_arm.ok('getActiveAlarm').alarms) == []
    fresh_arm.ok('servoON')


def test_getters_answer_while_alarmed_and_servo_off(fresh_arm):
    fresh_arm.node.core.emergency_stop()
    fresh_arm.wait_sim(0.01)
    for op in OPERATIONS:
        if op.idl.startswith('get'):
            res = fresh_arm.call(op.idl)
            assert res.return_id.id == OK, (op.idl, res.return_id.comment)
    info = fresh_arm.ok('getManipInfo').m_info
    assert (info.axis_num, info.is_gripper, info.cmd_cycle) == (6, True, fresh_arm.cfg.cmd_cycle_ms)
    assert info.manufactur == fresh_arm.cfg.manufacturer and info.type == fresh_arm.cfg.type_name
    assert len(fresh_arm.ok('getFeedbackPosJoint').pos) == 7  # 6 joints + the gripper
    fresh_arm.node.core.release_estop()


def test_feedback_pos_joint_is_measured(fresh_arm):
    target = [20.0, -10.0, 10.0, 0.0, 70.0, 15.0]
    fresh_arm.ok('movePTPJointAbs', joint_points=target)
    fresh_arm.wait_idle()
    fresh_arm.wait_sim(0.4)  # settled (0.1 s of wall time at time_scale 4 before)
    pos = fresh_arm.ok('getFeedbackPosJoint').pos
    np.testing.assert_allclose(pos[:6], target, atol=0.01)
    # The same measured values on joint_states, in rad.
    np.testing.assert_allclose(fresh_arm.node.core.snapshot().q, np.radians(target), atol=2e-4)


def test_soft_limit_joint(fresh_arm):
    lim = fresh_arm.ok('getSoftLimitJoint').soft_limit
    assert len(lim) == 6
    new = [LimitValue(lower=lv.lower, upper=lv.upper) for lv in lim]
    new[1] = LimitValue(lower=-30.0, upper=30.0)
    fresh_arm.ok('setSoftLimitJoint', soft_limit=new)
    assert fresh_arm.ok('getSoftLimitJoint').soft_limit[1].upper == pytest.approx(30.0)
    code, comment = fresh_arm.code('movePTPJointAbs', joint_points=[0, 40, 0, 0, 90, 0])
    assert code == VALUE_ERR and 'J2' in comment and '30' in comment
    code, comment = fresh_arm.code('setSoftLimitJoint', soft_limit=new[:3])
    assert code == VALUE_ERR and '6 axes' in comment


def test_get_state_bits(fresh_arm):
    fresh_arm.ok('setSpeedJoint', spd_ratio=20)
    fresh_arm.ok('movePTPJointRel', joint_points=[40.0, 0, 0, 0, 0, 0])
    fresh_arm.wait_progress(0.01)
    assert fresh_arm.ok('getState').state & 0x03 == 0x03
    fresh_arm.ok('pause')
    fresh_arm.wait_held()
    assert fresh_arm.ok('getState').state & 0x10
    fresh_arm.ok('stop')
    fresh_arm.wait_idle()
    assert fresh_arm.ok('getState').state == 0x01


# --- settings ---------------------------------------------------------------------------------

def test_base_offset(fresh_arm):
    p0, _ = fresh_arm.pose()
    fresh_arm.ok('setBaseOffset', offset=hg([100.0, -50.0, 0.0]))
    np.testing.assert_allclose(fresh_arm.ok('getBaseOffset').offset.data[3], 100.0)
    p1, _ = fresh_arm.pose()
    np.testing.assert_allclose(p1, p0 - [100.0, -50.0, 0.0], atol=0.05)
    bad = hg([0, 0, 0])
    bad.data[0] = 2.0
    code, comment = fresh_arm.code('setBaseOffset', offset=bad)
    assert code == VALUE_ERR and 'orthonormal' in comment


def test_control_point_offset(fresh_arm):
    p0, R0 = fresh_arm.pose()
    fresh_arm.ok('setControlPointOffset', offset=hg([0.0, 0.0, 100.0]))
    p1, _ = fresh_arm.pose()
    np.testing.assert_allclose(p1, p0 + 100.0 * R0[:, 2], atol=0.05)
    bad = hg([0, 0, 0])
    bad.data[3] = math.nan
    code, comment = fresh_arm.code('setControlPointOffset', offset=bad)
    assert code == VALUE_ERR and 'finite' in comment


def test_max_speed_joint(fresh_arm):
    v = list(fresh_arm.ok('getMaxSpeedJoint').speed)
    assert len(v) == 6
    base = _duration(fresh_arm.ok('movePTPJointRel',
                                  joint_points=[30.0, 0, 0, 0, 0, 0]).return_id.comment)
    fresh_arm.wait_idle()
    fresh_arm.ok('setMaxSpeedJoint', speed=[s / 4 for s in v])
    slow = _duration(fresh_arm.ok('movePTPJointRel',
                                  joint_points=[-30.0, 0, 0, 0, 0, 0]).return_id.comment)
    assert slow > base * 1.5
    code, comment = fresh_arm.code('setMaxSpeedJoint', speed=v[:2])
    assert code == VALUE_ERR
    code, comment = fresh_arm.code('setMaxSpeedJoint', speed=[-1.0] * 6)
    assert code == VALUE_ERR and 'greater than 0' in comment


def test_max_speed_cartesian(fresh_arm):
    sp = fresh_arm.ok('getMaxSpeedCartesian').speed
    assert sp.translation > 0 and sp.rotation > 0
    fresh_arm.ok('setSpeedCartesian', spd_ratio=100)
    base = _duration(fresh_arm.ok('moveLinearCartesianRel',
                          car_point=carpos((0, 0, -150))).return_id.comment)
    fresh_arm.wait_idle()
    fresh_arm.ok('setMaxSpeedCartesian', speed=CartesianSpeed(translation=sp.translation / 5,
                                                      rotation=sp.rotation))
    slow = _duration(fresh_arm.ok('moveLinearCartesianRel',
                          car_point=carpos((0, 0, 150))).return_id.comment)
    assert slow > base * 1.5
    code, comment = fresh_arm.code('setMaxSpeedCartesian', speed=CartesianSpeed(translation=-5.0,
                                                                        rotation=10.0))
    assert code == VALUE_ERR


@pytest.mark.parametrize('which', ['Joint', 'Cartesian'])
def test_accel_times(fresh_arm, which):
    t_min = fresh_arm.ok(f'getMinAccelTime{which}').acl_time
    assert t_min > 0
    move = (('movePTPJointRel', {'joint_points': [20.0, 0, 0, 0, 0, 0]}) if which == 'Joint' else
            ('moveLinearCartesianRel', {'car_point': carpos((0, 0, -100))}))
    base = _duration(fresh_arm.ok(move[0], **move[1]).return_id.comment)
    fresh_arm.wait_idle()
    fresh_arm.ok(f'setAccelTime{which}', acl_time=t_min * 4)
    slow = _duration(fresh_arm.ok(move[0], **move[1]).return_id.comment)
    assert slow > base * 1.2
    code, comment = fresh_arm.code(f'setAccelTime{which}', acl_time=t_min / 2)
    assert code == VALUE_ERR and f'setMinAccelTime{which}' in comment
    fresh_arm.ok(f'setMinAccelTime{which}', acl_time=t_min * 2)
    assert fresh_arm.ok(f'getMinAccelTime{which}').acl_time == pytest.approx(t_min * 2)
    code, comment = fresh_arm.code(f'setMinAccelTime{which}', acl_time=t_min / 2)
    assert code == VALUE_ERR and 'minimum' in comment


@pytest.mark.parametrize('which', ['Joint', 'Cartesian'])
def test_speed_ratio(fresh_arm, which):
    move = (('movePTPJointRel', {'joint_points': [20.0, 0, 0, 0, 0, 0]}) if which == 'Joint' else
            ('moveLinearCartesianRel', {'car_point': carpos((0, 0, -100))}))
    fresh_arm.ok(f'setSpeed{which}', spd_ratio=100)
    fast = _duration(fresh_arm.ok(move[0], **move[1]).return_id.comment)
    fresh_arm.wait_idle()
    fresh_arm.ok(f'setSpeed{which}', spd_ratio=10)
    slow = _duration(fresh_arm.ok(move[0], **move[1]).return_id.comment)
    assert slow > fast * 2
    code, comment = fresh_arm.code(f'setSpeed{which}', spd_ratio=101)
    assert code == VALUE_ERR and '100' in comment
    fresh_arm.stop_all = fresh_arm.call('stop')
    fresh_arm.wait_idle()
    fresh_arm.ok(f'setSpeed{which}', spd_ratio=0)
    code, comment = fresh_arm.code(move[0], **move[1])
    assert code == STATUS_ERR and f'setSpeed{which}' in comment


def test_soft_limit_cartesian(fresh_arm):
    p0, _ = fresh_arm.pose()
    box = fresh_arm.ok('getSoftLimitCartesian')
    fresh_arm.ok('setSoftLimitCartesian', x_limit=box.x_limit, y_limit=box.y_limit,
         z_limit=LimitValue(lower=p0[2] - 30.0, upper=box.z_limit.upper))
    assert fresh_arm.ok('getSoftLimitCartesian').z_limit.lower == pytest.approx(p0[2] - 30.0)
    code, comment = fresh_arm.code('moveLinearCartesianRel', car_point=carpos((0, 0, -60)))
    assert code == VALUE_ERR and 'z' in comment
    fresh_arm.ok('moveLinearCartesianRel', car_point=carpos((0, 0, -20)))
    code, comment = fresh_arm.code('setSoftLimitCartesian',
                                   x_limit=LimitValue(lower=10.0, upper=-10.0),
                                   y_limit=box.y_limit, z_limit=box.z_limit)
    assert code == VALUE_ERR


def test_home(fresh_arm):
    home = list(fresh_arm.ok('getHome').joint_point)
    assert len(home) == 6
    new = [15.0] + home[1:]
    fresh_arm.ok('setHome', joint_point=new)
    np.testing.assert_allclose(fresh_arm.ok('getHome').joint_point, new)
    fresh_arm.ok('goHome')
    fresh_arm.wait_idle()
    np.testing.assert_allclose(fresh_arm.joints(), new, atol=0.01)
    code, comment = fresh_arm.code('setHome', joint_point=[0, 0, 0, 0, 500, 0])
    assert code == VALUE_ERR and 'J5' in comment
    fresh_arm.ok('servoOFF')
    code, _ = fresh_arm.code('goHome')
    assert code == NOT_SV_ON_ERR


# --- motions -----------------------------------------------------------------------------------

def test_ptp_joint(fresh_arm):
    target = [-20.0, 10.0, -10.0, 20.0, 80.0, -30.0]
    fresh_arm.ok('movePTPJointAbs', joint_points=target)
    fresh_arm.wait_idle()
    np.testing.assert_allclose(fresh_arm.joints(), target, atol=0.01)
    fresh_arm.ok('movePTPJointRel', joint_points=[5.0, 0, 0, 0, 0, 5.0])
    fresh_arm.wait_idle()
    np.testing.assert_allclose(fresh_arm.joints(), np.add(target, [5, 0, 0, 0, 0, 5]), atol=0.01)
    code, comment = fresh_arm.code('movePTPJointAbs', joint_points=[0.0] * 5)
    assert code == VALUE_ERR and '6 axes' in comment
    code, comment = fresh_arm.code('movePTPJointRel', joint_points=[0, 0, 0, 0, 400, 0])
    assert code == VALUE_ERR and 'soft limit' in comment


def test_ptp_cartesian(fresh_arm):
    p0, R0 = fresh_arm.pose()
    target = p0 + [40.0, 60.0, -80.0]
    fresh_arm.ok('movePTPCartesianAbs', car_point=carpos(target, rpy_deg(R0)))
    fresh_arm.wait_idle()
    p, R = fresh_arm.pose()
    assert np.linalg.norm(p - target) < 0.5
    fresh_arm.ok('movePTPCartesianRel', car_point=carpos((0, -60, 0)))
    fresh_arm.wait_idle()
    p, R = fresh_arm.pose()
    assert np.linalg.norm(p - (target + [0, -60, 0])) < 0.5
    bad = carpos(target, rpy_deg(R0))
    bad.car_pos.data[1] = 0.5
    code, comment = fresh_arm.code('movePTPCartesianAbs', car_point=bad)
    assert code == VALUE_ERR and 'orthonormal' in comment
    code, comment = fresh_arm.code('movePTPCartesianAbs',
                                   car_point=carpos((5000, 0, 300), rpy_deg(R0)))
    assert code == VALUE_ERR
    fresh_arm.ok('setSpeedJoint', spd_ratio=0)
    code, comment = fresh_arm.code('movePTPCartesianRel', car_point=carpos((0, 0, -10)))
    assert code == STATUS_ERR


def test_linear(fresh_arm):
    p0, R0 = fresh_arm.pose()
    target = p0 + [30.0, -100.0, -50.0]
    fresh_arm.ok('moveLinearCartesianAbs', car_point=carpos(target, rpy_deg(R0)))
    fresh_arm.wait_idle()
    p, R = fresh_arm.pose()
    assert np.linalg.norm(p - target) < 0.5
    fresh_arm.ok('moveLinearCartesianRel', car_point=carpos((0, 100, 0)))
    fresh_arm.wait_idle()
    p, _ = fresh_arm.pose()
    assert np.linalg.norm(p - (target + [0, 100, 0])) < 0.5
    code, comment = fresh_arm.code('moveLinearCartesianAbs',
                                   car_point=carpos((3000, 0, 200), rpy_deg(R0)))
    assert code == VALUE_ERR
    nan = carpos((0, 0, 10))
    nan.car_pos.data[11] = math.nan
    code, comment = fresh_arm.code('moveLinearCartesianRel', car_point=nan)
    assert code == VALUE_ERR and 'finite' in comment


def test_circular(fresh_arm):
    p0, R0 = fresh_arm.pose()
    fresh_arm.ok('moveCircularCartesianRel', car_point_r=carpos((50, 50, 0)),
         car_point_t=carpos((0, 100, 0)))
    fresh_arm.wait_idle()
    p, _ = fresh_arm.pose()
    assert np.linalg.norm(p - (p0 + [0, 100, 0])) < 0.5
    via, tgt = p + [60.0, -50.0, 0.0], p + [0.0, -100.0, 0.0]
    fresh_arm.ok('moveCircularCartesianAbs', car_point_r=carpos(via, rpy_deg(R0)),
         car_point_t=carpos(tgt, rpy_deg(R0)))
    fresh_arm.wait_idle()
    p2, _ = fresh_arm.pose()
    assert np.linalg.norm(p2 - tgt) < 0.5
    code, comment = fresh_arm.code('moveCircularCartesianRel', car_point_r=carpos((0, 50, 0)),
                           car_point_t=carpos((0, 100, 0)))  # collinear
    assert code == VALUE_ERR
    code, comment = fresh_arm.code('moveCircularCartesianAbs', car_point_r=carpos(p2, rpy_deg(R0)),
                           car_point_t=carpos(p2, rpy_deg(R0)))  # coincident
    assert code == VALUE_ERR


def test_gripper(fresh_arm):
    fresh_arm.ok('closeGripper')
    fresh_arm.wait_idle()
    assert fresh_arm.ok('getFeedbackPosJoint').pos[-1] == pytest.approx(
        fresh_arm.cfg.gripper.closed * 1000, abs=0.2)
    fresh_arm.ok('moveGripper', angle_ratio=50)
    fresh_arm.wait_idle()
    half = 0.5 * (fresh_arm.cfg.gripper.open + fresh_arm.cfg.gripper.closed) * 1000
    assert fresh_arm.ok('getFeedbackPosJoint').pos[-1] == pytest.approx(half, abs=0.2)
    fresh_arm.ok('openGripper')
    fresh_arm.wait_idle()
    assert fresh_arm.ok('getFeedbackPosJoint').pos[-1] == pytest.approx(
        fresh_arm.cfg.gripper.open * 1000, abs=0.2)
    code, comment = fresh_arm.code('moveGripper', angle_ratio=101)
    assert code == VALUE_ERR
    fresh_arm.ok('servoOFF')
    for name in ('openGripper', 'closeGripper'):
        assert fresh_arm.code(name)[0] == NOT_SV_ON_ERR


def test_pause_resume_stop_services(fresh_arm):
    p0, R0 = fresh_arm.pose()
    target = p0 + [0.0, -150.0, -100.0]
    fresh_arm.ok('setSpeedCartesian', spd_ratio=10)
    assert 'ignored' in fresh_arm.ok('pause').return_id.comment   # idle: ignored
    assert 'ignored' in fresh_arm.ok('resume').return_id.comment  # not paused: ignored
    fresh_arm.ok('moveLinearCartesianAbs', car_point=carpos(target, rpy_deg(R0)))
    fresh_arm.ok('moveLinearCartesianRel', car_point=carpos((0, 0, 50)))
    fresh_arm.wait_progress(0.05)
    fresh_arm.ok('pause')
    fresh_arm.wait_held()
    assert fresh_arm.ok('getState').state & 0x10
    pa, _ = fresh_arm.pose()
    fresh_arm.wait_sim(1.2)  # held for 1.2 s of simulated time
    pb, _ = fresh_arm.pose()
    assert np.linalg.norm(pb - pa) < 0.05  # holds
    # On the line from p0 to the target.
    d = (target - p0) / np.linalg.norm(target - p0)
    off = (pa - p0) - np.dot(pa - p0, d) * d
    assert np.linalg.norm(off) < 0.5
    fresh_arm.ok('resume')
    fresh_arm.wait_idle()
    p, _ = fresh_arm.pose()
    assert np.linalg.norm(p - (target + [0, 0, 50])) < 0.5
    # stop: decelerates and discards the queue.
    fresh_arm.ok('moveLinearCartesianRel', car_point=carpos((0, 150, 0)))
    fresh_arm.ok('moveLinearCartesianRel', car_point=carpos((0, 0, 50)))
    fresh_arm.wait_progress(0.05)  # part-way along the first line (150 mm)
    fresh_arm.ok('stop')
    fresh_arm.wait_idle()
    st = fresh_arm.ok('getState')
    assert st.state == 0x01
    p_stop, _ = fresh_arm.pose()
    assert 1.0 < p_stop[1] - (target[1]) < 149.0
    fresh_arm.ok('servoOFF')
    assert 'ignored' in fresh_arm.ok('stop').return_id.comment  # servo off: ignored


# --- actions ---------------------------------------------------------------------------------

def test_action_feedback_and_result(fresh_arm):
    progress = []
    res = fresh_arm.client.move('movePTPJointAbs', joint_points=[30.0, 0, 0, 0, 90, 0],
                        feedback=lambda m: progress.append(m.feedback.progress))
    assert res.return_id.id == OK
    assert progress and progress[-1] > 0.5 and progress == sorted(progress)
    res = fresh_arm.client.move('movePTPJointAbs', joint_points=[0.0] * 3)
    assert res.return_id.id == VALUE_ERR


def test_action_cancel_stops_with_deceleration(fresh_arm):
    fresh_arm.ok('setSpeedJoint', spd_ratio=5)
    gh = fresh_arm.client.send_motion('movePTPJointAbs', joint_points=[90.0, 0, 0, 0, 90, 0])
    assert gh.accepted
    wait_until(lambda: fresh_arm.node.core.snapshot().q[0] > math.radians(3.0),
           what='J1 past 3 deg')
    wait_future(gh.cancel_goal_async())
    res = fresh_arm.client.result(gh, WAIT_S)
    from action_msgs.msg import GoalStatus
    assert res.status == GoalStatus.STATUS_CANCELED
    assert 'cancel' in res.result.return_id.comment
    fresh_arm.wait_idle()
    q = fresh_arm.joints()
    assert 2.0 < q[0] < 88.0


# --- topics ------------------------------------------------------------------------------------

def test_topics_joint_states_status_pose(fresh_arm):
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import JointState
    got = {'js': [], 'st': [], 'ps': []}
    node = fresh_arm.client.node
    subs = [node.create_subscription(JointState, f'{fresh_arm.namespace}/joint_states',
                                     lambda m: got['js'].append(m), 100),
            node.create_subscription(Status, f'{fresh_arm.namespace}/status',
                                     lambda m: got['st'].append(m), 10),
            node.create_subscription(PoseStamped, f'{fresh_arm.namespace}/tcp_pose',
                                     lambda m: got['ps'].append(m), 10)]
    # Until each topic has delivered (discovery of the new subscriptions comes first).
    wait_until(lambda: all(len(v) >= 3 for v in got.values()),
               what=lambda: f'3 messages on each topic (got {[len(v) for v in got.values()]})')
    # The subscriptions stay until the client closes: destroying them while the client's
    # executor spins races in rclpy (InvalidHandle in the spin thread).
    assert subs and got['js'] and got['st'] and got['ps']
    js = got['js'][-1]
    assert len(js.name) == 7 and len(js.position) == 7 and len(js.effort) == 7
    np.testing.assert_allclose(js.position[:6], np.radians(fresh_arm.joints()), atol=1e-3)
    st = got['st'][-1]
    assert st.state & 0x01 and st.units == 'mm_deg' and len(st.joint_pos) == 6
    p, _ = fresh_arm.pose()
    ps = got['ps'][-1].pose.position
    np.testing.assert_allclose([ps.x, ps.y, ps.z], p / 1000.0, atol=1e-4)  # SI on the topic


def test_parameters_read_only_and_bounds(fresh_arm):
    from rclpy.parameter import Parameter
    res = fresh_arm.node.set_parameters([Parameter('robot', value='scara_4axis')])
    assert not res[0].successful
    res = fresh_arm.node.set_parameters([Parameter('status_rate_hz', value=-5.0)])
    assert not res[0].successful
    res = fresh_arm.node.set_parameters([Parameter('status_rate_hz', value=10.0)])
    assert res[0].successful
