"""Tests of act_interface.recording (writing): exact CDR, rosbag2 MCAP layout, threads, crash.

Independent readers: ``rosbags`` (its CDR codec and its AnyReader), the ``mcap`` library's own
readers, and rclpy's deserializer.
"""

from __future__ import annotations

import importlib
import io
import os
import pathlib
import signal
import struct
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import yaml

from act_interface import recording
from act_interface.errors import ActValueError
from act_interface.recording import BagRecorder, RecorderError, exact_cdr, message_definition
from act_interface.ros import operations

rclpy_ser = pytest.importorskip('rclpy.serialization')
from geometry_msgs.msg import PoseStamped  # noqa: E402
from mcap import records as R  # noqa: E402,N812
from mcap.reader import make_reader  # noqa: E402
from mcap.stream_reader import StreamReader, get_chunk_data_stream  # noqa: E402
from rosbags.highlevel import AnyReader  # noqa: E402
from rosbags.typesys import Stores, get_types_from_msg, get_typestore  # noqa: E402
from rosidl_parser import definition as idl  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from act_interface_msgs.msg import Alarm, CommandLog, Status  # noqa: E402

REPO = pathlib.Path(__file__).resolve().parents[1]
NODE_TOPICS = {   # what the node records (relative to its namespace), with the QoS it offers
    'joint_states': (JointState, 'sensor'),
    'status': (Status, 'reliable'),
    'tcp_pose': (PoseStamped, 'reliable'),
    'act_calls': (CommandLog, 'reliable'),
}
JOINTS = [f'arm_joint_{i}' for i in range(1, 8)] + ['gripper_finger_left', 'gripper_finger_right']


# ---------------------------------------------------------------------------------------------
# helpers: random messages of any generated type, sample recordings
# ---------------------------------------------------------------------------------------------

_INT_RANGES = {'int8': (-128, 127), 'uint8': (0, 255), 'int16': (-2**15, 2**15 - 1),
               'uint16': (0, 2**16 - 1), 'int32': (-2**31, 2**31 - 1), 'uint32': (0, 2**32 - 1),
               'int64': (-2**63, 2**63 - 1), 'uint64': (0, 2**64 - 1)}
_TEXT = 'abcXYZ _-/:.0123456789éü日本語ロボット'


def _random_basic(typename: str, rng: np.random.Generator):
    if typename == 'boolean':
        return bool(rng.integers(2))
    if typename == 'octet':
        return bytes([int(rng.integers(256))])
    if typename == 'char':
        return str(chr(int(rng.integers(32, 127))))
    if typename in _INT_RANGES:
        lo, hi = _INT_RANGES[typename]
        edge = rng.random()
        if edge < 0.15:
            return lo
        if edge < 0.3:
            return hi
        return int(rng.integers(lo, hi, endpoint=True, dtype=np.int64 if hi < 2**63 else
                                np.uint64))
    if typename == 'float':
        return float(np.float32(rng.normal() * 10.0 ** rng.integers(-3, 4)))
    if typename == 'double':
        return float(rng.normal() * 10.0 ** rng.integers(-6, 7))
    raise AssertionError(typename)


def _random_string(rng, max_len=41) -> str:
    n = int(rng.integers(0, max_len))
    return ''.join(_TEXT[int(i)] for i in rng.integers(0, len(_TEXT), n))


def _class_of(t: idl.NamespacedType):
    return getattr(importlib.import_module('.'.join(t.namespaces)), t.name)


def _random_value(t, rng, depth):
    if isinstance(t, idl.BasicType):
        return _random_basic(t.typename, rng)
    if isinstance(t, idl.AbstractString):
        limit = t.maximum_size + 1 if isinstance(t, idl.BoundedString) else 41
        return _random_string(rng, limit)
    if isinstance(t, idl.NamespacedType):
        return random_message(_class_of(t), rng, depth + 1)
    if isinstance(t, idl.Array):
        return [_random_value(t.value_type, rng, depth) for _ in range(t.size)]
    if isinstance(t, idl.AbstractSequence):
        hi = t.maximum_size if isinstance(t, idl.BoundedSequence) else (7 if depth < 3 else 2)
        n = int(rng.integers(0, hi + 1))
        return [_random_value(t.value_type, rng, depth) for _ in range(n)]
    raise AssertionError(t)


def random_message(cls, rng: np.random.Generator, depth: int = 0):
    """An instance of any generated message class with random field values (seeded)."""
    msg = cls()
    for name, t in zip(cls.get_fields_and_field_types(), cls.SLOT_TYPES):
        setattr(msg, name, _random_value(t, rng, depth))
    return msg


def _nested_type_names(cls, out=None) -> set[str]:
    out = set() if out is None else out
    for t in cls.SLOT_TYPES:
        while isinstance(t, (idl.Array, idl.AbstractSequence)):
            t = t.value_type
        if isinstance(t, idl.NamespacedType):
            name = '/'.join(t.namespaces + [t.name])
            if name not in out:
                out.add(name)
                _nested_type_names(_class_of(t), out)
    return out


def all_interface_classes():
    """Every message class the node publishes or logs: topics, services, actions."""
    classes = [JointState, PoseStamped, Status, CommandLog, Alarm]
    for m in ('ReturnId', 'HgMatrix', 'CarPosWithElbow', 'CartesianSpeed', 'LimitValue',
              'ManipInfo'):
        classes.append(getattr(importlib.import_module('act_interface_msgs.msg'), m))
    for op in operations.OPERATIONS:
        srv = operations.srv_class(op)
        classes += [srv.Request, srv.Response]
        if op.motion:
            act = operations.action_class(op)
            classes += [act.Goal, act.Result, act.Feedback]
    extra = importlib.import_module('act_interface_msgs.srv')
    for name in ('GetHome', 'GoHome', 'SetHome'):   # interfaces outside the 44, if present
        if hasattr(extra, name):
            classes += [getattr(extra, name).Request, getattr(extra, name).Response]
    return list(dict.fromkeys(classes))


def rosbags_name(cls) -> str:
    """rosbags keys every type as pkg/msg/Name (it would rename pkg/srv/X_Request so)."""
    pkg, _, name = recording.type_name_of(cls).split('/')
    return f'{pkg}/msg/{name}'


def independent_store(classes):
    """A rosbags type store built only from recording.message_definition() texts."""
    store = get_typestore(Stores.EMPTY)
    types = {}
    for cls in classes:
        name = recording.type_name_of(cls)
        text = message_definition(name)
        if not cls.SLOT_TYPES:
            # ROS 2 gives an empty struct one uint8 member (rosidl); rosbags' .msg parser does
            # not add it, its built-in std_msgs/Empty has it spelled out like this.
            text = 'uint8 structure_needs_at_least_one_member\n' + text
        types.update(get_types_from_msg(text, rosbags_name(cls)))
    store.register(types)
    return store


def joint_state(i: int, t_ns: int) -> JointState:
    m = JointState()
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(t_ns, 10**9)
    m.header.frame_id = ''
    m.name = JOINTS
    s = i * 1e-3
    m.position = [0.8 * np.sin(0.7 * s + k) for k in range(7)] + [0.02, 0.02]
    m.velocity = [0.56 * np.cos(0.7 * s + k) for k in range(7)] + [0.0, 0.0]
    m.effort = [float(i % 100) + k for k in range(9)]
    return m


def tcp_pose(i: int, t_ns: int) -> PoseStamped:
    m = PoseStamped()
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(t_ns, 10**9)
    m.header.frame_id = 'robot'
    s = i * 1e-2
    m.pose.position.x = 0.4 + 0.1 * np.cos(s)
    m.pose.position.y = 0.1 * np.sin(s)
    m.pose.position.z = 0.3 + 0.02 * s
    m.pose.orientation.w = 1.0
    return m


def status(i: int, t_ns: int) -> Status:
    m = Status()
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(t_ns, 10**9)
    m.state = 1 | (2 if i % 3 else 0)
    m.alarms = [Alarm(code=0x400 + k, type=1, description='tracking error ' * k)
                for k in range(i % 3)]
    m.queue_length = i % 4
    m.queue_depth = 8
    m.progress = (i % 10) / 10
    m.joint_pos = [float(k * i) for k in range(7)]
    m.gripper_ratio = 50.0
    m.car_pos.car_pos.data = [float(k) for k in range(12)]
    m.units = 'mm_deg'
    return m


def command_log(i: int, t_ns: int) -> CommandLog:
    op = operations.OPERATIONS[i % len(operations.OPERATIONS)]
    srv = operations.srv_class(op)
    rng = np.random.default_rng(i)
    req, resp = random_message(srv.Request, rng), random_message(srv.Response, rng)
    m = CommandLog()
    m.stamp.sec, m.stamp.nanosec = divmod(t_ns, 10**9)
    m.operation = op.idl
    m.interface_type = op.srv_type
    m.kind = 'service'
    m.request_cdr = exact_cdr(req)
    m.response_cdr = exact_cdr(resp)
    m.request_text = str(req)
    m.response_text = str(resp)
    m.return_id.id = -3 if i % 2 else 0
    m.return_id.comment = '' if i % 2 == 0 else 'joint J3 target 171.2 deg is above 170.0 deg'
    m.duration_s = 1e-4 * i
    return m


MAKERS = {'joint_states': joint_state, 'status': status, 'tcp_pose': tcp_pose,
          'act_calls': command_log}
PERIODS_NS = {'joint_states': 1_000_000, 'status': 100_000_000, 'tcp_pose': 10_000_000,
              'act_calls': 250_000_000}
T0_NS = 1_765_000_000_000_000_000


def record_sample(path, seconds=2.0, ns='/arm', compression='zstd', **kw):
    """Record the node's four topics with synthetic data on a fixed clock.

    :returns: (list of (topic, log_ns, msg) in write order, final stats)
    """
    written = []
    with BagRecorder(path, compression=compression, **kw) as rec:
        for topic, (cls, qos) in NODE_TOPICS.items():
            rec.add_topic(f'{ns}/{topic}', cls, qos)
        events = []
        for topic, period in PERIODS_NS.items():
            n = int(seconds * 1e9 / period)
            events += [(T0_NS + k * period, topic, k) for k in range(n)]
        events.sort()
        for t_ns, topic, k in events:
            msg = MAKERS[topic](k, t_ns)
            assert rec.write(f'{ns}/{topic}', msg, t_ns)
            written.append((f'{ns}/{topic}', t_ns, msg))
        rec.close()
        stats = rec.stats()
    return written, stats


# ---------------------------------------------------------------------------------------------
# exact CDR
# ---------------------------------------------------------------------------------------------

def test_rclpy_serializer_is_not_exact_but_ours_is():
    """Documents why exact_cdr exists: rclpy's buffer differs from the true CDR stream."""
    store = get_typestore(Stores.ROS2_JAZZY)
    m = JointState(name=['j1'], position=[1.0], velocity=[2.0], effort=[])
    ours = exact_cdr(m)
    ref = bytes(store.serialize_cdr(store.deserialize_cdr(ours, 'sensor_msgs/msg/JointState'),
                                    'sensor_msgs/msg/JointState'))
    assert ours == ref
    theirs = bytes(rclpy_ser.serialize_message(m))
    assert len(theirs) >= len(ours)
    # Same message from rclpy's own deserializer, whatever the padding bytes were.
    assert rclpy_ser.deserialize_message(theirs, JointState) == \
        rclpy_ser.deserialize_message(ours, JointState)


def test_exact_cdr_every_interface_type_against_rosbags_and_rclpy():
    """All topic, service and action types; random contents incl. long/unicode strings, empty
    and long sequences, nested arrays (padding); 40 samples each."""
    classes = all_interface_classes()
    assert len(classes) >= 44 * 2 + 12 * 3
    store = independent_store(classes)
    rng = np.random.default_rng(20261214)
    checked = 0
    for cls in classes:
        name = rosbags_name(cls)
        for _ in range(40):
            msg = random_message(cls, rng)
            data = exact_cdr(msg)
            assert data[:4] == b'\x00\x01\x00\x00'
            # rosbags' deserializer raises unless it consumes exactly the whole buffer.
            decoded = store.deserialize_cdr(data, name)
            assert bytes(store.serialize_cdr(decoded, name)) == data, name
            assert rclpy_ser.deserialize_message(data, cls) == msg, name
            assert exact_cdr(rclpy_ser.deserialize_message(data, cls)) == data
            checked += 1
    assert checked == 40 * len(classes)


@pytest.mark.parametrize('n_names,n_pos,n_vel,n_eff', [
    (0, 0, 0, 0), (1, 1, 0, 0), (9, 9, 9, 9), (9, 9, 9, 0), (3, 0, 3, 0), (2, 1, 0, 1)])
def test_exact_cdr_joint_state_padding_cases(n_names, n_pos, n_vel, n_eff):
    store = get_typestore(Stores.ROS2_JAZZY)
    for frame in ('', 'a', 'abc', 'abcd', 'base_link_with_a_long_name'):
        m = JointState(name=['j' * (k + 1) for k in range(n_names)],
                       position=[0.5] * n_pos, velocity=[-1.5] * n_vel, effort=[2.0] * n_eff)
        m.header.frame_id = frame
        data = exact_cdr(m)
        dec = store.deserialize_cdr(data, 'sensor_msgs/msg/JointState')
        assert list(dec.name) == list(m.name) and dec.header.frame_id == frame
        assert bytes(store.serialize_cdr(dec, 'sensor_msgs/msg/JointState')) == data


def test_exact_cdr_rejects_non_messages():
    with pytest.raises(ActValueError):
        exact_cdr(object())


# ---------------------------------------------------------------------------------------------
# definitions, QoS, type names
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize('cls', [JointState, PoseStamped, Status, CommandLog])
def test_full_definition_layout(cls):
    """The schema text: the type's .msg verbatim, then each nested type exactly once, after
    the 80-'=' delimiter and a ``MSG: pkg/Type`` line, with that type's .msg verbatim."""
    name = recording.type_name_of(cls)
    text = message_definition(name)
    pkg, _, typ = name.split('/')
    own = pathlib.Path(recording.share_directory(pkg), 'msg', typ + '.msg').read_text()
    sections = text.split('\n' + '=' * 80 + '\n')
    assert sections[0] == own
    seen = set()
    for sec in sections[1:]:
        head, _, body = sec.partition('\n')
        assert head.startswith('MSG: ')
        dep = head[5:]
        dpkg, dtyp = dep.split('/')
        assert body == pathlib.Path(recording.share_directory(dpkg), 'msg',
                                    dtyp + '.msg').read_text()
        assert dep not in seen
        seen.add(dep)
    expected = {n.replace('/msg/', '/') for n in _nested_type_names(cls)}
    assert seen == expected


def test_type_hash_from_generated_json():
    h = recording.type_hash('sensor_msgs/msg/JointState')
    assert h.startswith('RIHS01_') and len(h) == 7 + 64
    assert recording.type_hash('act_interface_msgs/msg/CommandLog').startswith('RIHS01_')


def test_qos_yaml_follows_rosbag2_jazzy():
    text = recording.qos_profiles_yaml([recording.QOS_PRESETS['sensor']])
    data = yaml.safe_load(text)
    assert isinstance(data, list) and len(data) == 1
    p = data[0]
    assert p['history'] == 'keep_last' and p['depth'] == 5
    assert p['reliability'] == 'best_effort' and p['durability'] == 'volatile'
    assert p['liveliness'] == 'automatic' and p['avoid_ros_namespace_conventions'] is False
    for key in ('deadline', 'lifespan', 'liveliness_lease_duration'):
        assert p[key] == {'sec': 9223372036, 'nsec': 854775807}
    # The Jazzy decoder also reads the older integer form; so do we.
    old = ('- history: 1\n  depth: 7\n  reliability: 2\n  durability: 1\n  deadline: {sec: 0, '
           'nsec: 0}\n')
    assert recording.parse_qos_profiles(old) == [
        {'depth': 7, 'history': 'keep_last', 'reliability': 'best_effort',
         'durability': 'transient_local'}]
    with pytest.raises(ActValueError, match='reliability'):
        recording.QosSpec(reliability='sometimes')


def test_type_name_of():
    assert recording.type_name_of(JointState) == 'sensor_msgs/msg/JointState'
    assert recording.type_name_of(operations.srv_class(operations.lookup('servoON')).Request) == \
        'act_interface_msgs/srv/ServoON_Request'
    with pytest.raises(ActValueError):
        recording.type_name_of(dict)


NO_RCLPY_SCRIPT = r'''
import importlib, pkgutil, sys
class NoRclpy:
    def find_spec(self, name, path=None, target=None):
        if name == 'rclpy' or name.startswith('rclpy.'):
            raise ImportError(f'{name} is not importable in this test')
sys.meta_path.insert(0, NoRclpy())
import act_interface.recording as rec
for m in pkgutil.walk_packages(rec.__path__, 'act_interface.recording.'):
    importlib.import_module(m.name)
for t in ('sensor_msgs/msg/JointState', 'act_interface_msgs/msg/CommandLog',
          'act_interface_msgs/srv/ServoON_Request', 'act_interface_msgs/action/MoveGripper_Goal'):
    rec.exact_cdr(rec.message_class(t)())       # the generated message packages need no rclpy
assert not [k for k in sys.modules if k == 'rclpy' or k.startswith('rclpy.')]
print('OK')
'''


def test_recording_needs_no_rclpy():
    """Every module of act_interface.recording imports, and message classes load and encode,
    with rclpy unimportable."""
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get('PYTHONPATH', ''))
    out = subprocess.run([sys.executable, '-c', NO_RCLPY_SCRIPT], env=env, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == 'OK', out.stderr


# ---------------------------------------------------------------------------------------------
# the recorded file
# ---------------------------------------------------------------------------------------------

@pytest.fixture(scope='module')
def sample(tmp_path_factory):
    path = tmp_path_factory.mktemp('rec') / 'sample.mcap'
    written, stats = record_sample(path, seconds=2.0, chunk_size=32 * 1024)
    return path, written, stats


def test_anyreader_reads_every_message(sample):
    path, written, stats = sample
    assert stats.written == len(written) and stats.dropped == 0 and stats.encode_errors == 0
    by_topic: dict[str, list] = {}
    for topic, t_ns, msg in written:
        by_topic.setdefault(topic, []).append((t_ns, msg))
    got: dict[str, list] = {}
    with AnyReader([pathlib.Path(path)]) as reader:
        conns = {c.topic: c for c in reader.connections}
        assert set(conns) == set(by_topic)
        for c in conns.values():
            assert c.msgcount == len(by_topic[c.topic])
            assert c.msgtype == recording.type_name_of(NODE_TOPICS[c.topic.split('/')[-1]][0])
        assert reader.start_time == min(t for _, t, _ in written)
        assert reader.end_time == max(t for _, t, _ in written) + 1   # rosbags: exclusive end
        for conn, t_ns, raw in reader.messages():
            got.setdefault(conn.topic, []).append((t_ns, reader.deserialize(raw, conn.msgtype),
                                                   raw))
    for topic, items in by_topic.items():
        assert [t for t, _ in items] == [t for t, _, _ in got[topic]]
        for (_, msg), (_, _, raw) in zip(items, got[topic]):
            assert bytes(raw) == exact_cdr(msg)
    # Spot checks of decoded contents.
    js = got['/arm/joint_states'][1234][1]
    ref = by_topic['/arm/joint_states'][1234][1]
    assert list(js.name) == JOINTS and np.allclose(js.position, ref.position)
    log = got['/arm/act_calls'][5][1]
    assert log.operation == operations.OPERATIONS[5].idl
    assert bytes(log.request_cdr) == bytes(by_topic['/arm/act_calls'][5][1].request_cdr)


def test_rosbag2_layout(sample):
    """Header profile, schema/channel fields, channel metadata and the rosbag2 metadata record
    as Jazzy's MCAP storage plugin writes and reads them."""
    path, written, _ = sample
    with open(path, 'rb') as f:
        reader = make_reader(f)
        header = reader.get_header()
        summary = reader.get_summary()
        metas = list(reader.iter_metadata())
    assert header.profile == 'ros2'
    for ch in summary.channels.values():
        schema = summary.schemas[ch.schema_id]
        assert schema.encoding == 'ros2msg'
        assert schema.data.decode() == message_definition(schema.name)
        assert ch.message_encoding == 'cdr'
        assert ch.topic.startswith('/arm/')
        qos = yaml.safe_load(ch.metadata['offered_qos_profiles'])
        assert isinstance(qos[0]['history'], str) and isinstance(qos[0]['depth'], int)
        assert ch.metadata['topic_type_hash'] == recording.type_hash(schema.name)
    assert [m.name for m in metas] == ['rosbag2', 'rosbag2']
    final = yaml.safe_load(metas[-1].metadata['serialized_metadata'])
    first = yaml.safe_load(metas[0].metadata['serialized_metadata'])
    for md in (first, final):
        # every key rosbag2 Jazzy's BagMetadata decoder reads, with its type
        assert md['version'] == 9 and md['ros_distro'] == 'jazzy'
        assert md['storage_identifier'] == 'mcap'
        assert isinstance(md['duration']['nanoseconds'], int)
        assert isinstance(md['starting_time']['nanoseconds_since_epoch'], int)
        assert isinstance(md['message_count'], int)
        assert isinstance(md['topics_with_message_count'], list)
        assert isinstance(md['relative_file_paths'], list)
        assert md['compression_format'] == '' and md['compression_mode'] == ''
        assert isinstance(md['files'], list)
        assert isinstance(md['custom_data'], dict)
    assert final['message_count'] == len(written)
    assert final['starting_time']['nanoseconds_since_epoch'] == T0_NS
    assert final['duration']['nanoseconds'] == max(t for _, t, _ in written) - T0_NS
    tops = {t['topic_metadata']['name']: t for t in final['topics_with_message_count']}
    for name, t in tops.items():
        tm = t['topic_metadata']
        assert tm['serialization_format'] == 'cdr'
        assert isinstance(tm['offered_qos_profiles'], list)     # version 9: a YAML sequence
        assert t['message_count'] == sum(1 for tp, _, _ in written if tp == name)


def _read_record_at(f, offset):
    f.seek(offset)
    opcode, length = struct.unpack('<BQ', f.read(9))
    return opcode, f.read(length)


def test_summary_indexes_and_statistics(sample):
    """Validate the summary against the data with the mcap library's readers."""
    path, written, stats = sample
    with open(path, 'rb') as f:
        summary = make_reader(f).get_summary()
    st = summary.statistics
    assert st.message_count == len(written)
    assert st.chunk_count == stats.chunks == len(summary.chunk_indexes) > 10
    assert st.schema_count == 4 and st.channel_count == 4 and st.metadata_count == 2
    assert st.message_start_time == T0_NS
    assert st.message_end_time == max(t for _, t, _ in written)
    topic_of = {cid: ch.topic for cid, ch in summary.channels.items()}
    counts = {}
    for topic, _, _ in written:
        counts[topic] = counts.get(topic, 0) + 1
    assert {topic_of[c]: n for c, n in st.channel_message_counts.items()} == counts
    # Every chunk index points at its chunk and at message indexes that point at messages.
    indexed = 0
    with open(path, 'rb') as f:
        for ci in summary.chunk_indexes:
            opcode, body = _read_record_at(f, ci.chunk_start_offset)
            assert opcode == 0x06 and 9 + len(body) == ci.chunk_length
            from mcap.data_stream import ReadDataStream
            chunk = R.Chunk.read(ReadDataStream(io.BytesIO(body)))
            assert chunk.compression == 'zstd' == ci.compression
            assert len(chunk.data) == ci.compressed_size
            assert chunk.uncompressed_size == ci.uncompressed_size
            stream, n = get_chunk_data_stream(chunk, validate_crc=True)
            raw = stream.read(n)
            for cid, off in ci.message_index_offsets.items():
                opcode, ibody = _read_record_at(f, off)
                assert opcode == 0x07
                idx = R.MessageIndex.read(ReadDataStream(io.BytesIO(ibody)))
                assert idx.channel_id == cid
                for log_time, moff in idx.records:
                    mop, mlen = struct.unpack_from('<BQ', raw, moff)
                    assert mop == 0x05
                    ch_id, _seq, lt = struct.unpack_from('<HIQ', raw, moff + 9)
                    assert ch_id == cid and lt == log_time
                    assert ci.message_start_time <= lt <= ci.message_end_time
                    indexed += 1
    assert indexed == len(written)
    # The footer and the summary offsets point at groups of the right record types.
    data = pathlib.Path(path).read_bytes()
    op, flen, summary_start, offsets_start, _crc = struct.unpack_from('<BQQQI', data,
                                                                       len(data) - 8 - 29)
    assert op == 0x02 and flen == 20 and 0 < summary_start < offsets_start
    pos, groups = offsets_start, {}
    while pos < len(data) - 8 - 29:
        op, length = struct.unpack_from('<BQ', data, pos)
        assert op == 0x0E                                    # Summary Offset
        g_op, g_start, g_len = struct.unpack_from('<BQQ', data, pos + 9)
        groups[g_op] = (g_start, g_len)
        pos += 9 + length
    assert {0x03, 0x04, 0x0B, 0x08, 0x0D} <= set(groups)   # schema channel stats chunk-idx meta-idx
    for g_op, (g_start, g_len) in groups.items():
        p = g_start
        while p < g_start + g_len:
            op, length = struct.unpack_from('<BQ', data, p)
            assert op == g_op
            p += 9 + length
        assert p == g_start + g_len
    # CRCs of chunks and of the summary section: the library validates them on a full read.
    with open(path, 'rb') as f:
        n = sum(1 for _ in StreamReader(f, validate_crcs=True).records)
    assert n > len(written)
    with open(path, 'rb') as f:
        assert sum(1 for _ in make_reader(f, validate_crcs=True).iter_messages()) == \
            len(written)


def test_lz4_and_uncompressed(tmp_path):
    for comp in ('lz4', 'none'):
        path = tmp_path / f'{comp}.mcap'
        written, _ = record_sample(path, seconds=0.3, compression=comp)
        with AnyReader([path]) as reader:
            n = 0
            for conn, _, raw in reader.messages():
                reader.deserialize(raw, conn.msgtype)
                n += 1
        assert n == len(written)
        with open(path, 'rb') as f:
            s = make_reader(f).get_summary()
        assert {ci.compression for ci in s.chunk_indexes} == {'' if comp == 'none' else comp}


# ---------------------------------------------------------------------------------------------
# API contract, threads, back-pressure
# ---------------------------------------------------------------------------------------------

def test_errors_name_the_alternatives(tmp_path):
    rec = BagRecorder(tmp_path / 'e.mcap')
    rec.add_topic('/a/joint_states', JointState, 'sensor')
    with pytest.raises(RecorderError, match='/a/joint_states'):
        rec.write('/a/nope', JointState())
    with pytest.raises(ActValueError, match='sensor_msgs/msg/JointState'):
        rec.write('/a/joint_states', Status())
    with pytest.raises(ActValueError, match='reliable, sensor, latched'):
        rec.add_topic('/a/x', Status, qos='fast')
    with pytest.raises(ActValueError, match='already recorded'):
        rec.add_topic('/a/joint_states', Status)
    with pytest.raises(ActValueError, match='zstd, lz4, none'):
        BagRecorder(tmp_path / 'f.mcap', compression='gzip')
    rec.add_topic('a/joint_states', JointState)        # same topic, same type: a no-op
    assert rec.topics == {'/a/joint_states': 'sensor_msgs/msg/JointState'}
    rec.close()
    rec.close()                                          # idempotent
    with pytest.raises(RecorderError, match='closed'):
        rec.write('/a/joint_states', JointState())


def test_concurrent_writers(tmp_path):
    """Four threads write at once (one topic shared by two of them); nothing is lost, per-topic
    sequence numbers are contiguous."""
    path = tmp_path / 'threads.mcap'
    rec = BagRecorder(path, chunk_interval_s=0.02, max_queue=20000)   # room for all 12000
    for t in ('js', 'st', 'shared'):
        rec.add_topic(f'/n/{t}', JointState)
    per_thread = 3000

    def work(topic, base):
        for i in range(per_thread):
            assert rec.write(f'/n/{topic}', JointState(name=[f'{base}-{i}']), T0_NS + base + i)

    threads = [threading.Thread(target=work, args=a) for a in
               (('js', 0), ('st', 10**6), ('shared', 2 * 10**6), ('shared', 3 * 10**6))]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    stats = rec.close()
    assert stats.written == 4 * per_thread and stats.dropped == 0
    assert stats.per_topic == {'/n/js': 3000, '/n/st': 3000, '/n/shared': 6000}
    seqs: dict[str, list] = {}
    names: dict[str, set] = {}
    with open(path, 'rb') as f:
        reader = make_reader(f)
        for _, ch, msg in reader.iter_messages(log_time_order=False):
            seqs.setdefault(ch.topic, []).append(msg.sequence)
            names.setdefault(ch.topic, set()).add(
                rclpy_ser.deserialize_message(msg.data, JointState).name[0])
    for topic, s in seqs.items():
        assert s == list(range(len(s))), topic
    assert len(names['/n/shared']) == 6000


def test_full_queue_drops_and_counts_instead_of_blocking(tmp_path):
    """With the writer thread stalled (its lock held), write() returns False once the queue
    is full, counts the drops and never blocks; the bag holds exactly the accepted ones."""
    path = tmp_path / 'drops.mcap'
    rec = BagRecorder(path, max_queue=100)
    rec.add_topic('/n/js', JointState)
    accepted = []
    with rec._lock:                 # stall the writer thread (white-box: no other way)
        for i in range(1000):
            if rec.write('/n/js', JointState(name=[str(i)]), T0_NS + i):
                accepted.append(i)
        dropped = rec.stats().dropped
    stats = rec.close()
    assert 100 <= len(accepted) <= 101          # the writer may hold one item in flight
    assert dropped == stats.dropped == 1000 - len(accepted)
    got = [int(m.name[0]) for m in (
        rclpy_ser.deserialize_message(msg.data, JointState)
        for _, _, msg in make_reader(open(path, 'rb')).iter_messages())]
    assert got == accepted


def test_a_kept_topic_has_the_reserve_when_telemetry_fills_the_queue(tmp_path):
    """A topic added with ``keep=True`` (the call log) is still queued when telemetry fills
    the queue, up to as many again; the drops are counted per topic."""
    path = tmp_path / 'keep.mcap'
    rec = BagRecorder(path, max_queue=100)
    rec.add_topic('/n/js', JointState)
    rec.add_topic('/n/calls', JointState, keep=True)
    with rec._lock:                 # stall the writer thread (white-box, as above)
        telemetry = sum(rec.write('/n/js', JointState(name=[str(i)]), T0_NS + i)
                        for i in range(300))
        calls = [rec.write('/n/calls', JointState(name=[f'c{i}']), T0_NS + 300 + i)
                 for i in range(250)]
        stalled = rec.stats()
    stats = rec.close()
    assert 100 <= telemetry <= 101                      # the writer may hold one in flight
    kept = sum(calls)
    assert calls[:99] == [True] * 99 and 200 - telemetry <= kept <= 201 - telemetry + 1
    assert stats.dropped_per_topic == {'/n/js': 300 - telemetry, '/n/calls': 250 - kept}
    assert stats.dropped == 550 - telemetry - kept
    assert stalled.max_queued >= 199 and stats.per_topic == {'/n/js': telemetry,
                                                             '/n/calls': kept}


def test_bad_message_is_counted_not_fatal(tmp_path):
    path = tmp_path / 'bad.mcap'
    rec = BagRecorder(path)
    rec.add_topic('/n/js', JointState)
    rec.write('/n/js', JointState(name=['ok']), T0_NS)
    bad = JointState()
    object.__setattr__(bad, '_name', [object()])      # not a string: cannot be encoded
    rec.write('/n/js', bad, T0_NS + 1)
    rec.write('/n/js', JointState(name=['ok2']), T0_NS + 2)
    stats = rec.close()
    assert stats.written == 2 and stats.encode_errors == 1 and '/n/js' in stats.last_error


def test_writer_failure_drops_and_close_raises(tmp_path):
    """Disk trouble in the writer thread must not raise in the control loop: write() returns
    False and counts; close() reports the error; the file stays recoverable."""
    from act_interface.recording import bag
    path = tmp_path / 'fail.mcap'
    rec = BagRecorder(path, chunk_interval_s=0.01)
    rec.add_topic('/n/js', JointState)
    for i in range(10):
        rec.write('/n/js', JointState(name=[str(i)]), T0_NS + i)
    deadline = time.monotonic() + 30  # a bound: each loop ends on its condition
    while rec.stats().written < 10 and time.monotonic() < deadline:
        time.sleep(0.01)
    os.close(rec._file._fd)                 # white-box: the next write to the file fails
    rec._file._fd = os.open(os.devnull, os.O_RDONLY)
    for i in range(10, 20):
        rec.write('/n/js', JointState(name=[str(i)]), T0_NS + i)
    while rec.stats().last_error == '' and time.monotonic() < deadline:
        time.sleep(0.01)
    assert rec.write('/n/js', JointState(name=['late']), T0_NS + 99) is False
    assert rec.stats().dropped >= 1 and 'OSError' in rec.stats().last_error
    with pytest.raises(RecorderError, match='writing failed'):
        rec.close()
    assert [m.sequence for m in bag.read_messages(path)] == list(range(10))


# ---------------------------------------------------------------------------------------------
# crash safety
# ---------------------------------------------------------------------------------------------

CRASH_SCRIPT = r'''
import sys, time
from act_interface.recording import BagRecorder
from sensor_msgs.msg import JointState
rec = BagRecorder(sys.argv[1], chunk_interval_s=0.1)
rec.add_topic('/arm/joint_states', JointState, 'sensor')
rec.on_chunk(lambda s: print('CHUNK', s.written, flush=True))
t0 = time.monotonic()
i = 0
while True:                         # 1 kHz until killed
    rec.write('/arm/joint_states', JointState(name=['j1'], position=[float(i)]),
              1_765_000_000_000_000_000 + i * 1_000_000)
    i += 1
    delay = t0 + i * 1e-3 - time.monotonic()
    if delay > 0:
        time.sleep(delay)
'''


def test_kill_9_loses_nothing_before_the_last_completed_chunk(tmp_path):
    from act_interface.recording import bag
    path = tmp_path / 'crash.mcap'
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get('PYTHONPATH', ''))
    proc = subprocess.Popen([sys.executable, '-c', CRASH_SCRIPT, str(path)],
                            stdout=subprocess.PIPE, text=True, env=env)
    reported = []
    try:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            reported.append(int(line.split()[1]))
            if len(reported) >= 6:
                break
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert len(reported) >= 6, 'the recorder subprocess reported too few chunks'
    assert proc.returncode == -signal.SIGKILL
    durable = reported[-1]
    seen = []
    results = []
    for m in bag.read_messages(path, report=results.append):
        seen.append(rclpy_ser.deserialize_message(m.data, JointState).position[0])
    # every message up to the last completed chunk, in order, nothing skipped
    assert len(seen) >= durable > 0
    assert seen == [float(i) for i in range(len(seen))]
    assert results[0].complete is False
    d = bag.info(path)
    assert d['complete'] is False and d['messages'] == len(seen)
    assert d['topics'][0]['count'] == len(seen)


# README ("Recording and replay", "Faults"): a chunk closes 0.25 s of the writer's clock
# after the previous one (the writer looks every 20 ms), and after kill -9 everything up to
# the last closed chunk is read back: what is lost is the last chunk interval.  Held without
# timing the machine: the writer's clock is replaced by one the test moves (a chunk closes at
# 0.25 s of it, not at 0.2499 s, however long the test takes), and the kill test below checks
# what is read back against the chunks the writer reported closed before the kill.  The
# wall-clock gap between the last message read back and the kill is printed (measured
# largest: 0.26-0.29 s quiet, 0.43 s once with the disk and both cores loaded).

class _WriterClock:
    """Stands in for the ``time`` module of the writer: a clock the test sets."""

    def __init__(self):
        self.now = 1000.0

    def monotonic(self):
        return self.now

    @staticmethod
    def sleep(s):
        time.sleep(s)

    @staticmethod
    def time_ns():
        return time.time_ns()


class _CountingEvent(threading.Event):
    """The writer's stop event, counting the writer's polls (each one a wait on it)."""

    def __init__(self):
        super().__init__()
        self.polls = 0

    def wait(self, timeout=None):
        self.polls += 1
        return super().wait(timeout)


def test_a_chunk_closes_one_interval_of_the_writer_clock_after_the_previous(tmp_path,
                                                                            monkeypatch):
    from act_interface.recording import bag, writer
    clock = _WriterClock()
    monkeypatch.setattr(writer, 'time', clock)
    rec = BagRecorder(tmp_path / 'clock.mcap')
    stop = rec._stop = _CountingEvent()
    assert rec.chunk_interval_s == 0.25 and rec._poll_s == 0.02       # the defaults
    rec.add_topic('/a/js', JointState)

    def polls_pass(k=3):
        target = stop.polls + k
        t_end = time.monotonic() + 60
        while stop.polls < target:
            assert time.monotonic() < t_end, 'the writer thread stopped polling'
            time.sleep(0.005)
    t_chunk = clock.now
    for chunk in range(3):
        for i in range(50):
            rec.write('/a/js', JointState(name=[str(chunk * 50 + i)]), T0_NS + chunk * 50 + i)
        polls_pass()
        assert rec.stats().pending == 50 and rec.stats().chunks == chunk
        clock.now = t_chunk + 0.2499                    # just before: the writer keeps it open
        polls_pass()
        assert rec.stats().chunks == chunk and rec.stats().pending == 50
        clock.now = t_chunk + 0.25                      # one interval: it closes
        polls_pass()
        assert rec.stats().chunks == chunk + 1 and rec.stats().written == 50 * (chunk + 1)
        t_chunk = clock.now
    rec.close()
    assert [m.sequence for m in bag.read_messages(tmp_path / 'clock.mcap')] == list(range(150))


DEFAULT_INTERVAL_SCRIPT = r'''
import sys, time
from act_interface.recording import BagRecorder
from sensor_msgs.msg import JointState
rec = BagRecorder(sys.argv[1])                       # the default chunk interval
rec.add_topic('/arm/joint_states', JointState, 'sensor')
out = sys.stdout              # one write per line: the writer thread reports too
rec.on_chunk(lambda s: (out.write(f'CHUNK {time.monotonic()} {rec.chunk_interval_s} '
                                  f'{s.written}\n'), out.flush()))
t0 = time.monotonic()
i = 0
while True:                         # 1 kHz, stamped with the wall clock, until killed
    rec.write('/arm/joint_states', JointState(name=['j1'], position=[float(i)]), time.time_ns())
    i += 1
    if i % 25 == 0:
        out.write(f'WROTE {i}\n')
        out.flush()
    delay = t0 + i * 1e-3 - time.monotonic()
    if delay > 0:
        time.sleep(delay)
'''


def _kill_after_writes(proc, count: int) -> tuple[int, int, int]:
    """Kill -9 once the child reported ``count`` messages written and two chunks closed (a
    point of the chunk cycle that differs from run to run); ``(the kill's wall-clock time, the
    messages the child reported durable before it, the messages it reported written)``."""
    durable = written = chunks = 0
    while written < count or chunks < 2:
        line = proc.stdout.readline()
        assert line, 'the recorder subprocess ended'
        fields = line.split()
        if fields[0] == 'CHUNK':
            assert float(fields[2]) == 0.25                # the default
            durable, chunks = int(fields[3]), chunks + 1
        else:
            written = int(fields[1])
    t_ns = time.time_ns()
    proc.send_signal(signal.SIGKILL)
    proc.wait(10)
    return t_ns, durable, written


def test_kill_9_with_the_default_chunk_interval_keeps_every_closed_chunk(tmp_path):
    """Kills at different points of the chunk cycle (after 1000 + 37 k messages written);
    what is read back is every message the writer reported durable, and in order (the
    wall-clock gap to the kill is printed)."""
    from act_interface.recording import bag
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get('PYTHONPATH', ''))
    runs, gaps = [], []
    try:
        for k in range(5):
            path = tmp_path / f'kill{k}.mcap'
            runs.append((subprocess.Popen([sys.executable, '-c', DEFAULT_INTERVAL_SCRIPT,
                                           str(path)], stdout=subprocess.PIPE, text=True,
                                          env=env), path, 1000 + 37 * k))
        for proc, path, count in runs:
            t_kill, durable, written = _kill_after_writes(proc, count)
            assert proc.returncode == -signal.SIGKILL
            msgs = list(bag.read_messages(path))
            seen = [rclpy_ser.deserialize_message(m.data, JointState).position[0] for m in msgs]
            assert seen == [float(i) for i in range(len(seen))]
            assert written >= count and 0 < durable <= len(seen)
            gaps.append((t_kill - max(m.log_time_ns for m in msgs)) / 1e9)
    finally:
        for proc, _, _ in runs:
            if proc.poll() is None:
                proc.kill()
                proc.wait(10)
            proc.stdout.close()
    print(f'kill -9 at 5 points of the chunk cycle: gaps to the last message read back '
          f'{[round(g, 3) for g in gaps]} s')


def test_interpreter_exit_without_close_finalises_the_file(tmp_path):
    path = tmp_path / 'exit.mcap'
    script = ('import sys\n'
              'from act_interface.recording import BagRecorder\n'
              'from sensor_msgs.msg import JointState\n'
              'rec = BagRecorder(sys.argv[1])\n'
              'rec.add_topic("/a/js", JointState)\n'
              'for i in range(500):\n'
              '    rec.write("/a/js", JointState(name=[str(i)]), 10**18 + i)\n'
              'raise SystemExit(3)\n')
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get('PYTHONPATH', ''))
    out = subprocess.run([sys.executable, '-c', script, str(path)], env=env, timeout=60)
    assert out.returncode == 3
    with open(path, 'rb') as f:
        assert make_reader(f).get_summary().statistics.message_count == 500


def test_cut_anywhere_reads_a_prefix_without_error(sample, tmp_path):
    """A bag cut at any byte yields a prefix of its messages (monotone in the cut) and never
    raises; a cut right after the last chunk keeps all of them."""
    from act_interface.recording import bag
    path, written, _ = sample
    data = pathlib.Path(path).read_bytes()
    cut_path = tmp_path / 'cut.mcap'
    full = [m.data for m in bag.read_messages(path)]
    assert len(full) == len(written)
    rng = np.random.default_rng(7)
    cuts = sorted(set(rng.integers(8, len(data), 60).tolist()) | {8, 9, 20, len(data) - 1})
    last = 0
    for cut in cuts:
        cut_path.write_bytes(data[:cut])
        got = [m.data for m in bag.read_messages(cut_path)]
        assert got == full[:len(got)]
        assert len(got) >= last
        last = len(got)
        assert bag.info(cut_path)['messages'] == len(got)
    with open(path, 'rb') as f:
        summary = make_reader(f).get_summary()
    end_of_chunks = max(ci.chunk_start_offset + ci.chunk_length + ci.message_index_length
                        for ci in summary.chunk_indexes)
    cut_path.write_bytes(data[:end_of_chunks])
    assert len(list(bag.read_messages(cut_path))) == len(written)
