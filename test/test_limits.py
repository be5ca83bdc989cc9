"""README's limits and thresholds, checked on both sides of each figure.

"Behaviour and decisions of the core" states: rotations orthonormal within 1e-6, ratios
0..100, accel times up to 60 s, the soft-limit alarms (0x4 / 0x5) past a 0.5 deg / 0.5 mm
margin, the tracking alarm (0x400) past 1 deg / 1 mm.  Each is tried just inside and just
outside its figure on the core over the real simulation, stepped here.

The alarm thresholds are reached with a sensor fault: :class:`OffsetSensor` adds an offset
to the joints the real simulation measures (the physics and the command stay where they
are), so the measured value sits exactly where the test wants it.
"""

import dataclasses
import math

import numpy as np
import pytest

from act_interface import errors
from act_interface.codes import (
    ALARM_CARTESIAN_SOFT_LIMIT,
    ALARM_JOINT_SOFT_LIMIT,
    ALARM_TRACKING_ERROR,
)
from act_interface.core import ActCore, CarPos, Limit
from act_interface.robot import load_config
from act_interface.sim import Simulation

OK, VALUE_ERR = errors.OK, errors.VALUE_ERR
SOFT_MARGIN = {'revolute': 0.5, 'prismatic': 0.5}      # README: deg | mm past the soft limit
TRACKING = {'revolute': 1.0, 'prismatic': 1.0}         # README: deg | mm from the command
CART_MARGIN_MM = 0.5
NEAR = 0.02                                            # how far inside / outside each figure


class OffsetSensor:
    """The real simulation with an offset (SI) added to the measured joints."""

    def __init__(self, sim):
        self._sim = sim
        self.offset = np.zeros(len(sim.feedback().q))

    def feedback(self):
        fb = self._sim.feedback()
        return dataclasses.replace(fb, q=fb.q + self.offset)

    def __getattr__(self, name):
        return getattr(self._sim, name)


class Arm:
    def __init__(self, name):
        self.cfg = load_config(name)
        self.real = Simulation(self.cfg)
        self.sensor = OffsetSensor(self.real)
        self.core = ActCore(self.cfg, self.sensor)
        self.ok('servoON')
        self.steps(0.1)

    def call(self, idl, **kw):
        return self.core.call(idl, **kw)[:2]

    def ok(self, idl, **kw):
        code, comment = self.call(idl, **kw)
        assert code == OK, (idl, comment)

    def steps(self, seconds):
        for _ in range(max(1, int(round(seconds / self.core.cycle_s)))):
            self.core.step()

    def alarms(self):
        return sorted(a.code for a in self.core.call('getActiveAlarm')[2].values['alarms'])

    def joints(self):
        """Measured joints in ACT units (deg | mm)."""
        return np.array(self.core.call('getFeedbackPosJoint')[2].values['pos'][:self.cfg.axis_num])

    def offset_act(self, joint, act_value):
        """Offset the measured joint by ``act_value`` deg | mm."""
        kind = self.cfg.joints[joint].kind
        self.sensor.offset[joint] = math.radians(act_value) if kind == 'revolute' \
            else act_value / 1000.0

    def close(self):
        self.real.close()


@pytest.fixture
def make():
    arms = []

    def _make(name):
        arms.append(Arm(name))
        return arms[-1]
    yield _make
    for a in arms:
        a.close()


# ---------------------------------------------------------------- arguments ----------------

def _hg_with_deviation(p_mm, d):
    """An HgMatrix whose rotation deviates from orthonormal by exactly ``d``: R = I + d e01,
    R^T R - I has entries d, d, d^2, det R = 1."""
    R = np.eye(3)
    R[0, 1] = d
    return [float(v) for v in np.hstack([R, np.reshape(p_mm, (3, 1))]).reshape(12)]


def test_rotation_orthonormal_within_1e_6(make):
    a = make('articulated_6axis')
    for d, accepted in ((1e-6 * (1 - NEAR), True), (1e-6 * (1 + NEAR), False)):
        code, comment = a.call('setBaseOffset', offset=_hg_with_deviation([0, 0, 0], d))
        assert (code == OK) is accepted, (d, comment)
        if not accepted:
            assert code == VALUE_ERR and 'orthonormal' in comment
    a.ok('setBaseOffset', offset=_hg_with_deviation([0, 0, 0], 0.0))
    # a motion target: the same rule (checked before any planning)
    a.ok('setSpeedCartesian', spd_ratio=50)
    code, comment = a.call('moveLinearCartesianRel',
                           car_point=CarPos(_hg_with_deviation([0, 0, -10], 1e-6 * (1 + NEAR))))
    assert code == VALUE_ERR and 'orthonormal' in comment, comment
    code, comment = a.call('moveLinearCartesianRel',
                           car_point=CarPos(_hg_with_deviation([0, 0, -10], 1e-6 * (1 - NEAR))))
    assert 'orthonormal' not in comment, comment


@pytest.mark.parametrize('op', ['setSpeedJoint', 'setSpeedCartesian'])
def test_ratios_0_to_100(make, op):
    a = make('scara_4axis')
    answers = {r: a.call(op, spd_ratio=r)[0] for r in (-1, 0, 1, 100, 101)}
    assert answers == {-1: VALUE_ERR, 0: OK, 1: OK, 100: OK, 101: VALUE_ERR}


@pytest.mark.parametrize('kind', ['Joint', 'Cartesian'])
def test_accel_times_up_to_60_s(make, kind):
    a = make('articulated_6axis')
    assert a.call(f'setAccelTime{kind}', acl_time=60.0)[0] == OK
    code, comment = a.call(f'setAccelTime{kind}', acl_time=60.0 * (1 + NEAR / 100))
    assert code == VALUE_ERR and '60' in comment, comment
    assert a.call(f'setMinAccelTime{kind}', acl_time=60.0)[0] == OK
    assert a.call(f'setMinAccelTime{kind}', acl_time=60.0 * (1 + NEAR / 100))[0] == VALUE_ERR


# ---------------------------------------------------------------- alarm thresholds ---------

@pytest.mark.parametrize('name,joint', [('articulated_6axis', 0), ('cartesian_3axis', 0)])
def test_joint_soft_limit_alarm_past_0_5(make, name, joint):
    """Measured past the soft limit by less than the margin: no alarm; by more: 0x4."""
    a = make(name)
    kind = a.cfg.joints[joint].kind
    lims = a.core.call('getSoftLimitJoint')[2].values['soft_limit']
    q = a.joints()[joint]
    new = [Limit(lv.upper, lv.lower) for lv in lims]
    new[joint] = Limit(q + 1e-6, lims[joint].lower)         # the upper limit where it stands
    a.ok('setSoftLimitJoint', soft_limit=new)
    m = SOFT_MARGIN[kind]
    a.offset_act(joint, m * (1 - NEAR))
    a.steps(0.1)
    assert a.alarms() == [], a.alarms()
    a.offset_act(joint, m * (1 + NEAR))
    a.core.step()
    assert a.alarms() == [ALARM_JOINT_SOFT_LIMIT]
    assert a.cfg.joints[joint].name in a.core.alarms[ALARM_JOINT_SOFT_LIMIT].description


def test_cartesian_soft_limit_alarm_past_0_5_mm(make):
    a = make('cartesian_3axis')
    snap = a.core.step()
    p0 = snap.tcp_in_robot[:3, 3].copy()
    # which Cartesian axis J1 drives, and in which direction
    a.offset_act(0, 0.1)
    d = a.core.step().tcp_in_robot[:3, 3] - p0
    a.offset_act(0, 0.0)
    a.core.step()
    k = int(np.argmax(np.abs(d)))
    sign = 1.0 if d[k] > 0 else -1.0
    assert abs(abs(d[k]) - 1e-4) < 1e-9                     # 0.1 mm along one axis
    box = a.core.call('getSoftLimitCartesian')[2].values
    limits = [box['x_limit'], box['y_limit'], box['z_limit']]
    here = p0[k] * 1000.0
    limits[k] = Limit(here + 1e-6, limits[k].lower) if sign > 0 else \
        Limit(limits[k].upper, here - 1e-6)
    a.ok('setSoftLimitCartesian', x_limit=limits[0], y_limit=limits[1], z_limit=limits[2])
    a.offset_act(0, CART_MARGIN_MM * (1 - NEAR))           # J1 is mm for mm along axis k
    a.steps(0.1)
    assert a.alarms() == [], a.alarms()
    a.offset_act(0, CART_MARGIN_MM * (1 + NEAR))
    a.core.step()
    assert a.alarms() == [ALARM_CARTESIAN_SOFT_LIMIT]


@pytest.mark.parametrize('name,joint', [('articulated_6axis', 1), ('cartesian_3axis', 0)])
def test_tracking_alarm_past_1(make, name, joint):
    """Measured further from the command than 1 deg | 1 mm: 0x400; just under it: none."""
    a = make(name)
    kind = a.cfg.joints[joint].kind
    lims = a.core.call('getSoftLimitJoint')[2].values['soft_limit']
    q = a.joints()[joint]
    # towards the farther soft limit, so that no soft limit comes near
    direction = 1.0 if lims[joint].upper - q > q - lims[joint].lower else -1.0
    t = TRACKING[kind]
    a.offset_act(joint, direction * t * (1 - NEAR))
    a.steps(0.1)
    assert a.alarms() == [], a.alarms()
    a.offset_act(joint, direction * t * (1 + NEAR))
    a.core.step()
    assert a.alarms() == [ALARM_TRACKING_ERROR]
    assert a.cfg.joints[joint].name in a.core.alarms[ALARM_TRACKING_ERROR].description


def test_batch_checks_agree_with_the_per_point_rules():
    """rows_outside (the planners' batch check) flags exactly the rows ``outside`` names."""
    from act_interface.motion.limits import CartesianBox, JointLimits
    rng = np.random.default_rng(7)
    joints = JointLimits(np.array([[-1.0, 1.0], [-2.0, 0.5], [0.0, 3.0]]))
    q = rng.uniform(-2.5, 3.5, size=(500, 3))
    q[:5] = [[-1.0, -2.0, 0.0], [1.0, 0.5, 3.0], [1.0 + 5e-10, 0, 1], [1.0 + 2e-9, 0, 1],
             [0.0, -2.0 - 2e-9, 1.0]]                     # on, just inside, just outside
    expected = [bool(joints.outside(row, 1e-9)) for row in q]
    assert joints.rows_outside(q).tolist() == expected
    assert expected[:5] == [False, False, False, True, True] and 0 < sum(expected) < 500
    box = CartesianBox(np.array([[-0.5, 0.5], [-0.2, 0.3], [0.0, 1.0]]))
    p = rng.uniform(-0.7, 1.2, size=(500, 3))
    expected = [bool(box.outside(row, 1e-9)) for row in p]
    assert box.rows_outside(p).tolist() == expected and 0 < sum(expected) < 500
