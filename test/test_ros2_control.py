"""The ros2_control backend over real DDS, against a stand-in robot (``standin.py``: the
project's own simulation node in another process, serving a joint_trajectory_controller's
action and topic, joint_states and a GripperCommand action).

The ACT node runs in-process with ``backend:=ros2_control``; both run in real time (the wall
clock: two nodes on simulated time would each keep a clock of their own, which drift apart).
Checked: moves in both command modes land where the stand-in measures them (its pose equals
the ACT node's feedback), the conformance kit passes (6-axis streaming, 7-axis goals, ``slow``;
all four pairs with ``ACT_KIT_ALL_PAIRS=1``),
the stand-in killed mid-motion raises alarm 0x404 within ``feedback_timeout_s`` plus one cycle
(node time), motions answer STATUS_ERR and clearAlarms + servoON work once it is back, a
joint_states lacking a joint is named, a goal the controller refuses ends NG with its reason,
and one publisher per joint_states topic.
"""

import os
import re
import time

import numpy as np
import pytest
from ros_helpers import WAIT_S, NodeUnderTest, carpos, pose_of, wait_until
from standin import StandIn, act_params

from act_interface.codes import ALARM_BACKEND_FAULT, MOVING
from act_interface.ros.client import limits
from act_interface.tools.conformance import Conformance, format_table

pytestmark = pytest.mark.ros
OK, NG, STATUS_ERR = 0, -1, -2
TIME_SCALE = 1.0
#: the stand-in checks every trajectory it takes against the joints' limits (a real JTC
#: checks none): the margin it allows (its trajectory_limit_tolerance) at its widest
STANDIN_PARAMS = ('trajectory_limit_tolerance:=1.0',)


def _wait_connected(n: NodeUnderTest) -> None:
    """Until the ACT node's backend has fresh feedback; then no alarm of the start remains."""
    wait_until(lambda: n.node.core.snapshot().feedback_fresh, what=lambda: (
        f'fresh feedback ({n.node.core.snapshot().feedback_stale})'))
    n.call('clearAlarms')


def _act(robot: str, mode: str, namespace='/arm', **params) -> NodeUnderTest:
    n = NodeUnderTest(robot, namespace, time_scale=TIME_SCALE,
                      **{**act_params(mode=mode), **params})
    _wait_connected(n)
    return n


def _pose_gap(n: NodeUnderTest, robot: StandIn) -> float:
    """The stand-in's measured pose against the ACT node's feedback (mm)."""
    mine = pose_of(n.ok('getFeedbackPosCartesian').pos)
    theirs = pose_of(robot.call('getFeedbackPosCartesian').pos)
    return float(np.max(np.abs(mine[0] - theirs[0])))


def _same_pose(n: NodeUnderTest, robot: StandIn, tol_mm: float = 1e-6) -> None:
    """At rest, the ACT node's feedback is the stand-in's measurement: equal (1e-6 mm) once the
    last settling micrometres have reached both (two calls are never at the same instant)."""
    gaps = []
    wait_until(lambda: gaps.append(_pose_gap(n, robot)) or gaps[-1] < tol_mm,
               what=lambda: f'the same pose in both nodes (gaps {gaps[-5:]} mm)', poll=0.05)


def _same_joints(n: NodeUnderTest, robot: StandIn, tol_deg: float = 1e-6) -> None:
    """At rest, the ACT node's joints are the stand-in's measured ones (1e-6 deg) once the
    last settling micro-degrees have reached both (a motion ends within the arrival
    tolerance, 1e-5 rad, of its end: the arm may still settle below it)."""
    gaps = []

    def gap() -> float:
        theirs = np.asarray(robot.call('getFeedbackPosJoint').pos[:6])
        gaps.append(float(np.max(np.abs(theirs - np.asarray(n.joints())))))
        return gaps[-1]
    wait_until(lambda: gap() < tol_deg, poll=0.05,
               what=lambda: f'the same joints in both nodes (gaps {gaps[-5:]} deg)')


@pytest.fixture(scope='module')
def standin6(tmp_path_factory):
    robot = StandIn('articulated_6axis', tmp_path_factory.mktemp('standin') / 'robot.log',
                    time_scale=TIME_SCALE)
    yield robot
    robot.close()


@pytest.mark.parametrize('mode', ['stream', 'goal'])
def test_moves_land_where_the_standin_measures_them(standin6, mode):
    n = _act('articulated_6axis', mode)
    try:
        n.reset()
        target = [20.0, 10.0, 30.0, 0.0, 45.0, 10.0]
        res = n.client.move('movePTPJointAbs', joint_points=target, timeout=2 * WAIT_S)
        assert res.return_id.id == OK, res.return_id.comment
        np.testing.assert_allclose(n.joints(), target, atol=1e-3)
        _same_joints(n, standin6)
        res = n.client.move('moveLinearCartesianRel', car_point=carpos((0.0, 60.0, -40.0)),
                            timeout=2 * WAIT_S)
        assert res.return_id.id == OK, res.return_id.comment
        res = n.client.move('moveCircularCartesianRel', car_point_r=carpos((30.0, 30.0, 0.0)),
                            car_point_t=carpos((0.0, 60.0, 0.0)), timeout=2 * WAIT_S)
        assert res.return_id.id == OK, res.return_id.comment
        _same_pose(n, standin6)
        res = n.client.move('closeGripper', timeout=2 * WAIT_S)
        assert res.return_id.id == OK, res.return_id.comment
        assert n.ok('getFeedbackPosJoint').pos[6] == pytest.approx(
            standin6.call('getFeedbackPosJoint').pos[6], abs=1e-6)
        n.client.move('openGripper', timeout=2 * WAIT_S)
    finally:
        n.close()


def test_a_goal_the_controller_refuses_ends_ng_with_its_reason(standin6):
    n = _act('articulated_6axis', 'goal')
    try:
        n.reset()
        # the arm's controller knows a narrower J1 range than the ACT node
        lim = standin6.call('getSoftLimitJoint').soft_limit
        narrow = [(lv.lower, lv.upper) for lv in lim]
        narrow[0] = (-10.0, 10.0)
        assert standin6.call('setSoftLimitJoint', soft_limit=limits(narrow)).return_id.id == OK
        try:
            res = n.client.move('movePTPJointAbs', joint_points=[40.0, 0.0, 0.0, 0.0, 30.0, 0.0],
                                timeout=2 * WAIT_S)
            comment = res.return_id.comment
            assert res.return_id.id == NG and '/robot/arm_controller' in comment, comment
            assert 'soft limit' in comment or 'rejected' in comment, comment
            assert not n.ok('getActiveAlarm').alarms
            # the next motion starts where the arm is
            res = n.client.move('movePTPJointAbs', joint_points=[5.0, 0.0, 0.0, 0.0, 30.0, 0.0],
                                timeout=2 * WAIT_S)
            assert res.return_id.id == OK, res.return_id.comment + '\n' + standin6.log()
        finally:
            wide = [(lv.lower, lv.upper) for lv in lim]
            standin6.call('setSoftLimitJoint', soft_limit=limits(wide))
    finally:
        n.close()


def test_after_a_stall_of_the_loop_the_next_motion_is_stamped_on_time(standin6):
    """The ACT node's loop stalls 1.5 s (the core's lock held: the loop waits on it) early in
    a slow motion, another queued after it (the executor never idle between them).  The loop
    drops that time (``max_catch_up_s``), so the arm, which runs the first goal on the clock,
    ends it 1.5 s before the executor does.  The next motion starts from rest: its goal is
    stamped on the clock anew and the arm does it, no alarm.  (Stamped on the time base held
    from before the stall, it lay 1.5 s in the past, beyond the 1 s hold it starts with: the
    stand-in refused it, "taken over 1.678 s after its header.stamp".)"""
    n = _act('articulated_6axis', 'goal')
    try:
        n.reset()
        n.ok('setSpeedJoint', spd_ratio=2)
        first, second = [30.0, 10.0, 30.0, 0.0, 45.0, 10.0], [0.0, 0.0, 20.0, 0.0, 30.0, 0.0]
        comment = n.ok('movePTPJointAbs', joint_points=first).return_id.comment
        # long enough that the second motion comes after the stall
        assert float(re.search(r'([0-9.]+) s\)', comment).group(1)) > 6.0, comment
        n.ok('setSpeedJoint', spd_ratio=50)
        n.ok('movePTPJointAbs', joint_points=second)
        core = n.node.core
        wait_until(lambda: core.executor.moving and core.executor.progress > 0.01,
                   what='the first motion under way')
        with core._lock:
            time.sleep(1.5)         # the stall itself (not a wait: nothing to wait for)
        n.wait_idle()
        assert not n.ok('getActiveAlarm').alarms, standin6.log()
        np.testing.assert_allclose(n.joints(), second, atol=1e-3, err_msg=standin6.log())
        assert n.node.loop_dropped_s >= 1.0       # the stall was dropped
    finally:
        n.close()


def test_joint_states_lacking_a_joint_are_named(standin6):
    # a 7-axis config against the 6-axis arm: J7 never comes
    n = NodeUnderTest('articulated_7axis', '/arm7', time_scale=TIME_SCALE,
                      **act_params(mode='goal'))
    try:
        wait_until(lambda: 'J7' in n.node.core.snapshot().feedback_stale,
                   what=lambda: n.node.core.snapshot().feedback_stale)
        code, comment = n.code('servoON')
        assert code == STATUS_ERR and 'lack joint(s) J7' in comment, comment
        assert '/robot/joint_states' in comment
        code, comment = n.code('getFeedbackPosJoint')
        assert code == STATUS_ERR and 'J7' in comment
    finally:
        n.close()


def test_one_publisher_per_joint_states_topic(tmp_path):
    """An ACT node whose own joint_states topic is the arm's publishes none of its own."""
    robot = StandIn('articulated_6axis', tmp_path / 'robot.log', namespace='/cell',
                    time_scale=TIME_SCALE, remaps=['joint_states:=/shared/joint_states'])
    n = None
    try:
        n = _act('articulated_6axis', 'goal', namespace='/shared',
                 **{**act_params('/cell', mode='goal'), 'joint_states_topic': 'joint_states'})
        assert not n.node.own_joint_states
        wait_until(lambda: n.client.node.count_publishers('/shared/joint_states') >= 1,
                   what='the arm\'s joint_states publisher')
        assert n.client.node.count_publishers('/shared/joint_states') == 1
        n.reset()
        res = n.client.move('movePTPJointAbs', joint_points=[10.0, 0.0, 0.0, 0.0, 20.0, 0.0],
                            timeout=2 * WAIT_S)
        assert res.return_id.id == OK, res.return_id.comment
        assert n.client.node.count_publishers('/shared/joint_states') == 1
    finally:
        if n is not None:
            n.close()
        robot.close()


@pytest.mark.parametrize('mode', ['stream', 'goal'])
def test_standin_killed_mid_motion_alarms_in_time_and_recovers(tmp_path, mode):
    robot = StandIn('articulated_6axis', tmp_path / 'robot.log', namespace='/dying',
                    time_scale=TIME_SCALE)
    n = None
    try:
        n = _act('articulated_6axis', mode, namespace='/dyingact',
                 **act_params('/dying', mode=mode, timeout_s=1.0))
        n.reset()
        core, cycle_s = n.node.core, n.cfg.cmd_cycle_s
        n.ok('setSpeedJoint', spd_ratio=20)
        goal = n.client.send_motion('movePTPJointAbs', joint_points=[90.0, 20.0, 30.0, 0.0,
                                                                      60.0, 0.0])
        n.wait_progress(0.2)
        robot.kill()
        wait_until(lambda: ALARM_BACKEND_FAULT in core.alarms, what='alarm 0x404')
        last_ns = n.node.link.arm.joints.state()[3]
        age_s = (core.alarm_stamps[ALARM_BACKEND_FAULT] - last_ns) / 1e9
        timeout_s = n.node.link.arm.feedback_timeout_s
        # raised at the first cycle past the timeout: within one period of the control loop
        # (one cycle; longer where the loop stalled on a loaded machine)
        period_s = max(cycle_s, max(n.node.loop_periods))
        assert timeout_s < age_s <= timeout_s + period_s + 1e-9, (age_s, period_s)
        res = n.client.result(goal, timeout=WAIT_S).result
        assert res.return_id.id == NG and '0x404' in res.return_id.comment, res.return_id
        code, comment = n.code('movePTPJointAbs', joint_points=[0.0] * 6)
        assert code == STATUS_ERR and '0x404' in comment, comment
        assert n.code('clearAlarms')[0] == STATUS_ERR   # the cause is still there
        assert not n.state() & MOVING
        robot.start()                                   # back
        _wait_connected(n)
        n.ok('clearAlarms')
        n.ok('servoON')
        res = n.client.move('movePTPJointAbs', joint_points=[10.0, 0.0, 10.0, 0.0, 30.0, 0.0],
                            timeout=2 * WAIT_S)
        assert res.return_id.id == OK, res.return_id.comment
        _same_pose(n, robot)
    finally:
        if n is not None:
            n.close()
        robot.close()


#: the kit through the backend: each mode once, each arm once (both modes' rules are unit
#: tested in test_backend.py, both arms' kits on the simulation in test_conformance.py); the
#: other two pairs (9 minutes more of `make test`'s 50-70) with ACT_KIT_ALL_PAIRS=1
#: (`make test-kit-pairs`)
KIT_PAIRS = [('articulated_6axis', 'stream'), ('articulated_7axis', 'goal')] + (
    [('articulated_6axis', 'goal'), ('articulated_7axis', 'stream')]
    if os.environ.get('ACT_KIT_ALL_PAIRS') else [])


@pytest.mark.slow
@pytest.mark.parametrize('robot,mode', KIT_PAIRS)
def test_conformance_kit_passes_through_ros2_control(tmp_path, robot, mode):
    stand = StandIn(robot, tmp_path / 'robot.log', namespace='/kitrobot',
                    time_scale=TIME_SCALE, params=STANDIN_PARAMS)
    n = None
    try:
        n = _act(robot, mode, namespace='/kit',
                 **act_params('/kitrobot', mode=mode, lead_s=2.0 if mode == 'goal' else None))
        results = Conformance(n.client).run()
        table = format_table(results)
        print(table)
        failed = [r for r in results if r.passed is False]
        assert not failed, table + '\n' + stand.log()
        n.ok('servoON')
        _same_pose(n, stand)
    finally:
        if n is not None:
            n.close()
        stand.close()


def test_an_arm_missing_at_start_is_an_alarm_and_a_diagnostic(tmp_path):
    from act_interface.ros.diagnostics import ERROR, OK, WARN
    n = NodeUnderTest('articulated_6axis', '/lonely', time_scale=TIME_SCALE,
                      **act_params('/nobody', mode='goal'))
    robot = None
    try:
        def connection():
            msg = n.node.diagnostics.message(n.node.core.snapshot(), n.node.clock.now_msg())
            (st,) = [s for s in msg.status if s.name.endswith(': ros2_control')]
            return int.from_bytes(st.level, 'little'), st.message
        level, text = connection()
        assert level in (WARN, ERROR) and 'no joint_states received' in text
        wait_until(lambda: ALARM_BACKEND_FAULT in n.node.core.alarms, what='alarm 0x404')
        text = n.node.core.alarms[ALARM_BACKEND_FAULT].description
        assert 'no joint_states received on /nobody/joint_states' in text, text
        level, text = connection()
        assert level == ERROR, text
        code, comment = n.code('servoON')
        assert code == STATUS_ERR and '/nobody/joint_states' in comment
        assert n.code('clearAlarms')[0] == STATUS_ERR
        robot = StandIn('articulated_6axis', tmp_path / 'robot.log', namespace='/nobody',
                        time_scale=TIME_SCALE)                 # the arm comes up late
        _wait_connected(n)
        wait_until(lambda: connection()[0] == OK, what=lambda: connection()[1])
        n.ok('clearAlarms')
        n.ok('servoON')
        n.ok('setSpeedJoint', spd_ratio=50)
        res = n.client.move('movePTPJointRel', joint_points=[5.0, 0, 0, 0, 0, 0],
                            timeout=2 * WAIT_S)
        assert res.return_id.id == OK, res.return_id.comment
    finally:
        n.close()
        if robot is not None:
            robot.close()


def test_a_goal_request_no_controller_took_is_sent_again_until_one_answers(tmp_path):
    """A goal request that no server takes is lost (as one DDS delivers before the
    controller's server has matched the client): the link sends it again with its UUID every
    GOAL_RETRY_S, and once the controller is up it takes the goal, answered once."""
    from act_interface.ros.ros2_control import GOAL_RETRY_S
    n = NodeUnderTest('articulated_6axis', '/eager', time_scale=TIME_SCALE,
                      **act_params('/slow', mode='goal'))
    robot = None
    try:
        link = n.node.link
        sent = []
        send_once = link._send_once
        link._send_once = lambda which, request: sent.append(bytes(request.goal_id.uuid)) \
            or send_once(which, request)
        q = np.zeros(6)
        link.send_goal(1, 0, [0.5], [q], [q], [q])     # a hold at zero: nobody serves it yet
        wait_until(lambda: len(sent) >= 2, what='the request sent again')
        assert len(set(sent)) == 1                      # the same goal UUID each time
        request = link._unanswered['arm']
        assert request.serial == 1 and not request.answered
        robot = StandIn('articulated_6axis', tmp_path / 'robot.log', namespace='/slow',
                        time_scale=TIME_SCALE)          # the controller comes up late
        wait_until(lambda: 'arm' not in link._unanswered, what='the goal answered',
                   timeout=WAIT_S + 10 * GOAL_RETRY_S)
        assert request.answered
        repeats = len(sent)
        wait_until(lambda: 1 not in link._live['arm'], what='the goal ended at the controller')
        assert len(sent) == repeats                     # answered: not sent again
    finally:
        n.close()
        if robot is not None:
            robot.close()


def test_the_node_refuses_names_that_clash_with_its_own():
    with pytest.raises(ValueError, match='this node.s own FollowJointTrajectory'):
        NodeUnderTest('articulated_6axis', '/clash', time_scale=TIME_SCALE,
                      **{**act_params('/clash'), 'trajectory_controller_prefix': 'arm_controller',
                         'command_mode': 'goal'})

