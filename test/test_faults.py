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

from act_interface_msgs.msg import ReturnId

pytestmark = pytest.mark.ros
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope='module')
def arm(tmp_path_factory):
    path = str(tmp_path_factory.mktemp('faults') / 'faults.mcap')
    n = NodeUnderTest('articulated_6axis', '/faults', time_scale=4.0, record=path)
    n.bag_path = path
    yield n
    n.close()


def _estop_publisher(a):
    """A publisher on the node's emergency_stop input, matched before its first message."""
    pub = a.client.node.create_publisher(Bool, '/faults/emergency_stop', 10)
    wait_until(lambda: pub.get_subscription_count() >= 1, what='the node subscribed to e-stop')
    return pub


def test_collision_with_the_floor_alarms_stops_and_recovers(a):
    a.ok('setSpeedJoint', spd_ratio=30)
    res = a.client.move('movePTPJointAbs', joint_points=[0, 105, 60, 0, 0, 0])
    # The motion ends in the floor: aborted by the collision alarm, with the cause named.
    assert res.return_id.id == ReturnId.NG and 'collision' in res.return_id.comment
    alarms = a.ok('getActiveAlarm').alarms
    assert [al.code for al in alarms] == [0x401] and 'floor' in alarms[0].description
    st = a.ok('getState').state
    assert st & 0x04 and not st & 0x02
    q = a.joints()
    a.wait_sim(1.2)
    np.testing.assert_allclose(a.joints(), q, atol=0.1)  # it stays where it stopped (on the floor)
    code, comment = a.code('movePTPJointAbs', joint_points=[0, 0, 0, 0, 90, 0])
    assert code == ReturnId.STATUS_ERR and '0x401' in comment
    a.ok('clearAlarms')  # the collision is over; the arm may move away
    a.ok('movePTPJointAbs', joint_points=[0, 0, 0, 0, 90, 0])
    a.wait_idle()
    assert list(a.ok('getActiveAlarm').alarms) == []
    np.testing.assert_allclose(a.joints(), [0, 0, 0, 0, 90, 0], atol=0.01)


def test_emergency_stop_mid_motion(a):
    a.ok('setSpeedJoint', spd_ratio=10)
    a.ok('movePTPJointAbs', joint_points=[60, 0, 0, 0, 90, 0])
    a.ok('movePTPJointAbs', joint_points=[-60, 0, 0, 0, 90, 0])
    pub = _estop_publisher(a)
    a.wait_progress(0.05)
    pub.publish(Bool(data=True))
    a.wait_state(lambda st: st & 0x04, 'alarm bit 0x04')
    a.wait_sim(0.8)
    st = a.ok('getState').state
    assert st & 0x04 and not st & 0x01 and not st & 0x02
    assert [al.code for al in a.ok('getActiveAlarm').alarms] == [0x1]
    q = a.joints()
    a.wait_sim(1.2)
    np.testing.assert_allclose(a.joints(), q, atol=0.01)  # brakes hold
    assert a.node.core.executor.queue_length == 0
    assert a.code('servoON')[0] == ReturnId.STATUS_ERR
    pub.publish(Bool(data=False))
    wait_until(lambda: not a.node.core.estop_input, what='the e-stop released')
    a.ok('clearAlarms')
    a.ok('servoON')
    a.client.node.destroy_publisher(pub)


def test_servo_off_mid_motion_aborts_the_action(a):
    a.ok('setSpeedJoint', spd_ratio=10)
    gh = a.client.send_motion('movePTPJointAbs', joint_points=[80, 0, 0, 0, 90, 0])
    a.wait_progress(0.05)
    a.ok('servoOFF')
    res = a.client.result(gh, WAIT_S)
    assert res.result.return_id.id == ReturnId.NG and 'servoOFF' in res.result.return_id.comment
    assert a.ok('getState').state == 0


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


def test_client_that_disappears_mid_action(a):
    a.ok('setSpeedJoint', spd_ratio=20)
    proc = subprocess.Popen([sys.executable, '-c', CLIENT.format(repo=REPO, start_s=START_S)],
                            stdout=subprocess.PIPE, text=True, cwd=REPO)
    try:
        line = proc.stdout.readline()
        assert line.strip() == 'SENT True'
        a.wait_state(lambda st: st & 0x02, 'the motion under way')
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    # The motion goes on to its end; the node keeps answering.
    a.wait_idle()
    np.testing.assert_allclose(a.joints(), [70, 0, 0, 0, 90, 0], atol=0.01)
    assert a.ok('getState').state == 0x01


def test_the_bag_keeps_everything_up_to_the_faults(arm):
    """After the faults above the recording is still intact and readable."""
    from act_interface.recording import bag

    def calls():  # on disk once the recorder closed the chunk (at least every 0.25 s)
        return [m for m in bag.read_messages(arm.bag_path) if m.topic == '/faults/act_calls']
    wait_until(lambda: len(calls()) > 20, what=lambda: f'act_calls in the bag ({len(calls())})',
               poll=0.1)
    assert len(calls()) > 20
