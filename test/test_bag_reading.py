"""Tests of act_interface.recording.bag (tolerant reading, info, decode, plot, repair) and of
act_interface.ros.replay (replay into a live graph)."""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from sensor_msgs.msg import JointState  # noqa: E402
from test_recorder import JOINTS, NODE_TOPICS, T0_NS, joint_state, record_sample, tcp_pose  # noqa: E402

from act_interface.errors import ActValueError
from act_interface.recording import BagRecorder, bag, exact_cdr
from act_interface_msgs.msg import Status  # noqa: E402

REPO = pathlib.Path(__file__).resolve().parents[1]


@pytest.fixture(scope='module')
def sample(tmp_path_factory):
    path = tmp_path_factory.mktemp('bag') / 'sample.mcap'
    written, stats = record_sample(path, seconds=2.0, chunk_size=64 * 1024)
    return path, written, stats


def test_read_messages_file_order_and_filter(sample):
    path, written, _ = sample
    msgs = list(bag.read_messages(path))
    assert [(m.topic, m.log_time_ns) for m in msgs] == [(t, ns) for t, ns, _ in written]
    assert all(m.data == exact_cdr(w) for m, (_, _, w) in zip(msgs, written))
    only = list(bag.read_messages(path, topics=['arm/status']))     # relative name accepted
    assert {m.topic for m in only} == {'/arm/status'}
    assert len(only) == sum(1 for t, _, _ in written if t == '/arm/status')
    assert [m.sequence for m in only] == list(range(len(only)))


def test_info_complete(sample):
    path, written, stats = sample
    d = bag.info(path)
    assert d['complete'] and not d['truncated'] and d['problem'] == ''
    assert d['profile'] == 'ros2' and d['ros_distro'] == 'jazzy' and d['storage'] == 'mcap'
    assert d['messages'] == len(written) and d['chunks'] == stats.chunks
    assert d['compression'] == 'zstd'
    assert d['start_ns'] == T0_NS and d['end_ns'] == max(t for _, t, _ in written)
    assert d['duration_s'] == pytest.approx((d['end_ns'] - T0_NS) / 1e9)
    by = {t['name']: t for t in d['topics']}
    assert set(by) == {f'/arm/{n}' for n in NODE_TOPICS}
    js = by['/arm/joint_states']
    assert js['type'] == 'sensor_msgs/msg/JointState' and js['count'] == 2000
    assert js['rate_hz'] == pytest.approx(1000.0, rel=1e-3)
    assert js['qos'][0]['reliability'] == 'best_effort'
    assert by['/arm/status']['qos'][0]['reliability'] == 'reliable'
    # The summary path and the full scan agree.
    res = bag.scan(path)
    assert res.complete and {n: t.count for n, t in res.topics.items()} == \
        {t['name']: t['count'] for t in d['topics']}
    for t in d['topics']:
        assert res.topics[t['name']].first_ns == t['start_ns']
        assert res.topics[t['name']].last_ns == t['end_ns']
    text = bag.format_info(d)
    for needle in ('/arm/joint_states', 'Count: 2000', 'zstd', 'jazzy', 'complete',
                   'Duration:          1.999s'):
        assert needle in text


def test_info_of_a_cut_bag_says_recovered(sample, tmp_path):
    path, written, _ = sample
    data = pathlib.Path(path).read_bytes()
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data[:len(data) // 2])
    d = bag.info(cut)
    assert not d['complete'] and d['truncated'] and d['problem']
    n = len(list(bag.read_messages(cut)))
    assert 0 < n < len(written) and d['messages'] == n
    assert 'RECOVERED' in bag.format_info(d)


def test_repair_makes_a_crashed_bag_complete(sample, tmp_path):
    """Readers that need the summary (rosbags, the mcap seeking reader) reject a cut bag; the
    repaired copy has every recovered message, same bytes, times, types, QoS."""
    from rosbags.highlevel import AnyReader
    path, written, _ = sample
    data = pathlib.Path(path).read_bytes()
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data[:int(len(data) * 0.7)])
    with pytest.raises(Exception):  # noqa: B017 (any refusal will do; rosbags' type varies)
        with AnyReader([cut]) as r:
            list(r.messages())
    fixed = tmp_path / 'fixed.mcap'
    d = bag.repair(cut, fixed)
    before = list(bag.read_messages(cut))
    after = list(bag.read_messages(fixed))
    assert d['complete'] and d['messages'] == len(before) == len(after) > 0
    assert [(m.topic, m.type_name, m.log_time_ns, m.publish_time_ns, m.data) for m in after] == \
        [(m.topic, m.type_name, m.log_time_ns, m.publish_time_ns, m.data) for m in before]
    src, dst = bag.scan(path).topics, bag.scan(fixed).topics
    for name, t in dst.items():
        assert t.definition == src[name].definition and t.type_hash == src[name].type_hash
        assert t.qos_profiles == src[name].qos_profiles
    with AnyReader([fixed]) as r:
        assert sum(1 for c, _, raw in r.messages() if r.deserialize(raw, c.msgtype)) == \
            len(after)
    with pytest.raises(bag.BagError, match='source itself'):
        bag.repair(fixed, fixed)


def test_damaged_chunk_stops_reading_there(sample, tmp_path):
    """A flipped byte inside a chunk (CRC or decompression fails): the chunks before it are
    read, then reading stops with the reason."""
    from mcap.reader import make_reader
    path, written, _ = sample
    with open(path, 'rb') as f:
        cis = make_reader(f).get_summary().chunk_indexes
    victim = cis[len(cis) // 2]
    data = bytearray(pathlib.Path(path).read_bytes())
    data[victim.chunk_start_offset + victim.chunk_length - 100] ^= 0xFF
    bad = tmp_path / 'bad.mcap'
    bad.write_bytes(bytes(data))
    results = []
    got = list(bag.read_messages(bad, report=results.append))
    full = list(bag.read_messages(path))
    assert [m.data for m in got] == [m.data for m in full[:len(got)]]
    assert 0 < len(got) < len(full)
    assert 'damaged record' in results[0].problem
    assert max(m.log_time_ns for m in got) <= victim.message_start_time


def test_message_class_lookup():
    from act_interface.recording import message_class, type_name_of
    assert message_class('sensor_msgs/msg/JointState') is JointState
    assert message_class('act_interface_msgs/Status') is Status
    goal = message_class('act_interface_msgs/action/MovePTPJointAbs_Goal')
    assert type_name_of(goal) == 'act_interface_msgs/action/MovePTPJointAbs_Goal'
    req = message_class('act_interface_msgs/srv/ServoON_Request')
    assert type_name_of(req) == 'act_interface_msgs/srv/ServoON_Request'
    with pytest.raises(ActValueError, match='not installed'):
        message_class('no_such_pkg/msg/X')
    with pytest.raises(ActValueError, match='has no'):
        message_class('sensor_msgs/msg/NoSuchType')


def test_bag_directory_is_accepted(sample, tmp_path):
    path, written, _ = sample
    d = tmp_path / 'run_dir'
    d.mkdir()
    (d / 'metadata.yaml').write_text('rosbag2_bagfile_information: {}\n')
    (d / 'run_0.mcap').write_bytes(pathlib.Path(path).read_bytes())
    assert bag.info(d)['messages'] == len(written)
    assert bag.info(d)['path'].endswith('run_0.mcap')
    (d / 'run_1.mcap').write_bytes(b'')
    with pytest.raises(bag.BagError, match='2 .mcap files'):
        bag.info(d)


def test_not_a_bag(tmp_path):
    p = tmp_path / 'x.mcap'
    p.write_bytes(b'hello world, not mcap')
    with pytest.raises(bag.BagError, match='not an MCAP file'):
        bag.info(p)
    with pytest.raises(bag.BagError, match='cannot open'):
        list(bag.read_messages(tmp_path / 'missing.mcap'))


def test_decode_messages_uses_the_bag_definitions(sample):
    path, written, _ = sample
    ref = {(t, ns): m for t, ns, m in written}
    n = 0
    for raw, msg in bag.decode_messages(path, ['/arm/status', '/arm/joint_states']):
        orig = ref[(raw.topic, raw.log_time_ns)]
        if raw.topic == '/arm/status':
            assert msg.units == orig.units and [a.code for a in msg.alarms] == \
                [a.code for a in orig.alarms]
            assert np.allclose(msg.car_pos.car_pos.data, orig.car_pos.car_pos.data)
        else:
            assert list(msg.name) == JOINTS and np.allclose(msg.velocity, orig.velocity)
        n += 1
    assert n == 2020


def test_plot_writes_a_png(sample, tmp_path):
    path, _, _ = sample
    out = tmp_path / 'plot.png'
    res = bag.plot(path, out)
    assert res.joint_topic == '/arm/joint_states' and res.pose_topic == '/arm/tcp_pose'
    assert res.joint_samples == 2000 and res.pose_samples == 200 and res.joint_names == JOINTS
    import matplotlib.image as mpimg
    img = mpimg.imread(out)
    assert img.shape[0] > 800 and img.shape[1] > 1500
    # not a blank canvas: many distinct colours were drawn
    assert len(np.unique((img[..., :3] * 255).astype(np.uint8).reshape(-1, 3), axis=0)) > 200


def test_plot_without_plottable_topics(tmp_path):
    path = tmp_path / 'status_only.mcap'
    with BagRecorder(path) as rec:
        rec.add_topic('/a/status', Status)
        rec.write('/a/status', Status(), T0_NS)
    with pytest.raises(bag.BagError, match='nothing to plot'):
        bag.plot(path, tmp_path / 'x.png')


# ---------------------------------------------------------------------------------------------
# replay into a live ROS graph
# ---------------------------------------------------------------------------------------------

def _replay_bag(path):
    """~2.5 s: joint_states at ~40 Hz with irregular gaps (5-45 ms), tcp_pose every tenth.

    Long enough that 5 % of the span (60-125 ms) is above the scheduling stalls of this
    shared 2-core machine (up to ~50 ms seen in the benchmarks)."""
    rng = np.random.default_rng(3)
    gaps = rng.uniform(0.005, 0.045, 100)
    times = T0_NS + np.concatenate([[0], np.cumsum(gaps)]) * 1e9
    times = times.astype(np.int64)
    with BagRecorder(path) as rec:
        rec.add_topic('/replay_test/joint_states', JointState, 'sensor')
        rec.add_topic('/replay_test/tcp_pose', NODE_TOPICS['tcp_pose'][0])
        for i, t in enumerate(times):
            rec.write('/replay_test/joint_states', joint_state(i, int(t)), int(t))
            if i % 10 == 0:
                rec.write('/replay_test/tcp_pose', tcp_pose(i, int(t)), int(t) + 1)
    return times


REPLAY_SCRIPT = r'''
import sys
from act_interface.ros import env as ros_env
ros_env.configure()
from act_interface.ros.replay import replay
res = replay(sys.argv[1], rate=float(sys.argv[2]), wait_for_subscribers_s=60.0)
print('RESULT', res.published, res.max_lateness_s, flush=True)
'''


#: Attempts of the replay timing measurement: a wall-clock property, measured by a listener
#: in another process; a stall of the machine (other work on both cores) in one attempt is
#: not the replayer's fault. Correctness (bytes, order, nothing lost) is held on every attempt.
REPLAY_TIMING_ATTEMPTS = 3


def _replay_once(path, rate, n_joint_states):
    """Replay ``path`` from a subprocess into a listener here; (stdout, {topic: [(t, data)]})."""
    rclpy = pytest.importorskip('rclpy')
    from geometry_msgs.msg import PoseStamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    ctx = rclpy.context.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node('replay_listener', context=ctx)
    got = {'/replay_test/joint_states': [], '/replay_test/tcp_pose': []}
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)

    def cb(topic):
        return lambda data: got[topic].append((time.monotonic(), bytes(data)))

    node.create_subscription(JointState, '/replay_test/joint_states',
                             cb('/replay_test/joint_states'), qos, raw=True)
    node.create_subscription(PoseStamped, '/replay_test/tcp_pose', cb('/replay_test/tcp_pose'),
                             QoSProfile(depth=1000), raw=True)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    stop = threading.Event()
    spinner = threading.Thread(target=lambda: [ex.spin_once(0.01) for _ in iter(stop.is_set,
                                                                                  True)])
    spinner.start()
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get('PYTHONPATH', ''))
    try:
        out = subprocess.run([sys.executable, '-c', REPLAY_SCRIPT, str(path), str(rate)],
                             env=env, capture_output=True, text=True, timeout=180)
        assert out.returncode == 0, out.stderr
        deadline = time.monotonic() + 60  # a bound: the loop ends once everything arrived
        while time.monotonic() < deadline and len(got['/replay_test/joint_states']) < \
                n_joint_states:
            time.sleep(0.05)
    finally:
        stop.set()
        spinner.join()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
    return out.stdout, got


def _replay_timing_errors(stdout, js, recorded_js, rate) -> list[str]:
    """What breaks the 5 % pacing rules in one replay (empty: paced as recorded)."""
    arrival = np.array([t for t, _ in js]) - js[0][0]
    planned = (np.array([m.log_time_ns for m in recorded_js]) -
               recorded_js[0].log_time_ns) / 1e9 / rate
    span = planned[-1]
    assert span > 0.9 / rate
    bad = []
    if abs(arrival[-1] - span) > 0.05 * span:        # total duration within 5 %
        bad.append(f'total {arrival[-1]:.3f} s for {span:.3f} s')
    worst = float(np.max(np.abs(arrival - planned)))
    if worst > 0.05 * span:                          # every message within 5 % of it
        bad.append(f'a message {worst:.3f} s off its schedule')
    gaps = float(np.max(np.abs(np.diff(arrival) - np.diff(planned))))
    if gaps > 0.05 * span:
        bad.append(f'a gap {gaps:.3f} s off')
    # the replayer's own view: no publish later than 5 % of the span behind its schedule
    if float(stdout.split()[2]) > 0.05 * span:
        bad.append(f'replayer {float(stdout.split()[2]):.3f} s late')
    return bad


@pytest.mark.ros
@pytest.mark.parametrize('rate', [1.0, 2.0])
def test_replay_into_a_live_graph(tmp_path, rate):
    path = tmp_path / 'replay.mcap'
    times = _replay_bag(path)
    recorded = {m.topic: [] for m in bag.read_messages(path)}
    for m in bag.read_messages(path):
        recorded[m.topic].append(m)
    attempts = []
    for _ in range(REPLAY_TIMING_ATTEMPTS):
        stdout, got = _replay_once(path, rate, len(times))
        published = int(stdout.split()[1])
        assert published == sum(len(v) for v in recorded.values())
        for topic, items in got.items():
            rec = recorded[topic]
            # same bytes, same order, nothing lost (loopback, one host)
            sent = [m.data for m in rec]
            recv = [d for _, d in items]
            missing = [i for i, d in enumerate(sent) if d not in recv]
            assert recv == sent, f'{topic}: {len(recv)} of {len(sent)}, missing {missing}'
        attempts.append(_replay_timing_errors(stdout, got['/replay_test/joint_states'],
                                              recorded['/replay_test/joint_states'], rate))
        if not attempts[-1]:
            break
    assert not attempts[-1], f'paced outside 5 % in {len(attempts)} attempts: {attempts}'


@pytest.mark.ros
def test_replay_loop_progress_filter_and_unknown_types(tmp_path):
    """In-process replay at 20x: loops, progress reports, topic filter, a type that is not
    installed is skipped with the reason."""
    path = tmp_path / 'r.mcap'
    with BagRecorder(path) as rec:
        rec.add_topic('/r/joint_states', JointState, 'sensor')
        rec.add_topic('/r/status', Status)
        rec.add_topic_type('/r/thing', 'fake_msgs/msg/Thing', definition='int32 x\n')
        for i in range(20):
            t = T0_NS + i * 10_000_000
            rec.write('/r/joint_states', joint_state(i, t), t)
            rec.write_cdr('/r/thing', b'\x00\x01\x00\x00' + i.to_bytes(4, 'little'), t)
        rec.write('/r/status', Status(), T0_NS)
    calls = []
    from act_interface.ros.replay import replay
    res = replay(path, rate=20.0, loop=True, max_loops=2,
                     progress=lambda *a: calls.append(a))
    assert res.loops == 2 and res.published == 2 * 41 - 2 * 20
    assert res.per_topic == {'/r/joint_states': 40, '/r/status': 2}
    assert 'fake_msgs' in res.skipped_topics['/r/thing']
    assert calls[-1] == (21, 21, pytest.approx(0.19), pytest.approx(0.19))
    assert res.bag_s == pytest.approx(0.19)
    assert res.wall_s >= 0.9 * 2 * 0.19 / 20    # paced at 20x (a lower bound: load-proof)
    only = replay(path, rate=50.0, topics=['r/status'])
    assert only.per_topic == {'/r/status': 1} and only.skipped_topics == {}
    with pytest.raises(bag.BagError, match='no messages'):
        replay(path, topics=['/r/none'])


def test_replay_rejects_bad_rate(sample):
    pytest.importorskip('rclpy')
    from act_interface.ros.replay import replay
    path, _, _ = sample
    with pytest.raises(ActValueError, match='rate'):
        replay(path, rate=0)
