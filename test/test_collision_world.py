"""Tests of the planning-time collision world (act_interface.collision.CollisionWorld) and its path
sampling, on the seven robot configs.

Independent references: coal (hpp-fcl) on the URDF's collision geometry placed by Pinocchio
(the :class:`CoalReference` of test_sim.py) for distances, Pinocchio's forward kinematics for
the sampling bound, and the live :class:`Simulation` for the collision filter.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from test_sim import CoalReference

from act_interface import errors
from act_interface.collision import CollisionWorld
from act_interface.robot import available_configs, load_config
from act_interface.sim import BoxSpec, Simulation, parse_objects
from act_interface.sim.contacts import CONTACT_TOLERANCE_M

CONFIGS = available_configs()
ARTICULATED = [n for n in CONFIGS if n.startswith('articulated')]
DEG = math.pi / 180.0
MM = 1e-3
TOUCH = CONTACT_TOLERANCE_M


@pytest.fixture(scope='module')
def cfgs():
    return {name: load_config(name) for name in CONFIGS}


@pytest.fixture(scope='module')
def refs(cfgs):
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = CoalReference(cfgs[name])
        return cache[name]

    return get


@pytest.fixture
def make_world():
    worlds = []

    def make(cfg, **kw):
        w = CollisionWorld(cfg, **kw)
        worlds.append(w)
        return w

    yield make
    for w in worlds:
        w.close()


def key_of(c) -> tuple:
    """A collision as the reference's key: ('self', a, b) sorted, or (kind, link, other)."""
    if c.kind == 'self':
        return ('self',) + tuple(sorted((c.link_a, c.link_b)))
    return (c.kind, c.link_a, c.link_b)


def random_gripper(cfg, rng):
    return float(rng.uniform(cfg.gripper.closed, cfg.gripper.open)) if cfg.gripper else None


def search(cfg, ref, rng, want, tries=20000):
    """A seeded random configuration (hard limits) where ``want(distances)`` holds."""
    lim = cfg.hard_limits
    for _ in range(tries):
        q = rng.uniform(lim[:, 0], lim[:, 1])
        d = ref.distances(q)
        if want(d):
            return q, d
    raise AssertionError('no configuration found')


# ---------------------------------------------------------------- one configuration ---------

@pytest.mark.parametrize('name', CONFIGS)
def test_home_is_free(name, cfgs, make_world):
    cfg = cfgs[name]
    world = make_world(cfg)
    grippers = [None] + ([cfg.gripper.open, cfg.gripper.closed] if cfg.gripper else [])
    for g in grippers:
        assert world.check(cfg.home, g) is None
        assert world.pairs(cfg.home, g) == []
    # the nearest pair at home is more than 5 mm apart (test_sim): free with a 4 mm margin too
    assert make_world(cfg, margin_m=4 * MM).check(cfg.home) is None
    assert len(grippers) == (3 if cfg.gripper else 1)


@pytest.mark.parametrize('name', CONFIGS)
def test_agrees_with_the_live_simulation(name, cfgs, make_world):
    """The same pairs as Simulation.contacts() (the same filter, reused): random poses within
    the hard limits, random gripper."""
    cfg = cfgs[name]
    world = make_world(cfg)
    rng = np.random.default_rng(11)
    lim = cfg.hard_limits
    checked = colliding = 0
    with Simulation(cfg) as sim:
        for _ in range(150):
            q = rng.uniform(lim[:, 0], lim[:, 1])
            g = random_gripper(cfg, rng)
            sim.reset(q, g)
            want = {key_of(c): -c.depth_m for c in sim.contacts()}
            got = {key_of(c): c.distance_m for c in world.pairs(q, g)}
            assert set(got) == set(want), (q, got, want)
            for k, d in got.items():
                assert min(d, 0.0) == pytest.approx(want[k], abs=1e-9)
            worst = world.check(q, g)
            assert (worst is None) == (not want)
            if worst is not None:
                assert worst.distance_m == min(got.values())
            checked += 1
            colliding += bool(want)
    assert checked == 150
    if name in ARTICULATED:
        assert colliding > 5


@pytest.mark.parametrize('name', CONFIGS)
@pytest.mark.parametrize('margin_mm', [0.0, 10.0])
def test_agrees_with_coal(name, margin_mm, cfgs, refs, make_world):
    """Every pair coal puts closer than its limit by more than 1 mm is reported, none that it
    puts more than 1 mm beyond (limit: the margin for the floor, touching for self pairs);
    distances near contact equal coal's within 0.5 mm (Bullet's cylinder on a plane is the
    least accurate: up to 0.41 mm; boxes agree to 1e-6 mm)."""
    cfg = cfgs[name]
    ref = refs(name)
    margin = margin_mm * MM
    world = make_world(cfg, margin_m=margin)
    rng = np.random.default_rng(7)
    lim = cfg.hard_limits
    checked = 0
    worst_error = 0.0
    hits = {'self': 0, 'floor': 0}
    for _ in range(100):
        q = rng.uniform(lim[:, 0], lim[:, 1])
        g = random_gripper(cfg, rng)
        got = {key_of(c): c.distance_m for c in world.pairs(q, g)}
        want = ref.distances(q, g)
        assert set(got) <= set(want), set(got) - set(want)
        for key, dist in want.items():
            limit = margin if key[0] == 'floor' else 0.0
            if dist < limit - 1 * MM:
                hits[key[0]] += 1
                assert key in got, f'{name} q={q}: missed {key} at {dist * 1000:.2f} mm'
                if dist > -1 * MM:   # near contact: the distance itself (deep: EPA's estimate)
                    assert got[key] == pytest.approx(dist, abs=0.5 * MM)
                    worst_error = max(worst_error, abs(got[key] - dist))
                assert got[key] < limit + TOUCH
            elif dist > limit + 1 * MM:
                assert key not in got, f'{name}: {key} reported, coal: {dist * 1000:.1f} mm'
        checked += 1
    assert checked == 100
    if name in ARTICULATED:
        assert hits['self'] >= 1 and hits['floor'] > 5, hits


@pytest.mark.parametrize('margin_mm', [5.0, 20.0])
def test_margin_to_a_box(margin_mm, cfgs, make_world):
    """The 1-axis carriage driven towards a fixed wall: with a margin it collides that much
    earlier (the face region of a box is exact), reported at its distance to the real wall."""
    cfg = cfgs['cartesian_1axis']
    margin = margin_mm * MM
    home = np.array(cfg.home)
    probe = make_world(cfg)
    carriage = probe.link_origins(home)[probe.link_names.index('carriage') - 1]
    face_x = carriage[0] + 0.06 + 0.05   # 50 mm ahead of the carriage's +x face (URDF: 120 mm)
    wall = [BoxSpec('wall', ((face_x + 0.01) / MM, carriage[1] / MM, carriage[2] / MM),
                    (20.0, 400.0, 400.0), 0.0)]
    path = [home, home + 0.08]
    fine = dict(max_step_m=0.05 * MM, max_link_step_m=0.05 * MM)
    assert probe.check_motion(path, **fine) is None
    at_touch = make_world(cfg, objects=wall).check_motion(path, **fine)
    hit = make_world(cfg, objects=wall, margin_m=margin).check_motion(path, **fine)
    assert at_touch.collision.link_b == hit.collision.link_b == 'wall'
    assert at_touch.q[0] - home[0] == pytest.approx(0.05, abs=0.2 * MM)
    assert hit.q[0] == pytest.approx(at_touch.q[0] - margin, abs=0.1 * MM)
    assert margin - 0.1 * MM < hit.collision.distance_m < margin + 0.1 * MM


@pytest.mark.parametrize('name', ARTICULATED)
def test_through_the_floor(name, cfgs, refs, make_world):
    """A configuration with a link deep in the floor and no self contact: ('floor', link),
    the link coal finds deepest."""
    cfg = cfgs[name]

    def floor_only(d):
        floor = min(v for k, v in d.items() if k[0] == 'floor')
        self_ = min(v for k, v in d.items() if k[0] == 'self')
        return floor < -5 * MM and self_ > 2 * MM

    q, d = search(cfg, refs(name), np.random.default_rng(1), floor_only)
    deepest = min((k for k in d if k[0] == 'floor'), key=d.get)
    c = make_world(cfg).check(q)
    assert (c.kind, c.link_a, c.link_b) == deepest
    assert c.distance_m == pytest.approx(d[deepest], abs=0.5 * MM)
    assert str(c).startswith(f'floor: {deepest[1]} - floor (')


@pytest.mark.parametrize('name', ARTICULATED)
def test_self_collision_found_by_search(name, cfgs, refs, make_world):
    """A configuration where two links of the arm overlap (coal) and nothing touches the floor:
    the world names that pair."""
    cfg = cfgs[name]

    def self_only(d):
        floor = min(v for k, v in d.items() if k[0] == 'floor')
        self_ = min(v for k, v in d.items() if k[0] == 'self')
        return self_ < -2 * MM and floor > 2 * MM

    q, d = search(cfg, refs(name), np.random.default_rng(2), self_only)
    deepest = min((k for k in d if k[0] == 'self'), key=d.get)
    c = make_world(cfg).check(q)
    assert c.kind == 'self' and key_of(c) == deepest
    assert c.distance_m == pytest.approx(d[deepest], abs=0.5 * MM)


@pytest.mark.parametrize('name', CONFIGS)
def test_a_fixed_box_of_the_cell_is_hit(name, cfgs, make_world):
    """A fixed box around the flange at home collides with it (as a BoxSpec and as the node's
    objects text); the same box as a free part is left out unless include_parts."""
    cfg = cfgs[name]
    probe = make_world(cfg)
    flange = probe.link_origins(cfg.home)[probe.link_names.index(cfg.flange_link) - 1]
    c_mm = tuple(float(v) for v in flange / MM)
    fixed = [BoxSpec('fixture', c_mm, (20.0, 20.0, 20.0), 0.0)]
    text = 'fixture {} {} {} 20 20 20 0'.format(*c_mm)
    part = [BoxSpec('part', c_mm, (20.0, 20.0, 20.0), 0.05)]
    for objects in (fixed, text):
        world = make_world(cfg, objects=objects)
        assert world.object_names == ('fixture',)
        c = world.check(cfg.home)
        assert c is not None and c.kind == 'object' and c.link_b == 'fixture', c
        assert c.distance_m < 0
    skipped = make_world(cfg, objects=part)
    assert skipped.skipped_parts == ('part',) and skipped.check(cfg.home) is None
    included = make_world(cfg, objects=part, include_parts=True)
    assert included.check(cfg.home).link_b == 'part'


def test_the_demo_table_is_hit_on_the_way_down(cfgs, make_world):
    """The demo cell (6-axis): lowering the arm onto the table collides with 'table' (fixed);
    the free part is not an obstacle."""
    from act_interface.tools.demo import LAYOUTS
    cfg = cfgs['articulated_6axis']
    world = make_world(cfg, objects=LAYOUTS['default']['objects'])
    assert world.object_names == ('table',) and world.skipped_parts == ('part',)
    q_down = cfg.home + np.array([0, 60, 0, 0, 30, 0]) * DEG
    hit = world.check_motion([cfg.home, q_down])
    assert hit is not None and hit.collision.kind == 'object', hit
    assert hit.collision.link_b == 'table' and 0.0 < hit.fraction < 1.0
    assert str(hit).startswith(f'collision at {hit.fraction * 100:.1f} % of the path')


@pytest.mark.parametrize('name', ['articulated_6axis', 'scara_4axis'])
def test_the_demo_poses_are_free(name, cfgs, make_world):
    """The demo program's poses (pick, place, above them, the circle's via point), solved by
    the kinematics from home, with the demo's cell and tool: no collision, gripper open."""
    from act_interface.kinematics import Kinematics
    from act_interface.tools.demo import LAYOUTS
    cfg = cfgs[name]
    lay = dict(LAYOUTS['default'], **LAYOUTS.get(name, {}))
    world = make_world(cfg, objects=lay['objects'])
    kin = Kinematics(cfg)
    tool = np.eye(4)
    tool[2, 3] = lay['tool_mm'] * MM
    T0 = kin.tcp_in_robot(cfg.home, tcp_in_flange=tool)
    fw, lat, up, down = lay['forward'], lay['lateral'], lay['above'], lay['depth']
    offsets = [(fw, -lat, up), (fw, -lat, down), (fw, -lat, up), (lay['via_forward'], 0, up),
               (fw, lat, up), (fw, lat, down), (fw, lat, up), (0, 100, 0)]
    q = np.array(cfg.home)
    assert world.check(q) is None
    checked = 0
    for off in offsets:
        T = T0.copy()
        T[:3, 3] += np.array(off) * MM
        q = kin.ik(T, q, tcp_in_flange=tool).q
        assert world.check(q, cfg.gripper.open) is None, (off, world.check(q))
        checked += 1
    assert checked == len(offsets) == 8


# ---------------------------------------------------------------- paths ----------------------

def floor_distance(ref, q) -> float:
    return min(v for k, v in ref.distances(q).items() if k[0] == 'floor')


def first_contact(ref, path, lo=0.0, hi=0.5) -> float:
    """Bisection (coal) for the first u where a link touches the floor, path free at lo."""
    assert floor_distance(ref, path(lo)) > TOUCH and floor_distance(ref, path(hi)) < TOUCH
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if floor_distance(ref, path(mid)) > TOUCH else (lo, mid)
    return hi


@pytest.mark.parametrize('name', ARTICULATED)
def test_a_path_through_the_floor_is_reported_where_it_enters(name, cfgs, refs, make_world):
    """home -> into the floor -> back home, as a function and as waypoints: the first
    colliding sample is the first after coal's first contact, and the sample before is free."""
    cfg, ref = cfgs[name], refs(name)
    home = np.array(cfg.home)

    def self_clear(q):
        return min(v for k, v in ref.distances(q).items() if k[0] == 'self') > 1 * MM

    rng = np.random.default_rng(3)
    while True:  # deep in the floor at the end, no self contact on the way (coal)
        q_floor, d = search(cfg, ref, rng, lambda d: min(
            v for k, v in d.items() if k[0] == 'floor') < -20 * MM)
        if all(self_clear(home + (q_floor - home) * t) for t in np.linspace(0, 1, 60)):
            break
    world = make_world(cfg)
    bump = lambda u: home + (q_floor - home) * math.sin(math.pi * u)
    vee = lambda u: home + (q_floor - home) * (1.0 - abs(2.0 * u - 1.0))
    checked = 0
    for path, given in ((bump, bump), (vee, [home, q_floor, home])):
        hit = world.check_motion(given)
        assert hit is not None and hit.collision.kind == 'floor', hit
        u_star = first_contact(ref, path)
        sampled = world.sample(given)
        assert sampled.u[hit.index] == hit.fraction
        np.testing.assert_array_equal(sampled.q[hit.index], hit.q)
        assert sampled.u[hit.index - 1] - 1e-9 <= u_star <= hit.fraction + 1e-9
        assert world.check(sampled.q[hit.index - 1]) is None
        # the same samples through check_path: the same index and fraction
        again = world.check_path(sampled.q, u=sampled.u)
        assert (again.index, again.fraction) == (hit.index, hit.fraction)
        assert world.check_path(sampled.q).fraction == pytest.approx(
            hit.index / (len(sampled) - 1), abs=1e-15)
        checked += 1
    assert checked == 2


def link_origins_pinocchio(cfg):
    """``q, gripper -> (L, 3)`` origins of every link but the base, the world's link order."""
    model = pin.buildModelFromUrdf(str(cfg.urdf_path))
    data = model.createData()
    frames = {f.name: i for i, f in enumerate(model.frames) if f.type == pin.FrameType.BODY}

    def fk(q, gripper, link_names):
        qf = pin.neutral(model)
        values = dict(zip(cfg.joint_names, q))
        for j in (cfg.gripper.joints if cfg.gripper else ()):
            values[j] = gripper
        for jname, v in values.items():
            qf[model.joints[model.getJointId(jname)].idx_q] = v
        pin.framesForwardKinematics(model, data, qf)
        return np.array([data.oMf[frames[n]].translation for n in link_names])

    return fk


@pytest.mark.parametrize('name', CONFIGS)
def test_the_sampling_bound_holds(name, cfgs, make_world):
    """Random waypoint paths and random smooth path functions: between consecutive samples no
    joint moves more than 1 deg | 2 mm and no link origin more than 2 mm (Pinocchio's FK);
    the ends and every waypoint are samples; u increases from 0 to 1."""
    cfg = cfgs[name]
    world = make_world(cfg)
    fk = link_origins_pinocchio(cfg)
    links = world.link_names[1:]
    rng = np.random.default_rng(4)
    lim = cfg.joint_soft_limits
    step = np.array([1 * DEG if k == 'revolute' else 2 * MM for k in cfg.joint_kinds])
    checked = 0
    for case in range(10):
        g = random_gripper(cfg, rng)
        if case < 6:
            wps = rng.uniform(lim[:, 0], lim[:, 1], size=(int(rng.integers(2, 5)), cfg.axis_num))
            path = wps
        else:
            a, b = rng.uniform(lim[:, 0], lim[:, 1], size=(2, cfg.axis_num))
            w = rng.uniform(0.5, 3.0, size=cfg.axis_num)
            path = lambda u, a=a, b=b, w=w: a + (b - a) * (0.5 - 0.5 * np.cos(math.pi * w * u))
        s = world.sample(path, g)
        assert s.u[0] == 0.0 and s.u[-1] == 1.0 and np.all(np.diff(s.u) > 0)
        if case < 6:
            for i, wp in enumerate(wps):
                k = int(np.flatnonzero(np.isclose(s.u, i / (len(wps) - 1), atol=1e-15))[0])
                np.testing.assert_allclose(s.q[k], wp, atol=1e-15)
        else:
            np.testing.assert_allclose(s.q[[0, -1]], [path(0.0), path(1.0)], atol=1e-15)
        dq = np.abs(np.diff(s.q, axis=0))
        assert np.all(dq <= step * (1 + 1e-12)), dq.max(axis=0) / step
        p = np.array([fk(q, g, links) for q in s.q])
        dp = np.linalg.norm(np.diff(p, axis=0), axis=2)
        assert dp.max() <= 2 * MM, dp.max()
        assert s.max_link_step_m == pytest.approx(dp.max(), abs=1e-6)
        checked += 1
    assert checked == 10
    # tighter bounds are met too
    s = world.sample(wps, max_step_rad=0.5 * DEG, max_step_m=1 * MM, max_link_step_m=1 * MM)
    assert np.all(np.abs(np.diff(s.q, axis=0)) <= step / 2 * (1 + 1e-12))
    assert s.max_link_step_m <= 1 * MM


def test_a_box_in_the_way_of_a_path(cfgs, make_world):
    """J1 sweeps 180 deg; a fixed box where the flange is at J1 = 90 deg is hit before the
    middle; without it the path is free."""
    cfg = cfgs['articulated_6axis']
    home = np.array(cfg.home)
    q_mid = home.copy()
    q_mid[0] = 90 * DEG
    probe = make_world(cfg)
    flange = probe.link_origins(q_mid)[probe.link_names.index(cfg.flange_link) - 1]
    box = [BoxSpec('post', tuple(flange / MM), (30.0, 30.0, 30.0), 0.0)]
    start, end = home.copy(), home.copy()
    start[0], end[0] = 0.0, 180 * DEG - 15 * DEG
    assert probe.check_motion([start, end]) is None
    hit = make_world(cfg, objects=box).check_motion([start, end])
    assert hit.collision.kind == 'object' and hit.collision.link_b == 'post'
    assert 0.3 < hit.fraction < 90 / 165


# ---------------------------------------------------------------- independence, input ------

def test_never_touches_the_live_simulation(cfgs):
    """Separate clients; checks in the world leave the simulation bit-identical, stepping the
    simulation changes nothing in the world, closing one leaves the other working."""
    cfg = cfgs['articulated_6axis']
    sim = Simulation(cfg)
    world = CollisionWorld(cfg)
    try:
        assert world.client != sim._world.client
        sim.set_servo(True)
        for _ in range(5):
            sim.command(cfg.home)
            sim.step()
        before = (sim.feedback(), sim.link_in_world(cfg.flange_link), sim.time)
        q_floor = cfg.home.copy()
        q_floor[1] = 110 * DEG
        assert world.check(q_floor).kind == 'floor'
        assert world.check_motion([cfg.home, q_floor]) is not None
        after = (sim.feedback(), sim.link_in_world(cfg.flange_link), sim.time)
        np.testing.assert_array_equal(before[0].q, after[0].q)
        np.testing.assert_array_equal(before[0].qd, after[0].qd)
        np.testing.assert_array_equal(before[1], after[1])
        assert before[2] == after[2] and sim.collisions() == []
        # the other way round: the sim driven into the floor, the world unchanged
        sim.reset(q_floor)
        assert sim.collisions()
        assert world.check(cfg.home) is None
        world.close()
        world.close()  # idempotent
        sim.step()
        assert sim.collisions()
    finally:
        world.close()
        sim.close()
    with CollisionWorld(cfg) as w2, Simulation(cfg) as s2:
        s2.close()
        assert w2.check(cfg.home) is None


def test_bad_input_raises_act_value_error(cfgs, make_world):
    cfg = cfgs['articulated_6axis']
    world = make_world(cfg)
    home = np.array(cfg.home)
    nan = home.copy()
    nan[2] = math.nan
    calls = [
        lambda: world.check(home[:5]),
        lambda: world.check(nan),
        lambda: world.check(np.append(home, 0.0)),
        lambda: world.check(home, gripper=math.nan),
        lambda: world.check(home, gripper='open'),
        lambda: world.check(home, gripper=[0.01, 0.02]),
        lambda: world.check(['a'] * 6),
        lambda: world.pairs(nan),
        lambda: world.check_path([home, nan]),
        lambda: world.check_path(home),
        lambda: world.check_path(np.zeros((0, 6))),
        lambda: world.check_path([home, home], u=[0.0]),
        lambda: world.check_motion([home, nan]),
        lambda: world.check_motion(np.zeros((3, 5))),
        lambda: world.check_motion(lambda u: home[:4]),
        lambda: world.check_motion(lambda u: nan),
        lambda: world.check_motion(lambda u: home + (u > 0.5)),  # jumps
        lambda: world.sample([home, home], max_step_rad=0.0),
        lambda: world.sample([home, home], max_link_step_m=math.inf),
        lambda: world.sample(lambda u: home, min_intervals=0),
        lambda: make_world(cfg, margin_m=-1e-3),
        lambda: make_world(cfg, margin_m=math.nan),
        lambda: make_world(cfg, margin_m=1.0),
        lambda: make_world(cfg, objects=[{'name': 'box'}]),
        lambda: make_world(cfg, objects=['table 400 0 280 300 500 40 0']),
        lambda: make_world(cfg, objects=42),
        lambda: make_world(cfg, objects='table 400 0 280 300 500'),
        lambda: make_world(cfg, objects=[BoxSpec('b', (0, 0, 0), (0.0, 1, 1), 0.0)]),
        lambda: make_world(cfg, objects=[BoxSpec('b', (0, 0, math.nan), (1, 1, 1), 0.0)]),
        lambda: make_world(cfg, objects=[BoxSpec('b', (0, 0, 0), (1, 1, 1), -1.0)]),
        lambda: make_world(cfg, objects=[BoxSpec('floor', (0, 0, 0), (1, 1, 1), 0.0)]),
        lambda: make_world(cfg, objects=parse_objects('a 0 0 0 1 1 1 0; a 5 5 5 1 1 1 0')),
    ]
    raised = 0
    for k, call in enumerate(calls):
        with pytest.raises(errors.ActValueError) as exc:
            call()
        assert str(exc.value), k
        raised += 1
    assert raised == len(calls) == 32
    # a robot without a gripper refuses a gripper position
    bare = load_config('articulated_6axis')
    import dataclasses
    bare = dataclasses.replace(bare, gripper=None, home=np.array(bare.home))
    with pytest.raises(errors.ActValueError, match='no gripper'):
        make_world(bare).check(bare.home, gripper=0.01)
    # and still works after a refused call
    assert world.check(home) is None
