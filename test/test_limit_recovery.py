"""Limit recovery (shared spec section 9): after alarm 0x4 / 0x5 the arm stands outside a soft
limit; clearAlarms clears the latched alarm, and while the arm stands outside a motion is
accepted only if no sample of its path is further outside than its start on any violated joint
or axis.  Every other motion answers VALUE_ERR naming the limit.

The arm gets outside the way it does in a cell: a soft limit tightened while a motion runs
towards it (the setters check only where the arm stands), the motion crosses it, the safety
monitor raises the alarm and the arm halts past the limit.  The core runs over the real
simulation, stepped here.
"""

import numpy as np
import pytest

from act_interface import errors
from act_interface.codes import ALARM_CARTESIAN_SOFT_LIMIT, ALARM_JOINT_SOFT_LIMIT
from act_interface.core import ActCore, CarPos, Limit
from act_interface.core.trajectory_goal import TrajectoryGoal, TrajectoryPoint
from act_interface.robot import load_config
from act_interface.sim import Simulation

OK, VALUE_ERR = errors.OK, errors.VALUE_ERR
IDENTITY_ROTATION = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)


def relative(dx_mm=0.0, dy_mm=0.0, dz_mm=0.0) -> CarPos:
    r = IDENTITY_ROTATION
    return CarPos([r[0], r[1], r[2], dx_mm, r[3], r[4], r[5], dy_mm, r[6], r[7], r[8], dz_mm],
                  0.0, 0)


class Arm:
    """A core over the real simulation, servo on, speeds set."""

    def __init__(self, name: str):
        self.cfg = load_config(name)
        self.sim = Simulation(self.cfg)
        self.core = ActCore(self.cfg, self.sim, collision_check=False)
        for idl, kw in (('servoON', {}), ('setSpeedJoint', {'spd_ratio': 30}),
                        ('setSpeedCartesian', {'spd_ratio': 30})):
            self.ok(idl, **kw)
        self.step_until(lambda: True)

    def call(self, idl, **kw):
        return self.core.call(idl, **kw)[:2]

    def ok(self, idl, **kw):
        code, comment = self.call(idl, **kw)
        assert code == OK, (idl, comment)

    def step_until(self, condition, max_s: float = 30.0):
        """Step the control loop until ``condition()`` holds (simulated time bounded)."""
        for _ in range(int(max_s / self.core.cycle_s)):
            self.core.step()
            if condition():
                return
        raise AssertionError(f'condition not reached in {max_s} s of simulated time')

    def idle(self) -> bool:
        return not self.core.executor.moving and not self.core.executor.queue_length

    def settle(self):
        self.step_until(self.idle)
        for _ in range(int(0.3 / self.core.cycle_s)):
            self.core.step()

    def tcp_mm(self) -> np.ndarray:
        return self.core.step().tcp_in_robot[:3, 3] * 1000.0

    def joints_act(self) -> np.ndarray:
        pos = self.core.call('getFeedbackPosJoint')[2].values['pos']
        return np.array(pos[:self.cfg.axis_num])

    def alarms(self) -> list[int]:
        return sorted(a.code for a in self.core.call('getActiveAlarm')[2].values['alarms'])


@pytest.fixture
def six():
    arm = Arm('articulated_6axis')
    yield arm
    arm.sim.close()


def _outside_the_box_in_x(arm: Arm) -> tuple[float, float]:
    """Run a +80 mm linear move in x, tighten the box's upper x just ahead of the moving arm,
    let the alarm halt it past the limit; returns (limit_mm, x where it stands mm)."""
    x0 = arm.tcp_mm()[0]
    arm.ok('moveLinearCartesianRel', car_point=relative(dx_mm=80.0))
    arm.step_until(lambda: arm.tcp_mm()[0] > x0 + 20.0)
    box = arm.core.call('getSoftLimitCartesian')[2].values
    limit = float(arm.tcp_mm()[0] + 5.0)
    arm.ok('setSoftLimitCartesian', x_limit=Limit(limit, box['x_limit'].lower),
           y_limit=box['y_limit'], z_limit=box['z_limit'])
    arm.step_until(lambda: ALARM_CARTESIAN_SOFT_LIMIT in arm.alarms())
    arm.settle()
    x = float(arm.tcp_mm()[0])
    assert x > limit, (x, limit)        # it halted past the limit
    arm.ok('clearAlarms')
    assert arm.alarms() == []
    return limit, x


def test_after_a_box_alarm_only_motions_back_in_are_accepted(six):
    limit, x_out = _outside_the_box_in_x(six)
    # further out: every motion type refused, naming the limit, nothing moves
    for idl, kw in (('moveLinearCartesianRel', {'car_point': relative(dx_mm=10.0)}),
                    ('movePTPCartesianRel', {'car_point': relative(dx_mm=10.0)})):
        code, comment = six.call(idl, **kw)
        assert code == VALUE_ERR, (idl, comment)
        assert 'further outside' in comment and f'{limit:.4g}' in comment, comment
    # a joint move that takes x further out (the joint and direction found by FK)
    q_out = six.joints_act()
    kin = six.core.kin

    def x_mm(q_act):
        return kin.tcp_in_robot(np.radians(q_act))[0, 3] * 1000.0
    steps = [q_out + sign * 3.0 * np.eye(6)[j] for j in range(6) for sign in (1.0, -1.0)]
    outward = max(steps, key=x_mm)
    assert x_mm(outward) > x_out + 1.0
    code, comment = six.call('movePTPJointAbs', joint_points=list(outward))
    assert code == VALUE_ERR and 'further outside' in comment, comment
    six.settle()
    assert abs(six.tcp_mm()[0] - x_out) < 0.1       # nothing moved
    # sideways while outside, x unchanged: accepted (no sample further out in x)
    six.ok('moveLinearCartesianRel', car_point=relative(dy_mm=-5.0))
    six.settle()
    # partly back: still outside, accepted; then back inside, accepted
    back = min(0.5, (six.tcp_mm()[0] - limit) / 2.0)
    six.ok('moveLinearCartesianRel', car_point=relative(dx_mm=-back))
    six.settle()
    six.ok('moveLinearCartesianRel', car_point=relative(dx_mm=-(six.tcp_mm()[0] - limit) - 10.0))
    six.settle()
    assert six.tcp_mm()[0] < limit - 9.0
    # inside again: the ordinary rule, a path leaving the box is refused
    code, comment = six.call('moveLinearCartesianRel', car_point=relative(dx_mm=30.0))
    assert code == VALUE_ERR and 'further outside' not in comment, comment
    assert six.alarms() == []


def test_after_a_joint_limit_alarm_only_motions_back_in_are_accepted(six):
    q0 = six.joints_act()
    target = q0.copy()
    target[0] += 40.0
    six.ok('movePTPJointAbs', joint_points=list(target))
    six.step_until(lambda: six.joints_act()[0] > q0[0] + 10.0)
    lims = six.core.call('getSoftLimitJoint')[2].values['soft_limit']
    limit = float(six.joints_act()[0] + 3.0)
    new = [Limit(lv.upper, lv.lower) for lv in lims]
    new[0] = Limit(limit, lims[0].lower)
    six.ok('setSoftLimitJoint', soft_limit=new)
    six.step_until(lambda: ALARM_JOINT_SOFT_LIMIT in six.alarms())
    six.settle()
    j1 = float(six.joints_act()[0])
    assert j1 > limit
    six.ok('clearAlarms')
    code, comment = six.call('movePTPJointRel', joint_points=[1.0, 0, 0, 0, 0, 0])
    assert code == VALUE_ERR and 'further outside' in comment and 'J1' in comment, comment
    code, comment = six.call('movePTPJointAbs',
                             joint_points=list(six.joints_act() + [2.0, 0, 0, 0, 0, 0]))
    assert code == VALUE_ERR and 'further outside' in comment, comment
    # another joint moves, J1 stays: accepted; J1 a little back (still outside): accepted
    six.ok('movePTPJointRel', joint_points=[0, 0, 0, 0, 0, 2.0])
    six.settle()
    six.ok('movePTPJointRel', joint_points=[-min(0.2, (j1 - limit) / 2), 0, 0, 0, 0, 0])
    six.settle()
    assert six.joints_act()[0] > limit
    # a FollowJointTrajectory further out is refused, one back in accepted
    names = list(six.cfg.joint_names)
    q = np.radians(six.joints_act())
    out = TrajectoryGoal(names, [TrajectoryPoint(1.0, list(q + [0.02, 0, 0, 0, 0, 0]))])
    run = six.core.follow_joint_trajectory(out)
    assert run.error_code is not None and 'further outside' in run.error_string, run.error_string
    back_in = TrajectoryGoal(names, [TrajectoryPoint(2.0, list(
        q - [np.radians(j1 - limit + 2.0), 0, 0, 0, 0, 0]))])
    run = six.core.follow_joint_trajectory(back_in)
    assert run.error_code is None, run.error_string
    six.settle()
    assert six.joints_act()[0] < limit
    # goHome from inside works as usual
    six.ok('goHome')
    six.settle()
    assert six.alarms() == []



def test_an_acknowledged_limit_alarm_stays_acknowledged_in_the_margin_band():
    """Halted past a limit by its 0.5 deg margin, the arm settles back into the band between
    the limit and the margin: the acknowledged alarm must not come back while it wavers there,
    only after the arm was back inside the limit itself.  The safety monitor of a real core,
    fed measured states that sit exactly where the test wants them."""
    import dataclasses

    from safety_helpers import fresh_monitor
    with fresh_monitor() as (core, sim, snap0, monitor, raised):
        settings = core.settings
        limits = np.array(settings.joint_soft_limits)
        limits[0, 1] = snap0.q[0]                       # J1's upper limit where it stands
        settings = dataclasses.replace(settings, joint_soft_limits=limits)

        def measure(offset_deg):
            q = snap0.q.copy()
            q[0] += np.radians(offset_deg)
            snap = dataclasses.replace(snap0, q=q)
            monitor.check(snap, sim, {code: None for code in raised}, True, q, settings)

        measure(0.51)
        assert raised == [ALARM_JOINT_SOFT_LIMIT]
        raised.clear()
        monitor.acknowledge({})                          # clearAlarms
        for offset in (0.49, 0.51, 0.3, 0.52):           # wavering across the band's edge
            measure(offset)
            assert raised == [], offset
        measure(-0.1)                                    # back inside the limit
        measure(0.51)                                    # a new crossing: the alarm again
        assert raised == [ALARM_JOINT_SOFT_LIMIT]

