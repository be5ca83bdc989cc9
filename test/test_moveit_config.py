"""Tests of the MoveIt configuration packages (moveit/NAME_moveit_config/, written by
moveit/generate_moveit_configs.py).  MoveIt and the launch package are not installable here:
every file is parsed; the launch files are checked from their syntax tree (packages declared,
files present in the colcon install, arguments declared, the node's parameters valid); the
SRDF against the URDF the node publishes in a namespace (Pinocchio), the robot YAML (read raw
and converted here) and the collision world; the controllers against the node's live action
servers; a fresh run of the generator must reproduce every file byte for byte, and colcon must
install them."""

from __future__ import annotations

import ast
import dataclasses
import importlib.util
import itertools
import math
import os
import pathlib
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
import yaml
from test_sim import CoalReference

from act_interface.collision import CollisionWorld
from act_interface.frames import FrameTree
from act_interface.robot import load_config
from act_interface.robot.urdf import parse_urdf
from act_interface.ros import params as node_params

REPO = pathlib.Path(__file__).resolve().parents[1]
MOVEIT = REPO / 'moveit'
INSTALL = REPO / 'install'
ROBOTS = ('cartesian_3axis', 'scara_4axis', 'articulated_5axis', 'articulated_6axis',
          'articulated_7axis')
FILES = ('package.xml', 'CMakeLists.txt', '.setup_assistant', 'config/{name}.urdf',
         'config/{name}.srdf', 'config/joint_limits.yaml', 'config/kinematics.yaml',
         'config/moveit_controllers.yaml', 'config/pilz_cartesian_limits.yaml',
         'config/initial_positions.yaml', 'config/moveit.rviz', 'launch/move_group.launch.py',
         'launch/demo.launch.py')
YAMLS = ('joint_limits.yaml', 'kinematics.yaml', 'moveit_controllers.yaml',
         'pilz_cartesian_limits.yaml', 'initial_positions.yaml')
REASONS = {'Adjacent', 'Default', 'Always', 'Never'}
#: The node's actions as MoveIt's simple controller manager calls them (docs/moveit.md).
ACTIONS = {'arm_controller/follow_joint_trajectory': 'control_msgs/action/FollowJointTrajectory',
           'gripper_controller/gripper_cmd': 'control_msgs/action/GripperCommand'}
DEG = math.pi / 180.0
MM = 1e-3


def package(name: str) -> str:
    return f'{name}_moveit_config'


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
    """Links (those with collision geometry apart), joints (type, parent, child, lower,
    upper) and mimic joints of a URDF text, read here."""

    def __init__(self, text):
        root = ET.fromstring(text)
        self.links = {e.get('name') for e in root.findall('link')}
        self.solid = {e.get('name') for e in root.findall('link')
                      if e.find('collision') is not None}
        self.joints, self.mimic = {}, {}
        for e in root.findall('joint'):
            lim = e.find('limit')
            lo, hi = ((float(lim.get('lower')), float(lim.get('upper'))) if lim is not None
                      else (None, None))
            self.joints[e.get('name')] = (e.get('type'), e.find('parent').get('link'),
                                          e.find('child').get('link'), lo, hi)
            if e.find('mimic') is not None:
                self.mimic[e.get('name')] = e.find('mimic').get('joint')

    def up(self, link):
        """(joint, parent link) above ``link``, or None at the root."""
        for name, (_, parent, child, _, _) in self.joints.items():
            if child == link:
                return name, parent
        return None

    def chain(self, base, tip) -> list[str]:
        out, link = [], tip
        while link != base:
            joint, link = self.up(link)
            out.append(joint)
        return out[::-1]


@pytest.fixture(scope='module')
def robots():
    """name -> (cfg, raw robot YAML, Urdf of the package's URDF, SRDF root, {yaml: data})."""
    out = {}
    for name in ROBOTS:
        cfg = load_config(name)
        raw = yaml.safe_load((REPO / 'config' / f'{name}.yaml').read_text())
        folder = MOVEIT / package(name) / 'config'
        srdf = ET.parse(folder / f'{name}.srdf').getroot()
        data = {f: yaml.safe_load((folder / f).read_text()) for f in YAMLS}
        out[name] = (cfg, raw, Urdf((folder / f'{name}.urdf').read_text()), srdf, data)
    return out


def group(srdf, name):
    found = [g for g in srdf.findall('group') if g.get('name') == name]
    assert len(found) == 1, name
    return found[0]


def exec_depends(pkg_dir: pathlib.Path) -> set[str]:
    root = ET.parse(pkg_dir / 'package.xml').getroot()
    return {e.text for tag in ('depend', 'exec_depend') for e in root.findall(tag)}


# ---------------------------------------------------------------- the files parse ------------

@pytest.mark.parametrize('name', ROBOTS)
def test_every_file_parses_with_the_expected_elements(name, robots):
    cfg, _, urdf, srdf, data = robots[name]
    pkg = MOVEIT / package(name)
    assert sorted(str(p.relative_to(pkg)) for p in pkg.rglob('*') if p.is_file()) == sorted(
        f.format(name=name) for f in FILES)
    manifest = ET.parse(pkg / 'package.xml').getroot()
    assert manifest.findtext('name') == package(name)
    assert manifest.find('export/build_type').text == 'ament_cmake'
    assert f'project({package(name)} NONE)' in (pkg / 'CMakeLists.txt').read_text()
    assistant = yaml.safe_load((pkg / '.setup_assistant').read_text())
    assert assistant['moveit_setup_assistant_config']['urdf'] == {
        'package': package(name), 'relative_path': f'config/{name}.urdf'}
    assert assistant['moveit_setup_assistant_config']['srdf'] == {
        'relative_path': f'config/{name}.srdf'}
    rviz = yaml.safe_load((pkg / 'config' / 'moveit.rviz').read_text())
    assert rviz['Visualization Manager']['Global Options']['Fixed Frame'] == 'world'
    for launch in ('move_group', 'demo'):
        source = (pkg / 'launch' / f'{launch}.launch.py').read_text()
        compile(source, f'{launch}.launch.py', 'exec')
    assert srdf.tag == 'robot' and srdf.get('name') == name
    assert ET.fromstring((pkg / 'config' / f'{name}.urdf').read_text()).get('name') == name
    assert {g.get('name') for g in srdf.findall('group')} == {'arm', 'gripper'}
    assert [s.get('name') for s in srdf.findall('group_state')] == ['home', 'open', 'closed']
    (ee,) = srdf.findall('end_effector')
    assert ee.attrib == {'name': 'gripper', 'parent_link': 'tool0', 'group': 'gripper',
                         'parent_group': 'arm'}
    (vj,) = srdf.findall('virtual_joint')
    assert vj.attrib == {'name': 'virtual_joint', 'type': 'fixed', 'parent_frame': 'world',
                         'child_link': 'base_link'}
    assert srdf.findall('disable_collisions')
    assert not srdf.findall('passive_joint')     # the mirror finger is a <mimic> in the URDF
    assert set(data['joint_limits.yaml']) == {'default_velocity_scaling_factor',
                                              'default_acceleration_scaling_factor',
                                              'joint_limits'}
    assert set(data['kinematics.yaml']) == {'arm'}
    assert set(data['moveit_controllers.yaml']) == {'moveit_controller_manager',
                                                    'moveit_simple_controller_manager'}
    assert set(data['pilz_cartesian_limits.yaml']) == {'cartesian_limits'}
    assert set(data['initial_positions.yaml']) == {'initial_positions'}


@pytest.mark.parametrize('name', ROBOTS)
def test_the_urdf_is_the_one_the_node_publishes(name):
    """config/NAME.urdf is robot_description as the node publishes it, in any namespace."""
    text = (MOVEIT / package(name) / 'config' / f'{name}.urdf').read_text()
    cfg = load_config(name)
    assert text == FrameTree(cfg, '').description == FrameTree(cfg, 'arm1/').description


@pytest.mark.parametrize('name', ROBOTS)
def test_the_srdf_names_links_and_joints_of_the_urdf_the_node_publishes_in_a_namespace(name,
                                                                                       robots):
    """Loaded with Pinocchio from the description of a node in /arm1 (frame prefix arm1/):
    every link and joint the SRDF names is one of its frames; Pinocchio's SRDF reader finds the
    home state."""
    cfg, _, _, srdf, _ = robots[name]
    model = pin.buildModelFromXML(FrameTree(cfg, 'arm1/').description)
    bodies = {f.name for f in model.frames if f.type == pin.FrameType.BODY}
    joints_of_model = set(model.names) | {f.name for f in model.frames
                                          if f.type == pin.FrameType.FIXED_JOINT}
    links = [e.get(k) for e in srdf.iter() for k in ('link1', 'link2', 'child_link',
                                                       'parent_link', 'base_link', 'tip_link')
             if e.get(k)]
    links += [e.get('name') for g in srdf.findall('group') for e in g.findall('link')]
    joints = [e.get('name') for g in srdf.findall('group') for e in g.findall('joint')]
    joints += [e.get('name') for s in srdf.findall('group_state') for e in s.findall('joint')]
    assert links and joints
    assert set(links) <= bodies, set(links) - bodies
    assert set(joints) <= joints_of_model, set(joints) - joints_of_model
    pin.loadReferenceConfigurations(
        model, str(MOVEIT / package(name) / 'config' / f'{name}.srdf'), False)
    home = model.referenceConfigurations['home']
    got = [home[model.joints[model.getJointId(j)].idx_q] for j in cfg.joint_names]
    np.testing.assert_allclose(got, cfg.home, atol=1e-15)


@pytest.mark.parametrize('name', ROBOTS)
def test_the_groups(name, robots):
    """arm: the chain base_link -> tool0 (the ACT flange), its movable joints exactly J1..Jn;
    gripper: the body on the ACT flange link and the finger axis; the mirror follows the axis
    as a <mimic>."""
    cfg, _, urdf, srdf, _ = robots[name]
    (chain,) = group(srdf, 'arm').findall('chain')
    assert (chain.get('base_link'), chain.get('tip_link')) == ('base_link', 'tool0')
    arm = urdf.chain('base_link', 'tool0')
    assert [j for j in arm if urdf.joints[j][0] != 'fixed'] == cfg.joint_names
    assert cfg.flange_link in {urdf.joints[j][2] for j in arm}     # tool0 hangs on it
    hand = [e.get('name') for e in group(srdf, 'gripper').findall('joint')]
    assert [j for j in hand if urdf.joints[j][0] != 'fixed'] == [cfg.gripper.joints[0]]
    assert urdf.joints[hand[0]][1] == cfg.flange_link
    assert urdf.mimic == {j: cfg.gripper.joints[0] for j in cfg.gripper.joints[1:]}


@pytest.mark.parametrize('name', ROBOTS)
def test_the_named_states_and_initial_positions(name, robots):
    """home: one value per arm joint, the config's home in SI (converted here from the raw
    YAML), inside the URDF limits; open / closed: the gripper's travel; initial_positions: the
    home and the gripper open (where the node starts)."""
    cfg, raw, urdf, srdf, data = robots[name]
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
    initial = data['initial_positions.yaml']['initial_positions']
    assert list(initial) == cfg.joint_names + [cfg.gripper.joints[0]]
    assert [initial[j] for j in cfg.joint_names] == [v for _, v in home]
    assert initial[cfg.gripper.joints[0]] == pytest.approx(raw['gripper']['open_mm'] * MM)


# ---------------------------------------------------------------- disabled pairs -------------

def disabled(srdf) -> dict:
    return {tuple(sorted((e.get('link1'), e.get('link2')))): e.get('reason')
            for e in srdf.findall('disable_collisions')}


@pytest.mark.parametrize('name', ROBOTS)
def test_the_disabled_pairs_are_pairs_of_real_links(name, robots):
    """Pairs of links with collision geometry; Adjacent: a solid link and the nearest solid
    link above it (links without geometry, REP 199's frames, passed through)."""
    _, _, urdf, srdf, _ = robots[name]
    elems = srdf.findall('disable_collisions')
    pairs = disabled(srdf)
    assert len(pairs) == len(elems)                       # no pair twice
    for e in elems:
        assert e.get('link1') != e.get('link2')
        assert {e.get('link1'), e.get('link2')} <= urdf.solid
        assert e.get('reason') in REASONS
    adjacent = set()
    for link in urdf.solid:
        above = urdf.up(link)
        while above is not None and above[1] not in urdf.solid:
            above = urdf.up(above[1])
        if above is not None:
            adjacent.add(tuple(sorted((above[1], link))))
    assert {p for p, r in pairs.items() if r == 'Adjacent'} == adjacent
    assert urdf.links - urdf.solid >= {'base', 'flange', 'tool0', 'base_link_inertia'}


@pytest.mark.parametrize('name', ROBOTS)
def test_the_disabled_pairs_match_the_simulation(name, robots):
    """Every pair the live simulation never reports (its filter rule, as test_sim's coal
    reference states it) is disabled; no pair disabled as Never touches in an independent
    seeded sample of 3000 configurations; the pairs left enabled are the ones that can."""
    cfg, _, urdf, srdf, _ = robots[name]
    pairs = disabled(srdf)
    ref = CoalReference(cfg)
    allowed = {tuple(sorted((ref.link[a], ref.link[b]))) for a, b in ref.pairs}
    every = {tuple(sorted(p)) for p in itertools.combinations(urdf.solid, 2)}
    assert every - allowed <= set(pairs), (every - allowed) - set(pairs)
    seen = set()
    rng = np.random.default_rng(99)
    lim = cfg.joint_soft_limits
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
    assert list(lim) == cfg.joint_names + [cfg.gripper.joints[0]]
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
    got = lim[gr['joints'][0]]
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
    assert actions == list(ACTIONS)
    doc = (REPO / 'docs' / 'moveit.md').read_text()
    assert ('-p trajectory_controller_prefix:=arm_controller '
            '-p gripper_controller_prefix:=gripper_controller') in doc


# ---------------------------------------------------------------- the launch files -----------

class LaunchFile:
    """What a launch file uses, read from its syntax tree: imported top-level modules,
    packages (``package=``, ``FindPackageShare``, ``package_name=``), executables, package
    files (``PathJoinSubstitution([FindPackageShare(P), 'a', 'b'])``), the arguments it
    declares and reads, the launch files it includes with their arguments, and the node
    parameter dictionaries it gives act_interface."""

    def __init__(self, path: pathlib.Path):
        self.tree = ast.parse(path.read_text(), str(path))
        self.consts = {}
        for node in self.tree.body:
            if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(
                    node.targets[0], ast.Name):
                try:
                    self.consts[node.targets[0].id] = ast.literal_eval(node.value)
                except ValueError:
                    pass
        self.modules = set()
        self.packages, self.executables, self.files = set(), set(), set()
        self.declared, self.read, self.includes, self.act_parameters = set(), set(), [], []
        for node in ast.walk(self.tree):
            if isinstance(node, ast.Import):
                self.modules |= {a.name.split('.')[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom):
                self.modules.add(node.module.split('.')[0])
            elif isinstance(node, ast.Call):
                self._call(node)

    def value(self, node):
        """A literal, or a module constant by name (``None``: neither)."""
        if isinstance(node, ast.Name):
            return self.consts.get(node.id)
        try:
            return ast.literal_eval(node)
        except ValueError:
            return None

    def _name(self, call: ast.Call) -> str:
        f = call.func
        return f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else ''

    def _call(self, call: ast.Call) -> None:
        name = self._name(call)
        kw = {k.arg: k.value for k in call.keywords}
        if name == 'FindPackageShare':
            self.packages.add(self.value(call.args[0]))
        if 'package' in kw:
            self.packages.add(self.value(kw['package']))
            self.executables.add((self.value(kw['package']), self.value(kw['executable'])))
            if self.value(kw['package']) == 'act_interface':
                self.act_parameters += [self._dict(d) for d in kw['parameters'].elts]
        if name == 'MoveItConfigsBuilder':
            self.builder = (self.value(call.args[0]), self.value(kw['package_name']))
            self.packages.add(self.value(kw['package_name']))
        if name == 'PathJoinSubstitution':
            first, *rest = call.args[0].elts
            self.files.add((self.value(first.args[0]), '/'.join(self.value(r) for r in rest)))
        if name == 'LaunchConfiguration':
            self.read.add(self.value(call.args[0]))
        if name == 'DeclareLaunchArgument':
            arg = call.args[0]
            if isinstance(arg, ast.Name) and arg.id not in self.consts:   # over ARGUMENTS
                self.declared |= {a[0] for a in self.consts['ARGUMENTS']}
            else:
                self.declared.add(self.value(arg))
        if name == 'IncludeLaunchDescription':
            source = call.args[0].args[0]          # PythonLaunchDescriptionSource(path)
            first, *rest = source.args[0].elts
            included = (self.value(first.args[0]), '/'.join(self.value(r) for r in rest))
            arguments = kw['launch_arguments'].func.value      # {...}.items()
            self.includes.append((included, {self.value(k) for k in arguments.keys}))

    def _dict(self, node: ast.Dict) -> dict:
        """A parameter dictionary; a launch argument stands for its default."""
        defaults = {a[0]: a[1] for a in self.consts.get('ARGUMENTS', ())}
        out = {}
        for k, v in zip(node.keys, node.values):
            if isinstance(v, ast.Call) and self._name(v) == 'LaunchConfiguration':
                out[self.value(k)] = defaults[self.value(v.args[0])]
            else:
                out[self.value(k)] = self.value(v)
        return out


def installed_share(pkg: str) -> pathlib.Path:
    return INSTALL / pkg / 'share' / pkg


@pytest.mark.parametrize('name', ROBOTS)
@pytest.mark.parametrize('launch', ['move_group', 'demo'])
def test_the_launch_files_use_only_declared_packages_files_and_arguments(name, launch):
    pkg = package(name)
    lf = LaunchFile(MOVEIT / pkg / 'launch' / f'{launch}.launch.py')
    depends = exec_depends(MOVEIT / pkg)
    assert any(isinstance(n, ast.FunctionDef) and n.name == 'generate_launch_description'
               for n in lf.tree.body)
    # Every module it imports and every package it names is declared for rosdep.
    assert lf.modules and lf.modules <= depends, lf.modules - depends
    assert None not in lf.packages and lf.packages - {pkg} <= depends, lf.packages - depends
    # The builder finds this package and, through .setup_assistant, its files.
    assert lf.builder == (name, pkg)
    share = installed_share(pkg)
    for f in (f'config/{name}.urdf', f'config/{name}.srdf', 'config/kinematics.yaml',
              'config/joint_limits.yaml', 'config/pilz_cartesian_limits.yaml', '.setup_assistant'):
        assert (share / f).is_file(), f
    assert [p.name for p in (share / 'config').glob('*_controllers.yaml')] == [
        'moveit_controllers.yaml']               # the one the builder then picks
    # Every file it names is in the installed share directory of its package.
    for owner, rel in lf.files | {inc for inc, _ in lf.includes}:
        assert (installed_share(owner) / rel).is_file(), (owner, rel)
    # Every argument it reads it declares; an included file declares what it is given.
    assert lf.read <= lf.declared, lf.read - lf.declared
    for (owner, rel), given in lf.includes:
        inner = LaunchFile(MOVEIT / owner / rel)
        assert given <= inner.declared, given - inner.declared
    # The node it starts exists and takes its parameters.
    if launch == 'demo':
        assert ('act_interface', 'act_node') in lf.executables
        assert (INSTALL / 'act_interface' / 'lib' / 'act_interface' / 'act_node').is_file()
        (values,) = lf.act_parameters
        assert values['robot'] == name
        assert node_params.override_reasons(values) == []
        assert (values['trajectory_controller_prefix'], values['gripper_controller_prefix']) == (
            'arm_controller', 'gripper_controller')
    else:
        assert lf.executables == {('moveit_ros_move_group', 'move_group')}
        assert lf.declared >= {'namespace'}


# ---------------------------------------------------------------- install (colcon) ---------

@pytest.mark.parametrize('name', ROBOTS)
def test_the_colcon_install_holds_every_file(name):
    """scripts/setup.sh builds the packages with the others: every file of the package in
    install/<pkg>/share/<pkg>/, the same bytes, and the package in the ament index."""
    pkg = package(name)
    share = installed_share(pkg)
    for f in FILES:
        rel = f.format(name=name)
        if rel == 'CMakeLists.txt':
            continue
        assert (share / rel).read_bytes() == (MOVEIT / pkg / rel).read_bytes(), rel
    assert (INSTALL / pkg / 'share' / 'ament_index' / 'resource_index' / 'packages'
            / pkg).is_file()


@pytest.mark.slow
def test_colcon_builds_and_installs_the_packages_from_scratch(tmp_path):
    """A fresh colcon build of the five packages (copies, no symlinks) into a temporary
    workspace installs every file; the dependency on act_interface is only run-time."""
    env = dict(os.environ)
    venv = pathlib.Path(sys.prefix)
    env.setdefault('AMENT_PREFIX_PATH', str(venv))
    env.setdefault('CMAKE_PREFIX_PATH', str(venv))
    colcon = shutil.which('colcon') or str(venv / 'bin' / 'colcon')
    out = subprocess.run(
        [colcon, 'build', '--base-paths', str(MOVEIT), '--build-base', str(tmp_path / 'build'),
         '--install-base', str(tmp_path / 'install'), '--event-handlers', 'console_cohesion-',
         '--cmake-args', '-DBUILD_TESTING=OFF'],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=1800)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    for name in ROBOTS:
        pkg = package(name)
        share = tmp_path / 'install' / pkg / 'share' / pkg
        for f in FILES:
            rel = f.format(name=name)
            if rel != 'CMakeLists.txt':
                assert not (share / rel).is_symlink()
                assert (share / rel).read_bytes() == (MOVEIT / pkg / rel).read_bytes(), rel


# ---------------------------------------------------------------- the generator --------------

@pytest.mark.slow   # regenerates five packages with their collision sampling (~30-60 s)
def test_the_generated_files_are_up_to_date(gen, tmp_path):
    """A fresh run of the generator into a temporary directory writes the same bytes."""
    assert gen.main(['--out', str(tmp_path)]) == 0
    compared = 0
    for name in ROBOTS:
        pkg = package(name)
        fresh = sorted(str(p.relative_to(tmp_path / pkg)) for p in (tmp_path / pkg).rglob('*')
                       if p.is_file())
        assert fresh == sorted(f.format(name=name) for f in FILES)
        for f in fresh:
            assert (tmp_path / pkg / f).read_bytes() == (MOVEIT / pkg / f).read_bytes(), \
                f'moveit/{pkg}/{f} is out of date: run moveit/generate_moveit_configs.py'
            compared += 1
    assert compared == len(ROBOTS) * len(FILES) == 65
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(map(package, ROBOTS))


def test_a_robot_without_gripper(gen, tmp_path):
    """No gripper: no gripper group, end effector, finger limits or gripper controller."""
    cfg = load_config('articulated_6axis')
    root = ET.fromstring(cfg.urdf_path.read_text())
    for el in list(root):
        if el.tag in ('link', 'joint') and el.get('name').startswith('gripper'):
            root.remove(el)
    path = tmp_path / 'no_gripper.urdf'
    path.write_text(ET.tostring(root, encoding='unicode'))
    cfg = dataclasses.replace(cfg, gripper=None, home=np.array(cfg.home), urdf_path=path)
    tree = parse_urdf(FrameTree(cfg, '').description)
    srdf = ET.fromstring(gen.srdf(cfg, tree, gen.disabled_pairs(cfg, tree, samples=200)))
    assert [g.get('name') for g in srdf.findall('group')] == ['arm']
    assert not srdf.findall('end_effector')
    assert [s.get('name') for s in srdf.findall('group_state')] == ['home']
    lim = yaml.safe_load(gen.joint_limits_yaml(cfg))['joint_limits']
    assert list(lim) == cfg.joint_names
    scm = yaml.safe_load(gen.controllers_yaml(cfg))['moveit_simple_controller_manager']
    assert scm['controller_names'] == ['arm_controller'] and 'gripper_controller' not in scm
    assert list(yaml.safe_load(gen.initial_positions_yaml(cfg))['initial_positions']) == \
        cfg.joint_names


# ---------------------------------------------------------------- against the live node -----

@pytest.mark.ros
@pytest.mark.parametrize('name', ['scara_4axis', 'articulated_6axis'])
def test_a_node_started_as_demo_launch_starts_it_serves_what_the_package_names(name, robots):
    """The node with demo.launch.py's parameters in a namespace: its robot_description is the
    package's URDF, its action servers are the controllers' actions (types included), its
    joint_states name every controller joint, it starts at initial_positions, and TF has
    world -> <ns>/base_link (the SRDF's virtual joint)."""
    import rclpy.action
    from ros_helpers import NodeUnderTest, wait_until
    from test_graph import Listener

    _, _, _, _, data = robots[name]
    lf = LaunchFile(MOVEIT / package(name) / 'launch' / 'demo.launch.py')
    (values,) = lf.act_parameters
    values = {k: v for k, v in values.items() if k not in ('robot', 'record')}
    ns = '/mv_' + name.split('_')[1]
    n = NodeUnderTest(name, ns, **values)
    lis = Listener(n.client.node, ns)
    try:
        description = lis.wait('description').data
        assert description == (MOVEIT / package(name) / 'config' / f'{name}.urdf').read_text()
        want = {f'{ns}/{a}': [t] for a, t in ACTIONS.items()}

        def served():
            found = dict(rclpy.action.get_action_names_and_types(n.client.node))
            return all(found.get(a) == t for a, t in want.items())
        wait_until(served, what=f'the action servers {sorted(want)}')
        js = lis.wait('js')
        scm = data['moveit_controllers.yaml']['moveit_simple_controller_manager']
        assert set(scm['arm_controller']['joints'] + scm['gripper_controller']['joints']) <= set(
            js.name)
        initial = data['initial_positions.yaml']['initial_positions']
        np.testing.assert_allclose([dict(zip(js.name, js.position))[j] for j in initial],
                                   list(initial.values()), atol=2e-3)
        prefix = ns.strip('/') + '/'
        wait_until(lambda: lis.transforms().get(f'{prefix}base_link', ('',))[0] == 'world',
                   what='world -> base_link on tf_static')
    finally:
        lis.close()
        n.close()
