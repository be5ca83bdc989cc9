"""The node as a member of a ROS 2 graph: robot model, TF, diagnostics, clock,
parameter services from another process, params files, two arms, self-contained 3D bags,
``actctl up``.  Everything over real DDS on loopback (the harness)."""

import json
import os
import pathlib
import select
import signal
import subprocess
import sys
import threading
import time
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from ros_helpers import NodeUnderTest, hg, wait_until
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, String
from tf2_msgs.msg import TFMessage

from act_interface import geometry
from act_interface.frames import FrameNameError
from act_interface.robot import available_configs
from act_interface.ros import params

pytestmark = pytest.mark.ros
REPO = pathlib.Path(__file__).resolve().parents[1]
PARAMS = REPO / 'config' / 'params'
LATCHED = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)   # as RViz / tf2 subscribe
#: README: the TF walk robot -> tcp equals tcp_pose and getFeedbackPosCartesian ("measured 0 to
#: 2.5e-16 m"): held to the rounding of a few float64 products, in metres and in radians
TOL_M = 1e-12
TOL_RAD = 1e-12


def matrix_of_tf(t) -> np.ndarray:
    """4x4 of a geometry_msgs/Transform (own quaternion formula)."""
    q, p = t.rotation, t.translation
    x, y, z, w = q.x, q.y, q.z, q.w
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    return geometry.transform(R, [p.x, p.y, p.z])


def matrix_of_pose(p) -> np.ndarray:
    class _T:
        translation, rotation = p.position, p.orientation
    return matrix_of_tf(_T)


class Listener:
    """Subscribes as RViz / Foxglove do: the description and tf_static transient local."""

    def __init__(self, node, namespace: str):
        self.lock = threading.Lock()
        self.got = {'description': [], 'static': [], 'tf': [], 'pose': [], 'js': []}
        ns = namespace.rstrip('/')

        def keep(key):
            def cb(msg):
                with self.lock:
                    self.got[key].append(msg)
            return cb
        self.subs = [
            node.create_subscription(String, f'{ns}/robot_description', keep('description'),
                                     QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                                                durability=DurabilityPolicy.TRANSIENT_LOCAL)),
            node.create_subscription(TFMessage, '/tf_static', keep('static'), LATCHED),
            node.create_subscription(TFMessage, '/tf', keep('tf'), 100),
            node.create_subscription(PoseStamped, f'{ns}/tcp_pose', keep('pose'), 10),
            node.create_subscription(JointState, f'{ns}/joint_states', keep('js'), 10)]
        self.node = node

    def count(self, key: str) -> int:
        with self.lock:
            return len(self.got[key])

    def wait(self, key: str, more_than: int = 0, timeout: float = 20.0):
        t_end = time.monotonic() + timeout
        while self.count(key) <= more_than:
            assert time.monotonic() < t_end, f'no {key} message within {timeout} s'
            time.sleep(0.01)
        with self.lock:
            return self.got[key][-1]

    def transforms(self) -> dict:
        """child -> (parent, 4x4): every static transform seen, then the newest moving ones."""
        with self.lock:
            msgs = list(self.got['static']) + list(self.got['tf'])
        out = {}
        for m in msgs:
            for t in m.transforms:
                out[t.child_frame_id] = (t.header.frame_id, matrix_of_tf(t.transform))
        return out

    def close(self):
        pass  # the subscriptions go with the client's node (destroying one while the
        # executor waits on it makes rclpy log "cannot use Destroyable")


def in_root(transforms: dict, frame: str):
    T = np.eye(4)
    seen = set()
    while frame in transforms:
        assert frame not in seen, f'a loop in the TF tree at {frame}'
        seen.add(frame)
        parent, Tp = transforms[frame]
        T = Tp @ T
        frame = parent
    return frame, T


def walk(transforms: dict, source: str, target: str) -> np.ndarray:
    """Pose of ``target`` in ``source`` through the tree (as tf2 looks it up)."""
    r1, T1 = in_root(transforms, source)
    r2, T2 = in_root(transforms, target)
    assert r1 == r2, f'{source} (root {r1}) and {target} (root {r2}) are not in one tree'
    return geometry.inv_transform(T1) @ T2


def rot_err(Ra, Rb) -> float:
    return float(np.linalg.norm(geometry.log_so3(Ra.T @ Rb)))


def check_urdf(description: str, prefix: str, js: JointState, transforms: dict) -> None:
    """The URDF, joint_states and TF agree: names, and every movable joint animated."""
    root = ET.fromstring(description)
    # robot_description carries no prefix (robot_state_publisher's frame_prefix): TF does.
    links = {prefix + el.get('name') for el in root.findall('link')}
    assert links and not any(el.get('name').startswith(prefix) for el in root.findall('link'))
    movable = {el.get('name'): el for el in root.findall('joint')
               if el.get('type') in ('revolute', 'continuous', 'prismatic')}
    assert set(js.name) <= set(movable)
    for name, el in movable.items():
        assert name in js.name or el.find('mimic').get('joint') in js.name, name
    # Every link is a TF frame (base_link the root); TF has the ACT frames on top.
    frames = set(transforms) | {parent for parent, _ in transforms.values()}
    assert links <= frames, links - frames
    assert {in_root(transforms, f)[0] for f in frames} == {f'{prefix}base_link'}
    assert {f'{prefix}{f}' for f in ('base', 'flange', 'tool0', 'robot', 'tcp')} <= frames


def compare(n: NodeUnderTest, lis: Listener, prefix: str) -> float:
    """TF walk robot -> tcp = tcp_pose = getFeedbackPosCartesian; the worst error (m)."""
    k_pose, k_tf = lis.count('pose'), lis.count('tf')
    pose = lis.wait('pose', k_pose + 1)
    lis.wait('tf', k_tf + 1)
    assert pose.header.frame_id == f'{prefix}robot'
    T_tf = walk(lis.transforms(), f'{prefix}robot', f'{prefix}tcp')
    T_pose = matrix_of_pose(pose.pose)
    p_fb, R_fb = n.pose()
    p_fb = p_fb / 1000.0
    errs = [np.linalg.norm(T_tf[:3, 3] - T_pose[:3, 3]), np.linalg.norm(T_tf[:3, 3] - p_fb)]
    assert max(errs) < TOL_M, errs
    assert rot_err(T_tf[:3, :3], T_pose[:3, :3]) < TOL_RAD
    assert rot_err(T_tf[:3, :3], R_fb) < TOL_RAD
    return float(max(errs))


@pytest.mark.parametrize('robot', available_configs())
def test_tf_walk_equals_tcp_pose_and_feedback(robot):
    """Started from its params file in a namespace; before and after both ACT offsets."""
    ns = '/g_' + robot.split('_')[1]
    n = NodeUnderTest(None, ns, ros_args=['--params-file', str(PARAMS / f'{robot}.yaml')])
    lis = Listener(n.client.node, ns)
    try:
        assert n.cfg.name == robot   # the params file chose the robot
        prefix = ns.strip('/') + '/'
        description = lis.wait('description').data
        js = lis.wait('js')
        lis.wait('static')
        lis.wait('tf')
        check_urdf(description, prefix, js, lis.transforms())
        before = compare(n, lis, prefix)
        k_static = lis.count('static')
        n.ok('setBaseOffset', offset=hg([20.0, -10.0, 5.0], [0.0, 0.0, 10.0]))
        n.ok('setControlPointOffset', offset=hg([5.0, 0.0, 30.0], [0.0, 0.0, 15.0]))
        t_end = time.monotonic() + 10   # tf_static again after each change
        while True:
            static = lis.wait('static', k_static)
            by = {t.child_frame_id: (t.header.frame_id, matrix_of_tf(t.transform))
                  for t in static.transforms}
            # the offsets as set: robot in base, tcp in tool0 (= the ACT flange; tcp hangs
            # on flange, as REP 199 wants tool frames)
            robot_x = walk(by, f'{prefix}base', f'{prefix}robot')[0, 3]
            tcp_z = walk(by, f'{prefix}tool0', f'{prefix}tcp')[2, 3]
            if np.allclose([robot_x, tcp_z], [0.02, 0.03]):
                break
            assert time.monotonic() < t_end, (robot_x, tcp_z)
            time.sleep(0.01)
        after = compare(n, lis, prefix)
        print(f'{robot}: TF vs tcp_pose / feedback {before:.1e} m, after the offsets '
              f'{after:.1e} m')
    finally:
        lis.close()
        n.close()


def test_two_arms_one_tree_distinct_prefixes():
    path = str(PARAMS / 'two_arms.yaml')
    left = NodeUnderTest(None, '/left', ros_args=['--params-file', path])
    right = NodeUnderTest(None, '/right', ros_args=['--params-file', path])
    lis = Listener(left.client.node, '/left')
    try:
        assert (left.cfg.name, right.cfg.name) == ('articulated_6axis', 'scara_4axis')
        t_end = time.monotonic() + 20
        while not {'left/tcp', 'right/tcp', 'left/link6', 'right/link4'} <= set(
                lis.transforms()):
            assert time.monotonic() < t_end, sorted(lis.transforms())
            time.sleep(0.05)
        parents = {}
        with lis.lock:
            for m in lis.got['static'] + lis.got['tf']:
                for t in m.transforms:
                    parents.setdefault(t.child_frame_id, set()).add(t.header.frame_id)
        assert all(len(p) == 1 for p in parents.values()), parents   # a tree: one parent each
        frames = set(parents) | {p for ps in parents.values() for p in ps}
        assert {f for f in frames if not f.startswith(('left/', 'right/'))} == {'world'}
        tf = lis.transforms()
        assert {in_root(tf, f)[0] for f in frames} == {'world'}
        for n, arm, yaw in ((left, 'left', -np.pi / 2), (right, 'right', np.pi / 2)):
            p, R = n.pose()
            T_tcp_in_robot = geometry.transform(R, p / 1000.0)
            y = 0.6 if arm == 'left' else -0.6
            placement = geometry.transform(geometry.rpy_to_matrix(0, 0, yaw), [0.0, y, 0.0])
            T = walk(tf, 'world', f'{arm}/tcp')
            np.testing.assert_allclose(T[:3, 3], (placement @ T_tcp_in_robot)[:3, 3], atol=TOL_M)
        # The other arm's tcp seen from the left arm's robot frame: one consistent tree.
        walk(tf, 'left/robot', 'right/tcp')
    finally:
        lis.close()
        left.close()
        right.close()


def test_bag_is_self_contained_for_3d(tmp_path):
    """Description, TF and joint states in the bag, read with rosbags, the arm moving."""
    from rosbags.highlevel import AnyReader

    path = tmp_path / 'arm3d.mcap'
    n = NodeUnderTest('scara_4axis', '/b3d', record=str(path))
    try:
        n.ok('servoON')
        n.ok('setSpeedJoint', spd_ratio=80)
        res = n.client.move('movePTPJointRel', joint_points=[30.0, -20.0, -30.0, 45.0])
        assert res.return_id.id == 0
        n.wait_sim(0.2)             # the arm at rest in the bag for a while (simulated time)
    finally:
        n.close()
    msgs = {}
    qos = {}
    with AnyReader([path]) as reader:
        for conn in reader.connections:
            q = conn.ext.offered_qos_profiles[0]    # rosbags parses the metadata itself
            qos[conn.topic] = {'durability': q.durability.name, 'reliability': q.reliability.name,
                               'depth': q.depth}
        for conn, _, raw in reader.messages():
            msgs.setdefault(conn.topic, []).append(reader.deserialize(raw, conn.msgtype))
    assert {'/b3d/robot_description', '/tf_static', '/tf', '/b3d/joint_states'} <= set(msgs)
    assert qos['/b3d/robot_description']['durability'] == 'TRANSIENT_LOCAL'
    assert qos['/tf_static']['durability'] == 'TRANSIENT_LOCAL'
    # joint_states as the live publisher offers it (reliable, depth 50), not best effort.
    assert (qos['/b3d/joint_states']['reliability'], qos['/b3d/joint_states']['depth']) == (
        'RELIABLE', 50)
    (desc,) = msgs['/b3d/robot_description']
    root = ET.fromstring(desc.data)
    links = {'b3d/' + el.get('name') for el in root.findall('link')}   # TF's frame_prefix
    tf_frames = {t.child_frame_id for m in msgs['/tf_static'] + msgs['/tf'] for t in m.transforms}
    assert links <= tf_frames | {'b3d/base_link'}
    joints = {el.get('name') for el in root.findall('joint')}
    assert set(msgs['/b3d/joint_states'][0].name) <= joints
    j1 = [next(t for t in m.transforms if t.child_frame_id == 'b3d/link1').transform.rotation.z
          for m in msgs['/tf']]
    assert max(j1) - min(j1) > 0.2   # the arm moves in the bag's TF


PROBE = r'''
import json, sys
import rclpy
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
from type_description_interfaces.srv import GetTypeDescription
ns, changes, type_name, type_hash = sys.argv[1], json.loads(sys.argv[2]), sys.argv[3], sys.argv[4]
rclpy.init()
node = rclpy.create_node('param_probe')
target = f'{ns}/act_interface'
client = AsyncParameterClient(node, target)
assert client.wait_for_services(timeout_sec=30), 'no parameter services'
def wait(future):
    rclpy.spin_until_future_complete(node, future, timeout_sec=15)
    assert future.done(), 'no answer'
    return future.result()
out = {'names': sorted(wait(client.list_parameters()).result.names)}
out['set'] = [[r.successful, r.reason] for r in wait(client.set_parameters(
    [Parameter(k, value=v) for k, v in changes.items()])).results]
got = wait(client.get_parameters(list(changes))).values
out['get'] = dict(zip(changes, (parameter_value_to_python(v) for v in got)))
def one(name, value):
    r = wait(client.set_parameters([Parameter(name, value=value)])).results[0]
    return [r.successful, r.reason]
out['out_of_range'] = one('status_rate_hz', -5.0)
out['inconsistent'] = one('diag_period_warn', 50.0)
out['read_only'] = one('robot', 'scara_4axis')
d = wait(client.describe_parameters(['tf_rate_hz'])).descriptors[0]
out['describe'] = [d.read_only, d.description, d.floating_point_range[0].to_value]
tdc = node.create_client(GetTypeDescription, f'{target}/get_type_description')
assert tdc.wait_for_service(timeout_sec=30), 'no get_type_description'
r = wait(tdc.call_async(GetTypeDescription.Request(type_name=type_name, type_hash=type_hash,
                                                  include_type_sources=True)))
out['type_description'] = [r.successful, r.failure_reason,
                           r.type_description.type_description.type_name]
print('RESULT ' + json.dumps(out), flush=True)
node.destroy_node()
rclpy.shutdown()
'''


def _new_value(spec):
    if isinstance(spec.default, bool):
        return not spec.default
    if isinstance(spec.default, int):
        return spec.default + 1
    return {'diag_period_warn': 1.8, 'diag_period_error': 3.5, 'diag_step_warn': 0.6,
            'diag_step_error': 1.2}.get(spec.name, spec.default / 2.0 + 1.0)


def test_parameter_services_from_another_process():
    from act_interface.recording import type_hash
    n = NodeUnderTest('articulated_6axis', '/ps')
    try:
        changes = {name: _new_value(params.PARAMS_BY_NAME[name])
                   for name in params.RUNTIME_PARAMETERS}
        r = subprocess.run([sys.executable, '-c', PROBE, '/ps', json.dumps(changes),
                            'act_interface_msgs/msg/Status',
                            type_hash('act_interface_msgs/msg/Status')],
                           capture_output=True, text=True, timeout=120, cwd=REPO)
        lines = [ln for ln in r.stdout.splitlines() if ln.startswith('RESULT ')]
        assert r.returncode == 0 and lines, r.stdout + r.stderr
        out = json.loads(lines[0][len('RESULT '):])
        assert {p.name for p in params.PARAMETERS} <= set(out['names'])
        assert out['set'] == [[True, '']] * len(changes)
        assert out['get'] == changes
        assert {k: n.node._rates[k] for k in changes} == changes   # in force in the node
        ok, reason = out['out_of_range']
        assert not ok and 'status_rate_hz' in reason, reason
        ok, reason = out['inconsistent']
        assert not ok and 'diag_period_warn = 50.0 is above diag_period_error' in reason, reason
        ok, reason = out['read_only']
        assert not ok and 'read-only' in reason, reason
        assert out['describe'][0] is False and out['describe'][2] == 1000.0
        assert out['type_description'][0], out['type_description']
        assert out['type_description'][2] == 'act_interface_msgs/msg/Status'
    finally:
        n.close()


def test_diagnostics_levels_and_alarm():
    from diagnostic_msgs.msg import DiagnosticArray
    n = NodeUnderTest('articulated_6axis', '/dg', diagnostics_rate_hz=10.0)
    got = []
    node = n.client.node
    node.create_subscription(DiagnosticArray, '/diagnostics', got.append, 10)
    estop = node.create_publisher(Bool, '/dg/emergency_stop', 10)
    try:
        t_end = time.monotonic() + 20
        while not [m for m in got if m.status and m.status[0].name.startswith('/dg/')]:
            assert time.monotonic() < t_end
            time.sleep(0.05)
        mine = [m for m in got if m.status[0].name.startswith('/dg/')][-1]
        names = [s.name for s in mine.status]
        assert names == ['/dg/act_interface: control loop', '/dg/act_interface: simulation',
                         '/dg/act_interface: robot']
        keys = {kv.key for kv in mine.status[0].values}
        assert {'period p50 (ms)', 'period p99 (ms)', 'period max (ms)', 'overruns'} <= keys
        assert mine.status[2].level == b'\x00' and mine.status[0].hardware_id == 'articulated_6axis'
        k = len(got)
        estop.publish(Bool(data=True))
        t_end = time.monotonic() + 20
        while True:
            robot = [s for m in got[k:] for s in m.status if s.name == '/dg/act_interface: robot']
            if robot and robot[-1].level == b'\x02':
                break
            assert time.monotonic() < t_end, robot[-1:]
            time.sleep(0.05)
        assert 'alarm: 0x1' in robot[-1].message
    finally:
        estop.publish(Bool(data=False))
        wait_until(lambda: not n.node.core.estop_input, what='the release applied')
        n.close()


def test_simulated_time_on_clock_and_a_use_sim_time_client():
    from rclpy.parameter import Parameter
    from rosgraph_msgs.msg import Clock
    n = NodeUnderTest('articulated_6axis', '/ck', time_scale=4.0)
    client = None
    try:
        node = n.client.node
        clocks, states = [], []
        node.create_subscription(Clock, '/clock', clocks.append, 10)
        node.create_subscription(JointState, '/ck/joint_states', states.append, 10)
        import rclpy
        client = rclpy.create_node('sim_time_client', context=n.ctx,
                                   parameter_overrides=[Parameter('use_sim_time', value=True)])
        n.executor.add_node(client)
        t_end = time.monotonic() + 30.0
        while not (clocks and states) and time.monotonic() < t_end:
            time.sleep(0.01)
        # Simulated time advances by whole command cycles, message after message (how fast
        # against the wall clock is the loop's pacing: test_sim; no wall-clock wait here).
        cycle_ns = n.cfg.cmd_cycle_ms * 1_000_000
        wait_until(lambda: len(clocks) >= 50, what='50 /clock messages')
        ticks = [c.clock.sec * 10**9 + c.clock.nanosec for c in clocks[:50]]
        steps = np.diff(ticks)
        assert np.all(steps > 0) and np.all(steps % cycle_ns == 0), steps
        # Stamps are simulated time: whole command cycles after the node's start.
        s = states[-1].header.stamp
        assert (s.sec * 10**9 + s.nanosec - n.node.clock.start_ns) % cycle_ns == 0
        # A use_sim_time node's clock follows /clock.
        now = client.get_clock().now().nanoseconds
        latest = clocks[-1].clock.sec * 10**9 + clocks[-1].clock.nanosec
        assert abs(now - latest) < 0.5e9, (now, latest)
    finally:
        if client is not None:
            n.executor.remove_node(client)
            client.destroy_node()
        n.close()
    real = NodeUnderTest('scara_4axis', '/ck1', time_scale=1.0)
    try:
        assert real.node.clock.pub_clock is None and not real.node.clock.simulated
        lis = Listener(real.client.node, '/ck1')
        js = lis.wait('js')
        assert abs(js.header.stamp.sec + js.header.stamp.nanosec * 1e-9 - time.time()) < 2.0
        lis.close()
    finally:
        real.close()


@pytest.mark.parametrize('overrides, words', [
    ({'frame_prefix': 'arm 1/'}, "frame_prefix 'arm 1/': the prefix has characters other"),
    ({'frame_prefix': '/arm1/'}, "use 'arm1/'"),
    ({'world_frame': '/world'}, 'the world frame must not start or end with "/"'),
    ({'tf_topic': ''}, 'tf_topic'),
])
def test_bad_frames_refused_at_start_nothing_written(tmp_path, overrides, words):
    path = tmp_path / 'never.mcap'
    with pytest.raises(FrameNameError) as exc:
        NodeUnderTest('articulated_6axis', '/bf', record=str(path), **overrides)
    assert words in str(exc.value), str(exc.value)
    assert not path.exists()


def test_bad_params_file_refused_at_start(tmp_path):
    bad = tmp_path / 'bad.yaml'
    rec = tmp_path / 'never.mcap'
    bad.write_text('/**:\n  ros__parameters:\n    robot: scara_4axis\n    status_rate_hz: fast\n'
                   f'    frame_id: robot\n    tf_rate: 10.0\n    record: {rec}\n')
    with pytest.raises(ValueError) as exc:
        NodeUnderTest(None, '/bp', ros_args=['--params-file', str(bad)])
    text = str(exc.value)
    for words in ("status_rate_hz must be a double, not string 'fast'", 'frame_id: this parameter '
                  'was removed', 'tf_rate: no such parameter (did you mean tf_rate_hz?'):
        assert words in text, text
    r = subprocess.run([sys.executable, '-m', 'act_interface.ros.main', '--ros-args',
                        '--params-file', str(bad)], capture_output=True, text=True, timeout=60,
                       cwd=REPO)
    assert r.returncode == 2 and 'act_node: cannot start' in r.stderr, r.stderr
    assert 'did you mean tf_rate_hz' in r.stderr and not rec.exists()


def _read_until(proc, needle: str, timeout: float) -> list[str]:
    lines, t_end = [], time.monotonic() + timeout
    while time.monotonic() < t_end:
        ready, _, _ = select.select([proc.stdout], [], [], 0.2)
        if ready:
            line = proc.stdout.readline()
            if not line:
                break
            lines.append(line.rstrip())
            if needle in line:
                return lines
    raise AssertionError(f'no {needle!r} within {timeout} s: {lines}')


def test_actctl_up_starts_and_stops_two_arms(tmp_path):
    from act_interface.recording import bag
    proc = subprocess.Popen([sys.executable, '-m', 'act_interface.tools.cli', 'up',
                             str(PARAMS / 'two_arms.yaml'), '--record-dir', str(tmp_path)],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                            cwd=REPO)
    try:
        lines = _read_until(proc, 'ready, 2 arm(s) answer', 120)
        pids = [int(ln.split(' pid ')[1]) for ln in lines if ' pid ' in ln]
        assert len(pids) == 2
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, out
    assert 'actctl up: /left stopped, exit code 0' in out
    assert 'actctl up: /right stopped, exit code 0' in out
    for pid in pids:
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
    for ns in ('left', 'right'):
        info = bag.info(str(tmp_path / f'{ns}.mcap'))
        assert info['complete'], info     # each node finalised its bag: an ordered shutdown
        assert f'/{ns}/robot_description' in {t['name'] for t in info['topics']}


def test_actctl_up_refuses_a_bad_file_and_starts_nothing(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('/left/act_interface:\n  ros__parameters:\n    robto: scara_4axis\n')
    r = subprocess.run([sys.executable, '-m', 'act_interface.tools.cli', 'up', str(bad)],
                       capture_output=True, text=True, timeout=60, cwd=REPO)
    assert r.returncode == 2 and 'did you mean robot?' in r.stderr
    assert 'nothing was started' in r.stderr and 'pid' not in r.stdout
