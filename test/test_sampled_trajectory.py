"""Sampled joint trajectories (FollowJointTrajectory) without ROS: the interpolation and its
edges, every refusal, and the core with the real simulation stepped by the test (tracking,
queueing, pause / resume / stop / cancel on the trajectory's path, tolerances).

The expected interpolation is written here from its definition (the polynomial that meets the
given positions / velocities / accelerations at both knots, as ros2_control's
joint_trajectory_controller uses), not taken from the module under test.
"""

import dataclasses
import math

import numpy as np
import pytest
from trajectory_helpers import collision_free, curve_distance, moveit_like, waypoints_in_limits

from act_interface import errors
from act_interface.core import (
    ActCore,
    JointTolerance,
    TrajectoryDefaults,
    TrajectoryGoal,
    TrajectoryPoint,
)
from act_interface.core.trajectory_goal import (
    GOAL_TOLERANCE_VIOLATED,
    INVALID_GOAL,
    INVALID_JOINTS,
    OLD_HEADER_TIMESTAMP,
    PATH_TOLERANCE_VIOLATED,
    SUCCESSFUL,
    UNLIMITED_S,
    prepare,
)
from act_interface.core.trajectory_monitor import SUCCESS_TEXT
from act_interface.executor import MotionExecutor
from act_interface.kinematics import Kinematics
from act_interface.motion import (
    Knot,
    MotionPlanner,
    MotionSettings,
    SampledChecks,
    SampledPath,
    TimedPoints,
)
from act_interface.motion.sampled import knots_from_points, points_ahead
from act_interface.robot import load_config
from act_interface.sim import Simulation
from act_interface.units import Units

DEG = math.pi / 180.0
ARMS = ['articulated_6axis', 'articulated_7axis', 'scara_4axis']


# ------------------------------------------------------------------ interpolation ------------

def _poly_through(ta, tb, a, b):
    """The lowest-degree polynomial meeting the given derivatives at ta and tb (a linear solve
    of the Hermite conditions: independent of the module's closed forms)."""
    rows, rhs = [], []
    for t, vals in ((ta, a), (tb, b)):
        for d, v in enumerate(vals):
            rows.append([math.factorial(k) / math.factorial(k - d) * t ** (k - d) if k >= d
                         else 0.0 for k in range(2 * len(a))])
            rhs.append(v)
    return np.linalg.solve(np.array(rows), np.array(rhs))


def test_segment_kind_follows_the_fields_of_both_knots():
    q = [np.array([0.1, -0.2]), np.array([0.5, 0.3]), np.array([0.2, 0.6]), np.array([0.0, 0.1])]
    v = [np.array([0.0, 0.0]), np.array([0.4, -0.2]), np.array([-0.3, 0.1]), np.array([0.0, 0.0])]
    a = [np.array([0.0, 0.0]), np.array([1.0, 0.5]), None, np.array([0.0, 0.0])]
    t = [0.0, 0.7, 1.5, 2.1]
    knots = [Knot(t[0], q[0], v[0], a[0]), Knot(t[1], q[1], v[1], a[1]),
             Knot(t[2], q[2], v[2], a[2]), Knot(t[3], q[3], None, None)]
    path = SampledPath(knots)
    assert path.kinds == ['quintic', 'cubic', 'linear']
    for j in range(2):
        c5 = _poly_through(t[0], t[1], [q[0][j], v[0][j], a[0][j]], [q[1][j], v[1][j], a[1][j]])
        c3 = _poly_through(t[1], t[2], [q[1][j], v[1][j]], [q[2][j], v[2][j]])
        for tt in np.linspace(t[0], t[1], 7)[:-1]:
            assert path.at_time(tt)[0][j] == pytest.approx(np.polyval(c5[::-1], tt), abs=1e-12)
        for tt in np.linspace(t[1], t[2], 7)[:-1]:
            assert path.at_time(tt)[0][j] == pytest.approx(np.polyval(c3[::-1], tt), abs=1e-12)
            qd = np.polyval(np.polyder(c3[::-1]), tt)
            assert path.at_time(tt)[1][j] == pytest.approx(qd, abs=1e-11)
        lin = q[2][j] + (q[3][j] - q[2][j]) * (1.9 - t[2]) / (t[3] - t[2])
        assert path.at_time(1.9)[0][j] == pytest.approx(lin, abs=1e-12)
    # every knot is met, with its velocity where the segment after it uses it
    for k, kind in zip(knots[:-1], path.kinds):
        qk, vk, ak = path.at_time(k.t)
        np.testing.assert_allclose(qk, k.q, atol=1e-12)
        if kind != 'linear':
            np.testing.assert_allclose(vk, k.qd, atol=1e-10)
        if kind == 'quintic':
            np.testing.assert_allclose(ak, k.qdd, atol=1e-9)
    # after the last point: hold it at rest; the path in u = t / T has the derivatives * T^k
    q_end, v_end, _ = path.at_time(5.0)
    np.testing.assert_allclose(q_end, q[3])
    assert not v_end.any()
    qu, du, ddu = path.eval(0.3)
    qt, vt, at = path.at_time(0.3 * path.T)
    np.testing.assert_allclose([qu, du, ddu], [qt, vt * path.T, at * path.T ** 2], atol=1e-12)


def test_edges_first_point_ahead_at_the_takeover_and_from_a_moving_state():
    q0 = np.array([0.2, -0.1])
    p = [np.array([0.5, 0.0]), np.array([0.8, 0.4])]
    v = [np.array([0.3, 0.1]), np.array([0.0, 0.0])]
    # first point ahead: a first segment from the state the arm stands in (at rest)
    k = knots_from_points(q0, [0.5, 1.0], p, v, [None, None])
    path = SampledPath(k)
    assert [kn.t for kn in k] == [0.0, 0.5, 1.0] and path.kinds == ['cubic', 'cubic']
    np.testing.assert_allclose(path.at_time(0.0)[0], q0)
    assert not path.at_time(0.0)[1].any()
    np.testing.assert_allclose(path.at_time(0.5)[1], v[0])
    # a point at the takeover stands for that state: its positions become the start, its
    # velocities the state's (0 at rest); no velocities given: a line
    k = knots_from_points(q0, [0.0, 1.0], [q0 + 0.001, p[1]], [np.array([0.001, 0.0]), None],
                          [None, None])
    assert [kn.t for kn in k] == [0.0, 1.0]
    np.testing.assert_allclose(k[0].q, q0)
    assert not k[0].qd.any()
    assert SampledPath(k).kinds == ['linear']
    # taking over from a moving state: the first segment starts with its velocity and
    # acceleration (continuous command), the kind of the first point's
    qd0, qdd0 = np.array([0.4, -0.2]), np.array([1.0, 0.5])
    a = [np.zeros(2), np.zeros(2)]
    path = SampledPath(knots_from_points((q0, qd0, qdd0), [0.5, 1.0], p, v, a))
    assert path.kinds == ['quintic', 'quintic']
    for got, want in zip(path.at_time(0.0), (q0, qd0, qdd0)):
        np.testing.assert_allclose(got, want, atol=1e-12)


def test_points_ahead_of_a_takeover():
    times = [0.0, 0.5, 1.0, 1.5]
    # stamp 0 (takeover at the trajectory's time 0): every point, the first one at 0
    rel, first = points_ahead(times, 0.0)
    assert first == 0 and rel.tolist() == times
    # the stamp 0.3 s ahead: the takeover is at -0.3 s of the trajectory's time
    rel, first = points_ahead(times, -0.3)
    assert first == 0 and rel.tolist() == pytest.approx([0.3, 0.8, 1.3, 1.8])
    # the stamp 0.7 s ago: the points behind are skipped, the next one 0.3 s ahead
    rel, first = points_ahead(times, 0.7)
    assert first == 2 and rel.tolist() == pytest.approx([0.3, 0.8])
    assert points_ahead(times, 1.6) is None
    # inside the trajectory, a first point closer than min_first_s is skipped (not the last)
    rel, first = points_ahead(times, 0.45, min_first_s=0.1)
    assert first == 2 and rel.tolist() == pytest.approx([0.55, 1.05])
    rel, first = points_ahead(times, 0.45, min_first_s=0.01)
    assert first == 1 and rel.tolist() == pytest.approx([0.05, 0.55, 1.05])
    rel, first = points_ahead(times, 1.45, min_first_s=0.1)          # the last is kept
    assert first == 3 and rel.tolist() == pytest.approx([0.05])
    rel, first = points_ahead(times, -0.05, min_first_s=0.1)         # before time 0: kept
    assert first == 0 and rel.tolist() == pytest.approx([0.05, 0.55, 1.05, 1.55])
    rel, first = points_ahead([0.2, 0.5], 0.15, min_first_s=0.1)     # after time 0: skipped
    assert first == 1 and rel.tolist() == pytest.approx([0.35])
    dense = np.arange(1, 11) * 0.004                                 # a stream's, 4 ms apart
    rel, first = points_ahead(dense, 0.007, min_first_s=0.02)        # every one within 20 ms
    assert first == 6 and rel.tolist() == pytest.approx([0.021, 0.025, 0.029, 0.033])
    rel, first = points_ahead(dense, 0.03, min_first_s=0.02)         # the last is kept
    assert first == 9 and rel.tolist() == pytest.approx([0.01])
    rel, first = points_ahead(dense, 0.008, min_first_s=0.02)        # one at the takeover
    assert first == 6 and rel.tolist()[0] == pytest.approx(0.02)
    rel, first = points_ahead(dense, 0.008)                          # kept without a minimum
    assert first == 1 and rel.tolist()[0] == 0.0


# ------------------------------------------------------------------ goal refusals ------------

CFG6 = load_config('articulated_6axis')
NAMES6 = list(CFG6.joint_names)
KINDS6 = list(CFG6.joint_kinds)


def _goal(names=None, points=None, **kw):
    names = NAMES6 if names is None else names
    pts = points if points is not None else [
        TrajectoryPoint(0.5, [0.1] * len(names), [0.0] * len(names)),
        TrajectoryPoint(1.0, [0.2] * len(names), [0.0] * len(names))]
    return TrajectoryGoal(list(names), pts, **kw)


def _code(goal):
    try:
        prepare(goal, NAMES6, KINDS6, list(CFG6.gripper.joints), TrajectoryDefaults(),
                now_ns=12_000_000_000)
    except errors.ActError as exc:
        return exc.error_code, exc.message
    return SUCCESSFUL, ''


@pytest.mark.parametrize('goal, code, words', [
    (_goal(names=[]), INVALID_JOINTS, 'names no joint'),
    (_goal(names=NAMES6[:5] + ['J7']), INVALID_JOINTS, "unknown joint 'J7'"),
    (_goal(names=['J1', 'J1']), INVALID_JOINTS, 'more than once: J1'),
    (_goal(names=['J1', 'gripper_finger_joint']), INVALID_JOINTS, 'gripper_cmd'),
    (_goal(names=['J1', 'J3']), INVALID_JOINTS, 'allow_partial_joints_goal'),
    (_goal(multi_dof_joint_names=['base']), INVALID_JOINTS, 'multi-DOF'),
    (_goal(component_tolerance_joints=['J1']), INVALID_JOINTS, 'multi-DOF'),
    (_goal(points=[]), INVALID_GOAL, 'no points'),
    (_goal(points=[TrajectoryPoint(1.0, [0.1] * 6), TrajectoryPoint(1.0, [0.2] * 6)]),
     INVALID_GOAL, 'increase strictly'),
    (_goal(points=[TrajectoryPoint(1.0, [0.1] * 6), TrajectoryPoint(0.5, [0.2] * 6)]),
     INVALID_GOAL, 'increase strictly'),
    (_goal(points=[TrajectoryPoint(-0.1, [0.1] * 6), TrajectoryPoint(0.5, [0.2] * 6)]),
     INVALID_GOAL, '>= 0'),
    (_goal(points=[TrajectoryPoint(0.0, [0.1] * 6)]), INVALID_GOAL, 'time_from_start > 0'),
    (_goal(points=[TrajectoryPoint(1.0, [0.1] * 5)]), INVALID_GOAL, '5 positions for 6'),
    (_goal(points=[TrajectoryPoint(1.0, [0.1] * 6, [0.0] * 3)]), INVALID_GOAL,
     '3 velocities for 6'),
    (_goal(points=[TrajectoryPoint(1.0, [0.1] * 6, [0.0] * 6, [0.0] * 7)]), INVALID_GOAL,
     '7 accelerations'),
    (_goal(points=[TrajectoryPoint(1.0, [0.1] * 6, effort=[0.0] * 6)]), INVALID_GOAL,
     'efforts are not accepted'),
    (_goal(points=[TrajectoryPoint(1.0, [0.1] * 6, [], [0.0] * 6)]), INVALID_GOAL,
     'accelerations without velocities'),
    (_goal(points=[TrajectoryPoint(1.0, [0.1] * 5 + [math.nan])]), INVALID_GOAL, 'finite'),
    (_goal(points=[TrajectoryPoint(1.0, [0.1] * 6, [math.inf] + [0.0] * 5)]), INVALID_GOAL,
     'finite'),
    (_goal(points=[TrajectoryPoint(math.nan, [0.1] * 6)]), INVALID_GOAL, '>= 0'),
    # a single point (the last) that is not at rest: JTC's
    # allow_nonzero_velocity_at_trajectory_end false (the edge check skipped it once)
    (_goal(points=[TrajectoryPoint(1.0, [0.1] * 6, [0.0] * 5 + [0.2])]), INVALID_GOAL,
     'last point must be at rest: joint J6'),
    (_goal(points=[TrajectoryPoint(0.5, [0.1] * 6, [0.1] * 6),
                   TrajectoryPoint(1.0, [0.2] * 6, [1e-6] + [0.0] * 5)]), INVALID_GOAL,
     'last point must be at rest: joint J1'),
    (_goal(start_stamp_ns=10_000_000_000), OLD_HEADER_TIMESTAMP, 'in the past'),
])
def test_each_refusal_answers_its_code(goal, code, words):
    got, message = _code(goal)
    assert got == code, message
    assert words in message, message


def test_partial_goals_when_allowed_and_the_end_at_rest_to_float_epsilon():
    partial = TrajectoryDefaults(allow_partial_joints_goal=True)
    g = prepare(_goal(names=['J3', 'J1']), NAMES6, KINDS6, [], partial)
    assert g.joints.tolist() == [2, 0]
    # JTC's zero for the last velocity: |v| <= float epsilon
    pts = [TrajectoryPoint(1.0, [0.1] * 6, [1e-8] * 6)]
    assert prepare(_goal(points=pts), NAMES6, KINDS6, [], TrajectoryDefaults()).times[-1] == 1.0


def test_tolerances_default_erase_override_and_bad_ones_keep_the_defaults():
    d = TrajectoryDefaults(trajectory={'J1': 0.02, 'J4': 0.03}, goal={'J6': 0.001},
                           goal_time_s=2.0)
    g = prepare(_goal(path_tolerance=[JointTolerance('J2', 0.3, -1.0), JointTolerance('J1', -1)],
                      goal_tolerance=[JointTolerance('J6', 0.0, 0.5, 2.0)],
                      goal_time_tolerance_s=0.0), NAMES6, KINDS6, [], d)
    inf = math.inf
    assert g.path.position.tolist() == [inf, 0.3, inf, 0.03, inf, inf]   # 0: not checked
    assert g.path.velocity.tolist() == [inf] * 6
    assert g.goal.position.tolist() == [inf] * 5 + [0.001]
    assert g.goal.velocity.tolist() == [0.01] * 5 + [0.5]     # stopped_velocity_tolerance
    assert g.goal.acceleration.tolist() == [inf] * 5 + [2.0]
    assert g.goal_time_s == 2.0 and not g.notes               # 0 = the default
    # JTC's defaults: nothing checked but the stopped velocity, the goal time unlimited
    g = prepare(_goal(), NAMES6, KINDS6, [], TrajectoryDefaults())
    assert g.path.position.tolist() == [inf] * 6 and g.goal.position.tolist() == [inf] * 6
    assert g.goal_time_s == UNLIMITED_S
    # a tolerance JTC cannot use (unknown joint, a negative value): every default, noted
    for bad in (dict(path_tolerance=[JointTolerance('J9', 0.1)]),
                dict(goal_tolerance=[JointTolerance('J2', 0.2), JointTolerance('J3', -0.5)]),
                dict(path_tolerance=[JointTolerance('J2', 0.1, math.nan)]),
                dict(goal_time_tolerance_s=-2.0)):
        g = prepare(_goal(**bad), NAMES6, KINDS6, [], d)
        assert g.path.position.tolist() == [0.02, inf, inf, 0.03, inf, inf], bad
        assert g.goal.position.tolist() == [inf] * 5 + [0.001] and g.goal_time_s == 2.0, bad
        assert len(g.notes) == 1 and 'default tolerances are used' in g.notes[0], g.notes


def test_a_stamp_in_the_past_with_its_end_ahead_is_accepted():
    pts = [TrajectoryPoint(t, [0.1 * t] * 6) for t in (0.5, 1.0, 1.5)]
    g = prepare(_goal(points=pts, start_stamp_ns=5_000_000_000), NAMES6, KINDS6, [],
                TrajectoryDefaults(), now_ns=6_200_000_000)
    assert g.stamp_ns == 5_000_000_000 and g.times.tolist() == [0.5, 1.0, 1.5]


# ------------------------------------------------------------------ the planner -------------

@pytest.fixture(scope='module')
def plan6():
    cfg = CFG6
    planner = MotionPlanner(Kinematics(cfg), cfg)
    s = MotionSettings.from_config(cfg, 0.5, 0.5)
    n = cfg.axis_num
    start_tol = np.full(n, 0.01)

    def plan(times, q, v=None, a=None, q0=cfg.home, tol=0.05, settle=0.5, settings=s):
        v = v if v is not None else [None] * len(times)
        a = a if a is not None else [None] * len(times)
        points = TimedPoints(np.array(times, dtype=float),
                             [np.asarray(x, dtype=float) for x in q], v, a)
        return planner.sampled.plan(np.array(q0, dtype=float), points, settings,
                                    SampledChecks(start_tol, tol, settle))
    return cfg, plan, s


def _refusal(fn):
    with pytest.raises(errors.ActValueError) as exc:
        fn()
    return str(exc.value)


def test_planner_refusals_name_the_place(plan6):
    cfg, plan, s = plan6
    h = np.array(cfg.home)
    up = h.copy()
    up[1] = 105 * DEG                         # J2 limit 110 deg
    msg = _refusal(lambda: plan([0.0, 1.0], [h + 0.02, up]))        # point at 0 too far
    assert 'J1 is 0.02 rad away' in msg and 'start tolerance 0.01 rad' in msg
    over = h.copy()
    over[1] = 115 * DEG
    msg = _refusal(lambda: plan([1.0], [over]))
    assert 'J2' in msg and 'soft limit' in msg and 't = 1 s' in msg
    assert '2.007 rad' in msg and 'deg' not in msg             # SI, as control_msgs
    # between the points: a cubic overshoots the limit although both points are inside
    msg = _refusal(lambda: plan([1.0, 1.5], [up, up], [np.array([0, 3.0, 0, 0, 0, 0]),
                                                       np.zeros(6)]))
    assert 'J2' in msg and 'soft limit' in msg
    # speed: J1 250 deg/s; 1.2 rad in 0.25 s on a line = 275 deg/s
    fast = h.copy()
    fast[0] = 1.2
    msg = _refusal(lambda: plan([0.25], [fast]))
    assert 'J1 speed' in msg and 'above its limit 4.363 rad/s' in msg
    # acceleration 1667 deg/s^2 (250 / 0.15): a quintic rest-to-rest of 0.5 rad in 0.35 s
    # peaks at 5.77 * 0.5 / 0.35^2 = 23.6 rad/s^2 = 1350 deg/s^2 ... 0.3 s: 1837 deg/s^2
    a_ok = h.copy()
    a_ok[0] = 0.5
    z = np.zeros(6)
    plan([0.35], [a_ok], [z], [z])
    msg = _refusal(lambda: plan([0.3], [a_ok], [z], [z]))
    assert 'J1 acceleration' in msg and 'by more than 5 %' in msg
    # the Cartesian box: z of the control point below 0 (the floor)
    low = np.array([0, 100, 0, 0, 0, 0]) * DEG   # the control point 137 mm below the floor
    msg = _refusal(lambda: plan([2.0], [low]))
    assert 'Cartesian soft limit' in msg and 'z' in msg and ' m ' in msg and 'mm' not in msg


def test_speed_limit_tolerance(plan6):
    cfg, plan, s = plan6
    h = np.array(cfg.home)
    for factor, accepted in ((1.04, True), (1.06, False)):
        q1 = h.copy()
        T = 0.4
        q1[0] = 250 * DEG * T * factor           # a line at 104 % / 106 % of J1's speed
        if accepted:
            plan([T], [q1])
        else:
            assert 'J1 speed' in _refusal(lambda q1=q1, T=T: plan([T], [q1]))


def test_executor_plays_the_reference_brakes_and_resumes_on_it(plan6):
    cfg, plan, s = plan6
    tr = moveit_like(cfg, waypoints_in_limits(cfg, cfg.home, np.random.default_rng(3)))
    m = plan(tr.times, tr.q, list(tr.qd), list(tr.qdd), settle=0.2)
    ex = MotionExecutor(cfg, q_initial=cfg.home)
    ex.enqueue(m)
    dt = cfg.cmd_cycle_s
    Q, U = [], []
    k = 0
    while ex.queue_length:
        sp = ex.step(dt)
        k += 1
        Q.append(sp.q)
        U.append(sp.progress if sp.active_id is not None else 1.0)
        if k == int(0.4 * m.info['reference_s'] / dt):
            assert ex.pause()
        if k == int(0.4 * m.info['reference_s'] / dt) + 200:
            assert ex.resume()
    Q = np.array(Q)
    # before the pause the command is the interpolated reference at t = k dt
    n0 = int(0.4 * m.info['reference_s'] / dt)
    ref = m.path.states(np.arange(1, n0) * dt)[0]
    np.testing.assert_allclose(Q[:n0 - 1], ref, atol=1e-12)
    # every command lies on the path: its own point at its u
    dev = max(np.max(np.abs(q - m.path.eval(u)[0])) for q, u in zip(Q, U))
    assert dev < 1e-12
    # and the brake stays within the accepted joint limits (finite differences)
    v_lim, a_lim, _ = m.joint_limits
    acc = np.diff(Q, 2, axis=0) / dt ** 2
    assert np.all(np.abs(np.diff(Q, axis=0) / dt) <= v_lim * 1.001)
    assert np.all(np.abs(acc) <= a_lim * 1.01)
    np.testing.assert_allclose(Q[-1], tr.q[-1], atol=1e-12)
    # the settling hold ends the motion settle_s after the end ...
    assert len(Q) * dt > m.info['reference_s'] + 200 * dt


def test_end_settle_ends_the_hold_only_at_rest_at_the_end(plan6):
    cfg, plan, s = plan6
    q1 = np.array(cfg.home)
    q1[0] += 0.2
    m = plan([0.5], [q1], [np.zeros(6)], [np.zeros(6)], settle=1.0)
    ex = MotionExecutor(cfg, q_initial=cfg.home)
    mid = ex.enqueue(m)
    ex.step(0.25)
    assert not ex.end_settle(mid)               # still on the way
    ex.step(0.3)
    assert ex.end_settle(mid) and not ex.end_settle(mid + 1)
    assert ex.step(0.004).finished == [mid]


# ------------------------------------------------------------------ the core ---------------

class Arm:
    """A core with its simulation, stepped by the test; ``history`` of (snapshot, setpoint q)."""

    def __init__(self, name):
        self.cfg = load_config(name)
        self.sim = Simulation(self.cfg)
        self.core = ActCore(self.cfg, self.sim, Units('si'))
        self.core.step()
        assert self.core.call('servoON')[0] == 0
        self.core.call('setSpeedJoint', spd_ratio=50)
        for _ in range(5):
            self.core.step()

    def step_until(self, done, max_s=60.0, every=None):
        out = []
        for k in range(int(max_s / self.core.cycle_s)):
            if done():
                return out
            snap = self.core.step()
            ex = self.core.executor
            out.append((snap, ex.command()[0], ex.progress, ex.active_id))
            if every is not None:
                every(k)
        raise AssertionError('not done in time')

    def trajectory(self, seed=1, scaling=0.5, moving=None):
        return collision_free(self.cfg, self.core.executor.end_state().q, seed * 100, scaling,
                              moving=moving)

    def close(self):
        self.sim.close()


@pytest.fixture(scope='module', params=ARMS)
def arm(request):
    a = Arm(request.param)
    yield a
    a.close()


def path_deviation(path, Q) -> float:
    """Largest distance (joint space, Euclidean) of the rows of Q from the path's curve."""
    return curve_distance(path.states(np.linspace(0.0, path.T, 40001))[0], Q)


def test_moveit_like_trajectory_tracks_and_a_ptp_queues_behind(arm):
    core, cfg = arm.core, arm.cfg
    tr = arm.trajectory()
    run = core.follow_joint_trajectory(tr.goal(cfg.joint_names))
    assert run.accepted, run.error_string
    target = np.array(cfg.home)
    code, comment, ans = core.call('movePTPJointAbs', joint_points=target.tolist())
    assert code == 0, comment
    assert ans.record.motion_id == run.motion_id + 1
    hist = arm.step_until(lambda: run.record.done.is_set())
    assert run.result() == (SUCCESSFUL, SUCCESS_TEXT)
    prismatic = np.array(cfg.joint_kinds) == 'prismatic'
    # measured against the interpolated reference (the command while it plays), each cycle
    Q = np.array([h[0].q for h in hist])
    t_ref = np.array([h[2] for h in hist]) * run.reference_s
    ref = run.reference.states(t_ref)[0]
    playing = (t_ref < run.reference_s) & (np.array([h[3] for h in hist]) == run.motion_id)
    err = np.abs(Q - ref)[playing]
    assert np.all(err < np.where(prismatic, 0.0005, 0.01))      # MoveIt-like tolerances
    final = np.abs(hist[-1][0].q - tr.q[-1])
    assert np.all(final < np.where(prismatic, 1e-4, 1e-3))
    # the interpolation itself against the time parameterisation it was sampled from
    t = np.linspace(0.0, tr.duration, 3000)
    interp = np.abs(run.reference.states(t)[0] - tr.reference(t)[0]).max()
    print(f'\n{cfg.name}: {len(tr.times)} points, {tr.duration:.2f} s; measured vs reference '
          f'p50 {np.percentile(err.max(axis=1), 50):.3g} max {err.max():.3g}, final '
          f'{final.max():.3g}, interpolation vs parameterisation {interp:.3g} (rad | m)')
    assert interp < 5e-4
    # the PTP starts where the trajectory ends, after it, and ends on its target
    assert not ans.record.done.is_set()
    arm.step_until(lambda: ans.record.done.is_set())
    assert ans.record.code == 0
    for _ in range(50):
        core.step()
    np.testing.assert_allclose(core.snapshot().q, target, atol=1e-4)


@pytest.fixture(scope='module')
def arm6():
    a = Arm('articulated_6axis')
    yield a
    a.close()


def _hold(arm, seconds):
    for _ in range(int(seconds / arm.core.cycle_s)):
        arm.core.step()


def test_pause_resume_keeps_to_the_path(arm6):
    core, cfg = arm6.core, arm6.cfg
    tr = arm6.trajectory(seed=4)
    run = core.follow_joint_trajectory(tr.goal(cfg.joint_names))
    T = run.reference_s
    cycle = core.cycle_s
    state = {}

    def every(k):
        if k == int(0.45 * T / cycle):
            assert core.call('pause')[0] == 0
            state['paused_at'] = k
        if 'paused_at' in state and k == state['paused_at'] + int(0.5 / cycle):
            state['held'] = core.snapshot().q.copy()
            assert core.executor.paused and not core.executor.moving
            assert core.call('resume')[0] == 0
    hist = arm6.step_until(lambda: run.record.done.is_set(), every=every)
    assert run.result()[0] == SUCCESSFUL
    Q = np.array([h[0].q for h in hist])
    C = np.array([h[1] for h in hist])
    dev_measured = path_deviation(run.reference, Q)
    dev_commanded = path_deviation(run.reference, C)
    # the arm stood still while paused, on the path, and took longer by about the pause
    k0 = state['paused_at']
    assert len(hist) * cycle > T + 0.45
    print(f'\npause/resume: largest distance from the trajectory\'s path: measured '
          f'{dev_measured:.3g} rad, commanded {dev_commanded:.3g} rad; '
          f'stood at u = {hist[k0 + int(0.45 / cycle)][2]:.4f}')
    assert dev_commanded < 1e-6 and dev_measured < 1e-4
    np.testing.assert_allclose(Q[-1], tr.q[-1], atol=1e-3)


def test_stop_and_cancel_decelerate_on_the_path_and_drop_the_queue(arm6):
    core, cfg = arm6.core, arm6.cfg
    for how in ('cancel', 'stop'):
        tr = arm6.trajectory(seed=5)
        run = core.follow_joint_trajectory(tr.goal(cfg.joint_names))
        after = core.call('movePTPJointAbs', joint_points=list(cfg.home))[2].record
        T = run.reference_s

        def every(k, run=run, how=how, T=T):
            if k == int(0.5 * T / core.cycle_s):
                if how == 'cancel':
                    assert core.cancel_motion(run.motion_id)
                else:
                    assert core.call('stop')[0] == 0
        hist = arm6.step_until(lambda run=run: run.record.done.is_set(), every=every)
        code, text = run.result()
        assert code == INVALID_GOAL and ('cancelled' in text if how == 'cancel'
                                         else 'stopped by stop' in text), text
        _hold(arm6, 0.2)
        assert after.done.is_set() and after.code != 0
        Q = np.array([h[0].q for h in hist] + [core.snapshot().q])
        dev = path_deviation(run.reference, Q)
        u_end = max(h[2] for h in hist if h[3] == run.motion_id)
        print(f'\n{how}: stopped at u = {u_end:.3f} (requested at 0.5), distance from the '
              f'path {dev:.3g} rad')
        assert 0.5 < u_end < 0.8 and dev < 1e-4
        assert not core.executor.queue_length
        np.testing.assert_allclose(core.executor.end_state().q, core.executor.command()[0])


def test_path_and_goal_tolerance_violations(arm6):
    core, cfg = arm6.core, arm6.cfg
    tr = arm6.trajectory(seed=6)
    tight = [JointTolerance('J2', 1e-12)]
    run = core.follow_joint_trajectory(tr.goal(cfg.joint_names, path_tolerance=tight))
    hist = arm6.step_until(lambda: run.record.done.is_set())
    code, text = run.result()
    assert code == PATH_TOLERANCE_VIOLATED and 'J2 position error' in text, text
    assert max(h[2] for h in hist if h[3] == run.motion_id) < 0.2   # stopped early
    _hold(arm6, 0.1)
    # the goal: a tolerance the arm cannot reach in the goal time
    tr = arm6.trajectory(seed=7)
    goal = tr.goal(cfg.joint_names, goal_tolerance=[JointTolerance('J1', 1e-14)],
                   goal_time_tolerance_s=0.1)
    run = core.follow_joint_trajectory(goal)
    hist = arm6.step_until(lambda: run.record.done.is_set())
    code, text = run.result()
    assert code == GOAL_TOLERANCE_VIOLATED and 'J1 position error' in text, text
    assert len(hist) * core.cycle_s == pytest.approx(run.reference_s + 0.1, abs=0.02)
    # within the default (stopped velocity) tolerance at once: the settling hold ends
    # within a few cycles
    tr = arm6.trajectory(seed=8)
    run = core.follow_joint_trajectory(tr.goal(cfg.joint_names))
    hist = arm6.step_until(lambda: run.record.done.is_set())
    assert run.result()[0] == SUCCESSFUL
    assert len(hist) * core.cycle_s < run.reference_s + 0.05


def test_a_subset_of_joints_in_any_order_the_others_hold(arm6):
    core, cfg = arm6.core, arm6.cfg
    q0 = core.snapshot().q.copy()
    tr = arm6.trajectory(seed=9, moving=[0, 2, 4])
    goal = tr.goal(cfg.joint_names, joints=[4, 0, 2])
    run = core.follow_joint_trajectory(goal)          # JTC's default: every joint
    assert run.error_code == INVALID_JOINTS and 'missing: J2, J4, J6' in run.error_string
    before = core.trajectories.defaults
    core.trajectories.defaults = dataclasses.replace(before, allow_partial_joints_goal=True)
    try:
        run = core.follow_joint_trajectory(goal)
    finally:
        core.trajectories.defaults = before
    hist = arm6.step_until(lambda: run.record.done.is_set())
    assert run.result()[0] == SUCCESSFUL, run.result()
    Q = np.array([h[0].q for h in hist])
    held = [1, 3, 5]
    assert np.abs(Q[:, held] - q0[held]).max() < 1e-4
    np.testing.assert_allclose(Q[-1][[4, 0, 2]], tr.q[-1][[4, 0, 2]], atol=1e-3)


def test_positions_only_and_velocities_only_trajectories(arm6):
    core, cfg = arm6.core, arm6.cfg
    q0 = core.executor.end_state().q
    for with_vel in (False, True):
        pts = []
        for i, t in enumerate(np.linspace(0.2, 2.0, 10)):
            q = q0 + 0.3 * np.sin(np.pi * t / 2.0) * np.array([1, 0.5, -0.5, 0, 1, 0])
            v = 0.3 * np.pi / 2 * np.cos(np.pi * t / 2.0) * np.array([1, 0.5, -0.5, 0, 1, 0])
            if i == 9:
                v = np.zeros(6)
            pts.append(TrajectoryPoint(float(t), q.tolist(), v.tolist() if with_vel else []))
        run = core.follow_joint_trajectory(TrajectoryGoal(list(cfg.joint_names), pts))
        assert run.accepted, run.error_string
        assert set(run.reference.kinds) == ({'cubic'} if with_vel else {'linear'})
        arm6.step_until(lambda run=run: run.record.done.is_set())
        assert run.result()[0] == SUCCESSFUL, run.result()
        q0 = core.executor.end_state().q


def test_state_refusals_move_nothing(arm6):
    core, cfg = arm6.core, arm6.cfg
    tr = arm6.trajectory(seed=10)
    q_before = core.snapshot().q.copy()
    # not where the arm stands: the point at time 0 is elsewhere
    moved = tr.goal(cfg.joint_names)
    moved.points[0].positions = (np.array(moved.points[0].positions) + 0.05).tolist()
    cases = [('start', moved, 'start tolerance')]
    for name, goal, words in cases:
        run = core.follow_joint_trajectory(goal)
        assert run.error_code == INVALID_GOAL and words in run.error_string, name
    core.call('servoOFF')
    _hold(arm6, 0.05)
    run = core.follow_joint_trajectory(tr.goal(cfg.joint_names))
    assert run.error_code == INVALID_GOAL and 'servo is off' in run.error_string
    core.call('servoON')
    _hold(arm6, 0.05)
    core.raise_alarm(0x400, 1, 'test alarm')
    run = core.follow_joint_trajectory(tr.goal(cfg.joint_names))
    assert run.error_code == INVALID_GOAL and 'alarm is active' in run.error_string
    assert core.call('clearAlarms')[0] == 0
    core.call('servoON')
    _hold(arm6, 0.05)
    assert not core.executor.queue_length
    np.testing.assert_allclose(core.snapshot().q, q_before, atol=1e-6)
    # servo off while a trajectory runs: aborted with the reason
    run = core.follow_joint_trajectory(tr.goal(cfg.joint_names))
    _hold(arm6, 0.3)
    core.call('servoOFF')
    _hold(arm6, 0.05)
    code, text = run.result()
    assert code == INVALID_GOAL and 'servoOFF' in text, text
    core.call('servoON')
    _hold(arm6, 0.05)


def test_gripper_command_force_limit_reaches_the_simulation(arm6):
    core, cfg = arm6.core, arm6.cfg
    g = cfg.gripper
    code, comment, ans = core.gripper_command(0.005, 10.0)
    assert code == 0, comment
    arm6.step_until(lambda: ans.record.done.is_set())
    assert arm6.sim._gripper.force_limit == 10.0
    _hold(arm6, 0.2)
    out = core.gripper_outcome(0.005)
    assert out.reached_goal and not out.stalled
    # an ACT gripper motion uses the full force again; a command above it is capped
    code, comment, ans = core.call('openGripper')
    arm6.step_until(lambda: ans.record.done.is_set())
    assert arm6.sim._gripper.force_limit == g.max_force
    code, comment, ans = core.gripper_command(g.open, 500.0)
    assert code == 0 and 'capped' in comment
    for bad in ((math.nan, 5.0), (0.5, 5.0), (0.01, math.inf)):
        code, comment, _ = core.gripper_command(*bad)
        assert code == errors.VALUE_ERR, comment
    arm6.step_until(lambda: ans.record.done.is_set())


def test_a_trajectory_into_the_floor_is_refused_before_it_moves(arm6):
    """The planning-time collision check covers sampled trajectories like every motion: a
    trajectory whose end lies in the floor is refused (INVALID_GOAL, the collision named) and
    nothing moves; the same trajectory without the check would be queued."""
    from act_interface.core.types import Limit
    core = arm6.core
    assert core.collision_check
    box = core.call('getSoftLimitCartesian')[2].values
    # The box's floor (z above -5 mm by default) would refuse the path first: opened, so
    # the collision check is what answers.
    wide = Limit(box['z_limit'].upper, -5.0)       # SI units: m
    assert core.call('setSoftLimitCartesian', x_limit=Limit(5.0, -5.0),
                     y_limit=Limit(5.0, -5.0), z_limit=wide)[0] == errors.OK
    try:
        q0 = core.snapshot().q.copy()
        floor = np.radians([0.0, 105.0, 60.0, 0.0, 0.0, 0.0])   # test_faults.py: in the floor
        goal = TrajectoryGoal(NAMES6, [TrajectoryPoint(3.0, list(floor), [0.0] * 6)])
        run = core.follow_joint_trajectory(goal)
        assert not run.accepted and run.error_code == INVALID_GOAL
        assert 'collision' in run.error_string and 'floor' in run.error_string, run.error_string
        assert ' rad' in run.error_string and 'deg' not in run.error_string   # SI
        assert not core.executor.queue_length
        _hold(arm6, 0.05)
        np.testing.assert_allclose(core.snapshot().q, q0, atol=1e-6)
    finally:
        assert core.call('setSoftLimitCartesian', **box)[0] == errors.OK
