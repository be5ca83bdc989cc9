"""Clean shutdown, always: the demo and act_node as processes, their logs read afterwards.

- the demo's normal run: exit code 0, no ERROR / Traceback line (its output holds the node's,
  which inherits its stderr), the bag finalised;
- act_node on SIGTERM mid-motion: exit code 0, the goal in flight answered (aborted, with the
  reason), clean stderr, the bag finalised;
- the demo on SIGTERM mid-motion: it stops the node (one signal), exit code 128 + 15, clean
  output, the bag finalised, no node left behind;
- a second signal during act_node's shutdown: exit at once (130), the bag still readable.
"""

import os
import pathlib
import re
import signal
import subprocess
import sys

import pytest
import rclpy
from ros_helpers import START_S, WAIT_S, wait_until

from act_interface.codes import MOVING
from act_interface.recording import bag
from act_interface.ros.client import ActClient
from act_interface.ros.main import FORCED_EXIT
from act_interface_msgs.msg import ReturnId, Status

pytestmark = pytest.mark.ros
REPO = pathlib.Path(__file__).resolve().parents[1]
#: What a clean log never holds (the once-seen "control loop fault: RCLError(... context is
#: invalid)" and "Failed to publish log message to rosout" included).
# (the last: the EventsExecutor's warning when many timers share one clock, once printed 7
# times at every start: the action servers' expiry timers)
BAD = ('ERROR', 'Traceback', 'Failed to publish', 'exception was never retrieved',
       'number of timers associated with this clock')


def _bad_lines(text: str) -> list[str]:
    return [ln for ln in text.splitlines() if any(b in ln for b in BAD)]


def _node_processes(namespace: str) -> list[int]:
    """Pids of act_node processes started with this namespace (read from /proc)."""
    pids = []
    for d in pathlib.Path('/proc').iterdir():
        if not d.name.isdigit():
            continue
        try:
            cmd = (d / 'cmdline').read_bytes().split(b'\0')
        except OSError:
            continue
        if b'act_interface.ros.main' in cmd and f'__ns:={namespace}'.encode() in cmd:
            pids.append(int(d.name))
    return pids


def _start_node(namespace, bag_path, log_path):
    log = open(log_path, 'w')
    proc = subprocess.Popen([sys.executable, '-m', 'act_interface.ros.main', '--ros-args',
                             '-r', f'__ns:={namespace}', '-p', 'robot:=articulated_6axis',
                             '-p', f'record:={bag_path}'],
                            cwd=REPO, stdout=log, stderr=subprocess.STDOUT)
    log.close()
    return proc


class _Client:
    """An ActClient in a context of its own, and the node's status as it arrives."""

    def __init__(self, namespace, name, domain_id=None):
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain_id)
        self.client = ActClient(namespace, node_name=name, context=self.ctx)
        self.states = []
        self.client.node.create_subscription(Status, f'{namespace}/status',
                                             lambda m: self.states.append(m.state), 10)

    def close(self):
        self.client.close()
        rclpy.try_shutdown(context=self.ctx)


def _start_long_motion(c: ActClient):
    """A slow joint motion through its action; returns the goal handle once it moves."""
    assert c.wait_for_node(timeout=START_S)
    assert c.call('servoON', timeout=WAIT_S).return_id.id == ReturnId.OK
    assert c.call('setSpeedJoint', spd_ratio=5, timeout=WAIT_S).return_id.id == ReturnId.OK
    gh = c.send_motion('movePTPJointAbs', joint_points=[90.0, 0, 0, 0, 90, 0], timeout=WAIT_S)
    assert gh.accepted
    wait_until(lambda: c.call('getState', timeout=WAIT_S).state & MOVING, what='moving')
    return gh


def test_demo_normal_run_has_clean_logs(tmp_path):
    path = tmp_path / 'demo.mcap'
    r = subprocess.run([sys.executable, '-m', 'act_interface.tools.demo', '--record', str(path),
                        '--namespace', '/sd_demo'], cwd=REPO, capture_output=True, text=True,
                       timeout=10 * WAIT_S)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out[-3000:]
    assert _bad_lines(out) == [], out[-3000:]
    assert 'ACT interface up' in out  # the node's log is in there too
    inf = bag.info(path)
    assert inf['complete'] and not inf['truncated']


def test_node_sigterm_mid_motion_answers_the_goal_and_logs_clean(tmp_path):
    path, log = tmp_path / 'term.mcap', tmp_path / 'node.log'
    proc = _start_node('/sd_term', path, log)
    c = _Client('/sd_term', 'sd_term_client')
    try:
        gh = _start_long_motion(c.client)
        proc.send_signal(signal.SIGTERM)
        # The goal in flight is answered, not left hanging: aborted, with the reason.
        res = c.client.result(gh, WAIT_S).result
        assert res.return_id.id == ReturnId.NG and 'shutting down' in res.return_id.comment
        assert proc.wait(timeout=WAIT_S) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        c.close()
    text = log.read_text()
    assert 'ACT interface up' in text
    assert _bad_lines(text) == [], text[-3000:]
    inf = bag.info(path)
    assert inf['complete'] and not inf['truncated']
    calls = [m for m in bag.read_messages(path) if m.topic == '/sd_term/act_calls']
    assert len(calls) >= 4  # getState probes, servoON, setSpeedJoint, the aborted goal


def test_demo_sigterm_mid_motion_stops_the_node_and_logs_clean(tmp_path):
    path, log = tmp_path / 'demo_term.mcap', tmp_path / 'demo.log'
    with open(log, 'w') as f:
        demo = subprocess.Popen([sys.executable, '-u', '-m', 'act_interface.tools.demo',
                                 '--record', str(path), '--namespace', '/sd_dterm'], cwd=REPO,
                                stdout=f, stderr=subprocess.STDOUT)
    # The demo claims a ROS domain of its own and prints it: watch its node there.
    line = wait_until(lambda: re.search(r'domain (\d+)', log.read_text()), START_S,
                      'the demo started')
    c = _Client('/sd_dterm', 'sd_dterm_watch', domain_id=int(line.group(1)))
    try:
        # Mid-motion: the status topic says a motion runs (the demo's first moves).
        wait_until(lambda: any(st & MOVING for st in c.states) or demo.poll() is not None,
                   START_S, 'the demo moving the arm')
        assert demo.poll() is None, log.read_text()[-3000:]
        demo.send_signal(signal.SIGTERM)
        rc = demo.wait(timeout=WAIT_S)
    finally:
        if demo.poll() is None:
            demo.kill()
            demo.wait()
        c.close()
    text = log.read_text()
    assert rc == 128 + signal.SIGTERM, text[-3000:]
    assert 'interrupted by SIGTERM' in text
    assert _bad_lines(text) == [], text[-3000:]
    assert _node_processes('/sd_dterm') == []
    inf = bag.info(path)
    assert inf['complete'] and not inf['truncated']


def test_second_signal_during_shutdown_exits_at_once_bag_readable(tmp_path):
    path, log = tmp_path / 'forced.mcap', tmp_path / 'node.log'
    proc = _start_node('/sd_force', path, log)
    c = _Client('/sd_force', 'sd_force_client')
    try:
        _start_long_motion(c.client)
        def in_closed_chunks():   # the run's joint_states and the calls before the motion
            if not os.path.exists(path) or bag.info(path)['messages'] <= 50:
                return False
            return any(True for _ in bag.read_messages(path, topics=['/sd_force/act_calls']))
        wait_until(in_closed_chunks, what='joint_states and act_calls in closed chunks',
                   poll=0.1)
        proc.send_signal(signal.SIGTERM)
        proc.send_signal(signal.SIGINT)  # another signal number: not merged with the first
        assert proc.wait(timeout=WAIT_S) == FORCED_EXIT
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        c.close()
    assert 'Traceback' not in log.read_text()
    # Not corrupted: every complete chunk reads back, in order, each message whole.
    results = []
    msgs = list(bag.read_messages(path, report=results.append))
    assert len(msgs) > 50
    topics = {m.topic for m in msgs}
    assert '/sd_force/joint_states' in topics and '/sd_force/act_calls' in topics
    js = [m for m in msgs if m.topic == '/sd_force/joint_states']
    assert [m.sequence for m in js] == list(range(len(js)))
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState
    assert all(len(deserialize_message(m.data, JointState).position) == 7 for m in js)
    assert bag.info(path)['messages'] == len(msgs)
