"""Tests of the PyBullet simulation backend (act_interface.sim), on the seven robot configs.

The collision checks are compared with an independent implementation: Pinocchio places the
URDF's collision geometry and coal (hpp-fcl) computes the signed distances.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time

import coal
import numpy as np
import pinocchio as pin
import pytest

from act_interface import errors
from act_interface.codes import ALARM_EMERGENCY_STOP
from act_interface.geometry import matrix_to_rpy
from act_interface.robot import available_configs, load_config
from act_interface.sim import Simulation

CONFIGS = available_configs()
ARTICULATED = [n for n in CONFIGS if n.startswith('articulated')]
DEG = math.pi / 180.0
MM = 1e-3


@pytest.fixture(scope='module')
def cfgs():
    return {name: load_config(name) for name in CONFIGS}


@pytest.fixture
def make_sim():
    sims = []

    def make(cfg, **kw):
        s = Simulation(cfg, **kw)
        sims.append(s)
        return s

    yield make
    for s in sims:
        s.close()


# ---------------------------------------------------------------- the reference (coal) -----

class CoalReference:
    """Signed distances of the URDF collision shapes, by Pinocchio + coal.

    Pairs follow the rule the simulation documents: links on the same joint body or on
    bodies joined by one joint never collide, nor do the gripper's own links; every other
    pair does, and every link not on the base body can touch the floor (z = 0).
    """

    def __init__(self, cfg):
        self.cfg = cfg
        self.model = pin.buildModelFromUrdf(str(cfg.urdf_path))
        self.geom = pin.buildGeomFromUrdf(self.model, str(cfg.urdf_path),
                                          pin.GeometryType.COLLISION)
        self.data = self.model.createData()
        self.gdata = self.geom.createData()
        m, objs = self.model, self.geom.geometryObjects
        self.link = [m.frames[g.parentFrame].name for g in objs]
        joint = [g.parentJoint for g in objs]
        fingers = {m.getJointId(n) for n in (cfg.gripper.joints if cfg.gripper else ())}
        gripper = fingers | {m.parents[j] for j in fingers}
        self.pairs = []
        for a, b in itertools.combinations(range(len(objs)), 2):
            ja, jb = joint[a], joint[b]
            if ja == jb or m.parents[ja] == jb or m.parents[jb] == ja:
                continue
            if ja in gripper and jb in gripper:
                continue
            self.pairs.append((a, b))
        self.floor_objs = [a for a in range(len(objs)) if joint[a] != 0]
        self.floor = coal.Box(40.0, 40.0, 2.0)
        self.floor_tf = coal.Transform3s(np.eye(3), np.array([0.0, 0.0, -1.0]))
        self.finger_objs = [self.link.index(self._finger_link(j)) for j in
                            (cfg.gripper.joints if cfg.gripper else ())]

    def _finger_link(self, joint_name):
        m = self.model
        jid = m.getJointId(joint_name)
        return next(f.name for f in m.frames
                    if f.parentJoint == jid and f.type == pin.FrameType.BODY)

    def _place(self, q_arm, gripper):
        m = self.model
        q = pin.neutral(m)
        values = dict(zip(self.cfg.joint_names, q_arm))
        if self.cfg.gripper:
            for j in self.cfg.gripper.joints:
                values[j] = self.cfg.gripper.open if gripper is None else gripper
        for name, v in values.items():
            q[m.joints[m.getJointId(name)].idx_q] = v
        pin.updateGeometryPlacements(m, self.data, self.geom, self.gdata, q)
        return [coal.Transform3s(M.rotation, M.translation) for M in self.gdata.oMg]

    def _distance(self, a, tf_a, b, tf_b):
        return coal.distance(a, tf_a, b, tf_b, coal.DistanceRequest(), coal.DistanceResult())

    def distances(self, q_arm, gripper=None) -> dict:
        """``{('self', link_a, link_b) | ('floor', link, 'floor'): signed distance (m)}``."""
        tf = self._place(q_arm, gripper)
        objs = self.geom.geometryObjects
        out = {}
        for a, b in self.pairs:
            key = ('self',) + tuple(sorted((self.link[a], self.link[b])))
            d = self._distance(objs[a].geometry, tf[a], objs[b].geometry, tf[b])
            out[key] = min(d, out.get(key, math.inf))
        for a in self.floor_objs:
            key = ('floor', self.link[a], 'floor')
            d = self._distance(objs[a].geometry, tf[a], self.floor, self.floor_tf)
            out[key] = min(d, out.get(key, math.inf))
        return out

    def finger_gap(self, q_arm, gripper) -> float:
        tf = self._place(q_arm, gripper)
        objs = self.geom.geometryObjects
        a, b = self.finger_objs[:2]
        return self._distance(objs[a].geometry, tf[a], objs[b].geometry, tf[b])

    def finger_centres(self, q_arm, gripper):
        self._place(q_arm, gripper)
        return [self.gdata.oMg[k].translation.copy() for k in self.finger_objs[:2]]


@pytest.fixture(scope='module')
def refs(cfgs):
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = CoalReference(cfgs[name])
        return cache[name]

    return get


def contact_keys(sim) -> dict:
    out = {}
    for c in sim.contacts():
        if c.kind == 'self':
            key = ('self',) + tuple(sorted((c.link_a, c.link_b)))
        else:
            key = (c.kind, c.link_a, c.link_b)
        out[key] = c.depth_m
    return out


# ---------------------------------------------------------------- helpers ----------------------

def min_jerk(q0, q1, T, dt):
    """Setpoints (q, qd) at t = dt, 2 dt, ... T of a minimum-jerk move."""
    q0, q1 = np.asarray(q0, float), np.asarray(q1, float)
    n = max(1, int(math.ceil(T / dt)))
    for k in range(1, n + 1):
        u = min(k * dt / T, 1.0)
        h = 10 * u**3 - 15 * u**4 + 6 * u**5
        hd = (30 * u**2 - 60 * u**3 + 30 * u**4) / T
        yield q0 + (q1 - q0) * h, (q1 - q0) * hd


def move(sim, q1, speed_ratio=1.0, gripper=None):
    """Drive a min-jerk move from the measured pose; returns the largest |error| per joint."""
    cfg = sim.cfg
    q0 = sim.feedback().q
    d = np.abs(np.asarray(q1) - q0)
    # peak speed 1.875 D / T, peak acceleration 5.77 D / T^2 within the config's limits
    T = max(np.max(1.875 * d / (speed_ratio * cfg.max_speeds)),
            np.max(np.sqrt(5.774 * d / cfg.max_accels)), sim.dt)
    worst = np.zeros(sim.n)
    for q, qd in min_jerk(q0, q1, T, sim.dt):
        sim.command(q, qd, gripper)
        sim.step()
        worst = np.maximum(worst, np.abs(sim.feedback().q - q))
    return worst


def hold(sim, q, seconds, gripper=None):
    for _ in range(int(round(seconds / sim.dt))):
        sim.command(q, None, gripper)
        sim.step()
    return sim.feedback()


def move_gripper(sim, q, target, seconds_after=0.2):
    """Ramp the gripper to ``target`` at its max speed (a smooth profile), then wait."""
    g = sim.cfg.gripper
    g0 = sim.feedback().gripper
    T = max(1.875 * abs(target - g0) / g.max_speed, 2 * sim.dt)
    for gq, _ in min_jerk([g0], [target], T, sim.dt):
        sim.command(q, None, float(gq[0]))
        sim.step()
    return hold(sim, q, seconds_after, target)


def tol_per_joint(cfg, revolute, prismatic):
    return np.array([revolute if j.kind == 'revolute' else prismatic for j in cfg.joints])


# ---------------------------------------------------------------- collisions -----------------

@pytest.mark.parametrize('name', CONFIGS)
def test_home_has_no_contact(name, cfgs, refs, make_sim):
    cfg = cfgs[name]
    sim = make_sim(cfg)
    assert sim.collisions() == []
    d = refs(name).distances(cfg.home)
    nearest = min(d, key=d.get)
    assert d[nearest] > 5 * MM, f'{name} home: {nearest} only {d[nearest] * 1000:.2f} mm apart'
    # ... also while the servos hold it there, with the gripper open and closed.
    sim.set_servo(True)
    fb = hold(sim, cfg.home, 0.1)
    assert sim.collisions() == []
    if cfg.gripper:
        move_gripper(sim, cfg.home, cfg.gripper.closed)
        assert sim.collisions() == []
    assert np.max(np.abs(fb.q - cfg.home)) < 1e-6


@pytest.mark.parametrize('name', CONFIGS)
def test_collisions_agree_with_coal(name, cfgs, refs, make_sim):
    """Random poses within the hard limits: the simulation reports exactly the pairs that
    coal finds penetrating (> 1 mm), and none of those it finds apart (> 1 mm)."""
    cfg = cfgs[name]
    ref = refs(name)
    sim = make_sim(cfg)
    rng = np.random.default_rng(5)
    lim = cfg.hard_limits
    g = cfg.gripper
    hits = {'self': 0, 'floor': 0}
    apart = 0
    for _ in range(120):
        q = rng.uniform(lim[:, 0], lim[:, 1])
        gq = rng.uniform(g.closed, g.open) if g else None
        sim.reset(q, gq)
        got = contact_keys(sim)
        want = ref.distances(q, gq)
        for key in got:
            assert key in want, f'{name}: {key} is not a pair that may collide'
        for key, dist in want.items():
            if dist < -1 * MM:
                hits[key[0]] += 1
                assert key in got, f'{name} q={q}: missed {key}, coal depth {-dist * 1000:.1f} mm'
            elif dist > 1 * MM:
                apart += 1
                assert key not in got, f'{name} q={q}: {key} reported, coal says ' \
                                       f'{dist * 1000:.1f} mm apart'
    print(f'{name}: pairs checked penetrating {hits}, apart {apart}')
    # every pose checked: at least 7 pairs clearly apart or penetrating (seen 840 .. 6959)
    assert apart + sum(hits.values()) >= 7 * 120, (apart, hits)
    if name in ARTICULATED:  # these arms can reach the floor and themselves: the test bites
        assert hits['floor'] > 5 and hits['self'] > 2, hits


@pytest.mark.parametrize('name, q_deg, kind, pair', [
    ('articulated_6axis', [0, 110, 70, 0, 90, 0], 'self', ('base_link', 'link4')),
    ('articulated_6axis', [0, 0, 70, 0, 120, 0], 'self', ('gripper_finger', 'link2')),
    ('articulated_5axis', [0, 120, 120, 90, 0], 'self', ('base_link', 'link5')),
    ('articulated_6axis', [0, 110, 0, 0, 90, 0], 'floor', None),
    ('articulated_7axis', [0, 120, 0, -90, 0, 60, 0], 'floor', None),
])
def test_purpose_built_collision_poses(name, q_deg, kind, pair, cfgs, refs, make_sim):
    cfg = cfgs[name]
    q = np.array(q_deg, float) * DEG
    sim = make_sim(cfg)
    sim.reset(q)
    got = contact_keys(sim)
    want = {k: d for k, d in refs(name).distances(q).items() if d < -1 * MM}
    assert want, 'the pose must collide (coal)'
    if kind == 'self':
        assert ('self',) + pair in want and ('self',) + pair in got, (got, want)
    else:
        assert any(k[0] == 'floor' for k in got), got
    assert {k for k in got if got[k] > 1 * MM} <= set(want)
    text = sim.collisions()
    assert text and all(t.startswith(('self: ', 'floor: ')) for t in text), text


def test_floor_collision_detected_while_moving(cfgs, refs, make_sim):
    """Drive J2 of the 6-axis arm forward into the floor: contact reported in the cycle the
    measured pose reaches the floor (coal, on the measured poses), and the floor holds the arm
    up (measured pose short of the command)."""
    cfg = cfgs['articulated_6axis']
    sim = make_sim(cfg)
    sim.set_servo(True)
    target = cfg.home.copy()
    target[1] = 110 * DEG
    first = None
    measured = [sim.feedback().q]
    for k, (q, qd) in enumerate(min_jerk(cfg.home, target, 2.0, sim.dt)):
        sim.command(q, qd)
        sim.step()
        measured.append(sim.feedback().q)
        if first is None and sim.collisions():
            first = (k, sim.collisions())
    assert first is not None
    assert any(t.startswith('floor: ') for t in first[1]), first[1]

    def floor_distance(q):
        d = refs('articulated_6axis').distances(q)
        return min(v for key, v in d.items() if key[0] == 'floor')

    k = first[0] + 1
    tol = Simulation.CONTACT_TOLERANCE_M
    assert floor_distance(measured[k]) < tol + 0.01 * MM       # touching at the reported pose
    assert floor_distance(measured[k - 1]) > tol - 0.01 * MM   # and not one cycle earlier
    fb = hold(sim, target, 0.2)
    assert target[1] - fb.q[1] > 5 * DEG      # the floor stops it
    assert sim.collisions()


def test_obstacle_stops_cartesian_axis(cfgs, make_sim):
    """A fixed box in the carriage's way: the carriage stops at it, the motor pushes with
    its full force, the contact is reported as 'object'."""
    cfg = cfgs['cartesian_1axis']
    sim = make_sim(cfg)
    sim.set_servo(True)
    T0 = sim.link_in_world('carriage')
    aabb_lo, aabb_hi = sim.link_aabb('carriage')
    # box 30 mm ahead of the carriage's +x face, as tall and wide as the carriage
    size = [0.02, aabb_hi[1] - aabb_lo[1], aabb_hi[2] - aabb_lo[2]]
    centre = [aabb_hi[0] + 0.03 + 0.01, (aabb_hi[1] + aabb_lo[1]) / 2,
              (aabb_hi[2] + aabb_lo[2]) / 2]
    sim.add_box(size, centre, name='obstacle')
    assert sim.collisions() == []
    target = cfg.home + 0.1
    move(sim, target, speed_ratio=0.3)
    fb = hold(sim, target, 0.3)
    travelled = sim.link_in_world('carriage')[0, 3] - T0[0, 3]
    assert abs(travelled - 0.03) < 0.5 * MM, travelled      # stopped at the box face
    assert abs(fb.q[0] - (cfg.home[0] + 0.03)) < 0.5 * MM
    assert abs(fb.effort[0]) == pytest.approx(cfg.joints[0].max_effort, rel=1e-6)
    assert any(t.startswith('object: carriage - obstacle') for t in sim.collisions())


# ---------------------------------------------------------------- measured feedback ----------

def test_feedback_lags_a_step_command(cfgs, make_sim):
    cfg = cfgs['articulated_6axis']
    sim = make_sim(cfg)
    sim.set_servo(True)
    target = cfg.home.copy()
    target[0] += 10 * DEG
    sim.command(target)
    sim.step()
    fb = sim.feedback()
    moved = fb.q[0] - cfg.home[0]
    assert 0 < moved < 1 * DEG                  # the motor force limits the first cycle
    assert fb.qd[0] > 0
    assert abs(fb.effort[0]) == pytest.approx(cfg.joints[0].max_effort, rel=1e-6)
    assert fb.saturated[0] and not fb.saturated[1:].any()
    assert not np.allclose(fb.q, target)
    lag = []
    for _ in range(int(1.0 / sim.dt)):
        sim.command(target)
        sim.step()
        lag.append(abs(sim.feedback().q[0] - target[0]))
    assert lag[10] > 0.1 * DEG and lag[-1] < 1e-3 * DEG


@pytest.mark.parametrize('name, joint, q_deg_or_mm', [
    ('articulated_6axis', 1, [0, 90, -90, 0, 0, 0]),   # upper arm and forearm horizontal
    ('cartesian_3axis', 2, [300, 200, 100]),           # Z axis carries the gripper
])
def test_feedback_sags_under_a_load_the_motor_cannot_carry(name, joint, q_deg_or_mm, cfgs,
                                                           make_sim):
    cfg = cfgs[name]
    scale = np.array([DEG if j.kind == 'revolute' else MM for j in cfg.joints])
    q = np.array(q_deg_or_mm, float) * scale
    strong = make_sim(cfg)
    strong.set_servo(True)
    strong.reset(q)
    fb = hold(strong, q, 0.2)
    load = abs(fb.effort[joint])
    assert load > 1.0 and np.max(np.abs(fb.q - q)) < 1e-6
    # Same robot with the motor at 30 % of the static load.
    weak_joints = list(cfg.joints)
    weak_joints[joint] = dataclasses.replace(weak_joints[joint], max_effort=0.3 * load)
    weak = make_sim(dataclasses.replace(cfg, joints=tuple(weak_joints)))
    weak.set_servo(True)
    weak.reset(q)
    fb = hold(weak, q, 0.2)
    assert abs(fb.effort[joint]) == pytest.approx(0.3 * load, rel=1e-6)
    assert fb.saturated[joint]
    sag = abs(fb.q[joint] - q[joint])
    assert sag > (5 * DEG if cfg.joints[joint].kind == 'revolute' else 5 * MM)


@pytest.mark.parametrize('name', CONFIGS)
def test_settling_and_tracking(name, cfgs, make_sim):
    """A move at full speed to half-way to the soft limits, then standstill."""
    cfg = cfgs[name]
    sim = make_sim(cfg)
    sim.set_servo(True)
    lim = cfg.joint_soft_limits
    q0 = cfg.home
    up, down = lim[:, 1] - q0, q0 - lim[:, 0]
    target = q0 + np.where(up > down, 0.5 * up, -0.5 * down)
    worst = move(sim, target, speed_ratio=1.0)
    fb = hold(sim, target, 0.3)
    err = np.abs(fb.q - target)
    scale = tol_per_joint(cfg, 1 / DEG, 1 / MM)
    print(f'\n{name}: tracking max {np.round(worst * scale, 4)}, '
          f'standstill {np.round(err * scale, 6)} (deg | mm)')
    # README "Simulation": tracking during full-speed moves below 0.002 deg / 0.004 mm (seen:
    # 0.0015 deg SCARA J4, 0.0034 mm cartesian_2axis), standstill below 1e-6 deg / mm (seen
    # 5.3e-7 mm)
    assert np.all(worst < tol_per_joint(cfg, 0.002 * DEG, 0.004 * MM))
    assert np.all(err < tol_per_joint(cfg, 1e-6 * DEG, 1e-6 * MM))
    assert np.all(np.abs(fb.qd) < 1e-4) and not fb.saturated.any()
    assert sim.collisions() == []


# ---------------------------------------------------------------- gripper --------------------

@pytest.mark.parametrize('name', CONFIGS)
def test_gripper_closes_fully_when_empty(name, cfgs, refs, make_sim):
    cfg = cfgs[name]
    g = cfg.gripper
    sim = make_sim(cfg)
    sim.set_servo(True)
    fb = move_gripper(sim, cfg.home, g.closed)
    assert abs(fb.gripper - g.closed) < 1e-5
    assert not fb.gripper_blocked
    assert abs(fb.gripper_force) < 0.2 * g.max_force
    assert sim.finger_gap() == pytest.approx(refs(name).finger_gap(fb.q, fb.gripper), abs=2e-5)
    fb = move_gripper(sim, cfg.home, g.open)
    assert abs(fb.gripper - g.open) < 1e-5 and not fb.gripper_blocked


@pytest.mark.parametrize('name', CONFIGS)
def test_gripper_stops_on_a_box(name, cfgs, refs, make_sim):
    cfg = cfgs[name]
    g = cfg.gripper
    ref = refs(name)
    sim = make_sim(cfg)
    sim.set_servo(True)
    width = 0.6 * ref.finger_gap(cfg.home, g.open) + 0.4 * ref.finger_gap(cfg.home, g.closed)
    # A fixed box between the finger pads, its x axis along the closing direction.
    c0, c1 = ref.finger_centres(cfg.home, g.open)
    x = (c1 - c0) / np.linalg.norm(c1 - c0)
    z = sim.link_in_world(cfg.flange_link)[:3, 2]
    z = z - x * (z @ x)
    z /= np.linalg.norm(z)
    R = np.column_stack([x, np.cross(z, x), z])
    sim.add_box([width, 0.008, 0.008], (c0 + c1) / 2, matrix_to_rpy(R), name='part')
    assert sim.collisions() == []
    fb = move_gripper(sim, cfg.home, g.closed, seconds_after=0.3)
    # The finger position at which coal puts the jaws exactly one box width apart
    # (the gap is linear in the finger position).
    gap_open, gap_closed = ref.finger_gap(cfg.home, g.open), ref.finger_gap(cfg.home, g.closed)
    expected = g.closed + (width - gap_closed) / (gap_open - gap_closed) * (g.open - g.closed)
    print(f'\n{name}: box {width * 1000:.3f} mm, gap {sim.finger_gap() * 1000:.4f} mm, '
          f'gripper {fb.gripper * 1000:.4f} mm (expected {expected * 1000:.4f}), '
          f'force {fb.gripper_force:.2f} N')
    assert sim.finger_gap() == pytest.approx(width, abs=0.01 * MM)
    assert fb.gripper == pytest.approx(expected, abs=0.01 * MM)
    assert fb.gripper_blocked
    assert fb.gripper_force == pytest.approx(g.max_force, rel=0.01)
    assert sim.collisions() == []               # fingers on the object: not a collision
    # Open again: free.
    fb = move_gripper(sim, cfg.home, g.open)
    assert not fb.gripper_blocked and abs(fb.gripper - g.open) < 1e-5


def test_gripper_lifts_a_free_box(cfgs, make_sim):
    """A 100 g box on the floor under the 3-axis gantry: lower, close, lift -> it comes up."""
    cfg = cfgs['cartesian_3axis']
    g = cfg.gripper
    sim = make_sim(cfg)
    sim.set_servo(True)
    low = cfg.home.copy()
    low[2] = cfg.joint_soft_limits[2, 0]
    move(sim, low, speed_ratio=0.5)
    assert sim.finger_links == ['gripper_finger', 'gripper_finger_mirror']
    fl, fr = (sim.link_aabb(link) for link in sim.finger_links)
    lo = np.minimum(fl[0], fr[0])
    hi = np.maximum(fl[1], fr[1])
    centre = (lo + hi) / 2
    # finger travel is along y (joint axis); jaw gap when open
    gap = sim.finger_gap()
    move(sim, cfg.home, speed_ratio=0.5)
    # A box standing on the floor, reaching 15 mm up between the fingers at the low pose.
    height = lo[2] + 0.015
    sim.add_box([0.02, 0.6 * gap, height], [centre[0], centre[1], height / 2], mass_kg=0.1,
                name='part')
    hold(sim, cfg.home, 0.2)
    z0 = sim.box_in_world('part')[2, 3]
    assert z0 == pytest.approx(height / 2, abs=0.5 * MM)      # resting on the floor
    move(sim, low, speed_ratio=0.5)
    fb = move_gripper(sim, low, g.closed, seconds_after=0.2)
    assert fb.gripper_blocked
    move(sim, cfg.home, speed_ratio=0.3, gripper=g.closed)
    fb = hold(sim, cfg.home, 0.2, g.closed)
    lifted = sim.box_in_world('part')[2, 3] - z0
    assert lifted == pytest.approx(cfg.home[2] - low[2], abs=5 * MM)
    assert fb.gripper_blocked
    # Servo off and on again: the gripper keeps squeezing, the part stays up.
    sim.set_servo(False)
    hold(sim, cfg.home, 0.2)
    sim.set_servo(True)
    fb = hold(sim, cfg.home, 0.3)                  # no new gripper setpoint meanwhile
    assert fb.gripper_blocked
    assert sim.box_in_world('part')[2, 3] - z0 == pytest.approx(lifted, abs=1 * MM)


@pytest.mark.parametrize('name, q_deg', [
    ('articulated_5axis', [-75, 60, -10, -15, -100]),   # stretched: the solver converges worst
    ('articulated_7axis', [20, 60, 10, -60, 30, 80, 10]),
])
def test_arm_stays_accurate_while_holding_a_part(name, q_deg, cfgs, refs, make_sim):
    """A free 50 g part in the closed gripper (contacts: the solver no longer converges
    exactly): the servo's integral action keeps the standstill error below 0.001 deg."""
    cfg = cfgs[name]
    g = cfg.gripper
    ref = refs(name)
    q = np.array(q_deg, float) * DEG
    sim = make_sim(cfg)
    sim.set_servo(True)
    move(sim, q)
    hold(sim, q, 0.1)
    c0, c1 = ref.finger_centres(q, g.open)
    x = (c1 - c0) / np.linalg.norm(c1 - c0)
    z = sim.link_in_world(cfg.flange_link)[:3, 2]
    z = z - x * (z @ x)
    z /= np.linalg.norm(z)
    R = np.column_stack([x, np.cross(z, x), z])
    sim.add_box([0.6 * ref.finger_gap(q, g.open), 0.008, 0.008], (c0 + c1) / 2,
                matrix_to_rpy(R), mass_kg=0.05, name='part')
    fb = hold(sim, q, 0.3, g.closed)            # closes at once (a step): it catches the part
    assert fb.gripper_blocked and sim.collisions() == []
    worst = 0.0
    for _ in range(int(0.5 / sim.dt)):
        sim.command(q, None, g.closed)
        sim.step()
        worst = max(worst, np.max(np.abs(sim.feedback().q - q)))
    assert worst < 1e-3 * DEG, worst / DEG
    assert sim.box_in_world('part')[2, 3] > 0.05          # still held up in the air


# ---------------------------------------------------------------- servo, e-stop --------------

def test_servo_off_holds_and_servo_on_does_not_jump(cfgs, make_sim):
    cfg = cfgs['articulated_6axis']
    sim = make_sim(cfg)
    assert not sim.servo_on                        # a robot starts servo-off
    q = np.array([30, 45, -30, 20, 60, 10], float) * DEG   # gravity loads J2, J3
    sim.set_servo(True)
    move(sim, q)
    fb = hold(sim, q, 0.1)
    sim.set_servo(False)
    held = []
    for _ in range(int(1.0 / sim.dt)):
        sim.command(cfg.home)                      # ignored: the brakes hold
        sim.step()
        held.append(sim.feedback().q)
    drift = np.max(np.abs(np.array(held) - fb.q))
    assert drift < 1e-5 * DEG, drift
    assert not sim.feedback().servo_on
    # Servo on: the motors take over at the measured position.
    before = sim.feedback().q
    sim.set_servo(True)
    worst = 0.0
    for _ in range(50):
        sim.step()
        worst = max(worst, np.max(np.abs(sim.feedback().q - before)))
    assert worst < 1e-5 * DEG, worst
    move(sim, cfg.home)
    assert np.max(np.abs(hold(sim, cfg.home, 0.1).q - cfg.home)) < 1e-3 * DEG


def test_servo_off_during_motion_brakes(cfgs, make_sim):
    cfg = cfgs['articulated_6axis']
    sim = make_sim(cfg)
    sim.set_servo(True)
    target = cfg.home + np.array([90, 30, -30, 60, 0, 90]) * DEG
    steps = list(min_jerk(cfg.home, target, 1.0, sim.dt))
    for q, qd in steps[: len(steps) // 2]:         # half-way: top speed
        sim.command(q, qd)
        sim.step()
    assert np.max(np.abs(sim.feedback().qd)) > 1.0
    sim.set_servo(False)
    t_stop = None
    for k in range(int(0.5 / sim.dt)):
        sim.step()
        if t_stop is None and np.max(np.abs(sim.feedback().qd)) < 1e-3:
            t_stop = (k + 1) * sim.dt
            stopped = sim.feedback().q
    assert t_stop is not None and t_stop < 0.2, t_stop
    assert np.max(np.abs(sim.feedback().q - stopped)) < 1e-3 * DEG


def test_emergency_stop(cfgs, make_sim):
    cfg = cfgs['scara_4axis']
    sim = make_sim(cfg)
    sim.set_servo(True)
    target = cfg.home + np.array([60, -60, -50 / 1000 / DEG, 90]) * DEG
    steps = list(min_jerk(cfg.home, target, 1.0, sim.dt))
    for q, qd in steps[:40]:
        sim.command(q, qd)
        sim.step()
    assert sim.alarms == ()
    sim.emergency_stop()
    assert sim.alarms == (ALARM_EMERGENCY_STOP,) and sim.emergency_stop_active
    assert not sim.servo_on
    for q, qd in steps[40:]:                    # the executor would be halted; ignored anyway
        sim.command(q, qd)
        sim.step()
    fb = sim.feedback()
    assert fb.alarms == (ALARM_EMERGENCY_STOP,) and not fb.servo_on
    assert np.max(np.abs(fb.qd)) < 1e-3
    assert np.max(np.abs(fb.q - target)) > 10 * DEG
    with pytest.raises(errors.StatusError, match='emergency stop'):
        sim.set_servo(True)
    assert not sim.clear_alarms()                # the input is still pressed
    sim.release_emergency_stop()
    with pytest.raises(errors.StatusError, match='clearAlarms'):
        sim.set_servo(True)
    assert sim.clear_alarms() and sim.alarms == ()
    sim.set_servo(True)
    move(sim, target)
    assert np.max(np.abs(hold(sim, target, 0.1).q - target)) < 1e-3 * DEG


# ---------------------------------------------------------------- instances, API -------------

def test_instances_are_independent(cfgs, make_sim):
    cfg = cfgs['articulated_7axis']
    a, b = make_sim(cfg), make_sim(cfg)
    c = make_sim(cfgs['cartesian_2axis'])
    assert len({a._pc, b._pc, c._pc}) == 3
    a.set_servo(True)
    target = cfg.home + 20 * DEG
    move(a, target)
    a.add_box([0.1, 0.1, 0.1], [1.0, 1.0, 0.05])
    for _ in range(20):
        b.step()
        c.step()
    assert np.max(np.abs(a.feedback().q - target)) < 1e-3 * DEG
    # b evolves exactly like a fresh instance that nobody else disturbs (brakes hold:
    # ~1e-8 rad of settling), although a moved and got a box meanwhile.
    alone = make_sim(cfg)
    for _ in range(20):
        alone.step()
    assert np.array_equal(b.feedback().q, alone.feedback().q)
    assert np.max(np.abs(b.feedback().q - cfg.home)) < 1e-6
    assert b.time == pytest.approx(20 * b.dt) and a.time > b.time
    a.close()
    a.close()                                    # idempotent
    b.step()
    c.step()
    alone.step()
    assert np.array_equal(b.feedback().q, alone.feedback().q)


def test_time_step_is_the_command_cycle(cfgs, make_sim):
    for name in ('cartesian_1axis', 'articulated_6axis'):
        sim = make_sim(cfgs[name])
        assert sim.dt == pytest.approx(cfgs[name].cmd_cycle_ms / 1000.0)
        for _ in range(10):
            sim.step()
        assert sim.time == pytest.approx(10 * sim.dt)
    assert make_sim(cfgs['cartesian_1axis'], cycle_s=0.002).dt == 0.002


def test_gui_without_display_is_refused(cfgs, monkeypatch):
    """PyBullet's GUI exits the whole process when there is no X server: refuse cleanly."""
    monkeypatch.delenv('DISPLAY', raising=False)
    with pytest.raises(errors.ActError, match='DISPLAY'):
        Simulation(cfgs['cartesian_1axis'], gui=True)


def test_realtime_keeps_wall_clock_pace(cfgs, make_sim):
    sim = make_sim(cfgs['cartesian_1axis'], realtime=True)   # 10 ms cycle
    t0 = time.perf_counter()
    for _ in range(10):
        sim.step()
    assert time.perf_counter() - t0 >= 0.095


def test_command_validation(cfgs, make_sim):
    cfg = cfgs['articulated_6axis']
    sim = make_sim(cfg)
    sim.set_servo(True)
    with pytest.raises(errors.ActValueError, match='6 axes'):
        sim.command(np.zeros(5))
    with pytest.raises(errors.ActValueError, match='finite'):
        sim.command([0, 0, math.nan, 0, 0, 0])
    with pytest.raises(errors.ActValueError, match='finite'):
        sim.command(cfg.home, [0, 0, 0, math.inf, 0, 0])
    with pytest.raises(errors.ActValueError):
        sim.add_box([0.1, 0.1], [0, 0, 0])
    sim.add_box([0.1, 0.1, 0.1], [1, 1, 0.05], name='b')
    with pytest.raises(errors.ActValueError, match='taken'):
        sim.add_box([0.1, 0.1, 0.1], [1, 1, 0.05], name='b')
    sim.remove_box('b')
    with pytest.raises(errors.ActValueError, match='no box'):
        sim.remove_box('b')


def test_config_that_does_not_match_the_urdf(cfgs):
    cfg = cfgs['articulated_6axis']
    joints = list(cfg.joints)
    joints[2] = dataclasses.replace(joints[2], name='elbow')
    with pytest.raises(errors.ConfigError, match='no such joint'):
        Simulation(dataclasses.replace(cfg, joints=tuple(joints)))
    joints = list(cfg.joints)
    joints[2] = dataclasses.replace(joints[2], kind='prismatic')
    with pytest.raises(errors.ConfigError, match='another type'):
        Simulation(dataclasses.replace(cfg, joints=tuple(joints)))


def test_reset_teleports_at_rest(cfgs, make_sim):
    cfg = cfgs['scara_4axis']
    sim = make_sim(cfg)
    q = cfg.home + np.array([0.3, -0.3, -0.05, 1.0])
    sim.reset(q, cfg.gripper.closed)
    fb = sim.feedback()
    assert np.allclose(fb.q, q) and np.allclose(fb.qd, 0) and fb.time == 0
    assert fb.gripper == pytest.approx(cfg.gripper.closed)
    for _ in range(20):
        sim.step()                                  # servo off: brakes hold the new pose
    assert np.max(np.abs(sim.feedback().q - q)) < 1e-6


def test_robot_without_gripper(cfgs, make_sim):
    """A config without gripper: no gripper feedback, gripper commands refused; the finger
    joints the URDF still has are held passively (they do not flop)."""
    cfg = dataclasses.replace(cfgs['articulated_6axis'], gripper=None)
    sim = make_sim(cfg)
    sim.set_servo(True)
    fb = hold(sim, cfg.home, 0.2)
    assert fb.gripper is None and fb.gripper_force is None and not fb.gripper_blocked
    with pytest.raises(errors.NotSupportedError, match='no gripper'):
        sim.command(cfg.home, None, 0.01)
    move(sim, cfg.home + np.array([0, 30, -30, 0, 0, 0]) * DEG)
    assert sim.collisions() == []
