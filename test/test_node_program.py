"""A scripted program on the 6-axis arm, two arms side by side, the per-kind table through ROS."""

import math
import threading
import time

import numpy as np
import pytest
from ros_helpers import START_S, WAIT_S, NodeUnderTest, carpos, rpy_deg, wait_until
from sensor_msgs.msg import JointState

from act_interface.robot import available_configs
from act_interface.tools.demo import run_program
from act_interface_msgs.msg import ReturnId

pytestmark = pytest.mark.ros
# README (Benchmarks, row 4): final position error below 1e-4 mm, joints within 1e-4 deg | mm,
# once the servo has settled after the motion (the tracking lag at its end is up to 0.004 mm)
FINAL = 1e-4


def settle_on(read, target, tol=FINAL, timeout_s=10.0):
    """Read until the value is within ``tol`` of ``target`` (or time is up); the last error."""
    t_end = time.monotonic() + timeout_s
    while True:
        err = float(np.max(np.abs(np.asarray(read()) - np.asarray(target))))
        if err < tol or time.monotonic() > t_end:
            return err
        time.sleep(0.01)


def steady(read, tol=1e-6, timeout_s=10.0):
    """The value once two readings 20 ms apart differ by less than ``tol`` (servo settled)."""
    t_end = time.monotonic() + timeout_s
    last = np.asarray(read())
    while True:
        time.sleep(0.02)
        now = np.asarray(read())
        if np.max(np.abs(now - last)) < tol or time.monotonic() > t_end:
            return now
        last = now


# Where the demo places the part (LAYOUTS['default'] of act_interface/tools/demo.py), mm
PLACE_MM = np.array([360.0, 150.0, 315.0])
PLACE_TOL_MM = 0.5


def test_demo_program_ends_where_it_should():
    from act_interface.tools.demo import LAYOUTS
    n = NodeUnderTest('articulated_6axis', '/prog', time_scale=4.0,
                      objects=LAYOUTS['default']['objects'])
    try:
        states = []
        sub = n.client.node.create_subscription(JointState, '/prog/joint_states',
                                                lambda m: states.append(m), 100)
        summary = run_program(n.client, log=lambda *_: None)
        assert summary['failures'] == []
        # A real pick and place: the gripper closed on the 30 mm part (jaws 2 mm + 2 x finger),
        # which now stands on the table at the place position.
        assert 25.0 < 2.0 + 2.0 * summary['gripper_closed_at_mm'] < 31.0
        # Where the part ends (seen 0.01 mm; 0.8-1.6 mm, 5 mm under load, before the friction
        # anchor stopped the creep and the fingers were geared: docs/simulation.md).
        part = n.node.sim.box_in_world('part')[:3, 3] * 1000.0
        print(f'closed at {summary["gripper_closed_at_mm"]:.3f} mm per finger; the part '
              f'placed {np.linalg.norm(part - PLACE_MM):.2f} mm from its place')
        np.testing.assert_allclose(part, PLACE_MM, atol=PLACE_TOL_MM)
        assert summary['moves'] >= 12
        assert summary['worst_pos_error_mm'] <= 0.5
        assert summary['worst_rot_error_deg'] <= 0.1
        # On joint_states (SI), the arm is back home: a message stamped after the program (by
        # the node's clock: simulated time at time_scale 4, README "Time").
        t_mark = n.node.clock.now_ns()
        wait_until(lambda: states and (states[-1].header.stamp.sec * 10**9 +
                                       states[-1].header.stamp.nanosec >= t_mark),
                   what='a joint_states message stamped after the program')
        home = np.radians(n.ok('getHome').joint_point)
        last = states[-1]
        np.testing.assert_allclose(last.position[:6], home, atol=math.radians(0.1))
        # (the subscription goes with the client in n.close(): destroying it while the
        # client's executor thread spins can kill that thread, rclpy issues 1142 and 1206)
        del sub
    finally:
        n.close()


@pytest.mark.slow
def test_demo_placement_does_not_depend_on_standstill(monkeypatch):
    """The CI failure's experiment, made deterministic: the arm stands still at least 4 s of
    simulated time before each move of the demo (a wall-clock sleep would give a time that
    depends on the load); the part still ends at its place, not carried off in the jaws
    (0.01 mm; before the friction anchor and the geared fingers 1.30 mm here against
    0.83 mm without standstill, 5.0 mm in the CI run under load)."""
    from act_interface.tools import demo
    n = NodeUnderTest('articulated_6axis', '/prog', time_scale=4.0,
                      objects=demo.LAYOUTS['default']['objects'])
    try:
        move = demo._Program.move

        def move_after_standstill(program, name, target=None, **kw):
            n.wait_sim(4.0)
            return move(program, name, target, **kw)
        monkeypatch.setattr(demo._Program, 'move', move_after_standstill)
        summary = demo.run_program(n.client, log=lambda *_: None)
        assert summary['failures'] == []
        assert 25.0 < 2.0 + 2.0 * summary['gripper_closed_at_mm'] < 31.0
        part = n.node.sim.box_in_world('part')[:3, 3] * 1000.0
        print(f'with standstill before every move, the part placed '
              f'{np.linalg.norm(part - PLACE_MM):.2f} mm from its place')
        np.testing.assert_allclose(part, PLACE_MM, atol=PLACE_TOL_MM)
    finally:
        n.close()


def test_two_arms_in_two_namespaces_at_once():
    a1 = NodeUnderTest('articulated_6axis', '/arm1', time_scale=4.0)
    a2 = NodeUnderTest('scara_4axis', '/arm2', time_scale=4.0)
    try:
        def both():  # discovery of the other arm's services takes a moment
            names = dict(a1.client.node.get_service_names_and_types())
            return names if '/arm1/servo_on' in names and '/arm2/servo_on' in names else {}
        names = wait_until(both, what='both arms in the graph')
        assert '/arm1/servo_on' in names and '/arm2/servo_on' in names
        results = {}

        def program(arm, key, target):
            arm.ok('servoON')
            arm.ok('setSpeedJoint', spd_ratio=50)
            res = arm.client.move('movePTPJointAbs', joint_points=target)
            results[key] = res.return_id.id

        t1 = threading.Thread(target=program, args=(a1, 1, [30.0, 10.0, 0.0, 0.0, 60.0, 0.0]))
        t2 = threading.Thread(target=program, args=(a2, 2, [20.0, 40.0, -50.0, 90.0]))
        t1.start(), t2.start()
        t1.join(2 * WAIT_S), t2.join(2 * WAIT_S)
        assert not t1.is_alive() and not t2.is_alive()
        assert results == {1: ReturnId.OK, 2: ReturnId.OK}
        assert settle_on(a1.joints, [30.0, 10.0, 0.0, 0.0, 60.0, 0.0]) < FINAL
        assert settle_on(a2.joints, [20.0, 40.0, -50.0, 90.0]) < FINAL
        assert a1.ok('getManipInfo').m_info.axis_num == 6
        assert a2.ok('getManipInfo').m_info.axis_num == 4
    finally:
        a1.close()
        a2.close()


@pytest.mark.parametrize('robot', available_configs())
def test_per_kind_table_through_ros(robot):
    n = NodeUnderTest(robot, '/kind', time_scale=6.0)
    try:
        n.reset()
        kind, axes = n.cfg.kind, n.cfg.axis_num
        p0, R0 = n.pose()
        for op in ('moveLinearCartesianAbs', 'moveLinearCartesianRel', 'movePTPCartesianAbs',
                   'movePTPCartesianRel'):
            cp = carpos(p0, rpy_deg(R0)) if op.endswith('Abs') else carpos((0, 0, 0))
            code, comment = n.code(op, car_point=cp)
            expected = ReturnId.NG if kind == 'cartesian' else ReturnId.OK
            assert code == expected, (op, comment)
        n.wait_idle()
        code, comment = n.code('moveCircularCartesianRel', car_point_r=carpos((10, 10, 0)),
                               car_point_t=carpos((0, 20, 0)))
        assert code == (ReturnId.NG if (kind, axes) == ('cartesian', 1) else ReturnId.OK), comment
        n.wait_idle()
        q0 = steady(n.joints)
        n.ok('movePTPJointRel', joint_points=[5.0] * axes)
        n.wait_idle()
        assert settle_on(n.joints, q0 + 5.0) < FINAL
    finally:
        n.close()


def _solve_via_ros(n, hg_target, elbow=0.0, flag=0):
    from act_interface_msgs.msg import CarPosWithElbow, HgMatrix
    n.ok('movePTPCartesianAbs', car_point=CarPosWithElbow(car_pos=HgMatrix(data=hg_target),
                                                          elbow=elbow, struct_flag=flag))
    n.wait_idle()
    return n.joints()


def _hg_rpy(p, rpy):
    from act_interface.geometry import rpy_to_matrix
    R = rpy_to_matrix(*np.radians(rpy))
    return [float(v) for v in np.hstack([R, np.reshape(p, (3, 1))]).reshape(12)]


@pytest.mark.parametrize('robot, changed', [
    ('scara_4axis', (0, 1)),           # roll and pitch ignored
    ('articulated_5axis', (0,)),       # roll ignored
])
def test_ignored_rotations_through_ros(robot, changed):
    n = NodeUnderTest(robot, '/ign', time_scale=6.0)
    try:
        n.reset()
        p0, R0 = n.pose()
        rpy = np.array(rpy_deg(R0))
        target = p0 + [15.0, -20.0, -10.0]
        qa = _solve_via_ros(n, _hg_rpy(target, rpy))
        n.ok('goHome')
        n.wait_idle()
        other = rpy.copy()
        for k in changed:
            other[k] += 17.0
        qb = _solve_via_ros(n, _hg_rpy(target, other))
        np.testing.assert_allclose(qa, qb, atol=0.02)
        assert settle_on(lambda: n.pose()[0], target) < FINAL
    finally:
        n.close()


@pytest.mark.parametrize('robot', ['articulated_6axis', 'articulated_7axis'])
def test_elbow_through_ros(robot):
    n = NodeUnderTest(robot, '/elb', time_scale=6.0)
    try:
        n.reset()
        p0, R0 = n.pose()
        target = _hg_rpy(p0 + [20.0, 20.0, -30.0], rpy_deg(R0))
        qa = _solve_via_ros(n, target, elbow=0.0)
        n.ok('goHome')
        n.wait_idle()
        qb = _solve_via_ros(n, target, elbow=20.0)
        pos = n.ok('getFeedbackPosCartesian').pos
        if robot == 'articulated_7axis':
            assert np.max(np.abs(qa - qb)) > 1.0 and abs(pos.elbow - 20.0) < 0.5
        else:
            np.testing.assert_allclose(qa, qb, atol=0.02)
    finally:
        n.close()


def test_sigterm_shuts_down_cleanly_and_finalises_the_bag(tmp_path):
    import os
    import signal
    import subprocess
    import sys

    from act_interface.recording import bag
    path = str(tmp_path / 'term.mcap')
    repo = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    proc = subprocess.Popen([sys.executable, '-m', 'act_interface.ros.main', '--ros-args',
                             '-r', '__ns:=/term', '-p', 'robot:=cartesian_3axis',
                             '-p', f'record:={path}'], cwd=repo)
    try:
        def recording():
            assert proc.poll() is None, 'act_node exited'
            return os.path.exists(path) and bag.info(path)['messages'] > 10
        wait_until(recording, START_S, 'the node recording', poll=0.2)
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=WAIT_S) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
    inf = bag.info(path)
    assert inf['complete'] and not inf['truncated']


def test_bad_parameters_fail_at_start():
    import os
    import subprocess
    import sys
    repo = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    for args, words in ((['-p', 'robot:=no_such_robot'], 'no_such_robot'),
                        (['-p', 'units:=furlongs'], 'units'),
                        (['-p', 'time_scale:=0.0'], 'time_scale'),
                        (['-p', 'objects:=box 1 2 3'], 'expected NAME X Y Z SX SY SZ MASS')):
        r = subprocess.run([sys.executable, '-m', 'act_interface.ros.main', '--ros-args', *args],
                           cwd=repo, capture_output=True, text=True, timeout=START_S)
        assert r.returncode != 0 and words in (r.stderr + r.stdout), (args, r.stderr[-500:])


def test_action_feedback_every_50_ms():
    """README (Actions): feedback at 20 Hz, every 50 ms of wall clock, never faster, slower
    only while the node waits for the CPU.  Held exactly, without timing the machine: the
    control loop's own iterations (their wall-clock instants, recorded in the node) are the
    schedule, and a feedback goes out at the first iteration at least 50 ms after the last
    one, never at another; every feedback sent arrives."""
    from act_interface.ros.goals import FEEDBACK_PERIOD_S
    assert FEEDBACK_PERIOD_S == 0.05                      # README's 50 ms (20 Hz)
    n = NodeUnderTest('articulated_6axis', '/fb', time_scale=1.0)
    calls = []                    # (loop instant, feedback messages sent then)
    endpoints = n.node.endpoints
    real_publish, real_feedback = endpoints.publish_feedback, endpoints._feedback
    sent = []

    def feedback(*args):
        sent.append(1)
        return real_feedback(*args)

    def publish(snap, now):
        before = len(sent)
        real_publish(snap, now)
        calls.append((now, len(sent) - before))
    try:
        n.reset()
        n.ok('setSpeedJoint', spd_ratio=15)
        got = []
        endpoints._feedback, endpoints.publish_feedback = feedback, publish
        res = n.client.move('movePTPJointRel', joint_points=[40.0, 0, 0, 0, 0, 0],
                            feedback=lambda m: got.append(m.feedback.progress))
        assert res.return_id.id == ReturnId.OK, res.return_id.comment
        wait_until(lambda: len(got) >= len(sent), what=lambda: f'{len(sent)} feedbacks sent, '
                   f'{len(got)} received')
    finally:
        endpoints._feedback, endpoints.publish_feedback = real_feedback, real_publish
        n.close()
    sends = [t for t, k in calls if k]
    assert len(sends) >= 20 and all(k in (0, 1) for _, k in calls)
    # the schedule: after a feedback at t, none before t + 50 ms, one at the first iteration
    # from then on (the loop's instants between sends are all too early)
    running = [t for t, _ in calls if sends[0] <= t <= sends[-1]]
    late = []
    for t0, t1 in zip(sends, sends[1:]):
        assert t1 - t0 >= FEEDBACK_PERIOD_S - 1e-9, (t0, t1)
        between = [t for t in running if t0 < t < t1]
        assert all(t < t0 + FEEDBACK_PERIOD_S for t in between), (t0, t1, between)
        late.append(t1 - t0 - FEEDBACK_PERIOD_S)
    assert got == sorted(got) and got[-1] > 0.9 and len(got) == len(sent)
    print(f'feedback: {len(sends)} sent and received, intervals 50 ms + median '
          f'{np.median(late) * 1000:.1f} ms / max {max(late) * 1000:.1f} ms (the loop period)')
