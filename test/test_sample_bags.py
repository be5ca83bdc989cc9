"""The sample bags in bags/samples re-read by independent readers."""

import pathlib

import pytest

from act_interface.recording import bag

SAMPLES = sorted((pathlib.Path(__file__).resolve().parents[1] / 'bags' / 'samples').glob('*.mcap'))


def test_there_are_samples():
    assert len(SAMPLES) >= 2
    for p in SAMPLES:
        assert p.stat().st_size < 5_000_000


@pytest.mark.parametrize('path', SAMPLES, ids=lambda p: p.name)
def test_sample_reads_with_rosbags_and_mcap(path):
    from mcap.reader import make_reader
    from rosbags.highlevel import AnyReader
    counts = {}
    with AnyReader([path]) as reader:
        for conn, _, raw in reader.messages():
            reader.deserialize(raw, conn.msgtype)
            counts[conn.msgtype] = counts.get(conn.msgtype, 0) + 1
    # The node's topics and its part of the ROS graph: the robot model (one latched
    # message), TF (static and moving) and diagnostics (1 Hz).
    assert set(counts) == {'sensor_msgs/msg/JointState', 'geometry_msgs/msg/PoseStamped',
                           'act_interface_msgs/msg/Status', 'act_interface_msgs/msg/CommandLog',
                           'std_msgs/msg/String', 'tf2_msgs/msg/TFMessage',
                           'diagnostic_msgs/msg/DiagnosticArray'}
    assert counts['std_msgs/msg/String'] == 1
    assert counts['diagnostic_msgs/msg/DiagnosticArray'] >= 3
    assert all(counts[t] > 10 for t in ('sensor_msgs/msg/JointState', 'tf2_msgs/msg/TFMessage',
                                        'geometry_msgs/msg/PoseStamped',
                                        'act_interface_msgs/msg/Status',
                                        'act_interface_msgs/msg/CommandLog'))
    with open(path, 'rb') as f:
        summary = make_reader(f).get_summary()
    assert summary.statistics.message_count == sum(counts.values())
    inf = bag.info(path)
    assert inf['complete'] and inf['ros_distro'] == 'jazzy' and inf['compression'] == 'zstd'


@pytest.mark.parametrize('path', SAMPLES, ids=lambda p: p.name)
def test_sample_command_log_is_a_complete_program(path):
    from act_interface.tools.rerun import recorded_calls
    calls = [log for _, log in recorded_calls(path)]
    ops = {log.operation for log in calls}
    assert {'servoON', 'goHome', 'movePTPCartesianAbs', 'moveLinearCartesianAbs',
            'moveCircularCartesianAbs', 'moveCircularCartesianRel', 'closeGripper',
            'openGripper', 'moveGripper'} <= ops
    assert all(log.return_id.id == 0 for log in calls), [
        (log.operation, log.return_id.comment) for log in calls if log.return_id.id]
