"""Tests of the generated MoveIt configurations (config/moveit/NAME/, written by
config/moveit/generate_moveit_configs.py).  MoveIt is not installable here: the files are
parsed and checked against the URDF, the robot YAML (read raw and converted here) and the
collision world, and a fresh run of the generator must reproduce them byte for byte."""

from __future__ import annotations

import dataclasses
import importlib.util
import itertools
import math
import pathlib
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import yaml
from test_sim import CoalReference

from act_interface.collision import CollisionWorld
from act_interface.robot import load_config

REPO = pathlib.Path(__file__).resolve().parents[1]
MOVEIT = REPO / 'config' / 'moveit'
ROBOTS = ('cartesian_3axis', 'scara_4axis', 'articulated_5axis', 'articulated_6axis',
          'articulated_7axis')
FILES = ('{name}.srdf', 'joint_limits.yaml', 'kinematics.yaml', 'moveit_controllers.yaml',
         'pilz_cartesian_limits.yaml')
REASONS = {'Adjacent', 'Default', 'Always', 'Never'}
DEG = math.pi / 180.0
MM = 1e-3


def _generator():
    spec = importlib.util.spec_from_file_location('generate_moveit_configs',
                                                  MOVEIT / 'generate_moveit_configs.py')
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope='module')
def gen():
    return _generator()


class Urdf:
    """Links, joints (type, parent, child, lower, upper) of a URDF, read here."""

    def __init__(self, path):
        root = ET.parse(path).getroot()
        self.links = {e.get('name') for e in root.findall('link')}
        self.joints = {}
        for e in root.findall('joint'):
            lim = e.find('limit')
            lo, hi = ((float(lim.get('lower')), float(lim.get('upper'))) if lim is not None
                      else (None, None))
            self.joints[e.get('name')] = (e.get('type'), e.find('parent').get('link'),
                                          e.find('child').get('link'), lo, hi)


@pytest.fixture(scope='module')
def robots():
    """name -> (cfg, raw robot YAML, Urdf, SRDF root, {yaml file: data})."""
    out = {}
    for name in ROBOTS:
        cfg = load_config(name)
        raw = yaml.safe_load((REPO / 'config' / f'{name}.yaml').read_text())
        folder = MOVEIT / name
        srdf = ET.parse(folder / f'{name}.srdf').getroot()
        data = {f: yaml.safe_load((folder / f).read_text()) for f in FILES[1:]}
        out[name] = (cfg, raw, Urdf(cfg.urdf_path), srdf, data)
    return out


def group(srdf, name):
    found = [g for g in srdf.findall('group') if g.get('name') == name]
    assert len(found) == 1, name
    return found[0]


# ---------------------------------------------------------------- the files parse ------------

@pytest.mark.parametrize('name', ROBOTS)
def test_every_file_parses_with_the_expected_elements(name, robots):
    cfg, _, _, srdf, data = robots[name]
    assert sorted(p.name for p in (MOVEIT / name).iterdir()) == sorted(
        f.format(name=name) for f in FILES)
    assert srdf.tag == 'robot' and srdf.get('name') == name
    assert {g.get('name') for g in srdf.findall('group')} == {'arm', 'gripper'}
    assert [s.get('name') for s in srdf.findall('group_state')] == ['home', 'open', 'closed']
    (ee,) = srdf.findall('end_effector')
    assert ee.attrib == {'name': 'gripper', 'parent_link': cfg.flange_link, 'group': 'gripper',
                         'parent_group': 'arm'}
    (vj,) = srdf.findall('virtual_joint')
    assert vj.attrib == {'name': 'virtual_joint', 'type': 'fixed', 'parent_frame': 'world',
                         'child_link': cfg.base_link}
    assert srdf.findall('disable_collisions')
    assert set(data['joint_limits.yaml']) == {'default_velocity_scaling_factor',
                                              'default_acceleration_scaling_factor',
                                              'joint_limits'}
    assert set(data['kinematics.yaml']) == {'arm'}
    assert set(data['moveit_controllers.yaml']) == {'moveit_controller_manager',
                                                    'moveit_simple_controller_manager'}
    assert set(data['pilz_cartesian_limits.yaml']) == {'cartesian_limits'}


@pytest.mark.parametrize('name', ROBOTS)
def test_the_srdf_names_only_links_and_joints_of_the_urdf(name, robots):
    _, _, urdf, srdf, _ = robots[name]
    links = [e.get(k) for e in srdf.iter() for k in ('link1', 'link2', 'child_link',
                                                       'parent_link') if e.get(k)]
    links += [e.get('name') for g in srdf.findall('group') for e in g.findall('link')]
    joints = [e.get('name') for g in srdf.findall('group') for e in g.findall('joint')]
    joints += [e.get('name') for s in srdf.findall('group_state') for e in s.findall('joint')]
    joints += [e.get('name') for e in srdf.findall('passive_joint')]
    assert links and joints
    assert set(links) <= urdf.links, set(links) - urdf.links
    assert set(joints) <= set(urdf.joints), set(joints) - set(urdf.joints)


@pytest.mark.parametrize('name', ROBOTS)
def test_the_groups(name, robots):
    """arm: the movable joints are exactly J1..Jn in order, a chain whose tip is the flange;
    gripper: the finger axis only, the other fingers passive."""
    cfg, _, urdf, srdf, _ = robots[name]
    arm = [e.get('name') for e in group(srdf, 'arm').findall('joint')]
    assert [j for j in arm if urdf.joints[j][0] != 'fixed'] == cfg.joint_names
    for up, down in zip(arm, arm[1:]):
        assert urdf.joints[down][1] == urdf.joints[up][2], (up, down)  # a chain
    assert urdf.joints[arm[-1]][2] == cfg.flange_link
    assert urdf.joints[arm[0]][1] == cfg.base_link
    hand = [e.get('name') for e in group(srdf, 'gripper').findall('joint')]
    assert [j for j in hand if urdf.joints[j][0] != 'fixed'] == [cfg.gripper.joints[0]]
    assert urdf.joints[hand[0]][1] == cfg.flange_link
    assert [e.get('name') for e in srdf.findall('passive_joint')] == list(cfg.gripper.joints[1:])


@pytest.mark.parametrize('name', ROBOTS)
def test_the_named_states(name, robots):
    """home: one value per arm joint, the config's home in SI (converted here from the raw
    YAML), inside the URDF limits; open / closed: the gripper's travel."""
    cfg, raw, urdf, srdf, _ = robots[name]
    states = {s.get('name'): s for s in srdf.findall('group_state')}
    home = [(e.get('name'), float(e.get('value'))) for e in states['home'].findall('joint')]
    assert states['home'].get('group') == 'arm'
    assert [n for n, _ in home] == cfg.joint_names
    checked = 0
    for (jname, v), raw_v, jraw in zip(home, raw['home'], raw['joints']):
        scale = DEG if jraw['unit'] == 'deg' else MM
        assert v == pytest.approx(raw_v * scale, rel=1e-15, abs=1e-15)
        _, _, _, lo, hi = urdf.joints[jname]
        assert lo <= v <= hi
        checked += 1
    assert checked == cfg.axis_num
    for state, mm in (('open', raw['gripper']['open_mm']), ('closed', raw['gripper']['closed_mm'])):
        (e,) = states[state].findall('joint')
        assert e.get('name') == cfg.gripper.joints[0] and states[state].get('group') == 'gripper'
        assert float(e.get('value')) == pytest.approx(mm * MM, abs=1e-15)


# ---------------------------------------------------------------- disabled pairs -------------

def disabled(srdf) -> dict:
    return {tuple(sorted((e.get('link1'), e.get('link2')))): e.get('reason')
            for e in srdf.findall('disable_collisions')}


@pytest.mark.parametrize('name', ROBOTS)
def test_the_disabled_pairs_are_pairs_of_real_links(name, robots):
    _, _, urdf, srdf, _ = robots[name]
    elems = srdf.findall('disable_collisions')
    pairs = disabled(srdf)
    assert len(pairs) == len(elems)                       # no pair twice
    for e in elems:
        assert e.get('link1') != e.get('link2')
        assert {e.get('link1'), e.get('link2')} <= urdf.links
        assert e.get('reason') in REASONS
    adjacent = {tuple(sorted((p, c))) for _, p, c, _, _ in urdf.joints.values()}
    assert {p for p, r in pairs.items() if r == 'Adjacent'} == adjacent
    assert len(pairs) <= len(urdf.links) * (len(urdf.links) - 1) // 2


@pytest.mark.parametrize('name', ROBOTS)
def test_the_disabled_pairs_match_the_simulation(name, robots):
    """Every pair the live simulation never reports (its filter rule, as test_sim's coal
    reference states it) is disabled; no pair disabled as Never touches in an independent
    seeded sample of 3000 configurations; the pairs left enabled are the ones that can."""
    cfg, _, urdf, srdf, _ = robots[name]
    pairs = disabled(srdf)
    ref = CoalReference(cfg)
    allowed = {tuple(sorted((ref.link[a], ref.link[b]))) for a, b in ref.pairs}
    every = {tuple(sorted(p)) for p in itertools.combinations(urdf.links, 2)}
    assert every - allowed <= set(pairs), (every - allowed) - set(pairs)
    seen = set()
    rng = np.random.default_rng(99)
    lim = cfg.soft_limits
    g = cfg.gripper
    with CollisionWorld(cfg, sim_filter=False) as world:
        for _ in range(3000):
            q = rng.uniform(lim[:, 0], lim[:, 1])
            seen |= {tuple(sorted((c.link_a, c.link_b)))
                     for c in world.pairs(q, float(rng.uniform(g.closed, g.open)))
                     if c.kind == 'self'}
    never = {p for p, r in pairs.items() if r == 'Never'}
    assert not (seen & never), seen & never
    enabled = every - set(pairs)
    assert enabled <= allowed
    if name.startswith('articulated'):
        assert enabled and seen & enabled   # the arms can hit themselves: some pairs stay


# ---------------------------------------------------------------- limits ---------------------

@pytest.mark.parametrize('name', ROBOTS)
def test_the_joint_limits_are_the_robot_yaml_converted(name, robots):
    cfg, raw, _, _, data = robots[name]
    lim = data['joint_limits.yaml']['joint_limits']
    assert list(lim) == cfg.joint_names + list(cfg.gripper.joints)
    checked = 0
    for j in raw['joints']:
        scale = DEG if j['unit'] == 'deg' else MM
        got = lim[j['name']]
        assert got['has_position_limits'] and got['has_velocity_limits']
        assert got['has_acceleration_limits'] and got['has_jerk_limits']
        want = dict(min_position=j['soft_limits'][0] * scale,
                    max_position=j['soft_limits'][1] * scale,
                    max_velocity=j['max_speed'] * scale,
                    max_acceleration=j['max_speed'] * scale / j['min_accel_time'],
                    max_jerk=j['max_jerk'] * scale)
        for key, v in want.items():
            assert got[key] == pytest.approx(v, rel=1e-12, abs=1e-15), (j['name'], key)
        checked += 1
    assert checked == cfg.axis_num
    gr = raw['gripper']
    min_accel_time = max(j['min_accel_time'] for j in raw['joints'])
    for finger in gr['joints']:
        got = lim[finger]
        assert (got['min_position'], got['max_position']) == pytest.approx(
            (gr['closed_mm'] * MM, gr['open_mm'] * MM), abs=1e-15)
        assert got['max_velocity'] == pytest.approx(gr['max_speed_mm_s'] * MM, rel=1e-12)
        assert got['max_acceleration'] == pytest.approx(
            gr['max_speed_mm_s'] * MM / min_accel_time, rel=1e-12)
        assert got['has_jerk_limits'] is False
    scaling = data['joint_limits.yaml']
    assert 0 < scaling['default_velocity_scaling_factor'] <= 1
    assert 0 < scaling['default_acceleration_scaling_factor'] <= 1


@pytest.mark.parametrize('name', ROBOTS)
def test_the_pilz_cartesian_limits_are_the_robot_yaml_converted(name, robots):
    _, raw, _, _, data = robots[name]
    got = data['pilz_cartesian_limits.yaml']['cartesian_limits']
    c = raw['cartesian']
    v = c['max_speed']['translation_mm_s'] * MM
    want = dict(max_trans_vel=v, max_trans_acc=v / c['min_accel_time'],
                max_trans_dec=-v / c['min_accel_time'],
                max_rot_vel=c['max_speed']['rotation_deg_s'] * DEG)
    assert set(got) == set(want)
    for key, value in want.items():
        assert got[key] == pytest.approx(value, rel=1e-12), key


@pytest.mark.parametrize('name', ROBOTS)
def test_the_kinematics_solver(name, robots):
    cfg, _, _, _, data = robots[name]
    arm = data['kinematics.yaml']['arm']
    assert arm['kinematics_solver'] == 'kdl_kinematics_plugin/KDLKinematicsPlugin'
    assert 0 < arm['kinematics_solver_search_resolution'] <= 0.01
    assert 0 < arm['kinematics_solver_timeout'] <= 0.1
    assert arm.get('position_only_ik', False) == (cfg.kind == 'cartesian')


@pytest.mark.parametrize('name', ROBOTS)
def test_the_controllers_name_the_node_actions(name, robots):
    """MoveIt's simple controller manager calls ``<controller>/<action_ns>``: with the node's
    prefixes set to the controller names (docs/moveit.md), these are its action servers
    ``<namespace>/<prefix>/follow_joint_trajectory`` and ``.../gripper_cmd``."""
    cfg, _, _, _, data = robots[name]
    mc = data['moveit_controllers.yaml']
    assert mc['moveit_controller_manager'] == ('moveit_simple_controller_manager/'
                                               'MoveItSimpleControllerManager')
    scm = mc['moveit_simple_controller_manager']
    assert scm['controller_names'] == ['arm_controller', 'gripper_controller']
    arm, grip = scm['arm_controller'], scm['gripper_controller']
    assert arm == {'type': 'FollowJointTrajectory', 'action_ns': 'follow_joint_trajectory',
                   'default': True, 'joints': cfg.joint_names}
    assert grip == {'type': 'GripperCommand', 'action_ns': 'gripper_cmd', 'default': True,
                    'max_effort': cfg.gripper.max_force, 'joints': [cfg.gripper.joints[0]]}
    actions = [f'{n}/{scm[n]["action_ns"]}' for n in scm['controller_names']]
    assert actions == ['arm_controller/follow_joint_trajectory', 'gripper_controller/gripper_cmd']
    doc = (REPO / 'docs' / 'moveit.md').read_text()
    assert ('-p trajectory_controller_prefix:=arm_controller '
            '-p gripper_controller_prefix:=gripper_controller') in doc


# ---------------------------------------------------------------- the generator --------------

def test_the_generated_files_are_up_to_date(gen, tmp_path):
    """A fresh run of the generator into a temporary directory writes the same bytes."""
    assert gen.main(['--out', str(tmp_path)]) == 0
    compared = 0
    for name in ROBOTS:
        fresh = sorted(p.name for p in (tmp_path / name).iterdir())
        assert fresh == sorted(p.name for p in (MOVEIT / name).iterdir())
        for f in fresh:
            assert (tmp_path / name / f).read_bytes() == (MOVEIT / name / f).read_bytes(), \
                f'config/moveit/{name}/{f} is out of date: run the generator'
            compared += 1
    assert compared == len(ROBOTS) * len(FILES) == 25
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(ROBOTS)


def test_a_robot_without_gripper(gen):
    """No gripper: no gripper group, end effector, passive joint, finger limits or gripper
    controller."""
    cfg = load_config('articulated_6axis')
    cfg = dataclasses.replace(cfg, gripper=None, home=np.array(cfg.home))
    tree = gen.UrdfTree(cfg.urdf_path)
    srdf = ET.fromstring(gen.srdf(cfg, tree, gen.disabled_pairs(cfg, tree, samples=200)))
    assert [g.get('name') for g in srdf.findall('group')] == ['arm']
    assert not srdf.findall('end_effector') and not srdf.findall('passive_joint')
    assert [s.get('name') for s in srdf.findall('group_state')] == ['home']
    lim = yaml.safe_load(gen.joint_limits_yaml(cfg))['joint_limits']
    assert list(lim) == cfg.joint_names
    scm = yaml.safe_load(gen.controllers_yaml(cfg))['moveit_simple_controller_manager']
    assert scm['controller_names'] == ['arm_controller'] and 'gripper_controller' not in scm
