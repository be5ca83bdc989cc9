"""actctl view without a browser: the access rule, the robot model (meshes, package://), the
TF buffer, the frames, the commands and the status text (pure or in-process, no ROS)."""

import math
import threading
import time
import urllib.error
import urllib.request

import numpy as np
import pytest

from act_interface.tools.view import commands
from act_interface.tools.view.access import COOKIE_NAME, make_access
from act_interface.tools.view.caller import Caller
from act_interface.tools.view.errors import ViewError
from act_interface.tools.view.frames import frame_prefix, resolve_frames
from act_interface.tools.view.meshes import MeshResolver
from act_interface.tools.view.model import ArmModel
from act_interface.tools.view.scene import box_edges
from act_interface.tools.view.status_text import status_markdown
from act_interface.tools.view.tf_tree import TfTree, matrix_from_xyz_quat, wxyz_of

TOKEN = 'abcdefghijklmnop0123'


def headers(host='127.0.0.1:8080', **more):
    return {'Host': host, **{k.replace('_', '-'): v for k, v in more.items()}}


# ---------------------------------------------------------------- access --------------------

def test_loopback_hosts_need_no_token_and_other_hosts_get_a_random_one():
    for host in ('127.0.0.1', 'localhost', '::1'):
        assert make_access(host, None).token is None
    for host in ('127.0.0.2', '0.0.0.0', '192.0.2.7'):   # only parsed here, never bound
        access = make_access(host, None)
        assert access.token and len(access.token) >= 16
        assert access.url(8080).endswith(f'?token={access.token}')
    assert make_access('127.0.0.2', None).token != make_access('127.0.0.2', None).token
    assert make_access('127.0.0.1', TOKEN).token == TOKEN     # given: required on loopback too


@pytest.mark.parametrize('token', ['short', 'x' * 129, 'has space in it 1234',
                                   'semi;colon12345678'])
def test_bad_tokens_are_refused_with_the_rule(token):
    with pytest.raises(ViewError, match='16-128 characters'):
        make_access('127.0.0.2', token)


def test_a_token_is_required_in_the_url_or_the_cookie():
    access = make_access('127.0.0.2', TOKEN)
    host = headers('127.0.0.2:8080')
    assert not access.check('/', host).allowed
    assert not access.check('/?token=wrong-token-000000', host).allowed
    ok = access.check(f'/?token={TOKEN}', host)
    assert ok.allowed and ok.set_cookie
    assert access.cookie_header().startswith(f'{COOKIE_NAME}={TOKEN};')
    assert access.check('/assets/x.js', dict(host, Cookie=f'{COOKIE_NAME}={TOKEN}')).allowed
    assert not access.check('/', dict(host, Cookie=f'{COOKIE_NAME}=nope')).allowed
    assert not access.check('/', dict(host, Cookie='garbage;;;=')).allowed


def test_websockets_from_another_origin_and_foreign_host_names_are_refused():
    access = make_access('127.0.0.1', None)
    ws = dict(headers(), Upgrade='websocket')
    assert access.check('/', dict(ws, Origin='http://127.0.0.1:8080')).allowed
    assert access.check('/', ws).allowed                      # no Origin: not a browser page
    refused = access.check('/', dict(ws, Origin='http://evil.example'))
    assert not refused.allowed and 'another origin' in refused.reason
    rebinding = access.check('/', headers('evil.example:8080'))
    assert not rebinding.allowed and 'not a loopback name' in rebinding.reason
    assert access.check('/', headers('localhost:8080')).allowed
    assert access.check('/', headers('[::1]:8080')).allowed


def test_the_server_refuses_without_the_token_and_serves_with_it():
    """A real viser server on 127.0.0.2 (loopback on Linux, "another host" by the rule)."""
    from act_interface.tools.view.server import start_server
    access = make_access('127.0.0.2', TOKEN)
    server, refused = start_server(access, 0, 'test')
    try:
        base = f'http://127.0.0.2:{server.get_port()}/'
        with pytest.raises(urllib.error.HTTPError) as err:
            urllib.request.urlopen(base, timeout=30)
        assert err.value.code == 403 and refused
        with urllib.request.urlopen(f'{base}?token={TOKEN}', timeout=30) as ok:
            assert ok.status == 200 and COOKIE_NAME in ok.headers.get('Set-Cookie', '')
            assert b'<html' in ok.read().lower()
    finally:
        server.stop()


def test_an_address_of_no_interface_is_a_clear_error():
    from act_interface.tools.view.server import start_server
    with pytest.raises(ViewError, match='cannot bind|not an address'):
        start_server(make_access('203.0.113.9', None), 0, 'test')   # TEST-NET-3: bind fails


# ---------------------------------------------------------------- model and meshes ----------

MESH_URDF = '''<?xml version="1.0"?>
<robot name="meshy">
  <link name="base_link">
    <visual><geometry><mesh filename="package://fake_arm_description/meshes/base.stl"/></geometry></visual>
  </link>
  <link name="link1">
    <visual><origin xyz="0 0 0.1"/><geometry><box size="0.05 0.05 0.2"/></geometry>
      <material name="red"><color rgba="1 0 0 1"/></material></visual>
  </link>
  <link name="tool0"/>
  <joint name="J1" type="revolute"><parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="J1-tool0" type="fixed"><parent link="link1"/><child link="tool0"/>
    <origin xyz="0.2 0 0.2"/></joint>
</robot>'''


@pytest.fixture
def mesh_package(tmp_path):
    import trimesh
    meshes = tmp_path / 'share' / 'fake_arm_description' / 'meshes'
    meshes.mkdir(parents=True)
    trimesh.creation.box((0.3, 0.3, 0.1)).export(meshes / 'base.stl')
    return tmp_path


def test_package_meshes_resolve_from_the_package_path_and_the_ament_index(mesh_package):
    name = 'package://fake_arm_description/meshes/base.stl'
    want = str(mesh_package / 'share' / 'fake_arm_description' / 'meshes' / 'base.stl')
    assert MeshResolver((str(mesh_package / 'share'),), environ={}).resolve(name) == want
    assert MeshResolver((str(mesh_package / 'share' / 'fake_arm_description'),),
                        environ={}).resolve(name) == want
    assert MeshResolver(environ={'AMENT_PREFIX_PATH': str(mesh_package)}).resolve(name) == want
    assert MeshResolver(environ={}).resolve(name) is None
    assert MeshResolver(environ={}).resolve(f'file://{want}') == want


def test_a_urdf_with_a_package_mesh_is_drawn_with_it(mesh_package):
    model = ArmModel(MESH_URDF, MeshResolver((str(mesh_package / 'share'),), environ={}))
    assert model.missing_meshes == []
    by_link = {s.link: s.mesh for s in model.shapes}
    assert set(by_link) == {'base_link', 'link1'}
    extent = by_link['base_link'].bounds[1] - by_link['base_link'].bounds[0]
    assert np.allclose(extent, (0.3, 0.3, 0.1))               # the STL itself, not a stand-in
    model.set_joints({'J1': math.pi / 2, 'unknown_joint': 1.0})
    tip = model.link_pose(model.tip_link())
    assert model.tip_link() == 'tool0'
    assert np.allclose(tip[:3, 3], (0.0, 0.2, 0.3), atol=1e-12)   # FK of the URDF


def test_missing_meshes_are_named_and_the_rest_is_drawn():
    model = ArmModel(MESH_URDF, MeshResolver(environ={}))
    assert model.missing_meshes == ['package://fake_arm_description/meshes/base.stl']
    assert [s.link for s in model.shapes] == ['link1']


@pytest.mark.parametrize('text, words', [('not xml at all', 'not a URDF'),
                                         ('<robot name="x"><link name=', 'cannot be read')])
def test_bad_urdfs_are_clear_errors(text, words):
    with pytest.raises(ViewError, match=words):
        ArmModel(text, MeshResolver(environ={}))


def test_every_built_in_robot_loads_with_every_joint():
    import glob
    import os
    urdfs = sorted(glob.glob(os.path.join(os.path.dirname(__file__), '..', 'config', 'urdf',
                                          '*.urdf')))
    assert len(urdfs) == 7
    for path in urdfs:
        model = ArmModel(open(path).read(), MeshResolver(environ={}))
        assert model.shapes and model.missing_meshes == [], path
        assert 'gripper_finger_joint' in model.joint_names, path
        model.set_joints(dict.fromkeys(model.joint_names, 0.01))
        assert model.reach_m() >= 0.2


def test_the_forward_kinematics_equals_yourdfpys_on_every_published_description():
    """The page's own FK (origins, axes, mimic) against yourdfpy's scene graph, on the URDFs
    the node publishes (prefixed links, the mirrored finger a mimic), random joints."""
    import io

    import yourdfpy

    from act_interface.frames import FrameTree
    from act_interface.robot import available_configs, load_config
    rng = np.random.default_rng(7)
    for name in available_configs():
        text = FrameTree(load_config(name), prefix='arm1/').description
        model = ArmModel(text, MeshResolver(environ={}))
        reference = yourdfpy.URDF.load(io.StringIO(text))
        assert model.root_link in ('base_link', 'arm1/base_link')   # prefixed or REP 199
        assert 'gripper_finger_mirror_joint' not in model.joint_names      # a mimic
        for _ in range(10):
            q = {j: float(rng.uniform(-0.02, 0.02) if reference.joint_map[j].type == 'prismatic'
                          else rng.uniform(-1.5, 1.5)) for j in model.joint_names}
            model.set_joints(q)
            reference.update_cfg(q)
            for link in model.links:
                assert np.allclose(model.link_pose(link),
                                   reference.get_transform(link, model.root_link),
                                   rtol=0.0, atol=1e-12), (name, link)


# ---------------------------------------------------------------- TF, frames, scene ---------

def test_tf_tree_composes_to_the_root_and_looks_up_across_branches():
    tree = TfTree()
    q90z = (0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4))
    tree.set('world', 'a/base_link', (1.0, 0.0, 0.0), q90z)
    tree.set('a/base_link', 'a/base', (0.0, 0.0, 0.0), (0, 0, 0, 1))
    tree.set('a/base', 'a/robot', (0.0, 0.5, 0.0), (0, 0, 0, 1))
    root, T = tree.in_root('a/robot')
    assert root == 'world' and np.allclose(T[:3, 3], (0.5, 0.0, 0.0))
    assert np.allclose(tree.lookup('a/base_link', 'a/robot')[:3, 3], (0.0, 0.5, 0.0))
    assert tree.in_root('nowhere') is None and tree.lookup('world', 'nowhere') is None
    tree.set('a/robot', 'a/base_link', (0, 0, 0), (0, 0, 0, 1))   # a loop ends, never hangs
    assert tree.in_root('a/robot') is not None


def test_quaternions_round_trip():
    rng = np.random.default_rng(3)
    for _ in range(50):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        T = matrix_from_xyz_quat((0, 0, 0), q)
        w, x, y, z = wxyz_of(T[:3, :3])
        assert np.allclose(np.abs(np.dot([x, y, z, w], q)), 1.0)


@pytest.mark.parametrize('root_link', ['arm1/base_link', 'base_link'])
def test_frames_from_tf_whether_the_urdf_is_prefixed_or_not(root_link):
    tree = TfTree()
    tree.set('world', 'arm1/base_link', (0.0, 1.0, 0.0), (0, 0, 0, 1))
    tree.set('arm1/base_link', 'arm1/base', (0, 0, 0), (0, 0, 0, 1))
    tree.set('arm1/base', 'arm1/robot', (0.1, 0.0, 0.0), (0, 0, 0, 1))
    tree.set('arm1/flange', 'arm1/tool0', (0, 0, 0), (0, 0, 0, 1))
    tree.set('arm1/tool0', 'arm1/tcp', (0, 0, 0.09), (0, 0, 0, 1))
    assert frame_prefix('arm1/robot') == 'arm1/' and frame_prefix('robot') == ''
    tcp = np.eye(4)
    frames = resolve_frames(tree, root_link, 'arm1/', tcp, None, None)
    assert np.allclose(frames.root_in_world[:3, 3], (0.0, 1.0, 0.0))
    assert np.allclose(frames.robot_in_root[:3, 3], (0.1, 0.0, 0.0))
    assert np.allclose(frames.tcp_in_tool0[:3, 3], (0.0, 0.0, 0.09))
    # without TF: the robot frame from getBaseOffset, tcp from the URDF's tip link
    offset = np.hstack([np.eye(3), [[0.0], [0.2], [0.0]]])
    tip = np.eye(4)
    tip[:3, 3] = (0.3, 0.2, 0.5)
    bare = resolve_frames(TfTree(), root_link, 'arm1/', None, offset, tip)
    assert np.allclose(bare.robot_in_root[:3, 3], (0.0, 0.2, 0.0))
    assert np.allclose(bare.tcp_in_robot[:3, 3], (0.3, 0.0, 0.5))


def test_box_edges_are_the_twelve_edges():
    edges = box_edges((-1, -2, 0), (1, 2, 3))
    lengths = sorted(np.round(np.linalg.norm(edges[:, 1] - edges[:, 0], axis=1), 9))
    assert len(edges) == 12 and lengths == [2.0] * 4 + [3.0] * 4 + [4.0] * 4


# ---------------------------------------------------------------- commands, caller, text ----

def test_jog_commands_carry_act_values_in_the_nodes_units():
    c = commands.jog_joint(2, 6, 5.0, -1, prismatic=False)
    assert (c.button, c.operation, c.kwargs()['joint_points']) == (
        'J3 -', 'movePTPJointRel', [0.0, 0.0, -5.0, 0.0, 0.0, 0.0])
    si = commands.jog_joint(0, 3, 10.0, 1, prismatic=True, units='si')
    assert si.kwargs()['joint_points'] == pytest.approx([0.01, 0.0, 0.0])
    assert commands.jog_joint(0, 1, 10.0, 1, prismatic=False, units='si').kwargs()[
        'joint_points'] == pytest.approx([math.radians(10.0)])
    z = commands.jog_cartesian('Z', 1.0, 1).kwargs()['car_point']
    m = np.asarray(z.car_pos.data).reshape(3, 4)
    assert np.allclose(m[:, 3], (0, 0, 1.0)) and np.allclose(m[:, :3], np.eye(3))
    rz = commands.jog_cartesian('RZ', 90.0, -1, units='si').kwargs()['car_point']
    m = np.asarray(rz.car_pos.data).reshape(3, 4)
    assert np.allclose(m[:, 3], 0) and np.allclose(m[:2, :2], [[0, 1], [-1, 0]])
    assert commands.speed_joint(49.6).kwargs() == {'spd_ratio': 50}
    with pytest.raises(ValueError):
        commands.gripper(float('nan'))


class _Client:
    """Stands in for ActClient in the caller's unit test (the node is tested live)."""

    def __init__(self):
        self.calls = []
        self.event = threading.Event()

    def call(self, name, timeout=10.0, **fields):
        from act_interface_msgs.msg import ReturnId
        from act_interface_msgs.srv import ServoON
        self.calls.append(name)
        if name == 'servoON':
            self.event.set()
            return ServoON.Response(return_id=ReturnId(id=0, comment='servo on'))
        from act_interface.ros.client import ActCallError
        raise ActCallError(f'{name}: no answer within {timeout:g} s')


def test_a_read_only_caller_commands_nothing():
    client = _Client()
    caller = Caller(client, read_only=True).start()
    try:
        assert not caller.submit(commands.Command('Servo ON', 'servoON'))
        assert 'read-only' in caller.answers[0].comment
        assert 'servoON' not in client.calls
    finally:
        caller.stop()
    caller = Caller(client).start()
    try:
        assert caller.submit(commands.Command('Servo ON', 'servoON'))
        assert client.event.wait(60)
        t_end = time.monotonic() + 60
        while not any(a.operation == 'servoON' for a in caller.answers):
            assert time.monotonic() < t_end, 'no answer shown'
            time.sleep(0.01)
        answer = next(a for a in caller.answers if a.operation == 'servoON')
        assert answer.text() == 'servoON: OK (0) - servo on'
    finally:
        caller.stop()


def test_the_status_text_names_bits_alarms_queue_ratios_and_offsets():
    from act_interface.tools.view.caller import ArmFacts
    from act_interface_msgs.msg import Alarm, Status
    status = Status(state=0x05, queue_length=2, queue_depth=16, spd_ratio_joint=30,
                    spd_ratio_cartesian=40, units='mm_deg', joint_pos=[1.0, 2.0],
                    alarms=[Alarm(code=0x401, type=0, description='collision: link3 / floor')])
    status.car_pos.car_pos.data = [1.0, 0, 0, 400.0, 0, 1.0, 0, 0.0, 0, 0, 1.0, 300.0]
    facts = ArmFacts(axis_num=2, manip='ACME arm', box_lower_upper=((-800, -800, 0),
                                                                     (800, 800, 1200)),
                     base_offset=np.hstack([np.eye(3), [[10.0], [0.0], [0.0]]]))
    tcp_offset = np.eye(4)
    tcp_offset[2, 3] = 0.09
    text = status_markdown('/arm1', status, facts, tcp_offset, connected=True)
    assert 'MOVING' not in text and 'state 0x00: **idle, servo off**' in status_markdown(
        '/arm1', Status(units='mm_deg'), facts, None, True)
    for words in ('**/arm1** · ACME arm', 'state 0x05: **SERVO_ON · ALARM**',
                  'ALARM 0x401 FAULT: collision: link3 / floor', 'queue 2 waiting / depth 16',
                  'joint 30 % · Cartesian 40 %', 'tcp xyz (400.0, 0.0, 300.0) mm',
                  'base offset xyz (10.0, 0.0, 0.0) mm',
                  'control point offset xyz (0.0, 0.0, 90.0)',
                  'x -800 .. 800'):
        assert words in text, (words, text)
    assert 'does not answer' in status_markdown('/arm1', status, facts, None, connected=False)
    assert 'no status received yet' in status_markdown('/arm1', None, facts, None, True)


# ---------------------------------------------------------------- the command line ----------

def _actctl_view(*args):
    import subprocess
    import sys
    return subprocess.run([sys.executable, '-m', 'act_interface.tools.cli', 'view', *args],
                          capture_output=True, text=True, timeout=120)


def test_view_help_names_its_options():
    r = _actctl_view('--help')
    assert r.returncode == 0
    for option in ('--namespace', '--port', '--host', '--token', '--read-only',
                   '--package-path'):
        assert option in r.stdout, option


@pytest.mark.parametrize('args, words', [
    (('--token', 'short', '--host', '127.0.0.2'), '16-128 characters'),
    (('--port', '70000'), '--port must be 0-65535'),
    (('--rate', '0'), '--rate must be'),
    (('--host', ''), '--host is empty'),
    (('--host', '203.0.113.9'), 'cannot bind'),     # numeric: no name lookup, no packet
    (('/nonexistent/run.mcap',), 'no such bag'),
])
def test_bad_options_exit_2_with_the_reason(args, words):
    r = _actctl_view(*args)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert words in r.stderr, r.stderr


@pytest.mark.ros
@pytest.mark.slow
def test_make_view_runs_the_node_the_demo_loop_and_the_page():
    """``make view``'s program: the page's URL printed and served, a demo loop done, all
    three stopped at the end (exit 0)."""
    import re
    import subprocess
    import sys
    proc = subprocess.Popen([sys.executable, '-m', 'act_interface.tools.view.session', '--port',
                             '0', '--cycles', '1'], stdout=subprocess.PIPE, text=True,
                            stderr=subprocess.STDOUT, start_new_session=True)
    lines = []
    try:
        for line in proc.stdout:
            lines.append(line)
            match = re.search(r'the page: (http://127\.0\.0\.1:\d+/)', line)
            if match:
                with urllib.request.urlopen(match.group(1), timeout=60) as page:
                    assert page.status == 200
            if line.startswith('demo loop 1:'):
                assert '(ok)' in line, ''.join(lines)
        assert proc.wait(timeout=120) == 0, ''.join(lines)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    text = ''.join(lines)
    assert 'the page: http://127.0.0.1:' in text and 'demo loop 1:' in text, text
