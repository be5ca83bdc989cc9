"""The third release's decisions (spec section 9), edges 2-5 of issue 24, on the core and
through the node.

- getters return exactly the ACT values their setters were given (every getter of a setter);
- a zero-length linear move refused where one with length would be (another posture), and a
  7-axis elbow-only line never "OK and nothing";
- ignored rotation components removed by swing-twist about the kept axis (SCARA relative Rx /
  Ry of any size change nothing; Abs targets at pitch exactly 90 deg do not take their yaw from
  rounding; the 5-axis arm's relative roll about its own tool X);
- the via point's rotation, elbow and struct_flag ignored whatever they hold.

Expected values come from the contract; poses are measured (the simulation's feedback).
"""

import math

import numpy as np
import pytest

from act_interface import errors, geometry
from act_interface.core import ActCore, CarPos, CartSpeed, Limit
from act_interface.robot import available_configs, kind_of, kind_with_axes, load_config
from act_interface.sim import Simulation
from act_interface.units import Units

ALL = available_configs()
OK, VALUE_ERR = errors.OK, errors.VALUE_ERR
RNG_SEED = 24


# ----------------------------------------------------------------- pure: swing-twist

def _random_rotation(rng):
    return geometry.exp_so3(rng.normal(size=3) * rng.uniform(0, math.pi) / math.sqrt(3))


def test_swing_twist_recomposes_and_separates_the_axis():
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(500):
        R = _random_rotation(rng)
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        swing, angle = geometry.swing_twist(R, axis)
        twist = geometry.exp_so3(angle * axis)
        np.testing.assert_allclose(swing @ twist, R, atol=1e-12)
        # the swing turns about an axis perpendicular to ``axis``
        w = geometry.log_so3(swing)
        assert abs(w @ axis) < 1e-9
        assert -math.pi <= angle <= math.pi


def test_swing_twist_of_a_half_turn_swing_has_no_twist():
    for R in (geometry.rot_y(math.pi), geometry.rot_x(math.pi),
              geometry.rot_z(0.4) @ geometry.rot_y(math.pi)):
        swing, angle = geometry.swing_twist(R, [0.0, 0.0, 1.0])
        assert angle == 0.0
        np.testing.assert_array_equal(swing, R)


# ----------------------------------------------------------------- pure: the kinds' rule

def _deg(*rpy):
    return geometry.rpy_to_matrix(*np.radians(rpy))


SCARA = kind_of('scara', 4)
FIVE = kind_of('articulated', 5)
SIX = kind_of('articulated', 6)
TOOL_DOWN = _deg(180, 0, 30)


def test_the_axis_count_alone_names_the_kind():
    """A client knows only getManipInfo's axis count: each count belongs to one kind."""
    assert [kind_with_axes(n) for n in range(9)] == [
        None, 'cartesian', 'cartesian', 'cartesian', 'scara', 'articulated', 'articulated',
        'articulated', None]
    for (kind, axis_num) in [('cartesian', 2), ('scara', 4), ('articulated', 7)]:
        assert kind_of(kind, axis_num).kind == kind_with_axes(axis_num)


@pytest.mark.parametrize('rpy', [(120, 0, 0), (0, 120, 0), (180, 0, 0), (0, 180, 0),
                                 (-170, 0, 0), (0, -135, 0), (0, 90, 0)])
def test_scara_relative_roll_or_pitch_of_any_size_changes_nothing(rpy):
    np.testing.assert_allclose(SCARA.target_rotation(_deg(*rpy), TOOL_DOWN, True), TOOL_DOWN,
                               atol=1e-12)


def test_scara_relative_rotation_keeps_its_twist_about_z():
    """Roll and pitch together turn about Z too (swing-twist: Ry(b) Rx(a) has the twist
    -2 atan(tan(b/2) tan(a/2)) about Z); the SCARA keeps exactly that twist."""
    for a, b, c in ((20, 10, 15), (-170, 35, 0), (75, -120, 40)):
        a_, b_ = math.radians(a) / 2, math.radians(b) / 2
        twist = math.radians(c) - 2 * math.atan(math.tan(b_) * math.tan(a_))
        np.testing.assert_allclose(SCARA.target_rotation(_deg(a, b, c), TOOL_DOWN, True),
                                   geometry.rot_z(twist) @ TOOL_DOWN, atol=1e-12)


def test_scara_relative_yaw_is_kept_exactly():
    for yaw in (-170.0, -15.0, 0.5, 90.0, 179.0):
        got = SCARA.target_rotation(_deg(40, 0, yaw) if abs(yaw) < 100 else _deg(0, 0, yaw),
                                    TOOL_DOWN, True)
        np.testing.assert_allclose(got, geometry.rot_z(math.radians(yaw)) @ TOOL_DOWN,
                                   atol=1e-12)


def test_scara_abs_pitch_90_takes_no_yaw_from_rounding():
    """Rz(c) Ry(90) Rx(a) = Rz(c - a) Ry(90): built by rpy_to_matrix (cos 90 = 6e-17 in its
    first column) or written with exact zeros, the kept yaw is c - a, and the same."""
    for c, a in ((30.0, 0.0), (30.0, 10.0), (-120.0, 45.0)):
        rounded = _deg(a, 90, c)
        exact = np.round(rounded, 15)
        exact[np.abs(exact) < 1e-15] = 0.0
        want = geometry.rot_z(math.radians(c - a - 30.0)) @ TOOL_DOWN
        for R in (rounded, exact, _deg(0, 90, c - a)):
            np.testing.assert_allclose(SCARA.target_rotation(R, TOOL_DOWN, False), want,
                                       atol=1e-12)


def test_scara_abs_keeps_the_euler_yaw_and_the_arm_reaches_it():
    for rpy in ((180, 0, 75), (0, 0, 75), (20, 30, 75), (180, -40, 75)):
        got = SCARA.target_rotation(_deg(*rpy), TOOL_DOWN, False)
        np.testing.assert_allclose(got, geometry.rot_z(math.radians(45.0)) @ TOOL_DOWN,
                                   atol=1e-12)


def test_5axis_relative_roll_about_its_own_tool_x_changes_nothing():
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(50):
        R_ref = _random_rotation(rng)
        about_x = geometry.exp_so3(R_ref[:, 0] * rng.uniform(-math.pi, math.pi))
        np.testing.assert_allclose(FIVE.target_rotation(about_x, R_ref, True), R_ref,
                                   atol=1e-9)
        # any relative rotation sends the tool X where the whole rotation sends it
        R_rel = _random_rotation(rng)
        got = FIVE.target_rotation(R_rel, R_ref, True)
        np.testing.assert_allclose(got[:, 0], R_rel @ R_ref[:, 0], atol=1e-9)


def test_6axis_keeps_every_component():
    R_rel, R_ref = _deg(120, 180, 10), _deg(10, 20, 30)
    np.testing.assert_allclose(SIX.target_rotation(R_rel, R_ref, True), R_rel @ R_ref)
    np.testing.assert_array_equal(SIX.target_rotation(R_rel, R_ref, False), R_rel)


# ----------------------------------------------------------------- the core, stepped

class Arm:
    """A core on its simulation, stepped by the test, servo on, ratios 50 %."""

    def __init__(self, name, units='mm_deg'):
        self.cfg = load_config(name)
        self.sim = Simulation(self.cfg)
        self.core = ActCore(self.cfg, self.sim, Units(units), collision_check=False)
        self.core.step()
        for idl, kw in (('servoON', {}), ('setSpeedJoint', {'spd_ratio': 50}),
                        ('setSpeedCartesian', {'spd_ratio': 50})):
            self.ok(idl, **kw)
        for _ in range(3):
            self.core.step()

    def call(self, idl, **kw):
        code, comment, ans = self.core.call(idl, **kw)
        return code, comment, (ans.values if ans else {})

    def ok(self, idl, **kw):
        code, comment, values = self.call(idl, **kw)
        assert code == OK, f'{idl}: {code} {comment}'
        return values

    def run(self, max_s=30.0):
        n, limit = 0, int(max_s / self.core.cycle_s)
        while self.core.executor.moving or self.core.executor.queue_length:
            self.core.step()
            n += 1
            assert n <= limit, f'still moving after {max_s} s'
        for _ in range(int(0.3 / self.core.cycle_s)):
            self.core.step()

    def joints(self):
        return np.array(self.ok('getFeedbackPosJoint')['pos'][:self.cfg.axis_num])

    def pose(self):
        cp = self.ok('getFeedbackPosCartesian')['pos']
        m = np.asarray(cp.hg).reshape(3, 4)
        return m[:, 3], m[:, :3], cp

    def close(self):
        self.core.close()
        self.sim.close()


@pytest.fixture
def arm(request):
    a = Arm(request.param)
    yield a
    a.close()


def _hg(p, R):
    return [float(v) for v in np.hstack([R, np.reshape(p, (3, 1))]).reshape(12)]


@pytest.mark.parametrize('units', ['mm_deg', 'si'])
@pytest.mark.parametrize('name', ALL)
def test_every_getter_reads_what_its_setter_was_given(name, units):
    """spec sec. 9: exactly the values given (a round trip through SI changes the last digits
    of 30 deg, 60 deg, 503.54 mm), on every kind and in both unit modes."""
    a = Arm(name, units)
    try:
        si = units == 'si'
        # at start: the config's figures (12 significant digits; SI values as they are)
        home0 = a.ok('getHome')['joint_point']
        if not si:
            assert home0 == [float(f'{v:.12g}') for v in home0]
        lim = a.ok('getSoftLimitJoint')['soft_limit']
        inner = [Limit(upper=lv.upper - (0.1 + 0.01 * i), lower=lv.lower + 0.07)
                 for i, lv in enumerate(lim)]
        if si:
            inner = [Limit(upper=lv.upper * 0.999, lower=lv.lower * 0.999) for lv in lim]
        home = [lv.lower + (lv.upper - lv.lower) * (0.3 + 0.05 * i) for i, lv in enumerate(inner)]
        home[0] = 0.5235987755982988 if si else 30.0     # 30 deg: 29.999999999999996 by rad
        a.ok('setSoftLimitJoint', soft_limit=inner)
        a.ok('setHome', joint_point=home)
        assert a.ok('getHome')['joint_point'] == home
        got = a.ok('getSoftLimitJoint')['soft_limit']
        assert [(lv.upper, lv.lower) for lv in got] == [(lv.upper, lv.lower) for lv in inner]
        speeds = [v * 0.37 for v in a.ok('getMaxSpeedJoint')['speed']]
        a.ok('setMaxSpeedJoint', speed=speeds)
        assert a.ok('getMaxSpeedJoint')['speed'] == speeds
        cs = a.ok('getMaxSpeedCartesian')['speed']
        given = CartSpeed(translation=cs.translation * 0.123, rotation=cs.rotation * 0.61)
        a.ok('setMaxSpeedCartesian', speed=given)
        got = a.ok('getMaxSpeedCartesian')['speed']
        assert (got.translation, got.rotation) == (given.translation, given.rotation)
        for which in ('Joint', 'Cartesian'):
            t = a.ok(f'getMinAccelTime{which}')['acl_time'] * 1.7 + 0.0123
            a.ok(f'setMinAccelTime{which}', acl_time=t)
            assert a.ok(f'getMinAccelTime{which}')['acl_time'] == t
        L = 1.0 if si else 1000.0
        box = a.ok('getSoftLimitCartesian')
        p, _, _ = a.pose()
        # 503.54 mm (503.53999999999996 by metres) unless the arm stands beyond it
        x_mm = p[0] * 1000.0 / L
        x_up = (503.54 if x_mm < 503.0 else round(x_mm + 13.54, 2)) * L / 1000.0
        new = [Limit(upper=x_up, lower=box['x_limit'].lower),
               Limit(upper=box['y_limit'].upper - 0.01 / L, lower=box['y_limit'].lower),
               Limit(upper=box['z_limit'].upper, lower=box['z_limit'].lower + 0.003 / L)]
        a.ok('setSoftLimitCartesian', x_limit=new[0], y_limit=new[1], z_limit=new[2])
        got = a.ok('getSoftLimitCartesian')
        assert [(got[k].upper, got[k].lower) for k in ('x_limit', 'y_limit', 'z_limit')] \
            == [(lv.upper, lv.lower) for lv in new]
        R = geometry.rot_z(math.radians(0.3)) @ geometry.rot_x(math.radians(0.7))
        offset = _hg(np.array([0.1, -0.2, 0.3]) * (1e-3 if si else 1.0), R)
        a.ok('setBaseOffset', offset=offset)
        assert a.ok('getBaseOffset')['offset'] == offset
    finally:
        a.close()


@pytest.mark.parametrize('arm', ['scara_4axis'], indirect=True)
def test_zero_length_line_asking_for_another_posture_answers_like_a_posture_change(arm):
    """The SCARA's other arm (righty <-> lefty) is reachable where it stands (a PTP goes
    there), a line cannot change it: refused with length and without."""
    a = arm
    p, R, cp = a.pose()
    other = cp.struct_flag ^ 0x03        # the other arm (righty <-> lefty)
    code_long, comment_long, _ = a.call('moveLinearCartesianAbs', car_point=CarPos(
        _hg(p + [0.0, 0.0, -20.0], R), 0.0, other))
    code, comment, _ = a.call('moveLinearCartesianAbs', car_point=CarPos(_hg(p, R), 0.0, other))
    assert code == code_long == VALUE_ERR, (comment_long, comment)
    assert 'posture' in comment
    rel = CarPos(_hg([0.0, 0.0, 0.0], np.eye(3)), 0.0, other)
    assert a.call('moveLinearCartesianRel', car_point=rel)[0] == VALUE_ERR
    assert not a.core.executor.queue_length
    # the posture it stands in: accepted (a motion of nothing)
    assert a.call('moveLinearCartesianAbs', car_point=CarPos(_hg(p, R), 0.0,
                                                             cp.struct_flag))[0] == OK


@pytest.mark.parametrize('arm', ['articulated_7axis'], indirect=True)
def test_7axis_elbow_only_line_is_never_ok_and_nothing(arm):
    a = arm
    q0 = a.joints()
    elbow0 = a.pose()[2].elbow
    code, comment, _ = a.call('moveLinearCartesianRel',
                              car_point=CarPos(_hg([0.0, 0.0, 0.0], np.eye(3)), 30.0, 0))
    a.run()
    elbow = a.pose()[2].elbow
    if code == OK:       # the contract allows it only if the elbow turned
        assert elbow - elbow0 == pytest.approx(30.0, abs=0.05)
    else:
        assert code == VALUE_ERR and 'elbow' in comment, comment
        np.testing.assert_allclose(a.joints(), q0, atol=1e-6)
    # with a length it turns the elbow along the line
    a.ok('moveLinearCartesianRel', car_point=CarPos(_hg([0.0, 0.0, -5.0], np.eye(3)), 30.0, 0))
    a.run()
    assert a.pose()[2].elbow - elbow0 == pytest.approx(30.0, abs=0.05)
    # an elbow free (0x40) zero-length line: nothing asked, accepted
    assert a.call('moveLinearCartesianRel', car_point=CarPos(
        _hg([0.0, 0.0, 0.0], np.eye(3)), math.nan, 0x40))[0] == OK


@pytest.mark.parametrize('arm', ['scara_4axis'], indirect=True)
def test_scara_relative_ry_120_and_180_change_nothing_through_the_core(arm):
    a = arm
    q0 = a.joints()
    for rpy in ((0, 120, 0), (0, 180, 0), (120, 0, 0), (180, 0, 0)):
        rel = CarPos(_hg([0.0, 0.0, 0.0], _deg(*rpy)), 0.0, 0)
        for idl in ('moveLinearCartesianRel', 'movePTPCartesianRel'):
            a.ok(idl, car_point=rel)
            a.run()
            np.testing.assert_allclose(a.joints(), q0, atol=1e-3, err_msg=f'{idl} {rpy}')


@pytest.mark.parametrize('arm', ['scara_4axis'], indirect=True)
def test_scara_abs_pitch_90_reaches_the_same_joints_however_rounded(arm):
    a = arm
    p, _, _ = a.pose()
    rounded = _deg(10, 90, 40)                 # = Rz(30) Ry(90): the kept yaw is 30 deg
    exact = np.round(rounded, 15)
    exact[np.abs(exact) < 1e-15] = 0.0
    ends = []
    for R in (rounded, exact, _deg(0, 90, 30), _deg(180, 0, 30)):
        a.ok('movePTPCartesianAbs', car_point=CarPos(_hg(p, R), 0.0, 0))
        a.run()
        ends.append(a.joints())
        _, Rm, _ = a.pose()
        assert math.degrees(math.atan2(Rm[1, 0], Rm[0, 0])) == pytest.approx(30.0, abs=1e-3)
    for q in ends[1:]:
        np.testing.assert_allclose(q, ends[0], atol=1e-3)


@pytest.mark.parametrize('arm', ['cartesian_3axis', 'scara_4axis', 'articulated_5axis',
                                 'articulated_6axis', 'articulated_7axis'], indirect=True)
def test_the_via_point_rotation_elbow_and_struct_flag_are_ignored(arm):
    """spec sec. 8/9: only the via point's position is used; NaN, inf and any struct_flag in
    the rest are accepted and change nothing."""
    a = arm
    p0, R0, cp0 = a.pose()
    via_rel = [1.0, 0.0, 0.0, 5.0, 0.0, 1.0, 0.0, 5.0, 0.0, 0.0, 1.0, 0.0]
    for bad in (math.nan, math.inf, -math.inf):
        via = list(via_rel)
        for i in (0, 1, 2, 4, 5, 6, 8, 9, 10):
            via[i] = bad
        a.ok('moveCircularCartesianRel', car_point_r=CarPos(via, bad, 0xFFFFFFFF),
             car_point_t=CarPos(_hg([0.0, 10.0, 0.0], np.eye(3)), 0.0, 0))
        a.run()
        p, R, _ = a.pose()
        np.testing.assert_allclose(p - p0, [0.0, 10.0, 0.0], atol=1e-3)
        np.testing.assert_allclose(R, R0, atol=1e-6)
        a.ok('moveCircularCartesianRel',
             car_point_r=CarPos([1, 0, 0, -5.0, 0, 1, 0, -5.0, 0, 0, 1, 0], 0.0, 0),
             car_point_t=CarPos(_hg([0.0, -10.0, 0.0], np.eye(3)), 0.0, 0))
        a.run()
    # the via point's position is used: NaN there is refused, naming it
    via = list(via_rel)
    via[3] = math.nan
    code, comment, _ = a.call('moveCircularCartesianRel', car_point_r=CarPos(via, 0.0, 0),
                              car_point_t=CarPos(_hg([0.0, 10.0, 0.0], np.eye(3)), 0.0, 0))
    assert code == VALUE_ERR and 'car_point_r' in comment
