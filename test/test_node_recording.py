"""The node's recording: independent readers, counts, kill -9, rerun of a recorded program."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from ros_helpers import START_S, WAIT_S, NodeUnderTest, pose_of, wait_until

from act_interface.recording import bag
from act_interface.tools.demo import run_program

pytestmark = pytest.mark.ros
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope='module')
def recorded(tmp_path_factory):
    """Run the demo program on a recording node; return (bag path, published counts, run)."""
    path = str(tmp_path_factory.mktemp('rec') / 'demo.mcap')
    t0 = time.time_ns()
    n = NodeUnderTest('articulated_6axis', '/rec', time_scale=4.0, record=path)
    try:
        summary = run_program(n.client, log=lambda *_: None)
        final = n.ok('getFeedbackPosCartesian').pos
    finally:
        n.close()  # finalises the bag
    t1 = time.time_ns()
    return (path, dict(n.node.published), summary, final, (t0, t1), n.node.recorder.bag.stats(),
            dict(n.node.recorder.topics))


def test_anyreader_reads_every_message_and_counts_match(recorded):
    from rosbags.highlevel import AnyReader
    path, published, summary, _, (t0, t1), stats, topics = recorded
    assert summary['failures'] == []
    assert stats.dropped == 0
    counts = {}
    with AnyReader([__import__('pathlib').Path(path)]) as reader:
        for conn, stamp, raw in reader.messages():
            reader.deserialize(raw, conn.msgtype)
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
            assert t0 <= stamp <= t1
    # The namespace's topics, and the absolute TF topics and /diagnostics.
    assert {k: topics[k] for k in ('joint_states', 'tcp_pose', 'status', 'act_calls',
                                   'robot_description')} == {
        k: f'/rec/{k}' for k in ('joint_states', 'tcp_pose', 'status', 'act_calls',
                                 'robot_description')}
    assert (topics['tf'], topics['tf_static'], topics['diagnostics']) == \
        ('/tf', '/tf_static', '/diagnostics')
    assert counts == {topics[k]: v for k, v in published.items()}
    # The program's calls, the final getFeedbackPosCartesian, and the client's getState probes.
    assert counts['/rec/act_calls'] >= summary['calls'] + 1


def test_mcap_reader_validates_summary_indexes_statistics(recorded):
    from mcap.reader import make_reader
    path, published, *_ = recorded
    with open(path, 'rb') as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.statistics.message_count == sum(published.values())
        assert summary.chunk_indexes and all(ci.compression in ('zstd', 'lz4')
                                             for ci in summary.chunk_indexes)
        assert reader.get_header().profile == 'ros2'
        n = sum(1 for _ in reader.iter_messages())
        assert n == sum(published.values())
        channels = summary.channels.values()
        assert all(c.message_encoding == 'cdr' and 'offered_qos_profiles' in c.metadata
                   for c in channels)
        assert all(s.encoding == 'ros2msg' for s in summary.schemas.values())
        assert any(m.name == 'rosbag2' for m in reader.iter_metadata())


def test_command_log_holds_requests_and_answers(recorded):
    from act_interface.tools.rerun import recorded_calls
    path, *_ = recorded
    calls = recorded_calls(path)
    ops = [log.operation for _, log in calls if log.operation != 'getState']
    assert ops[0] == 'getManipInfo' and 'moveCircularCartesianAbs' in ops
    kinds = {log.kind for _, log in calls}
    assert kinds == {'service', 'action'}
    assert all(log.request_text and log.response_text for _, log in calls)


def test_rerun_against_a_fresh_node_gives_the_same_answers(recorded):
    from act_interface.tools.rerun import rerun_bag
    path, _, _, final, *_ = recorded
    n = NodeUnderTest('articulated_6axis', '/rerun', time_scale=4.0)
    try:
        report = rerun_bag(path, '/rerun', rate=4.0, client=n.client)
    finally:
        n.close()
    assert not report['no_node']
    assert report['differences'] == []
    p_rec, R_rec = pose_of(final)
    p, R = pose_of(report['final_pose'])
    assert np.linalg.norm(p - p_rec) < 0.5 and np.allclose(R, R_rec, atol=1e-3)


def test_kill_9_while_recording_keeps_everything_before_the_last_chunk(tmp_path):
    import rclpy
    from sensor_msgs.msg import JointState

    from act_interface.ros.client import ActClient
    path = str(tmp_path / 'killed.mcap')
    proc = subprocess.Popen([sys.executable, '-m', 'act_interface.ros.main', '--ros-args',
                             '-r', '__ns:=/k9', '-p', 'robot:=scara_4axis',
                             '-p', f'record:={path}'], cwd=REPO)
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    client = ActClient('/k9', node_name='k9_client', context=ctx)
    received = []
    client.node.create_subscription(JointState, '/k9/joint_states',
                                    lambda m: received.append(m.header.stamp), 1000)
    try:
        assert client.wait_for_node(timeout=START_S)
        client.call('servoON', timeout=WAIT_S)
        client.call('setSpeedJoint', spd_ratio=50, timeout=WAIT_S)
        client.call('movePTPJointRel', joint_points=[30.0, 30.0, -20.0, 45.0], timeout=WAIT_S)

        def on_disk():  # joint_states received here and in closed chunks of the bag
            stamps = [m.log_time_ns for m in bag.read_messages(path, topics=['/k9/joint_states'])]
            # enough closed chunks to measure their spacing (the first closes early: it
            # holds the start's latched messages)
            return (len(received) >= 100 and len(stamps) >= 100
                    and len(_chunk_start_times_ns(path)) >= 6)
        wait_until(on_disk, what='100 joint_states received and 6 chunks in the bag',
                   poll=0.1)
    finally:
        t_kill = time.time_ns()
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        client.close()
        rclpy.try_shutdown(context=ctx)
    inf = bag.info(path)
    assert not inf['complete'] and inf['messages'] > 0
    stamps = [m.log_time_ns for m in bag.read_messages(path, topics=['/k9/joint_states'])]
    assert stamps, inf
    last = max(stamps)
    got = {s.sec * 1_000_000_000 + s.nanosec for s in received}
    in_bag = set(stamps)
    before = [s for s in got if s <= last]
    assert before and all(s in in_bag for s in before)
    # The node records with the default chunk interval (BagRecorder's 0.25 s of its clock:
    # test_recorder.py holds when a chunk closes and that kill -9 keeps every closed one);
    # the spacing of the chunks and the loss in wall-clock time depend on the machine's load
    # (0.26-0.27 s seen quiet, up to 0.33 s with both cores loaded): printed, not asserted.
    import inspect

    from act_interface.recording import BagRecorder
    assert inspect.signature(BagRecorder).parameters['chunk_interval_s'].default == 0.25
    starts = _chunk_start_times_ns(path)
    spacing = np.diff(starts) / 1e9
    assert len(spacing) >= 4 and np.all(spacing > 0), spacing
    gap_s = (t_kill - max(m.log_time_ns for m in bag.read_messages(path))) / 1e9
    print(f'kill -9: chunks every {np.median(spacing):.3f} s, last message {gap_s:.3f} s '
          f'before the kill')
    assert gap_s >= 0.0, gap_s


def _chunk_start_times_ns(path) -> list[int]:
    """message_start_time of every complete chunk of a (possibly truncated) MCAP file."""
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader
    starts = []
    with open(path, 'rb') as f:
        try:
            for rec in StreamReader(f, emit_chunks=True).records:
                if isinstance(rec, Chunk) and rec.message_start_time:
                    starts.append(rec.message_start_time)
        except Exception:  # noqa: BLE001 (the file ends in the middle of a record)
            pass
    return starts
