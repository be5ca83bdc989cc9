"""Collisions refused at planning time: in the core and through the node.

Every motion type is checked against self collision, the floor and the cell's fixed boxes in a
collision world of the core's own before it is queued; a colliding motion answers VALUE_ERR
with the pair and where on the path, and nothing moves.  The independent reference for "it
would have collided" is the live simulation: the same motion run with the check off raises
the runtime alarm 0x401 (or the collision world's own check of the configuration named).
"""

import math

import numpy as np
import pytest
from ros_helpers import NodeUnderTest, carpos, rpy_deg

from act_interface import errors
from act_interface.codes import ALARM_COLLISION
from act_interface.collision import CollisionWorld
from act_interface.core import ActCore, CarPos
from act_interface.kinematics import Kinematics
from act_interface.motion import MotionPlanner, MotionSettings
from act_interface.motion.collision import CollisionCheck
from act_interface.robot import load_config
from act_interface.sim import BoxSpec, Simulation, add_objects, parse_objects

FLOOR_PTP = [0, 105, 60, 0, 0, 0]          # the 6-axis arm folds down into the floor
# a fixed box 110 mm in front of the 6-axis arm's home pose, and a free part (not an obstacle)
OBJECTS = 'wall 430 0 300 40 400 600 0; part 400 300 25 50 50 50 0.2'


def core_with(name='articulated_6axis', objects='', check=True):
    cfg = load_config(name)
    sim = Simulation(cfg)
    specs = parse_objects(objects)
    add_objects(sim, specs)
    core = ActCore(cfg, sim, collision_check=check, objects=specs)
    core.call('servoON')
    core.step()
    core.call('setSpeedJoint', spd_ratio=50)
    core.call('setSpeedCartesian', spd_ratio=50)
    return core, sim


def steps(core, n):
    for _ in range(n):
        core.step()


def home_pose(core):
    return core.kin.tcp_in_robot(np.array(core.cfg.home, dtype=float))


def car(T):
    m = np.array(T, dtype=float)[:3, :4].copy()
    m[:, 3] *= 1000.0
    return CarPos([float(v) for v in m.reshape(12)], 0.0, 0)


def test_ptp_through_the_floor_is_refused_and_nothing_moves():
    core, sim = core_with()
    try:
        q0 = core.snapshot().q.copy()
        code, comment, _ = core.call('movePTPJointAbs', joint_points=FLOOR_PTP)
        assert code == errors.VALUE_ERR
        assert 'floor' in comment and '% of its path' in comment and 'J2' in comment
        assert 'deg' in comment and 'collision_check' in comment
        steps(core, 50)
        assert core.executor.queue_length == 0 and not core.alarms
        np.testing.assert_allclose(core.snapshot().q, q0, atol=1e-6)
        # the same motion with the check off reaches the floor: the simulation alarms 0x401
        core.set_collision_check(False)
        code, _, ans = core.call('movePTPJointAbs', joint_points=FLOOR_PTP)
        assert code == errors.OK
        for _ in range(3000):
            core.step()
            if core.alarms:
                break
        assert ALARM_COLLISION in core.alarms
    finally:
        core.close()
        sim.close()


@pytest.mark.parametrize('kind', ['linear', 'circular', 'ptp_cartesian', 'home'])
def test_every_motion_type_is_checked_against_the_fixed_objects(kind):
    core, sim = core_with(objects=OBJECTS)
    try:
        T0 = home_pose(core)
        Tg = T0.copy()
        Tg[0, 3] += 0.13          # into the wall at x = 410 .. 450 mm
        if kind == 'linear':
            res = core.call('moveLinearCartesianAbs', car_point=car(Tg))
        elif kind == 'circular':
            Tv = T0.copy()
            Tv[0, 3] += 0.15
            Tv[1, 3] += 0.1
            Tg2 = T0.copy()
            Tg2[1, 3] += 0.2
            res = core.call('moveCircularCartesianAbs', car_point_r=car(Tv), car_point_t=car(Tg2))
        elif kind == 'ptp_cartesian':
            res = core.call('movePTPCartesianAbs', car_point=car(Tg))
        else:
            # home behind the wall: move away with the check off, then goHome is refused
            core.set_collision_check(False)
            q_far = core.kin.ik(Tg, np.array(core.cfg.home, dtype=float)).q
            code, _, ans = core.call('setHome', joint_point=core.joints_from_si(q_far))
            assert code == errors.OK
            core.set_collision_check(True)
            res = core.call('goHome')
        code, comment, _ = res
        assert code == errors.VALUE_ERR, comment
        assert 'object' in comment and 'wall' in comment, comment
        assert core.executor.queue_length == 0
    finally:
        core.close()
        sim.close()


def test_a_free_part_is_no_obstacle_and_free_motions_pass():
    core, sim = core_with(objects=OBJECTS)
    try:
        T0 = home_pose(core)
        Tg = T0.copy()
        Tg[1, 3] += 0.15
        code, comment, ans = core.call('moveLinearCartesianAbs', car_point=car(Tg))
        assert code == errors.OK, comment
        assert core.collisions.world.skipped_parts == ('part',)
    finally:
        core.close()
        sim.close()


def test_collision_error_carries_the_pair_and_the_place():
    cfg = load_config('articulated_6axis')
    planner = MotionPlanner(Kinematics(cfg), cfg)
    s = MotionSettings.from_config(cfg, 0.5, 0.5)
    with CollisionWorld(cfg) as world:
        check = CollisionCheck(world, planner.joint_limits)
        q0 = np.array(cfg.home, dtype=float)
        m = planner.ptp.plan(q0, np.radians(FLOOR_PTP), s)
        with pytest.raises(errors.CollisionError) as ei:
            check.check(m, None, what='movePTPJointAbs')
        e = ei.value
        assert e.code == errors.VALUE_ERR and e.kind == 'floor' and e.link_b == 'floor'
        assert 0.0 < e.fraction < 1.0 and e.distance_m < 1e-4 and len(e.q) == 6
        # the joints named are those of the path at that fraction, and they collide
        np.testing.assert_allclose(e.q, q0 + e.fraction * (np.radians(FLOOR_PTP) - q0),
                                   atol=1e-9)
        assert world.check(e.q) is not None
        # the sample before it on the path is free (the bound: 1 deg / 2 mm apart)
        sampled = world.sample(np.array([q0, np.radians(FLOOR_PTP)]))
        k = int(np.argmin(np.abs(sampled.u - e.fraction)))
        assert world.check(sampled.q[k - 1]) is None
        # a self collision is reported as such: search a target whose first contact is self
        rng = np.random.default_rng(5)
        lim = np.asarray(cfg.joint_soft_limits)
        found = None
        for _ in range(400):
            q1 = rng.uniform(lim[:, 0], lim[:, 1])
            try:
                m = planner.ptp.plan(q0, q1, s)
            except errors.CartesianLimitError:
                continue        # the control point leaves the box: refused before this check
            hit = check.first_collision(m)
            if hit is not None and hit.collision.kind == 'self':
                found = q1
                break
        assert found is not None
        with pytest.raises(errors.CollisionError, match='self: '):
            check.check(m)


def test_a_motion_out_of_a_contact_is_allowed_a_new_contact_is_not():
    """After a collision (alarm 0x401, say) the arm stands in contact: moving out of it must be
    possible, moving further in (a new pair) or back into it after it came free is refused."""
    cfg = load_config('articulated_6axis')
    planner = MotionPlanner(Kinematics(cfg), cfg)
    s = MotionSettings.from_config(cfg, 0.5, 0.5)
    home = np.array(cfg.home, dtype=float)
    with CollisionWorld(cfg) as world:
        check = CollisionCheck(world, planner.joint_limits)
        touch = check.first_collision(planner.ptp.plan(home, np.radians(FLOOR_PTP), s))
        q_touch = touch.q          # the fingers just touch the floor
        assert {c.kind for c in world.pairs(q_touch)} == {'floor'}
        assert check.first_collision(planner.ptp.plan(q_touch, home, s)) is None
        hit = check.first_collision(planner.ptp.plan(q_touch, np.radians(FLOOR_PTP), s))
        assert hit is not None and hit.fraction > 0.0
        assert (hit.collision.link_a, hit.collision.link_b) not in {
            (c.link_a, c.link_b) for c in world.pairs(q_touch)}
        # out of contact and back into it: the second contact counts
        q_out = q_touch + 0.5 * (home - q_touch)
        assert world.check(q_out) is None
        assert check.first_collision(planner.ptp.plan(q_touch, q_out, s)) is None
        m = planner.ptp.plan(q_touch, q_out, s)
        back = planner.ptp.plan(q_out, q_touch, s)
        assert check.first_collision(back) is not None and m.duration > 0.0


# ----------------------------------------------------------------- through the node

@pytest.fixture(scope='module')
def node():
    n = NodeUnderTest('articulated_6axis', '/coll', time_scale=4.0, objects=OBJECTS)
    yield n
    n.close()


@pytest.mark.ros
def test_node_refuses_colliding_motions_with_the_pair_and_nothing_moves(node):
    a = node
    a.reset()
    q0 = a.joints()
    code, comment = a.code('movePTPJointAbs', joint_points=FLOOR_PTP)
    assert code == errors.VALUE_ERR and 'floor' in comment and '% of its path' in comment
    p, R = a.pose()
    code, comment = a.code('moveLinearCartesianAbs',
                           car_point=carpos(p + [130.0, 0.0, 0.0], rpy_deg(R)))
    assert code == errors.VALUE_ERR and 'wall' in comment, comment
    st = a.ok('getState').state
    assert not st & 0x06   # neither moving nor alarmed
    np.testing.assert_allclose(a.joints(), q0, atol=1e-3)
    # free motions pass
    a.ok('moveLinearCartesianAbs', car_point=carpos(p + [0.0, 100.0, 0.0], rpy_deg(R)))
    a.wait_idle()


@pytest.mark.ros
def test_node_parameter_switches_the_check_off():
    n = NodeUnderTest('articulated_6axis', '/coll_off', time_scale=4.0, collision_check=False)
    try:
        n.reset()
        n.ok('setSpeedJoint', spd_ratio=30)
        res = n.client.move('movePTPJointAbs', joint_points=FLOOR_PTP)
        # accepted, then stopped by the simulation's collision alarm: the second line stays
        assert res.return_id.id == errors.NG and 'collision' in res.return_id.comment
        assert [al.code for al in n.ok('getActiveAlarm').alarms] == [ALARM_COLLISION]
    finally:
        n.close()


def test_sampling_bound_is_the_worlds():
    # the check samples with the collision world's bound (docs/collision.md)
    from act_interface.collision import path_sampling
    assert path_sampling.DEFAULT_MAX_STEP_RAD == pytest.approx(math.radians(1.0))
    assert path_sampling.DEFAULT_MAX_STEP_M == pytest.approx(2e-3)
    assert path_sampling.DEFAULT_MAX_LINK_STEP_M == pytest.approx(2e-3)


# ---------------------------------------------------------- swept check = dense check -------

def planned_motions():
    """The planning benchmark's PTP, 500 mm line and 180 deg arc on the 6-axis arm."""
    cfg = load_config('articulated_6axis')
    kin = Kinematics(cfg)
    planner = MotionPlanner(kin, cfg)
    s = MotionSettings.from_config(cfg, joint_speed_ratio=0.5, cart_speed_ratio=0.5)
    q0 = np.radians([0.0, 10.0, -20.0, 0.0, 60.0, 0.0])
    Ta = kin.tcp_in_robot(q0)
    Ta[1, 3] = -0.25
    qa = kin.ik(Ta, q0).q
    Tl, Tv, Tc = Ta.copy(), Ta.copy(), Ta.copy()
    Tl[1, 3] = 0.25
    Tv[:3, 3] += [-0.15, 0.15, 0.0]
    Tc[:3, 3] += [0.0, 0.3, 0.0]
    q_ptp = qa + np.radians([40.0, -20.0, 25.0, 30.0, -30.0, 45.0])
    return cfg, Ta, {'ptp': planner.ptp.plan(qa, q_ptp, s),
                     'linear': planner.linear.plan(qa, Tl, s),
                     'circular': planner.circular.plan(qa, Tv, Tc, s)}


def answer(hit):
    if hit is None:
        return None
    c = hit.collision
    return hit.index, hit.fraction, c.kind, c.link_a, c.link_b, round(c.distance_m, 6)


@pytest.mark.parametrize('kind', ['ptp', 'linear', 'circular'])
def test_the_swept_check_answers_as_the_dense_one_near_contact(kind):
    """A plate under the motion at 20, 3, 0.5 and -1 mm from where the dense check (every
    sample) first finds contact: the swept check gives the same answer (sample, pair,
    distance), with and without leave_start_contacts, and at 20 mm it skips samples."""
    cfg, Ta, motions = planned_motions()
    path = CollisionCheck.path_of(motions[kind])
    x_mm, y_mm = Ta[0, 3] * 1000.0, 0.0

    def world_at(top_mm):
        return CollisionWorld(cfg, objects=[BoxSpec('plate', (x_mm, y_mm, top_mm - 10.0),
                                                    (300.0, 900.0, 20.0), 0.0)])

    def dense_hits(top_mm):
        with world_at(top_mm) as w:
            return w.check_motion(path, dense=True) is not None

    lo, hi = 0.0, Ta[2, 3] * 1000.0          # free with the plate on the floor, hit at the TCP
    assert not dense_hits(lo) and dense_hits(hi)
    while hi - lo > 0.05:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if dense_hits(mid) else (mid, hi)
    for gap_mm in (20.0, 3.0, 0.5, -1.0):
        with world_at(hi - 0.05 - gap_mm) as w:
            for leave in (False, True):
                swept = w.check_motion(path, leave_start_contacts=leave)
                dense = w.check_motion(path, leave_start_contacts=leave, dense=True)
                assert answer(swept) == answer(dense), (gap_mm, leave)
                assert (dense is None) == (gap_mm > 0.0) or leave, (gap_mm, dense)
            if gap_mm == 20.0:
                assert w.last_walk.visited < len(w.sample(path)) / 2


def test_the_swept_check_answers_as_the_dense_one_on_random_paths():
    """Random joint lines (up to 45 deg or 80 mm per joint, soft limits) on the 6- and 7-axis
    arms and the SCARA, some into the floor or the arm itself: the same first collision
    (sample, pair, distance)."""
    rng = np.random.default_rng(11)
    hits = inside = 0
    for name in ('articulated_6axis', 'articulated_7axis', 'scara_4axis'):
        cfg = load_config(name)
        lo, hi = cfg.joint_soft_limits.T
        with CollisionWorld(cfg) as w:
            step = np.array([0.8 if k == 'revolute' else 0.08 for k in cfg.joint_kinds])
            for _ in range(12):
                a = rng.uniform(lo, hi)
                path = [a, np.clip(a + rng.uniform(-step, step), lo, hi)]
                for leave in (False, True):
                    swept = w.check_motion(path, leave_start_contacts=leave)
                    assert answer(swept) == answer(w.check_motion(
                        path, leave_start_contacts=leave, dense=True)), (name, path, leave)
                    hits += swept is not None
                    inside += swept is not None and swept.index > 0
    assert hits >= 6 and inside >= 4
