"""Faults end in defined states: collision, emergency stop and servo off mid-motion, a client
that disappears mid-action.  (The node killed while recording: test_node_recording.py.)"""

import os
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from ros_helpers import START_S, WAIT_S, NodeUnderTest, wait_until
from std_msgs.msg import Bool

from act_interface.errors import STATUS_ERR
from act_interface_msgs.msg import ReturnId

pytestmark = pytest.mark.ros
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope='module')
def arm(tmp_path_factory):
    path = str(tmp_path_factory.mktemp('faults') / 'faults.mcap')
    # the planning-time collision check off: these tests drive the arm into the floor to see
    # the simulation's runtime alarm 0x401 (the second line of defence)
    n = NodeUnderTest('articulated_6axis', '/faults', time_scale=4.0, record=path,
                      collision_check=False)
    n.bag_path = path
    yield n
    n.close()


def _estop_publisher(node_under_test):
    """A publisher on the node's emergency_stop input, matched before its first message."""
    pub = node_under_test.client.node.create_publisher(Bool, '/faults/emergency_stop', 10)
    wait_until(lambda: pub.get_subscription_count() >= 1, what='the node subscribed to e-stop')
    return pub


def test_collision_with_the_floor_alarms_stops_and_recovers(fresh_arm):
    fresh_arm.ok('setSpeedJoint', spd_ratio=30)
    res = fresh_arm.client.move('movePTPJointAbs', joint_points=[0, 105, 60, 0, 0, 0])
    # The motion ends in the floor: aborted by the collision alarm, with the cause named.
    assert res.return_id.id == ReturnId.NG and 'collision' in res.return_id.comment
    alarms = fresh_arm.ok('getActiveAlarm').alarms
    assert [al.code for al in alarms] == [0x401] and 'floor' in alarms[0].description
    st = fresh_arm.ok('getState').state
    assert st & 0x04 and not st & 0x02
    # The abort is answered at the alarm (within a millisecond or two since the goals end by
    # callback); the arm, blocked mid-motion, comes to rest within ~40 ms of simulated time
    # (0.48 deg of travel): look after 0.2 s of simulated time, whatever the machine's load.
    fresh_arm.wait_sim(0.2)
    q = fresh_arm.joints()
    fresh_arm.wait_sim(1.2)
    # it stays where it stopped (on the floor)
    np.testing.assert_allclose(fresh_arm.joints(), q, atol=0.1)
    code, comment = fresh_arm.code('movePTPJointAbs', joint_points=[0, 0, 0, 0, 90, 0])
    assert code == ReturnId.STATUS_ERR and '0x401' in comment
    fresh_arm.ok('clearAlarms')  # the collision is over; the arm may move away
    fresh_arm.ok('movePTPJointAbs', joint_points=[0, 0, 0, 0, 90, 0])
    fresh_arm.wait_idle()
    assert list(fresh_arm.ok('getActiveAlarm').alarms) == []
    np.testing.assert_allclose(fresh_arm.joints(), [0, 0, 0, 0, 90, 0], atol=0.01)


def test_emergency_stop_mid_motion(fresh_arm):
    fresh_arm.ok('setSpeedJoint', spd_ratio=10)
    fresh_arm.ok('movePTPJointAbs', joint_points=[60, 0, 0, 0, 90, 0])
    fresh_arm.ok('movePTPJointAbs', joint_points=[-60, 0, 0, 0, 90, 0])
    pub = _estop_publisher(fresh_arm)
    fresh_arm.wait_progress(0.05)
    pub.publish(Bool(data=True))
    fresh_arm.wait_state(lambda st: st & 0x04, 'alarm bit 0x04')
    fresh_arm.wait_sim(0.8)
    st = fresh_arm.ok('getState').state
    assert st & 0x04 and not st & 0x01 and not st & 0x02
    assert [al.code for al in fresh_arm.ok('getActiveAlarm').alarms] == [0x1]
    q = fresh_arm.joints()
    fresh_arm.wait_sim(1.2)
    np.testing.assert_allclose(fresh_arm.joints(), q, atol=0.01)  # brakes hold
    assert fresh_arm.node.core.executor.queue_length == 0
    assert fresh_arm.code('servoON')[0] == ReturnId.STATUS_ERR
    pub.publish(Bool(data=False))
    wait_until(lambda: not fresh_arm.node.core.estop_input, what='the e-stop released')
    fresh_arm.ok('clearAlarms')
    fresh_arm.ok('servoON')
    # pub stays until the client closes (destroying it while the client spins races in rclpy)


def test_servo_off_mid_motion_aborts_the_action(fresh_arm):
    fresh_arm.ok('setSpeedJoint', spd_ratio=10)
    gh = fresh_arm.client.send_motion('movePTPJointAbs', joint_points=[80, 0, 0, 0, 90, 0])
    fresh_arm.wait_progress(0.05)
    fresh_arm.ok('servoOFF')
    res = fresh_arm.client.result(gh, WAIT_S)
    assert res.result.return_id.id == ReturnId.NG and 'servoOFF' in res.result.return_id.comment
    assert fresh_arm.ok('getState').state == 0


CLIENT = textwrap.dedent('''
    import sys, time
    sys.path.insert(0, {repo!r})
    from act_interface.ros import env as ros_env
    ros_env.configure()
    import rclpy
    rclpy.init()
    from act_interface.ros.client import ActClient
    c = ActClient('/faults', node_name='doomed_client')
    c.wait_for_node({start_s})
    gh = c.send_motion('movePTPJointAbs', joint_points=[70.0, 0, 0, 0, 90, 0], timeout={start_s})
    print('SENT', gh.accepted, flush=True)
    time.sleep(60)
''')


def test_client_that_disappears_mid_action(fresh_arm):
    fresh_arm.ok('setSpeedJoint', spd_ratio=20)
    proc = subprocess.Popen([sys.executable, '-c', CLIENT.format(repo=REPO, start_s=START_S)],
                            stdout=subprocess.PIPE, text=True, cwd=REPO)
    try:
        line = proc.stdout.readline()
        assert line.strip() == 'SENT True'
        fresh_arm.wait_state(lambda st: st & 0x02, 'the motion under way')
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    # The motion goes on to its end; the node keeps answering.
    fresh_arm.wait_idle()
    np.testing.assert_allclose(fresh_arm.joints(), [70, 0, 0, 0, 90, 0], atol=0.01)
    assert fresh_arm.ok('getState').state == 0x01


def test_the_bag_keeps_everything_up_to_the_faults(arm):
    """After the faults above the recording is still intact and readable."""
    from act_interface.recording import bag

    def calls():  # on disk once the recorder closed the chunk (at least every 0.25 s)
        return [m for m in bag.read_messages(arm.bag_path) if m.topic == '/faults/act_calls']
    wait_until(lambda: len(calls()) > 20, what=lambda: f'act_calls in the bag ({len(calls())})',
               poll=0.1)
    assert len(calls()) > 20


# --- the disk fills up while recording ------------------------------------------------------

DISK_BYTES = 512 * 1024  # the bag's room: full after a few seconds of the 6-axis arm's topics


def _mount_small_disk(where) -> str:
    """Mount a tmpfs of DISK_BYTES at ``where``; '' on success, else why not."""
    os.makedirs(where, exist_ok=True)
    try:
        r = subprocess.run(['mount', '-t', 'tmpfs', '-o', f'size={DISK_BYTES}', 'tmpfs',
                            str(where)], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f'mount: {exc}'
    return '' if r.returncode == 0 else f'mount -t tmpfs: {r.stderr.strip() or r.returncode}'


def _limit_file_size():
    """In the node's process: files may not grow past DISK_BYTES (EFBIG; Python ignores
    SIGXFSZ), the same failure of os.write as a full disk."""
    import resource
    resource.setrlimit(resource.RLIMIT_FSIZE, (DISK_BYTES, DISK_BYTES))


@pytest.fixture(params=['tmpfs', 'file_size_limit'])
def full_disk(request, tmp_path):
    """(bag path, preexec_fn for the node, the error expected): a bag that cannot grow."""
    if request.param == 'tmpfs':
        disk = tmp_path / 'disk'
        why = _mount_small_disk(disk)
        if why:
            pytest.skip(f'cannot mount a small tmpfs here ({why}); the file_size_limit case '
                        f'covers the same failure')
        yield str(disk / 'full.mcap'), None, 'No space left on device'
        # The node is gone by now (the test stops it): nothing holds the mount.
        if subprocess.run(['umount', str(disk)], capture_output=True).returncode != 0:
            subprocess.run(['umount', '-l', str(disk)], capture_output=True)
    else:
        yield str(tmp_path / 'limited.mcap'), _limit_file_size, 'File too large'


def test_disk_full_while_recording_node_goes_on_and_reports_it(full_disk, tmp_path):
    import rclpy

    from act_interface.codes import ALARM_RECORDER_FAULT
    from act_interface.recording import bag
    from act_interface.ros.client import ActClient
    from act_interface_msgs.msg import Status
    path, preexec, expected = full_disk
    log_path = tmp_path / 'node.log'
    with open(log_path, 'w') as log:
        proc = subprocess.Popen([sys.executable, '-m', 'act_interface.ros.main', '--ros-args',
                                 '-r', '__ns:=/full', '-p', 'robot:=articulated_6axis',
                                 '-p', 'time_scale:=4.0', '-p', f'record:={path}'],
                                cwd=REPO, stdout=log, stderr=subprocess.STDOUT,
                                preexec_fn=preexec)
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    c = ActClient('/full', node_name='full_client', context=ctx)
    status = []
    c.node.create_subscription(Status, '/full/status', status.append, 10)

    def recorder_alarm():
        return next((al for m in status[-3:] for al in m.alarms
                     if al.code == ALARM_RECORDER_FAULT), None)
    try:
        assert c.wait_for_node(timeout=START_S)
        assert c.call('servoON', timeout=WAIT_S).return_id.id == ReturnId.OK
        assert c.call('setSpeedJoint', spd_ratio=100, timeout=WAIT_S).return_id.id == ReturnId.OK
        targets = ([30.0, 10.0, 10.0, 0.0, 60.0, 0.0], [-30.0, 0.0, 0.0, 0.0, 90.0, 0.0])
        moves = 0
        while recorder_alarm() is None:  # moving (the bag grows) until the disk is full
            assert proc.poll() is None, log_path.read_text()[-3000:]
            assert moves < 200, 'the recording never failed'
            res = c.move('movePTPJointAbs', joint_points=targets[moves % 2], timeout=2 * WAIT_S)
            assert res.return_id.id == ReturnId.OK, res.return_id.comment
            moves += 1
        alarm = recorder_alarm()
        assert expected in alarm.description and alarm.type == 1  # a WARNING
        failed_at = os.path.getsize(path)
        # The node goes on: it answers, moves exactly, and the arm is not alarmed.
        st = c.call('getState', timeout=WAIT_S).state
        assert not st & 0x04 and st & 0x01, hex(st)
        assert list(c.call('getActiveAlarm', timeout=WAIT_S).alarms) == []
        for target in targets:
            res = c.move('movePTPJointAbs', joint_points=target, timeout=2 * WAIT_S)
            assert res.return_id.id == ReturnId.OK, res.return_id.comment
            pos = c.call('getFeedbackPosJoint', timeout=WAIT_S).pos[:6]
            np.testing.assert_allclose(pos, target, atol=0.01)
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=WAIT_S) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        c.close()
        rclpy.try_shutdown(context=ctx)
    text = log_path.read_text()
    assert 'Traceback' not in text and 'recording to' in text and expected in text, text[-3000:]
    # The bag up to the failure stays readable: whole messages, in order, on every topic.
    msgs = list(bag.read_messages(path))
    by_topic = {}
    for m in msgs:
        by_topic.setdefault(m.topic, []).append(m.sequence)
    assert set(by_topic) == ({f'/full/{t}' for t in ('joint_states', 'status', 'tcp_pose',
                                                      'act_calls', 'robot_description')}
                             | {'/tf', '/tf_static', '/diagnostics'})
    assert all(seq == list(range(len(seq))) for seq in by_topic.values())
    assert bag.info(path)['messages'] == len(msgs)
    print(f'\ndisk full ({full_disk[2]}): recording failed at {failed_at} B after {moves} '
          f'moves; {len(msgs)} messages readable afterwards; the node answered and moved on, '
          f'exit code 0')


# --- requests undone before the control cycle applied them (core races, reported) ----------

def _core(robot='articulated_6axis'):
    from act_interface.core import ActCore
    from act_interface.robot import load_config
    from act_interface.sim import Simulation
    cfg = load_config(robot)
    sim = Simulation(cfg)
    return ActCore(cfg, sim), sim


def test_estop_pressed_and_released_within_one_cycle_leaves_no_alarm():
    core, sim = _core()
    try:
        assert core.call('servoON')[0] == 0
        for _ in range(3):
            core.step()
        core.emergency_stop()
        core.release_estop()  # before any control cycle ran
        for _ in range(3):
            core.step()
        assert core.call('clearAlarms')[0] == 0
        assert core.call('servoON')[0] == 0
        for _ in range(3):
            snap = core.step()
        assert snap.alarms == [] and snap.state & 0x01, (hex(snap.state), snap.alarms)
    finally:
        sim.close()


def test_servo_on_refused_while_the_arm_brakes_then_no_alarm():
    """servoOFF then servoON within one control cycle during a fast joint motion: the motors
    would take over at a position the braking arm coasts past (tracking error): servoON is
    refused, with the reason, until the arm stands still; then it works, with no alarm."""
    core, sim = _core()
    try:
        assert core.call('servoON')[0] == 0
        assert core.call('setSpeedJoint', spd_ratio=100)[0] == 0
        for _ in range(5):
            core.step()
        assert core.call('movePTPJointAbs', joint_points=[40, 30, -30, 40, 60, 40])[0] == 0
        for _ in range(47):  # well into the motion, near its top speed
            core.step()
        assert core.call('servoOFF')[0] == 0
        code, comment, _ = core.call('servoON')  # before the next control cycle
        assert code == STATUS_ERR and 'still braking' in comment, comment
        for _ in range(300):   # 1.2 s: braked and held
            snap = core.step()
        assert core.call('servoON')[0] == 0
        for _ in range(50):
            snap = core.step()
        assert snap.alarms == [] and snap.state & 0x01, snap.alarms
    finally:
        sim.close()
