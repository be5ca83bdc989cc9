"""The backend interface and the ros2_control backend's logic, without ROS.

The core drives a :class:`~act_interface.backend.RemoteArm` whose transport is a
joint_trajectory_controller on the real simulation (``sim_controller.SimController``): what is
sent arrives ``latency`` cycles later, the measured joints come back ``latency`` cycles later,
all on one clock stepped by the test, so every timing is exact in cycles.  Checked: motions in
both command modes end once the arm has arrived and land where the simulation backend lands,
pause brakes along the path, the watchdog (stale feedback -> alarm 0x404 within the timeout
plus one cycle, nothing commanded from stale feedback, clearAlarms + servoON once it is
back), a missing joint named, a refused goal answered NG with the controller's reason, a
missing controller, the tracking check against the commanded path, the gripper.
"""

import re

import numpy as np
import pytest
from sim_controller import SimController

from act_interface import errors
from act_interface.backend import (
    CONNECT_GRACE_S,
    REST_TAIL_S,
    STREAM_POINTS,
    Backend,
    JointFeedback,
    RemoteArm,
)
from act_interface.codes import ALARM_BACKEND_FAULT, ALARM_TRACKING_ERROR
from act_interface.core import ActCore, CarPos
from act_interface.geometry import rpy_to_matrix
from act_interface.robot import load_config
from act_interface.sim import Simulation

OK, NG, STATUS_ERR = errors.OK, errors.NG, errors.STATUS_ERR
NAMES = ['joint1', 'joint2', 'joint3']


# ------------------------------------------------------------------ the interface

def test_simulation_and_remote_arm_implement_the_backend_interface():
    cfg = load_config('articulated_6axis')
    sim = Simulation(cfg)
    ctl = SimController(cfg)
    try:
        arm = RemoteArm(cfg, ctl, ctl.now_ns, 'stream', 0.1, '/joint_states', 'jtc')
        for backend in (sim, arm):
            assert isinstance(backend, Backend)
        assert sim.immediate_feedback and not arm.immediate_feedback
        fb = sim.feedback()
        assert fb.fresh and fb.stale_reason == '' and fb.q.shape == (6,)
    finally:
        sim.close()
        ctl.close()


@pytest.mark.parametrize('cartesian', [False, True])
def test_a_segment_read_ahead_is_what_the_executor_commands_next(cartesian):
    cfg = load_config('articulated_6axis')
    sim = Simulation(cfg)
    core = ActCore(cfg, sim, collision_check=False)
    try:
        core.step()
        assert core.call('servoON')[0] == OK
        core.call('setSpeedJoint', spd_ratio=50)
        core.call('setSpeedCartesian', spd_ratio=50)
        core.step()
        if cartesian:
            tcp = core.kin.tcp_in_robot(core.snapshot().q)
            hg = [*tcp[0, :3], tcp[0, 3] * 1000.0, *tcp[1, :3], tcp[1, 3] * 1000.0 + 200.0,
                  *tcp[2, :3], tcp[2, 3] * 1000.0 - 50.0]
            assert core.call('moveLinearCartesianAbs', car_point=CarPos(hg))[0] == OK
        else:
            assert core.call('movePTPJointAbs', joint_points=[40.0, 10.0, 20.0, 0.0, 30.0,
                                                               0.0])[0] == OK
        for _ in range(30):
            core.step()
        seg = core.executor.segment()
        dt = cfg.cmd_cycle_s
        times, q, qd, qdd, _ = seg.samples(dt, 12)
        rough = seg.samples(dt, 12, corrected=False)[1]
        whole = seg.samples(dt)
        steps = [core.executor.step(dt) for _ in range(12)]
        np.testing.assert_allclose(times, dt * np.arange(1, 13))
        np.testing.assert_allclose(q, [s.q for s in steps], atol=1e-12)
        np.testing.assert_allclose(qd, [s.qd for s in steps], atol=1e-12)
        np.testing.assert_allclose(qdd, [s.qdd for s in steps], atol=1e-9)
        assert np.max(np.abs(rough - q)) < (1e-4 if cartesian else 1e-15)
        # the whole rest: to the law's end, the exact end state last, at rest
        assert whole[0][-1] >= seg.remaining_s - 1e-12
        assert np.max(np.abs(whole[2][-1])) < 1e-12
        np.testing.assert_allclose(whole[1][:12], q, atol=1e-12)
    finally:
        core.close()
        sim.close()


# ------------------------------------------------------------------ joint_states matching

def test_joint_feedback_matches_names_in_any_order_and_ignores_extra_joints():
    jf = JointFeedback(NAMES, 'finger', 0.1, '/robot/joint_states')
    assert jf.stale_reason(0) == 'no joint_states received on /robot/joint_states yet'
    why = jf.update(['other', 'joint3', 'finger', 'joint1', 'joint2'], [9.0, 3.0, 0.01, 1.0, 2.0],
                    [], [0.5, 0.3, 0.0, 0.1, 0.2], now_ns=1_000)
    assert why == ''
    pos, vel, eff, oldest = jf.state()
    np.testing.assert_array_equal(pos, [1.0, 2.0, 3.0, 0.01])
    np.testing.assert_array_equal(vel, [0.0, 0.0, 0.0, 0.0])      # none reported: 0
    np.testing.assert_array_equal(eff, [0.1, 0.2, 0.3, 0.0])
    assert oldest == 1_000 and jf.stale_reason(1_000 + 100_000_000) == ''
    assert 'no joint_states on /robot/joint_states for 0.100' in jf.stale_reason(
        1_000 + 100_000_001)


def test_joint_feedback_names_a_missing_joint_and_refuses_bad_messages():
    jf = JointFeedback(NAMES, None, 0.1, '/js')
    jf.update(['joint1', 'joint2'], [0.0, 0.0], [], [], now_ns=0)
    why = jf.stale_reason(0)
    assert 'lack joint(s) joint3' in why and 'they name joint1, joint2' in why
    assert jf.update(['joint1', 'joint2', 'joint3'], [0.0, 0.0], [], [], now_ns=1) == \
        '3 joint names but 2 positions'
    assert 'non-finite position of joint2' in jf.update(NAMES, [0.0, float('nan'), 0.0], [], [],
                                                        now_ns=2)
    assert 'refused' in jf.stale_reason(2) and jf.refused == 2
    # two publishers on one topic (the gripper's own broadcaster): merged by name
    jf = JointFeedback(NAMES, 'finger', 0.1, '/js')
    jf.update(NAMES, [1.0, 2.0, 3.0], [], [], now_ns=0)
    jf.update(['finger'], [0.02], [], [], now_ns=0)
    assert jf.stale_reason(0) == '' and jf.state()[0][-1] == 0.02


# ------------------------------------------------------------------ the core on a remote arm

class Rig:
    """ActCore -> RemoteArm -> SimController (a JTC on the simulation), one clock."""

    def __init__(self, robot='articulated_6axis', mode='stream', latency=2, timeout_s=0.2,
                 gripper=True):
        self.cfg = load_config(robot)
        self.ctl = SimController(self.cfg, latency)
        self.arm = RemoteArm(self.cfg, self.ctl, self.ctl.now_ns, mode, timeout_s,
                             '/robot/joint_states', 'jtc', has_gripper=gripper,
                             arrival_tolerance_rad=1e-5, arrival_tolerance_m=1e-6,
                             arrival_timeout_s=2.0, grace_clock_ns=self.ctl.now_ns)
        self.ctl.arm = self.arm
        self.core = ActCore(self.cfg, self.arm, collision_check=False, now_ns=self.ctl.now_ns)
        self.cycles(2 * latency + 20)       # (the controller's clock known by then)
        assert self.core.snapshot().feedback_fresh
        self.ok('servoON')
        self.ok('setSpeedJoint', spd_ratio=100)
        self.ok('setSpeedCartesian', spd_ratio=100)
        self.cycles(2)

    def cycles(self, n: int) -> None:
        for _ in range(n):
            self.core.step()
            self.ctl.step()

    def call(self, idl, **kw):
        code, comment, ans = self.core.call(idl, **kw)
        return code, comment, ans

    def ok(self, idl, **kw):
        code, comment, ans = self.call(idl, **kw)
        assert code == OK, f'{idl}: {code} {comment}'
        return ans

    def run(self, record, max_s=20.0):
        """Cycle until the motion's record ends; returns the cycles taken."""
        for n in range(int(max_s / self.cfg.cmd_cycle_s)):
            if record.done.is_set():
                return n
            self.cycles(1)
        raise AssertionError(f'motion {record.motion_id} still running after {max_s} s')

    def close(self):
        self.core.close()
        self.ctl.close()


@pytest.fixture(params=['stream', 'goal'])
def rig(request):
    r = Rig(mode=request.param)
    yield r
    r.close()


def _carpos(xyz_mm, rpy_deg=(180.0, 0.0, 0.0)):
    R = rpy_to_matrix(*np.radians(rpy_deg))
    return CarPos([*R[0], xyz_mm[0], *R[1], xyz_mm[1], *R[2], xyz_mm[2]])


def test_ptp_ends_once_the_arm_has_arrived_where_the_simulation_lands(rig):
    target = [30.0, 20.0, 40.0, 10.0, 50.0, -20.0]
    before = rig.ctl.sent['stream']
    ans = rig.ok('movePTPJointAbs', joint_points=target)
    n = rig.run(ans.record)
    assert ans.record.code == OK, ans.record.comment
    # at the record's end the arm is there (not only the command)
    np.testing.assert_allclose(np.degrees(rig.ctl.sim.feedback().q), target, atol=1e-3)
    np.testing.assert_allclose(rig.ok('getFeedbackPosJoint').values['pos'][:6], target,
                               atol=1e-3)
    sent = rig.ctl.sent
    if rig.arm.mode == 'stream':
        # one per cycle while it moves (none once it stands: the controller holds the end)
        moving = round(float(re.search(r'([0-9.]+) s\)', ans.comment).group(1))
                       / rig.cfg.cmd_cycle_s)
        assert moving <= sent['stream'] - before < n and sent['goal'] == 0
    else:
        assert sent['goal'] == 1 and sent['stream'] == 0   # one goal for the motion


def test_stream_sends_the_next_setpoints_then_the_rest_of_the_motion():
    r = Rig(mode='stream')
    sent = []
    r.ctl.send_stream = lambda stamp, t, q, qd, qdd: sent.append((stamp, t, q, qd, qdd))
    try:
        q0 = r.core.snapshot().q.copy()
        target = np.radians([40.0, 0.0, 0.0, 0.0, 30.0, 0.0])
        r.ok('movePTPJointAbs', joint_points=np.degrees(target).tolist())
        r.cycles(40)
        stamp, t, q, qd, qdd = sent[-1]
        dt, k = r.cfg.cmd_cycle_s, STREAM_POINTS
        # stamped on the controller's clock (its joint_states' stamps), one offset per session
        assert stamp > 0 and len({s[0] - int(round(i * dt * 1e9))
                                  for i, s in enumerate(sent[-20:])}) <= 2
        np.testing.assert_allclose(t[:k], dt * np.arange(1, k + 1))
        assert np.all(np.diff(t) > 0) and len(t) > k
        # the executor's next setpoints: q advances by qd over a cycle
        np.testing.assert_allclose(q[1] - q[0], qd[0] * dt, rtol=0.05, atol=1e-9)
        # then the rest of the motion on its joint line to rest at the target, held
        np.testing.assert_allclose(q[-1], target, atol=1e-12)
        np.testing.assert_allclose(q[-2], target, atol=1e-12)
        assert t[-1] - t[-2] == pytest.approx(REST_TAIL_S)
        assert np.max(np.abs(qd[-2:])) < 1e-9 and np.max(np.abs(qdd[-2:])) < 1e-6
        along = (q - q0) @ (target - q0) / np.dot(target - q0, target - q0)
        off = q - (q0 + np.outer(along, target - q0))
        assert np.max(np.abs(off)) < 1e-6 and np.all(np.diff(along) >= -1e-12)
        vmax = np.array([j.max_speed for j in r.cfg.joints])
        amax = np.array([j.max_accel for j in r.cfg.joints])
        assert np.all(np.abs(qd) <= vmax * 1.001) and np.all(np.abs(qdd) <= amax * 1.001)
    finally:
        r.close()


def test_linear_move_and_pause_resume_stay_on_the_line(rig):
    rig.ok('setSpeedCartesian', spd_ratio=20)
    start = rig.core.kin.tcp_in_robot(rig.core.snapshot().q)[:3, 3] * 1000.0
    goal = start + [0.0, 250.0, -50.0]
    R = rig.core.kin.tcp_in_robot(rig.core.snapshot().q)[:3, :3]
    hg = [*R[0], goal[0], *R[1], goal[1], *R[2], goal[2]]
    ans = rig.ok('moveLinearCartesianAbs', car_point=CarPos(hg))
    direction = (goal - start) / np.linalg.norm(goal - start)
    worst = 0.0
    paused = resumed = False
    for _ in range(int(20 / rig.cfg.cmd_cycle_s)):
        if ans.record.done.is_set():
            break
        rig.cycles(1)
        p = rig.core.kin.tcp_in_robot(rig.ctl.sim.feedback().q)[:3, 3] * 1000.0
        off = (p - start) - np.dot(p - start, direction) * direction
        worst = max(worst, float(np.linalg.norm(off)))
        if not paused and rig.core.executor.progress > 0.4:
            rig.ok('pause')
            paused = True
        elif paused and not resumed and not rig.core.executor.moving:
            held_at = rig.core.executor.progress
            rig.cycles(25)                 # held
            rig.ok('resume')
            resumed = True
    assert paused and resumed and ans.record.code == OK, ans.record.comment
    assert 0.4 < held_at < 0.9
    assert worst < 0.1, f'{worst:.4f} mm off the line'
    if rig.arm.mode == 'goal':
        assert rig.ctl.sent['goal'] >= 3   # the motion, the pause's brake, the resume


def test_stale_feedback_alarms_within_the_timeout_plus_one_cycle_and_commands_nothing(rig):
    ans = rig.ok('movePTPJointAbs', joint_points=[60.0, 0.0, 30.0, 0.0, 60.0, 0.0])
    rig.cycles(40)
    rig.ctl.alive = False                      # the driver dies mid-motion
    last_ns = None
    for _ in range(400):
        rig.cycles(1)
        if ALARM_BACKEND_FAULT in rig.core.alarms:
            break
        last_ns = rig.arm.joints.state()[3]
    stamp = rig.core.alarm_stamps[ALARM_BACKEND_FAULT]
    age = (stamp - last_ns) / 1e9
    assert rig.arm.feedback_timeout_s < age <= rig.arm.feedback_timeout_s + rig.cfg.cmd_cycle_s
    alarm = rig.core.alarms[ALARM_BACKEND_FAULT]
    assert 'no joint_states on /robot/joint_states' in alarm.description
    assert ALARM_TRACKING_ERROR not in rig.core.alarms   # a frozen feedback is not a lag
    assert ans.record.done.is_set() and ans.record.code == NG
    sent = dict(rig.ctl.sent)
    rig.cycles(50)
    assert dict(rig.ctl.sent) == sent            # nothing more is sent
    assert sent['hold' if rig.arm.mode == 'stream' else 'cancel'] >= 1
    code, comment, _ = rig.call('movePTPJointAbs', joint_points=[0.0] * 6)
    assert code == STATUS_ERR and '0x404' in comment
    code, comment, _ = rig.call('getFeedbackPosJoint')
    assert code == STATUS_ERR and 'no fresh feedback' in comment
    code, comment, _ = rig.call('clearAlarms')
    assert code == STATUS_ERR and 'no joint_states' in comment
    rig.ctl.alive = True                         # back
    rig.cycles(2 * rig.ctl.latency + 1)
    rig.ok('clearAlarms')
    rig.ok('servoON')
    rig.cycles(2)
    ans = rig.ok('movePTPJointAbs', joint_points=[0.0, 10.0, 10.0, 0.0, 45.0, 0.0])
    rig.run(ans.record)
    assert ans.record.code == OK, ans.record.comment


def test_a_missing_joint_is_named_and_blocks_servo_on():
    r = Rig()
    try:
        r.ok('servoOFF')
        r.ctl.drop_joint = 'J4'
        r.cycles(int(0.3 / r.cfg.cmd_cycle_s))
        text = r.core.alarms[ALARM_BACKEND_FAULT].description
        assert 'lack joint(s) J4' in text, text
        code, comment, _ = r.call('servoON')
        assert code == STATUS_ERR and 'J4' in comment
    finally:
        r.close()


def test_a_refused_goal_ends_the_motion_ng_with_the_controllers_reason():
    r = Rig(mode='goal')
    try:
        r.ctl.refuse_goals = 'joint1 would leave its limit'
        ans = r.ok('movePTPJointAbs', joint_points=[20.0, 0.0, 0.0, 0.0, 30.0, 0.0])
        r.run(ans.record)
        assert ans.record.code == NG and 'joint1 would leave its limit' in ans.record.comment
        assert 'rejected' in ans.record.comment and not r.core.alarms
        r.ctl.refuse_goals = ''                  # the next motion starts where the arm is
        ans = r.ok('movePTPJointAbs', joint_points=[20.0, 0.0, 0.0, 0.0, 30.0, 0.0])
        r.run(ans.record)
        assert ans.record.code == OK, ans.record.comment
    finally:
        r.close()


def test_a_goal_after_a_stall_of_the_loop_is_stamped_on_the_controllers_clock_now():
    """The node's loop stalls 0.6 s (it drops that time) just before a motion starts: the
    goal's time 0 is the controller's clock now, not the readings of before the stall (they
    would place its start 0.6 s in the past: a controller jumps there, or refuses)."""
    r = Rig(mode='goal')
    sent = []
    send_goal = r.ctl.send_goal

    def capture(serial, stamp_ns, *rest):
        sent.append((stamp_ns, r.ctl.now_ns()))
        send_goal(serial, stamp_ns, *rest)
    r.ctl.send_goal = capture
    try:
        for _ in range(int(round(0.6 / r.cfg.cmd_cycle_s))):
            r.ctl.step()            # the controller and its clock run on, our loop does not
        ans = r.ok('movePTPJointAbs', joint_points=[20.0, 0.0, 0.0, 0.0, 30.0, 0.0])
        r.run(ans.record)
        assert ans.record.code == OK, ans.record.comment
        stamp_ns, sent_at_ns = sent[0]
        assert sent_at_ns <= stamp_ns <= sent_at_ns + 50_000_000, (stamp_ns - sent_at_ns) * 1e-9
    finally:
        r.close()


def test_a_missing_controller_is_an_alarm_after_the_start_grace():
    cfg = load_config('articulated_6axis')
    ctl = SimController(cfg)
    ctl.problem = 'no FollowJointTrajectory server /robot/jtc'
    arm = RemoteArm(cfg, ctl, ctl.now_ns, 'goal', 0.2, '/js', 'jtc', grace_clock_ns=ctl.now_ns)
    ctl.arm = arm
    core = ActCore(cfg, arm, collision_check=False, now_ns=ctl.now_ns)
    try:
        grace = int(CONNECT_GRACE_S / cfg.cmd_cycle_s)
        for _ in range(grace - 5):
            core.step()
            ctl.step()
        assert not core.alarms                     # discovery takes a moment
        for _ in range(10):
            core.step()
            ctl.step()
        assert 'no FollowJointTrajectory server' in core.alarms[ALARM_BACKEND_FAULT].description
        assert core.call('clearAlarms')[0] == STATUS_ERR
        ctl.problem = ''
        for _ in range(30):
            core.step()
            ctl.step()
        assert core.call('clearAlarms')[0] == OK
        assert core.call('servoON')[0] == OK
    finally:
        core.close()
        ctl.close()


def test_a_controller_that_disappears_is_an_alarm_and_stops_commanding():
    r = Rig(mode='goal')
    try:
        r.ok('setSpeedJoint', spd_ratio=10)
        ans = r.ok('movePTPJointAbs', joint_points=[40.0, 0.0, 20.0, 0.0, 40.0, 0.0])
        r.cycles(20)
        r.ctl.problem = 'no FollowJointTrajectory server /robot/jtc'   # unloaded
        bound = (r.arm.feedback_timeout_s + 2 * 0.1) / r.cfg.cmd_cycle_s   # + the look-ups
        cycles = 0
        while ALARM_BACKEND_FAULT not in r.core.alarms and cycles <= bound:
            r.cycles(1)
            cycles += 1
        assert 'no FollowJointTrajectory server' in r.core.alarms[ALARM_BACKEND_FAULT].description
        assert cycles < bound and ans.record.code == NG
        assert r.ctl.sent['cancel'] >= 1 and r.ok('getState').values['state'] & 0x04
        assert 'no FollowJointTrajectory server' in ans.record.comment
    finally:
        r.close()


def test_tracking_is_checked_against_the_commanded_path_not_this_cycles_command():
    r = Rig(latency=5)
    try:
        ans = r.ok('movePTPJointAbs', joint_points=[90.0, 0.0, 0.0, 0.0, 30.0, 0.0])
        r.run(ans.record)
        assert ans.record.code == OK and not r.core.alarms   # 10 cycles behind: no alarm
        ans = r.ok('movePTPJointAbs', joint_points=[0.0, 0.0, 0.0, 0.0, 30.0, 0.0])
        r.cycles(30)
        r.ctl._traj = None                                   # the controller stops following
        r.ctl._inbox.clear()
        r.ctl._q_target = np.array(r.ctl.sim.feedback().q)
        r.ctl.send_stream = lambda *a: None
        r.run(ans.record)
        assert ALARM_TRACKING_ERROR in r.core.alarms and ans.record.code == NG
        assert 'commanded path' in r.core.alarms[ALARM_TRACKING_ERROR].description
    finally:
        r.close()


def test_gripper_through_its_controller_and_refused_without_one():
    r = Rig()
    try:
        ans = r.ok('closeGripper')
        r.run(ans.record)
        assert ans.record.code == OK and r.ctl.sent['gripper'] == 1
    finally:
        r.close()
    r = Rig(gripper=False)
    try:
        code, comment, _ = r.call('closeGripper')
        assert code == NG and 'gripper_action' in comment
        assert not r.ok('getManipInfo').values['m_info'].is_gripper
    finally:
        r.close()


# ------------------------------------------------------------------ parameters, diagnostics

def test_simulation_only_settings_are_refused_with_ros2_control():
    from act_interface.ros import params
    assert params.override_reasons({'backend': 'ros2_control'}) == []
    reasons = params.override_reasons({'backend': 'ros2_control', 'realtime': False,
                                       'gui': True})
    assert any('needs realtime true' in r for r in reasons), reasons
    assert any('set gui false' in r for r in reasons), reasons
    assert params.override_reasons({'backend': 'hardware'})[0].startswith(
        'backend must be one of simulation, ros2_control')
    assert params.override_reasons({'command_mode': 'stream'}) == []


def test_connection_status_levels():
    from act_interface.ros.diagnostics import ERROR, OK, WARN, connection_status
    ok = {'fault': 'none', 'feedback problem': 'none', 'controller problem': 'none',
          'mode': 'stream', 'controller': '/jtc/joint_trajectory'}
    assert connection_status(ok)[:2] == (OK, 'connected (stream to /jtc/joint_trajectory)')
    waiting = {**ok, 'feedback problem': 'no joint_states received on /js yet'}
    assert connection_status(waiting)[:2] == (WARN, 'waiting: no joint_states received on /js '
                                                    'yet')
    lost = {**waiting, 'fault': 'no joint_states on /js for 0.2 s'}
    assert connection_status(lost)[:2] == (ERROR, 'no joint_states on /js for 0.2 s')


# ------------------------------------------------------------------ against the stand-in's core

@pytest.mark.parametrize('mode', ['stream', 'goal'])
def test_the_standins_own_core_takes_every_message_with_the_lead(mode):
    """The stand-in robot of the ROS tests is the project's node: it plans every trajectory
    it is sent from its own commanded state and refuses one it could only follow beyond a
    joint's limits.  Stamped on its clock, with the changes of plan announced ahead, every
    message fits what it already runs, through a motion paused and resumed midway."""
    from core_standin import CoreStandIn
    cfg = load_config('articulated_6axis')
    stand = CoreStandIn(cfg, latency=2)
    arm = RemoteArm(cfg, stand, stand.our_ns, mode, 0.5, '/js', 'stand-in',
                    tracking_window_s=1.0, command_lead_s=0.05, stream_every=6,
                    grace_clock_ns=stand.our_ns)
    stand.arm = arm
    core = ActCore(cfg, arm, collision_check=False, now_ns=stand.our_ns)

    def cycles(n):
        for _ in range(n):
            core.step()
            stand.step()
    try:
        cycles(30)
        assert core.call('servoON')[0] == OK
        core.call('setSpeedJoint', spd_ratio=20)
        ans = core.call('movePTPJointRel', joint_points=[40.0, 10.0, 0.0, 0.0, 0.0, 0.0])[2]
        while core.executor.progress < 0.3:
            cycles(1)
        assert core.call('pause')[0] == OK
        while core.executor.moving:
            cycles(1)
        cycles(20)
        assert core.call('resume')[0] == OK
        while not ans.record.done.is_set():
            cycles(1)
        assert ans.record.code == OK, ans.record.comment
        assert stand.refused == [] and stand.taken >= 3
        np.testing.assert_allclose(np.degrees(stand.core.snapshot().q[:2]), [40.0, 10.0],
                                   atol=1e-3)
    finally:
        core.close()
        stand.close()


def test_a_stream_a_fraction_of_a_millisecond_off_the_running_plan_is_taken():
    """Two nodes' time bases never agree to the nanosecond: the stand-in takes each streamed
    message over from the state of the one before, and the two disagree by the jitter of
    the stamps (on a loaded machine, a few hundred microseconds; at 2 rad/s, a fraction of a
    milliradian).  Joined to the new path over a few cycles, not one, that disagreement is
    no acceleration worth refusing; the stand-in refuses nothing and lands on the target.
    (Joined over one cycle: 0.3 mrad is about 100 rad/s^2, refused.)"""
    from core_standin import CoreStandIn
    cfg = load_config('articulated_6axis')
    stand = CoreStandIn(cfg, latency=2)
    jitter_ns = [200_000, -150_000, 0, 250_000, -200_000]
    count = [0]

    def jittered(stamp_ns, times_s, q, qd, qdd):
        count[0] += 1
        stamp_ns += jitter_ns[count[0] % len(jitter_ns)] if stamp_ns else 0
        CoreStandIn.send_stream(stand, stamp_ns, times_s, q, qd, qdd)
    stand.send_stream = jittered
    arm = RemoteArm(cfg, stand, stand.our_ns, 'stream', 0.5, '/js', 'stand-in',
                    tracking_window_s=1.0, command_lead_s=0.05, stream_every=6,
                    grace_clock_ns=stand.our_ns)
    stand.arm = arm
    core = ActCore(cfg, arm, collision_check=False, now_ns=stand.our_ns)
    try:
        for _ in range(30):
            core.step()
            stand.step()
        assert core.call('servoON')[0] == OK
        core.call('setSpeedJoint', spd_ratio=40)
        step = [30.0, 0.0, 0.0, 0.0, 0.0, 120.0]
        ans = core.call('movePTPJointRel', joint_points=step)[2]
        while not ans.record.done.is_set():
            core.step()
            stand.step()
        assert stand.refused == [] and stand.taken >= 5, "\n".join(stand.refused[:3])
        assert ans.record.code == OK, ans.record.comment
        np.testing.assert_allclose(np.degrees(stand.core.snapshot().q[[0, 5]]), [30.0, 120.0],
                                   atol=1e-3)
    finally:
        core.close()
        stand.close()
