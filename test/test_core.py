"""ActCore on the real simulation, stepped by the test (no ROS): every operation's effect
and error answers, the state machine, and the per-kind table on all seven robots.

Expected answers come from the contract (spec sections 5 and 6); poses are checked with
PyBullet's own link frames, not with the planner's kinematics.
"""

import dataclasses
import math
import re

import numpy as np
import pytest

from act_interface import errors
from act_interface.core import ActCore, CarPos, CartSpeed, Limit
from act_interface.errors import StatusError
from act_interface.geometry import rpy_to_matrix
from act_interface.robot import available_configs, load_config
from act_interface.sim import Simulation
from act_interface.units import Units

ALL = available_configs()
ARMS = [n for n in ALL if not n.startswith('cartesian')]
OK, NG, STATUS_ERR, VALUE_ERR = errors.OK, errors.NG, errors.STATUS_ERR, errors.VALUE_ERR
NOT_SV_ON_ERR, FULL = errors.NOT_SV_ON_ERR, errors.FULL_MOTION_QUEUE_ERR
# README (Benchmarks, row 4): final position error below 1e-4 mm; joints within 1e-4 deg | mm
# once the arm has settled (Arm.run waits 0.3 s)
FINAL_MM = 1e-4
FINAL_DEG = 1e-4


class Arm:
    """A core with its simulation, stepped by the test."""

    def __init__(self, name, units='mm_deg'):
        self.cfg = load_config(name)
        self.sim = Simulation(self.cfg)
        self.core = ActCore(self.cfg, self.sim, Units(units))
        self.core.step()

    def call(self, idl, **kw):
        code, comment, ans = self.core.call(idl, **kw)
        return code, comment, (ans.values if ans else {})

    def ok(self, idl, **kw):
        code, comment, values = self.call(idl, **kw)
        assert code == OK, f'{idl}: {code} {comment}'
        return values

    def run(self, max_s=30.0):
        """Step until idle (nothing moving, nothing queued); returns simulated seconds."""
        n = 0
        limit = int(max_s / self.core.cycle_s)
        while self.core.executor.moving or self.core.executor.queue_length:
            self.core.step()
            n += 1
            if n > limit:
                raise AssertionError(f'still moving after {max_s} s')
        for _ in range(int(0.3 / self.core.cycle_s)):  # let the servo settle
            self.core.step()
        return n * self.core.cycle_s

    def ready(self, joint=50, cart=50):
        self.ok('servoON')
        self.ok('setSpeedJoint', spd_ratio=joint)
        self.ok('setSpeedCartesian', spd_ratio=cart)
        self.core.step()

    def joints(self):
        return np.array(self.ok('getFeedbackPosJoint')['pos'][:self.cfg.axis_num])

    def pose(self):
        cp = self.ok('getFeedbackPosCartesian')['pos']
        m = np.asarray(cp.hg).reshape(3, 4)
        return m[:, 3], m[:, :3], cp

    def close(self):
        self.sim.close()


@pytest.fixture
def arm6():
    a = Arm('articulated_6axis')
    yield a
    a.close()


def hg(p, rpy_deg=(0, 0, 0), R=None):
    R = rpy_to_matrix(*np.radians(rpy_deg)) if R is None else R
    return [float(v) for v in np.hstack([R, np.reshape(p, (3, 1))]).reshape(12)]


# --- servo, state, alarms -------------------------------------------------------------------

def test_starts_servo_off_and_refuses_motion(arm6):
    assert arm6.ok('getState')['state'] == 0
    code, comment, _ = arm6.call('movePTPJointAbs', joint_points=[0, 0, 0, 0, 90, 0])
    assert code == NOT_SV_ON_ERR and 'servoON' in comment
    arm6.ok('servoON')
    assert arm6.ok('getState')['state'] & 0x01


def test_speed_ratio_zero_refuses_motion(arm6):
    arm6.ok('servoON')
    code, comment, _ = arm6.call('movePTPJointAbs', joint_points=[0, 0, 0, 0, 90, 0])
    assert code == STATUS_ERR and 'setSpeedJoint' in comment
    code, comment, _ = arm6.call('moveLinearCartesianRel', car_point=CarPos(hg([0, 0, -10])))
    assert code == STATUS_ERR and 'setSpeedCartesian' in comment


@pytest.mark.parametrize('idl', ['moveLinearCartesianRel', 'moveCircularCartesianRel'])
def test_a_cartesian_target_is_checked_once_and_the_planner_trusts_it(arm6, monkeypatch, idl):
    """Validate once (issue 25): the CarPos is checked when the operation is called, and the
    planner gets the checked SI poses (plan_checked), not the raw request again."""
    arm6.ready()
    checks, planner_checks = [], []
    robot_units = arm6.core.motions.targets.robot_units
    to_si = robot_units.carpos_to_si
    monkeypatch.setattr(robot_units, 'carpos_to_si',
                        lambda *args, **kw: checks.append(args[1]) or to_si(*args, **kw))
    for planner in (arm6.core.planner.linear, arm6.core.planner.circular):
        validate = planner.validate
        monkeypatch.setattr(planner, 'validate', lambda *args, _v=validate, **kw:
                            planner_checks.append(args) or _v(*args, **kw))
    points = ({'car_point': CarPos(hg([0, 0, -20]))} if 'Linear' in idl else
              {'car_point_r': CarPos(hg([0, 20, -20])), 'car_point_t': CarPos(hg([0, 40, 0]))})
    arm6.ok(idl, **points)
    assert checks == list(points)           # each field once, in the request's order
    assert planner_checks == []
    arm6.run()
    assert checks == list(points)           # planning and running checked nothing again
    # the planner's own entry for raw input still checks what it is given
    with pytest.raises(errors.ActValueError, match='NaN'):
        arm6.core.planner.linear.plan(arm6.core.snapshot().q, np.full((4, 4), np.nan),
                                      arm6.core.settings)


def test_ptp_joint_abs_reaches_target_and_sets_moving(arm6):
    arm6.ready()
    target = [10.0, -20.0, 15.0, 30.0, 60.0, -45.0]
    arm6.ok('movePTPJointAbs', joint_points=target)
    arm6.core.step()
    assert arm6.ok('getState')['state'] & 0x02
    arm6.run()
    assert not arm6.ok('getState')['state'] & 0x02
    np.testing.assert_allclose(arm6.joints(), target, atol=FINAL_DEG)
    # Measured by the simulation, in SI: the same joints in rad.
    np.testing.assert_allclose(arm6.sim.feedback().q, np.radians(target),
                               atol=math.radians(FINAL_DEG))


def test_relative_moves_chain_from_the_queue_end(arm6):
    arm6.ready()
    q0 = arm6.joints()
    for _ in range(3):
        arm6.ok('movePTPJointRel', joint_points=[5.0, 0, 0, 0, 0, 0])
    arm6.run()
    np.testing.assert_allclose(arm6.joints() - q0, [15.0, 0, 0, 0, 0, 0], atol=FINAL_DEG)


def test_bad_joint_input(arm6):
    arm6.ready()
    for bad, words in (([1.0, 2.0], 'has 2 values'), ([math.nan] * 6, 'finite'),
                       ([math.inf] * 6, 'finite'), ([0, 0, 0, 0, 300, 0], 'soft limit')):
        code, comment, _ = arm6.call('movePTPJointAbs', joint_points=bad)
        assert code == VALUE_ERR and words in comment, comment
    assert arm6.core.executor.queue_length == 0 and not arm6.core.executor.moving


def test_queue_full(arm6):
    arm6.ready(joint=1)
    depth = arm6.cfg.queue_depth
    codes = [arm6.call('movePTPJointRel', joint_points=[0.5, 0, 0, 0, 0, 0])[0]
             for _ in range(depth + 3)]
    assert codes.count(FULL) >= 1 and codes[0] == OK
    assert arm6.ok('getState')['state'] & 0x08


def test_servo_off_stops_at_once_and_empties_queue(arm6):
    arm6.ready()
    arm6.ok('movePTPJointAbs', joint_points=[90, 0, 0, 0, 90, 0])
    arm6.ok('movePTPJointAbs', joint_points=[0, 0, 0, 0, 90, 0])
    for _ in range(50):
        arm6.core.step()
    arm6.ok('servoOFF')
    for _ in range(100):
        arm6.core.step()
    st = arm6.ok('getState')['state']
    assert st == 0
    assert arm6.core.executor.queue_length == 0
    q = arm6.joints()
    assert 0.5 < q[0] < 89.0  # it stopped on the way
    for _ in range(100):
        arm6.core.step()
    np.testing.assert_allclose(arm6.joints(), q, atol=0.05)  # brakes hold


def test_emergency_stop_alarm_and_clear(arm6):
    arm6.ready()
    arm6.core.emergency_stop()
    arm6.core.step()
    alarms = arm6.ok('getActiveAlarm')['alarms']
    assert [a.code for a in alarms] == [0x1]
    st = arm6.ok('getState')['state']
    assert st & 0x04 and not st & 0x01
    code, comment, _ = arm6.call('servoON')
    assert code == STATUS_ERR
    code, comment, _ = arm6.call('clearAlarms')
    assert code == STATUS_ERR and 'release' in comment
    arm6.core.release_estop()
    arm6.core.step()
    arm6.ok('clearAlarms')
    assert arm6.ok('getActiveAlarm')['alarms'] == []
    arm6.ok('servoON')


def test_pause_resume_stop(arm6):
    arm6.ready(joint=30)
    arm6.ok('movePTPJointAbs', joint_points=[60, 0, 0, 0, 90, 0])
    arm6.ok('movePTPJointAbs', joint_points=[0, 0, 0, 0, 90, 0])
    for _ in range(40):
        arm6.core.step()
    arm6.ok('pause')
    for _ in range(200):
        arm6.core.step()
    st = arm6.ok('getState')['state']
    assert st & 0x10
    q_paused = arm6.joints()
    for _ in range(50):
        arm6.core.step()
    np.testing.assert_allclose(arm6.joints(), q_paused, atol=0.01)
    assert 'ignored' in arm6.call('pause')[1]
    arm6.ok('resume')
    for _ in range(40):
        arm6.core.step()
    arm6.ok('stop')
    arm6.run()
    assert arm6.core.executor.queue_length == 0
    q = arm6.joints()
    assert 1.0 < q[0] < 59.0  # stopped before the first target, second motion discarded
    assert 'ignored' in arm6.call('resume')[1]


def test_settings_round_trip(arm6):
    v = arm6.ok('getMaxSpeedJoint')['speed']
    assert len(v) == 6 and all(s > 0 for s in v)
    arm6.ok('setMaxSpeedJoint', speed=[s / 2 for s in v])
    np.testing.assert_allclose(arm6.ok('getMaxSpeedJoint')['speed'], [s / 2 for s in v])
    code, comment, _ = arm6.call('setMaxSpeedJoint', speed=[s * 2 for s in v])
    assert code == VALUE_ERR and 'maximum' in comment
    t = arm6.ok('getMinAccelTimeJoint')['acl_time']
    code, comment, _ = arm6.call('setAccelTimeJoint', acl_time=t / 2)
    assert code == VALUE_ERR and 'setMinAccelTimeJoint' in comment
    arm6.ok('setMinAccelTimeJoint', acl_time=t * 2)
    assert arm6.ok('getMinAccelTimeJoint')['acl_time'] == pytest.approx(t * 2)
    sc = arm6.ok('getMaxSpeedCartesian')['speed']
    arm6.ok('setMaxSpeedCartesian', speed=CartSpeed(sc.translation / 2, sc.rotation / 2))
    assert arm6.ok('getMaxSpeedCartesian')['speed'].translation == pytest.approx(sc.translation / 2)
    code, _, _ = arm6.call('setSpeedJoint', spd_ratio=101)
    assert code == VALUE_ERR
    home = arm6.ok('getHome')['joint_point']
    arm6.ok('setHome', joint_point=[5.0] + home[1:])
    assert arm6.ok('getHome')['joint_point'][0] == pytest.approx(5.0)
    code, _, _ = arm6.call('setHome', joint_point=[5.0])
    assert code == VALUE_ERR


def test_speed_ratios_are_fractions_inside_and_percent_outside(arm6):
    settings_ops = arm6.core.settings_ops
    assert arm6.core.settings.joint_speed_ratio == 0.0 == arm6.core.settings.cart_speed_ratio
    assert settings_ops.speed_ratio_pct('joint') == 0 == settings_ops.speed_ratio_pct('cart')
    arm6.ok('servoON')
    code, comment, _ = arm6.call('movePTPJointRel', joint_points=[1.0, 0, 0, 0, 0, 0])
    assert code == STATUS_ERR and 'setSpeedJoint' in comment     # 0 % at start refuses motion
    # one rule of the 0 % ratio: the core asks the settings, as the planner does
    for field_name, setter in (('joint_speed_ratio', 'setSpeedJoint'),
                               ('cart_speed_ratio', 'setSpeedCartesian')):
        with pytest.raises(StatusError) as refused:
            arm6.core.settings.check_speed_ratio(field_name)
        assert setter in refused.value.message
    assert refused.value.message not in comment      # the joint rule's, not the Cartesian's
    with pytest.raises(StatusError) as refused:
        arm6.core.settings.check_speed_ratio('joint_speed_ratio')
    assert refused.value.message in comment
    for ratio in (1, 7, 29, 57, 100):
        arm6.ok('setSpeedJoint', spd_ratio=ratio)
        arm6.ok('setSpeedCartesian', spd_ratio=101 - ratio)
        assert arm6.core.settings.joint_speed_ratio == ratio / 100
        assert arm6.core.settings.cart_speed_ratio == (101 - ratio) / 100
        assert settings_ops.speed_ratio_pct('joint') == ratio
        assert settings_ops.speed_ratio_pct('cart') == 101 - ratio
    # the planner gets the settings in force as they are (no copy with other units)
    settings = arm6.core.settings
    assert arm6.core.checks._settings() is settings
    assert arm6.core._settings_from(arm6.core.snapshot().q) is settings   # inside: no widening
    with pytest.raises(dataclasses.FrozenInstanceError):
        settings.joint_speed_ratio = 1.0
    assert not settings.joint_soft_limits.flags.writeable


def test_soft_limits_enforced(arm6):
    arm6.ready()
    lims = arm6.ok('getSoftLimitJoint')['soft_limit']
    new = [Limit(lim.upper, lim.lower) for lim in lims]
    new[0] = Limit(20.0, -20.0)
    arm6.ok('setSoftLimitJoint', soft_limit=new)
    code, comment, _ = arm6.call('movePTPJointAbs', joint_points=[25, 0, 0, 0, 90, 0])
    assert code == VALUE_ERR and 'J1' in comment and '20' in comment
    code, _, _ = arm6.call('setSoftLimitJoint', soft_limit=[Limit(-1.0, 1.0)] * 6)
    assert code == VALUE_ERR  # lower above upper
    p, R, _ = arm6.pose()
    x = arm6.ok('getSoftLimitCartesian')
    arm6.ok('setSoftLimitCartesian', x_limit=x['x_limit'], y_limit=x['y_limit'],
            z_limit=Limit(x['z_limit'].upper, p[2] - 20.0))
    code, comment, _ = arm6.call('moveLinearCartesianRel', car_point=CarPos(hg([0, 0, -50])))
    assert code == VALUE_ERR and 'z' in comment


def test_offsets_change_cartesian_meaning(arm6):
    arm6.ready()
    p0, R0, _ = arm6.pose()
    # Robot frame 100 mm along the base x axis: the same point reads 100 mm smaller in x.
    arm6.ok('setBaseOffset', offset=hg([100.0, 0, 0]))
    p1, _, _ = arm6.pose()
    np.testing.assert_allclose(p1, p0 - [100.0, 0, 0], atol=1e-6)
    assert arm6.ok('getBaseOffset')['offset'][3] == pytest.approx(100.0)
    arm6.ok('setBaseOffset', offset=hg([0, 0, 0]))
    # A tool 50 mm along the flange z axis.
    arm6.ok('setControlPointOffset', offset=hg([0, 0, 50.0]))
    p2, R2, _ = arm6.pose()
    np.testing.assert_allclose(p2, p0 + R0[:, 2] * 50.0, atol=1e-6)
    code, comment, _ = arm6.call('setBaseOffset', offset=[1.0, 0.1, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0])
    assert code == VALUE_ERR and 'orthonormal' in comment


def test_manip_info(arm6):
    info = arm6.ok('getManipInfo')['m_info']
    assert info.axis_num == 6 and info.is_gripper and info.cmd_cycle == arm6.cfg.cmd_cycle_ms
    assert info.manufactur == arm6.cfg.manufacturer


def test_gripper_closes_and_opens(arm6):
    arm6.ready()
    arm6.ok('closeGripper')
    arm6.run()
    closed = arm6.ok('getFeedbackPosJoint')['pos'][-1]
    arm6.ok('openGripper')
    arm6.run()
    opened = arm6.ok('getFeedbackPosJoint')['pos'][-1]
    g = arm6.cfg.gripper
    assert closed == pytest.approx(g.closed * 1000, abs=0.2)
    assert opened == pytest.approx(g.open * 1000, abs=0.2)
    code, _, _ = arm6.call('moveGripper', angle_ratio=150)
    assert code == VALUE_ERR


def test_linear_move_reaches_target(arm6):
    arm6.ready()
    p0, R0, _ = arm6.pose()
    rpy = _rpy(R0)
    target = p0 + np.array([50.0, -80.0, -60.0])
    arm6.ok('moveLinearCartesianAbs', car_point=CarPos(hg(target, R=R0)))
    arm6.run()
    p, R, _ = arm6.pose()
    assert np.linalg.norm(p - target) < FINAL_MM
    del rpy


def _rpy(R):
    from act_interface.geometry import matrix_to_rpy
    return np.degrees(matrix_to_rpy(R))


# --- the per-kind table (spec section 6), every robot ----------------------------------------

@pytest.mark.parametrize('name', ALL)
def test_per_kind_table(name):
    arm = Arm(name)
    try:
        arm.ready()
        kind, n = arm.cfg.kind, arm.cfg.axis_num
        p0, R0, cp0 = arm.pose()
        small = CarPos(hg([0.0, 0.0, 0.0]))
        for op in ('moveLinearCartesianAbs', 'moveLinearCartesianRel', 'movePTPCartesianAbs',
                   'movePTPCartesianRel'):
            arg = CarPos(hg(p0, R=R0)) if op.endswith('Abs') else small
            code, comment, _ = arm.call(op, car_point=arg)
            if kind == 'cartesian':
                assert code == NG and 'Cartesian robot' in comment, (op, comment)
            else:
                assert code == OK, (op, comment)
        arm.run()
        via, tgt = CarPos(hg([10.0, 10.0, 0.0])), CarPos(hg([0.0, 20.0, 0.0]))
        code, comment, _ = arm.call('moveCircularCartesianRel', car_point_r=via, car_point_t=tgt)
        if kind == 'cartesian' and n == 1:
            assert code == NG
        else:
            assert code == OK, comment
            arm.run()
            p1, _, _ = arm.pose()
            if not (kind == 'cartesian' and n == 2):
                np.testing.assert_allclose(p1 - p0, [0.0, 20.0, 0.0], atol=FINAL_MM)
        # Joint moves: mm on prismatic axes, deg on revolute ones.
        q0 = arm.joints()
        delta = [5.0] * n
        arm.ok('movePTPJointRel', joint_points=delta)
        arm.run()
        np.testing.assert_allclose(arm.joints() - q0, delta, atol=FINAL_DEG)
        fb = arm.sim.feedback().q
        for i, j in enumerate(arm.cfg.joints):
            scale = 1000.0 if j.kind == 'prismatic' else 180.0 / math.pi
            assert fb[i] * scale == pytest.approx(arm.joints()[i], abs=0.02)
    finally:
        arm.close()


def _ik_joints(arm, T_hg, elbow=0.0, flag=0):
    """Joints the core's PTP Cartesian planner chooses for a target (executed)."""
    arm.ok('movePTPCartesianAbs', car_point=CarPos(T_hg, elbow, flag))
    arm.run()
    return arm.joints()


def test_scara_ignores_roll_and_pitch():
    arm = Arm('scara_4axis')
    try:
        arm.ready()
        p0, R0, _ = arm.pose()
        target = p0 + [20.0, -30.0, -10.0]
        yaw = _rpy(R0)[2] + 20.0
        qa = _ik_joints(arm, hg(target, (180.0, 0.0, yaw)))
        arm.ok('goHome')
        arm.run()
        qb = _ik_joints(arm, hg(target, (160.0, 15.0, yaw)))
        np.testing.assert_allclose(qa, qb, atol=0.02)
        p, R, _ = arm.pose()
        np.testing.assert_allclose(p, target, atol=FINAL_MM)
        assert abs(((_rpy(R)[2] - yaw) + 180) % 360 - 180) < 0.1
    finally:
        arm.close()


def test_5axis_ignores_roll():
    arm = Arm('articulated_5axis')
    try:
        arm.ready()
        p0, R0, _ = arm.pose()
        rpy = _rpy(R0)
        target = p0 + [20.0, 0.0, -20.0]
        qa = _ik_joints(arm, hg(target, rpy))
        arm.ok('goHome')
        arm.run()
        qb = _ik_joints(arm, hg(target, (rpy[0] + 25.0, rpy[1], rpy[2])))
        np.testing.assert_allclose(qa, qb, atol=0.02)
    finally:
        arm.close()


@pytest.mark.parametrize('name', ['articulated_6axis', 'articulated_7axis'])
def test_elbow_only_matters_on_7_axes(name):
    arm = Arm(name)
    try:
        arm.ready()
        p0, R0, cp0 = arm.pose()
        target = hg(p0 + [30.0, 20.0, -40.0], R=R0)
        qa = _ik_joints(arm, target, elbow=0.0)
        pa, Ra, cpa = arm.pose()
        arm.ok('goHome')
        arm.run()
        qb = _ik_joints(arm, target, elbow=25.0)
        pb, Rb, cpb = arm.pose()
        np.testing.assert_allclose(pa, pb, atol=FINAL_MM)
        np.testing.assert_allclose(pa, np.reshape(target, (3, 4))[:, 3], atol=FINAL_MM)
        if name == 'articulated_7axis':
            assert np.max(np.abs(qa - qb)) > 1.0
            assert cpb.elbow == pytest.approx(25.0, abs=0.5)
            assert cpa.elbow == pytest.approx(0.0, abs=0.5)
        else:
            np.testing.assert_allclose(qa, qb, atol=0.02)
    finally:
        arm.close()


def test_si_units_switch_every_act_field():
    arm = Arm('articulated_6axis', units='si')
    try:
        arm.ready()
        target = [0.1, -0.2, 0.15, 0.3, 1.2, -0.4]  # rad
        arm.ok('movePTPJointAbs', joint_points=target)
        arm.run()
        np.testing.assert_allclose(arm.joints(), target, atol=math.radians(FINAL_DEG))
        p, _, _ = arm.pose()
        assert np.all(np.abs(p) < 2.0)  # metres, not mm
    finally:
        arm.close()




# per node units: a place (x, y, z), a length and an angle as a planner message names them,
# and the unit words it must not name
NUM = r'-?\d+(\.\d+)?'
PLAN_UNITS = {
    'mm_deg': (rf'\({NUM}, {NUM}, {NUM}\) mm', rf'{NUM} mm', rf'{NUM} deg', {'m', 'rad'}),
    'si': (rf'\({NUM}, {NUM}, {NUM}\) m\b', rf'{NUM} m\b', rf'{NUM} rad', {'mm', 'deg'}),
}


@pytest.mark.parametrize('units', sorted(PLAN_UNITS))
def test_planner_refusals_name_the_node_units(units):
    """A PTP leaving the Cartesian box and a line crossing a joint soft limit, both between
    targets inside the limits (the planner refuses, not the request check): the message names
    the place and the value in the node's units."""
    place, length_re, angle_re, others = PLAN_UNITS[units]
    arm = Arm('articulated_6axis', units=units)
    length, angle = arm.core.units.length, arm.core.units.angle

    def joints(*deg):
        return [math.radians(v) * angle for v in deg]

    def refused(idl, **kw):
        code, comment, _ = arm.call(idl, **kw)
        assert code == VALUE_ERR, comment
        assert not others & set(re.findall(r'\b(mm|m|deg|rad)\b', comment)), comment
        assert arm.core.executor.queue_length == 0
        return comment

    try:
        arm.ready(100, 100)
        # J1 -60 -> 60 deg: the control point swings out from x = 151 to 302 mm at J1 = 0
        arm.ok('movePTPJointAbs', joint_points=joints(-60, 0, 0, 0, 90, 0))
        arm.run()
        box = arm.ok('getSoftLimitCartesian')
        arm.ok('setSoftLimitCartesian', x_limit=Limit(0.25 * length, box['x_limit'].lower),
               y_limit=box['y_limit'], z_limit=box['z_limit'])
        comment = refused('movePTPJointAbs', joint_points=joints(60, 0, 0, 0, 90, 0))
        assert re.search(rf'ptp path at [\d.]+ % {place}: control point x = {length_re} is '
                         rf'outside the Cartesian soft limit {NUM} \.\. {length_re}',
                         comment), comment
        arm.ok('setSoftLimitCartesian', **box)
        # a line along y in front of the robot: J3 bends from 20 to 40 deg half-way
        arm.ok('movePTPJointAbs', joint_points=joints(-40, 20, 20, 0, 50, 0))
        arm.run()
        start, R_start, _ = arm.pose()
        arm.ok('movePTPJointAbs', joint_points=joints(40, 20, 20, 0, 50, 0))
        arm.run()
        soft = arm.ok('getSoftLimitJoint')['soft_limit']
        narrowed = [Limit(lim.upper, lim.lower) for lim in soft]
        narrowed[2] = Limit(math.radians(30.0) * angle, soft[2].lower)
        arm.ok('setSoftLimitJoint', soft_limit=narrowed)
        comment = refused('moveLinearCartesianAbs', car_point=CarPos(hg(start, R=R_start)))
        assert re.search(rf'J3 linear path at [\d.]+ % {place} {angle_re} is above its soft '
                         rf'limit {angle_re}', comment), comment
    finally:
        arm.close()

def test_tracking_error_alarm_on_a_motor_too_weak():
    """A 6-axis arm whose shoulder motor cannot carry the arm: alarm 0x400, halted."""
    import dataclasses
    cfg = load_config('articulated_6axis')
    joints = list(cfg.joints)
    joints[1] = dataclasses.replace(joints[1], max_effort=0.5)  # N m: far below the gravity load
    weak = dataclasses.replace(cfg, joints=tuple(joints))
    sim = Simulation(weak)
    core = ActCore(weak, sim)
    try:
        core.call('servoON')
        core.call('setSpeedJoint', spd_ratio=50)
        code, comment, _ = core.call('movePTPJointAbs', joint_points=[0, 60, 0, 0, 30, 0])
        assert code == OK, comment
        for _ in range(2000):
            core.step()
            if core.alarms:
                break
        codes = [a.code for a in core.call('getActiveAlarm')[2].values['alarms']]
        assert codes == [0x400], codes
        assert 'J2' in core.alarms[0x400].description
        assert core.call('movePTPJointAbs', joint_points=[0, 0, 0, 0, 90, 0])[0] == STATUS_ERR
    finally:
        sim.close()
