"""The control_msgs actions through real ROS 2 (DDS on loopback): follow_joint_trajectory,
controller_state and gripper_cmd on a node started with the MoveIt configuration's controller
prefixes and the demo's cell (a table and a part), recording; actctl trajectory / gripper.
"""

import math
import os
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np
import pytest
import rclpy.action
import yaml
from action_msgs.msg import GoalStatus
from builtin_interfaces.msg import Time as TimeMsg
from control_msgs.action import FollowJointTrajectory, GripperCommand
from control_msgs.msg import JointTrajectoryControllerState
from rclpy.qos import QoSProfile
from ros_helpers import NodeUnderTest, arm_fixture, carpos, hg, wait_future, wait_until
from sensor_msgs.msg import JointState
from trajectory_helpers import collision_free, curve_distance, goal_dict

from act_interface.core.trajectory_goal import INVALID_GOAL, SUCCESSFUL
from act_interface.motion import SampledPath
from act_interface.motion.sampled import knots_from_points
from act_interface.ros.actions import ReliableActionClient
from act_interface.ros.goals import FEEDBACK_PERIOD_S
from act_interface.tools.demo import LAYOUTS, _near_home, _rpy_deg
from act_interface.tools.trajectory_cmd import goal_message, result_of, send_goal

pytestmark = pytest.mark.ros
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NS = '/fjt6'
OBJECTS = LAYOUTS['default']['objects']
RECORD = os.path.join(tempfile.mkdtemp(prefix='act_fjt_'), 'fjt.mcap')
TYPES = {'FollowJointTrajectory': 'control_msgs/action/FollowJointTrajectory',
         'GripperCommand': 'control_msgs/action/GripperCommand'}

arm = arm_fixture('articulated_6axis', NS, time_scale=4.0, objects=OBJECTS, record=RECORD,
                  trajectory_controller_prefix='arm_controller',
                  gripper_controller_prefix='gripper_controller')


def controllers(robot):
    path = os.path.join(REPO, 'moveit', f'{robot}_moveit_config', 'config',
                        'moveit_controllers.yaml')
    with open(path) as f:
        data = yaml.safe_load(f)['moveit_simple_controller_manager']
    return {name: data[name] for name in data['controller_names']}


@pytest.fixture(scope='module')
def clients(arm):
    ctl = controllers('articulated_6axis')
    node = arm.client.node
    fjt = ReliableActionClient(node, FollowJointTrajectory,
                               f'{NS}/arm_controller/{ctl["arm_controller"]["action_ns"]}')
    grip = ReliableActionClient(node, GripperCommand,
                                f'{NS}/gripper_controller/'
                                f'{ctl["gripper_controller"]["action_ns"]}')
    assert fjt.wait_for_server(timeout_sec=20.0) and grip.wait_for_server(timeout_sec=20.0)
    return fjt, grip


class Recorder:
    """Messages of a topic with their wall-clock arrival times."""

    def __init__(self, node, cls, topic):
        self.msgs, self.times = [], []
        self._lock = threading.Lock()
        self.sub = node.create_subscription(cls, topic, self._on, QoSProfile(depth=500))

    def _on(self, msg):
        with self._lock:
            self.msgs.append(msg)
            self.times.append(time.monotonic())

    def clear(self):
        with self._lock:
            self.msgs, self.times = [], []


def trajectory(a, seed):
    return collision_free(a.cfg, a.node.core.executor.end_state().q, seed, objects=OBJECTS)


def run_goal(fjt, goal, feedback=None, timeout=180.0):
    gh = send_goal(fjt, goal, feedback)
    assert gh.accepted
    res = result_of(gh, timeout)
    return res.status, res.result


def path_distance(tr, Q) -> tuple[float, float]:
    """Largest distance (rad) of the rows of Q from the trajectory's path: from the
    interpolated reference the node plays (rebuilt here from the points), and from the time
    parameterisation the points were sampled from."""
    ref = SampledPath(knots_from_points(tr.q[0], tr.times, tr.q, list(tr.qd), list(tr.qdd)))
    return (curve_distance(ref.states(np.linspace(0.0, ref.T, 40001))[0], Q),
            curve_distance(tr.reference(np.linspace(0.0, tr.duration, 40001))[0], Q))


# ------------------------------------------------------------------ names ---------------------

def test_actions_are_where_the_moveit_controllers_file_says(fresh_arm, clients):
    expected = {f'{NS}/{name}/{c["action_ns"]}': TYPES[c['type']]
                for name, c in controllers('articulated_6axis').items()}
    t_end = time.monotonic() + 10.0
    while True:
        found = dict(rclpy.action.get_action_names_and_types(fresh_arm.client.node))
        if all(k in found for k in expected) or time.monotonic() > t_end:
            break
        time.sleep(0.1)
    for name, type_name in expected.items():
        assert found.get(name) == [type_name], (name, sorted(found))
    topics = dict(fresh_arm.client.node.get_topic_names_and_types())
    assert topics.get(f'{NS}/arm_controller/controller_state') == [
        'control_msgs/msg/JointTrajectoryControllerState']
    assert fresh_arm.node.trajectory_action.name == 'arm_controller/follow_joint_trajectory'


# ------------------------------------------------------------------ trajectories --------------

def test_moveit_like_trajectory_feedback_state_and_a_ptp_behind(fresh_arm, clients):
    fjt, _ = clients
    tr = trajectory(fresh_arm, 11)
    states = Recorder(fresh_arm.client.node, JointTrajectoryControllerState,
                      f'{NS}/arm_controller/controller_state')
    fb_times, fbs = [], []

    def on_feedback(msg):
        fb_times.append(time.monotonic())
        fbs.append(msg.feedback)
    t_sent = time.monotonic()
    gh = send_goal(fjt, goal_message(goal_dict(tr, fresh_arm.cfg.joint_names)), on_feedback)
    assert gh.accepted
    target = [0.0, 10.0, -10.0, 0.0, 60.0, 0.0]
    ptp = fresh_arm.client.send_motion('movePTPJointAbs', joint_points=target)
    res = result_of(gh, 180.0)
    t_done = time.monotonic()
    assert res.status == GoalStatus.STATUS_SUCCEEDED, res.result.error_string
    assert res.result.error_code == SUCCESSFUL
    rate = (len(fb_times) - 1) / (fb_times[-1] - fb_times[0])
    print(f'\nfeedback {len(fbs)} messages at {rate:.1f} Hz, controller_state '
          f'{len(states.msgs)} messages')
    # The node sends it every 50 ms of wall clock (20 Hz, JTC's action_monitor_rate): never
    # more than that in the time the goal ran; how many arrive per second depends on the CPU
    # the node gets (printed).
    assert 5 <= len(fbs) <= (fb_times[-1] - t_sent) / FEEDBACK_PERIOD_S + 2
    f = fbs[len(fbs) // 2]
    assert list(f.joint_names) == list(fresh_arm.cfg.joint_names)
    assert len(f.desired.positions) == len(f.actual.positions) == len(f.error.velocities) == 6
    np.testing.assert_allclose(np.array(f.desired.positions) - f.actual.positions,
                               f.error.positions, atol=1e-12)
    assert max(abs(e) for fb in fbs for e in fb.error.positions) < 0.01
    assert len(states.msgs) >= 0.8 * len(fbs)
    s = states.msgs[len(states.msgs) // 2]
    assert list(s.joint_names) == list(fresh_arm.cfg.joint_names) and s.speed_scaling_factor == 1.0
    # the PTP was queued behind: it ends after the trajectory, on its target
    pres = fresh_arm.client.result(ptp, 60.0).result
    assert pres.return_id.id == 0 and time.monotonic() >= t_done
    np.testing.assert_allclose(fresh_arm.joints(), target, atol=0.01)


class RosoutLog:
    """The node's log lines on /rosout (rcl_interfaces/Log)."""

    def __init__(self, node, name):
        from rcl_interfaces.msg import Log
        from rclpy.qos import DurabilityPolicy, QoSProfile
        self.lines, self.name = [], name
        qos = QoSProfile(depth=1000, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.sub = node.create_subscription(Log, '/rosout', self._on, qos)

    def _on(self, msg):
        if msg.name.endswith(self.name):
            self.lines.append((msg.level, msg.msg))

    def wait_for(self, words):
        return wait_until(lambda: [m for _lv, m in self.lines if words in m],
                          what=f'a /rosout line with {words!r}')


def test_invalid_goals_are_rejected_at_the_goal_response_with_the_reason_logged(fresh_arm, clients):
    fjt, _ = clients
    tr = trajectory(fresh_arm, 12)
    before = fresh_arm.joints()
    log = RosoutLog(fresh_arm.client.node, fresh_arm.node.get_name())
    good = goal_dict(tr, fresh_arm.cfg.joint_names)
    cases = []
    g = goal_message(good)
    g.trajectory.joint_names[2] = 'elbow'
    cases.append(('unknown joint', g, "unknown joint 'elbow'"))
    g = goal_message(good)
    g.trajectory.joint_names = []
    cases.append(('no names', g, 'names no joint'))
    g = goal_message(good)
    g.trajectory.joint_names[3] = g.trajectory.joint_names[2]
    cases.append(('a name twice', g, 'more than once'))
    g = goal_message(good)
    g.trajectory.joint_names.append('gripper_finger_joint')
    for p in g.trajectory.points:
        p.positions.append(0.01)
    cases.append(('gripper joint', g, 'gripper_cmd'))
    g = goal_message(goal_dict(tr, fresh_arm.cfg.joint_names, joints=[0, 1, 2]))
    cases.append(('partial', g, 'allow_partial_joints_goal'))
    g = goal_message(good)
    g.trajectory.points = []
    cases.append(('no points', g, 'has no points'))
    g = goal_message(good)
    g.trajectory.points[5].time_from_start = g.trajectory.points[4].time_from_start
    cases.append(('times', g, 'increase strictly'))
    g = goal_message(good)
    g.trajectory.points[7].positions[1] = math.nan
    cases.append(('nan', g, 'finite'))
    g = goal_message(good)
    g.trajectory.points[9].velocities = g.trajectory.points[9].velocities[:3]
    cases.append(('sizes', g, '3 velocities for 6'))
    g = goal_message(good)
    g.trajectory.points = g.trajectory.points[-1:]
    g.trajectory.points[0].velocities[4] = 0.3        # a single point, not at rest
    cases.append(('single point moving', g, 'last point must be at rest: joint J5'))
    g = goal_message(good)
    g.trajectory.header.stamp = TimeMsg(sec=1000, nanosec=0)
    cases.append(('old stamp', g, 'in the past'))
    for what, goal, words in cases:
        gh = send_goal(fjt, goal)
        assert not gh.accepted, what
        log.wait_for(words)
    assert fresh_arm.node.trajectory_action.rejected >= len(cases)
    # accepted, then it cannot run: aborted at once with the reason, in SI units
    g = goal_message(good)
    g.trajectory.points[-1].positions[1] = math.radians(115)   # J2 soft limit 110 deg
    status, res = run_goal(fjt, g)
    assert status == GoalStatus.STATUS_ABORTED and res.error_code == INVALID_GOAL
    assert 'soft limit' in res.error_string and 'rad' in res.error_string, res.error_string
    assert 'deg' not in res.error_string
    fresh_arm.ok('servoOFF')
    assert not send_goal(fjt, goal_message(good)).accepted     # the controller is not running
    log.wait_for('servo is off')
    fresh_arm.ok('servoON')
    np.testing.assert_allclose(fresh_arm.joints(), before, atol=1e-3)


def _joint_states(a):
    return Recorder(a.client.node, JointState, f'{NS}/joint_states')


def test_cancel_decelerates_on_the_path(fresh_arm, clients):
    fjt, _ = clients
    tr = trajectory(fresh_arm, 13)
    js = _joint_states(fresh_arm)
    gh = send_goal(fjt, goal_message(goal_dict(tr, fresh_arm.cfg.joint_names)))
    fresh_arm.wait_progress(0.5)
    wait_future(gh.cancel_goal_async(), 10.0)
    res = result_of(gh, 30.0)
    assert res.status == GoalStatus.STATUS_CANCELED
    text = res.result.error_string
    assert res.result.error_code == SUCCESSFUL and text.startswith('cancelled: ') and \
        'cancelled: cancelled' not in text, text
    fresh_arm.wait_idle()
    seen = len(js.msgs)
    wait_until(lambda: len(js.msgs) > seen + 10, what='joint_states at rest')
    Q = np.array([m.position[:6] for m in js.msgs])
    moved = np.abs(Q[-1] - tr.q[0]).max()
    left = np.abs(Q[-1] - tr.q[-1]).max()
    dev, dev_param = path_distance(tr, Q)
    print(f'\ncancel at 50 %: {len(Q)} joint_states, distance from the path {dev:.3g} rad '
          f'(from the time parameterisation {dev_param:.3g} rad)')
    assert moved > 0.05 and left > 0.05 and dev < 1e-4 and dev_param < 5e-4


def test_pause_resume_through_the_act_services(fresh_arm, clients):
    fjt, _ = clients
    tr = trajectory(fresh_arm, 14)
    js = _joint_states(fresh_arm)
    gh = send_goal(fjt, goal_message(goal_dict(tr, fresh_arm.cfg.joint_names)))
    fresh_arm.wait_progress(0.4)
    fresh_arm.ok('pause')
    fresh_arm.wait_held()
    held = fresh_arm.joints()
    fresh_arm.wait_sim(0.2)
    np.testing.assert_allclose(fresh_arm.joints(), held, atol=1e-4)
    fresh_arm.ok('resume')
    res = result_of(gh, 180.0)
    assert res.status == GoalStatus.STATUS_SUCCEEDED, res.result.error_string
    Q = np.array([m.position[:6] for m in js.msgs])
    dev, dev_param = path_distance(tr, Q)
    print(f'\npause / resume at 40 %: {len(Q)} joint_states, distance from the path '
          f'{dev:.3g} rad (from the time parameterisation {dev_param:.3g} rad)')
    assert dev < 1e-4 and dev_param < 5e-4


def _later(goal, seconds):
    """The goal's points ``seconds`` later (the first one ahead: a replanning client's)."""
    for p in goal.trajectory.points:
        t = p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 + seconds
        p.time_from_start.sec, p.time_from_start.nanosec = int(t), int(round(t % 1 * 1e9))
    return goal


def _where_a_goes(tr, q_now, seconds):
    """Where the arm on ``tr``, now at ``q_now``, will be ``seconds`` later (rad): a
    replacement made to start there needs no way back along ``tr`` (a way back may leave the
    path's clearance: a MoveIt-like client plans from the state it expects at the takeover)."""
    times = np.linspace(0.0, tr.duration, 4001)
    dense = tr.reference(times)[0]
    t_now = times[int(np.argmin(np.linalg.norm(dense - q_now, axis=1)))]
    return tr.reference(np.array([min(t_now + seconds, tr.duration)]))[0][0]


def _max_rates(js, cfg):
    """Largest joint speed between consecutive joint_states (by their stamps: the arm's time),
    as a fraction of each joint's limit."""
    msgs = list(js.msgs)
    t = np.array([m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in msgs])
    Q = np.array([m.position[:cfg.axis_num] for m in msgs])
    keep = np.diff(t) > 0
    v = np.diff(Q, axis=0)[keep] / np.diff(t)[keep, None]
    v_lim = np.array([j.max_speed for j in cfg.joints])
    return float(np.max(np.abs(v) / v_lim))


def test_a_new_goal_preempts_the_running_one_from_its_state(fresh_arm, clients):
    fjt, _ = clients
    js = _joint_states(fresh_arm)
    tr_a = trajectory(fresh_arm, 17)
    # B's first point is where A will be 1.5 s after 30 % of its time, its first time 1.5 s
    # ahead: the arm reaches it from wherever on A it is when B takes over (how far it went
    # on depends on the machine's load) within the joints' limits (0.5 s ahead did not), and
    # without a way back along A (one left A's clearance and touched the table).  B is
    # planned before A starts: planned meanwhile, on a loaded machine A had ended first.
    q_30 = tr_a.reference(np.array([0.3 * tr_a.duration]))[0][0]
    q_b0 = _where_a_goes(tr_a, q_30, 1.5)
    tr_b = collision_free(fresh_arm.cfg, q_b0, 1018, objects=OBJECTS)   # far seeds: not A's
    msg_b = goal_message(goal_dict(tr_b, fresh_arm.cfg.joint_names))
    gh_a = send_goal(fjt, goal_message(goal_dict(tr_a, fresh_arm.cfg.joint_names)))
    assert gh_a.accepted
    fresh_arm.wait_progress(0.3)
    gh_b = send_goal(fjt, _later(msg_b, 1.5))
    assert gh_b.accepted
    res_a = result_of(gh_a, 30.0)        # JTC: the old goal aborted, "preempted", at once
    assert res_a.status == GoalStatus.STATUS_ABORTED
    assert res_a.result.error_code == INVALID_GOAL
    assert res_a.result.error_string == 'Current goal preempted by new incoming action.'
    res_b = result_of(gh_b, 180.0)
    assert res_b.status == GoalStatus.STATUS_SUCCEEDED, res_b.result.error_string
    assert res_b.result.error_string == 'Goal successfully reached!'
    np.testing.assert_allclose(fresh_arm.joints(), np.degrees(tr_b.q[-1]), atol=0.05)
    # it left A's path without stopping: no step in the measured joints (speed within limits)
    peak = _max_rates(js, fresh_arm.cfg)
    print(f'\npreempted at 30 %: {len(js.msgs)} joint_states, peak speed {peak:.2f} of the '
          f'limits')
    assert peak < 1.05
    Q = np.array([m.position[:6] for m in js.msgs])
    dev, _ = path_distance(tr_a, Q[-20:])
    assert dev > 0.05                    # it ended on B's path, far from A's


def test_joint_trajectory_topic_replaces_and_a_goal_goes_on_with_it(fresh_arm, clients):
    from trajectory_msgs.msg import JointTrajectory
    fjt, _ = clients
    log = RosoutLog(fresh_arm.client.node, fresh_arm.node.get_name())
    pub = fresh_arm.client.node.create_publisher(
        JointTrajectory, f'{NS}/arm_controller/joint_trajectory', 10)
    wait_until(lambda: pub.get_subscription_count() > 0, what='the node on joint_trajectory')
    # fire and forget: the arm follows it
    tr = trajectory(fresh_arm, 19)
    pub.publish(goal_message(goal_dict(tr, fresh_arm.cfg.joint_names)).trajectory)
    fresh_arm.wait_state(lambda st: st & 0x02, 'moving')
    fresh_arm.wait_idle()
    np.testing.assert_allclose(fresh_arm.joints(), np.degrees(tr.q[-1]), atol=0.05)
    # a message replaces the one the arm follows (a streaming client): the arm ends on the
    # new one, and the replaced one is not reported (JTC logs nothing for it)
    tr_a = trajectory(fresh_arm, 23)
    pub.publish(goal_message(goal_dict(tr_a, fresh_arm.cfg.joint_names)).trajectory)
    fresh_arm.wait_progress(0.3)
    q_t0 = _where_a_goes(tr_a, fresh_arm.node.core.executor.command()[0], 1.5)
    tr_b = collision_free(fresh_arm.cfg, q_t0, 1023, objects=OBJECTS)
    pub.publish(_later(goal_message(goal_dict(tr_b, fresh_arm.cfg.joint_names)), 1.5).trajectory)
    fresh_arm.wait_idle()
    np.testing.assert_allclose(fresh_arm.joints(), np.degrees(tr_b.q[-1]), atol=0.05)
    # an invalid message changes nothing, and says why (the empty one too: JTC's code)
    before = fresh_arm.joints()
    empty = JointTrajectory(joint_names=list(fresh_arm.cfg.joint_names))
    pub.publish(empty)
    log.wait_for('joint_trajectory: message ignored: the trajectory has no points')
    # logged in order: the line of the replaced message would have come before it
    assert not [m for _lv, m in log.lines if 'preempted' in m], log.lines
    fresh_arm.wait_sim(0.2)
    assert not fresh_arm.state() & 0x02
    np.testing.assert_allclose(fresh_arm.joints(), before, atol=1e-4)
    # a goal whose trajectory the topic replaces is not aborted: it ends with the new one
    tr_a = trajectory(fresh_arm, 20)
    gh = send_goal(fjt, goal_message(goal_dict(tr_a, fresh_arm.cfg.joint_names)))
    fresh_arm.wait_progress(0.3)
    # 1.5 s ahead, from where A will be then, as in the preemption test
    q_t0 = _where_a_goes(tr_a, fresh_arm.node.core.executor.command()[0], 1.5)
    tr_t = collision_free(fresh_arm.cfg, q_t0, 1021, objects=OBJECTS)
    pub.publish(_later(goal_message(goal_dict(tr_t, fresh_arm.cfg.joint_names)), 1.5).trajectory)
    res = result_of(gh, 180.0)
    assert res.status == GoalStatus.STATUS_SUCCEEDED, res.result.error_string
    np.testing.assert_allclose(fresh_arm.joints(), np.degrees(tr_t.q[-1]), atol=0.05)
    fresh_arm.client.node.destroy_publisher(pub)


def test_query_state_and_controller_state_all_the_time(fresh_arm, clients):
    from control_msgs.srv import QueryTrajectoryState
    fjt, _ = clients
    srv = fresh_arm.client.node.create_client(QueryTrajectoryState,
                                          f'{NS}/arm_controller/query_state')
    assert srv.wait_for_service(timeout_sec=20.0)
    states = Recorder(fresh_arm.client.node, JointTrajectoryControllerState,
                      f'{NS}/arm_controller/controller_state')
    # idle: controller_state goes on (its rate), query_state has no trajectory to sample
    wait_until(lambda: len(states.msgs) >= 5, what='controller_state while idle')
    s = states.msgs[-1]
    np.testing.assert_allclose(s.reference.positions, np.radians(fresh_arm.joints()), atol=1e-3)
    assert len(s.feedback.velocities) == 6 and not s.feedback.accelerations
    now = fresh_arm.node.clock.now_msg()
    ans = wait_future(srv.call_async(QueryTrajectoryState.Request(time=now)))
    assert not ans.success and 'no trajectory' in ans.message and len(ans.position) == 6
    tr = trajectory(fresh_arm, 22)
    gh = send_goal(fjt, goal_message(goal_dict(tr, fresh_arm.cfg.joint_names)))
    fresh_arm.wait_progress(0.3)
    run = fresh_arm.node.core.trajectories.active_run()
    t_ns = fresh_arm.node.clock.now_ns() + 300_000_000
    ans = wait_future(srv.call_async(QueryTrajectoryState.Request(
        time=TimeMsg(sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000))))
    assert ans.success, ans.message
    assert list(ans.name) == list(fresh_arm.cfg.joint_names)
    # the reference 0.3 s (node clock) ahead: within the time the control loop ran meanwhile
    q_ref = run.reference.states(np.linspace(0.0, run.reference_s, 40001))[0]
    assert curve_distance(np.array(q_ref), np.array([ans.position])) < 1e-6
    res = result_of(gh, 180.0)
    assert res.status == GoalStatus.STATUS_SUCCEEDED
    states.clear()
    fresh_arm.wait_sim(0.5)
    assert len(states.msgs) >= 3          # still published after the trajectory


def test_tolerance_parameters_are_jtcs(fresh_arm, clients):
    from rclpy.parameter import Parameter
    fjt, _ = clients
    names = {n for n in fresh_arm.node._parameters}
    for j in fresh_arm.cfg.joint_names:
        assert {f'constraints.{j}.trajectory', f'constraints.{j}.goal'} <= names
    assert {'constraints.goal_time', 'constraints.stopped_velocity_tolerance',
            'allow_partial_joints_goal'} <= names
    assert fresh_arm.node.get_parameter('constraints.J2.trajectory').value == 0.0      # not checked
    res = fresh_arm.node.set_parameters([Parameter('constraints.J2.trajectory', value=1e-9)])
    assert res[0].successful, res[0].reason
    try:
        status, result = run_goal(fjt, goal_message(goal_dict(trajectory(fresh_arm, 23),
                                                              fresh_arm.cfg.joint_names)))
        assert status == GoalStatus.STATUS_ABORTED
        assert result.error_code == -4 and 'J2 position error' in result.error_string
        assert result.error_string.startswith('Aborted due to path tolerance violation')
    finally:
        fresh_arm.node.set_parameters([Parameter('constraints.J2.trajectory', value=0.0)])
    bad = fresh_arm.node.set_parameters([Parameter('constraints.J2.goal', value=-1.0)])
    assert not bad[0].successful and 'constraints.J2.goal' in bad[0].reason
    fresh_arm.wait_idle()


@pytest.mark.parametrize('robot', ['articulated_7axis', 'scara_4axis'])
def test_moveit_like_trajectory_on_other_arms(robot):
    n = NodeUnderTest(robot, f'/fjt_{robot[-5:]}', time_scale=4.0)
    try:
        n.reset()
        fjt = ReliableActionClient(n.client.node, FollowJointTrajectory,
                                   f'{n.namespace}/follow_joint_trajectory')
        assert fjt.wait_for_server(timeout_sec=20.0)
        tr = collision_free(n.cfg, n.node.core.executor.end_state().q, 21)
        # a 16 s trajectory of the arm's time: two nodes in this process on a loaded machine
        # may run it at a fifth of real time
        status, res = run_goal(fjt, goal_message(goal_dict(tr, n.cfg.joint_names)),
                               timeout=600.0)
        assert status == GoalStatus.STATUS_SUCCEEDED and res.error_code == SUCCESSFUL, \
            res.error_string
        n.wait_sim(0.05)
        q = n.node.core.snapshot().q
        prismatic = np.array(n.cfg.joint_kinds) == 'prismatic'
        assert np.all(np.abs(q - tr.q[-1]) < np.where(prismatic, 1e-4, 1e-3))
    finally:
        n.close()


# ------------------------------------------------------------------ gripper -------------------

def test_gripper_cmd_reaches_and_stalls_on_the_part(fresh_arm, clients):
    _, grip = clients
    g = fresh_arm.cfg.gripper
    lay = LAYOUTS['default']
    fresh_arm.ok('setControlPointOffset', offset=hg([0.0, 0.0, lay['tool_mm']]))
    fresh_arm.client.move('goHome')
    p0, R0 = fresh_arm.pose()
    rpy = _rpy_deg(R0)
    above = _near_home(p0, R0, lay['forward'], -lay['lateral'], lay['above'])
    pick = _near_home(p0, R0, lay['forward'], -lay['lateral'], lay['depth'])

    def command(position, effort=0.0):
        goal = GripperCommand.Goal()
        goal.command.position, goal.command.max_effort = float(position), float(effort)
        return run_goal(grip, goal, timeout=30.0)
    status, res = command(g.open)
    assert status == GoalStatus.STATUS_SUCCEEDED and res.reached_goal and not res.stalled
    res = fresh_arm.client.move('movePTPCartesianAbs', car_point=carpos(above[0], rpy))
    assert res.return_id.id == 0
    res = fresh_arm.client.move('moveLinearCartesianAbs', car_point=carpos(pick[0], rpy))
    assert res.return_id.id == 0
    status, res = command(g.closed, 15.0)
    print(f'\nclosed on the part at {res.position * 1000:.3f} mm, {res.effort:.2f} N, stalled '
          f'{res.stalled}, reached {res.reached_goal}')
    assert status == GoalStatus.STATUS_SUCCEEDED
    assert res.stalled and not res.reached_goal
    assert res.effort == pytest.approx(15.0, rel=0.05)
    assert 0.010 < res.position < 0.018          # a 30 mm part: jaws 2 .. 42 mm over 0 .. 20
    status, res = command(0.5)                   # outside the travel: refused
    assert status == GoalStatus.STATUS_ABORTED
    status, res = command(g.open)
    assert status == GoalStatus.STATUS_SUCCEEDED and res.reached_goal
    assert fresh_arm.client.move('moveLinearCartesianAbs', car_point=carpos(above[0], rpy)
                         ).return_id.id == 0


# ------------------------------------------------------------------ actctl, recording ---------

def actctl(*args, timeout=120):
    return subprocess.run([sys.executable, '-m', 'act_interface.tools.cli', *args], cwd=REPO,
                          capture_output=True, text=True, timeout=timeout)


def test_actctl_trajectory_yaml_csv_and_gripper(fresh_arm, tmp_path):
    tr = trajectory(fresh_arm, 15)
    d = goal_dict(tr, fresh_arm.cfg.joint_names)
    path = tmp_path / 'traj.yaml'
    path.write_text(yaml.safe_dump({'trajectory': d, 'goal_time_tolerance': 0.5}))
    r = actctl('trajectory', str(path), '-n', NS, '--prefix', 'arm_controller')
    assert r.returncode == 0 and 'SUCCESSFUL (0)' in r.stdout, (r.stdout, r.stderr)
    assert '100.0 %' in r.stderr or '[###' in r.stderr
    # back along the same points as a CSV (positions and velocities)
    rows = ['time,' + ','.join(d['joint_names']) + ','
            + ','.join(f'{n}.velocity' for n in d['joint_names'])]
    for i, t in enumerate(tr.times):
        k = len(tr.times) - 1 - i
        rows.append(','.join(str(x) for x in [t, *tr.q[k], *(-tr.qd[k])]))
    csv_path = tmp_path / 'back.csv'
    csv_path.write_text('\n'.join(rows) + '\n')
    r = actctl('trajectory', str(csv_path), '-n', NS, '--prefix', 'arm_controller')
    assert r.returncode == 0 and 'SUCCESSFUL' in r.stdout, (r.stdout, r.stderr)
    r = actctl('gripper', '0.01', '-n', NS, '--prefix', 'gripper_controller')
    assert r.returncode == 0 and 'reached_goal True' in r.stdout, (r.stdout, r.stderr)
    bad = tmp_path / 'bad.csv'
    bad.write_text('t,J1\n0.5,0.1\n')
    r = actctl('trajectory', str(bad), '-n', NS)
    assert r.returncode == 2 and 'header' in r.stderr
    r = actctl('trajectory', str(path), '-n', '/nobody_here', '--timeout', '2')
    assert r.returncode == 3 and 'no action server' in r.stderr


def test_goals_are_recorded_in_act_calls(fresh_arm, clients):
    from rclpy.serialization import deserialize_message

    from act_interface.recording import bag
    from act_interface_msgs.msg import CommandLog
    fjt, _ = clients
    tr = trajectory(fresh_arm, 16)
    t0_ns = fresh_arm.node.clock.now_ns()          # act_calls stamps are the node's clock
    bad = goal_message(goal_dict(tr, fresh_arm.cfg.joint_names))
    bad.trajectory.joint_names[0] = 'shoulder'
    assert not send_goal(fjt, bad).accepted            # rejected: logged all the same
    run_goal(fjt, goal_message(goal_dict(tr, fresh_arm.cfg.joint_names)))

    def fjt_logged():   # the recorder closes a chunk every 0.25 s: read until it is there
        logs = [deserialize_message(m.data, CommandLog) for m in bag.read_messages(RECORD)
                if m.type_name == 'act_interface_msgs/msg/CommandLog']
        ops = {}
        for log in logs:
            ops.setdefault(log.operation, []).append(log)
        for log in ops.get('FollowJointTrajectory', []):
            if log.stamp.sec * 1_000_000_000 + log.stamp.nanosec < t0_ns:
                continue            # an earlier test's (the same seed from home: the same goal)
            goal = deserialize_message(bytes(log.request_cdr), FollowJointTrajectory.Goal)
            pts = goal.trajectory.points
            if list(goal.trajectory.joint_names) == list(fresh_arm.cfg.joint_names) and \
                    len(pts) == len(tr.times) and all(
                    len(pts[k].positions) == 6 and np.allclose(pts[k].positions, tr.q[k],
                                                               atol=1e-12) for k in (0, -1)):
                return ops, log     # this test's accepted goal
        return None
    ops, last = wait_until(fjt_logged, what='this goal in the bag\'s act_calls')
    assert 'GripperCommand' in ops
    assert last.interface_type == 'control_msgs/action/FollowJointTrajectory'
    assert last.kind == 'action' and last.return_id.id == 0
    goal = deserialize_message(bytes(last.request_cdr), FollowJointTrajectory.Goal)
    assert len(goal.trajectory.points) == 50
    result = deserialize_message(bytes(last.response_cdr), FollowJointTrajectory.Result)
    assert result.error_code == SUCCESSFUL
    refused = [x for x in ops['FollowJointTrajectory'] if x.return_id.id != 0
               and x.stamp.sec * 1_000_000_000 + x.stamp.nanosec >= t0_ns]
    assert any("INVALID_JOINTS: rejected: unknown joint 'shoulder'" in x.return_id.comment
               for x in refused)


def test_goals_in_flight_end_when_the_node_shuts_down():
    """A FollowJointTrajectory goal running and a GripperCommand goal waiting behind it get
    their results when the node shuts down (aborted), the executor still spinning."""
    n = NodeUnderTest('articulated_6axis', '/fjt_down', time_scale=1.0)
    try:
        n.reset()
        fjt = ReliableActionClient(n.client.node, FollowJointTrajectory,
                                   '/fjt_down/follow_joint_trajectory')
        grip = ReliableActionClient(n.client.node, GripperCommand, '/fjt_down/gripper_cmd')
        assert fjt.wait_for_server(timeout_sec=20.0) and grip.wait_for_server(timeout_sec=20.0)
        tr = collision_free(n.cfg, n.node.core.executor.end_state().q, 5, scaling=0.2)
        gh = send_goal(fjt, goal_message(goal_dict(tr, n.cfg.joint_names)))
        assert gh.accepted
        goal = GripperCommand.Goal()
        goal.command.position = float(n.cfg.gripper.closed)
        ggh = wait_future(grip.send_goal_async(goal))
        assert ggh.accepted
        n.wait_progress(0.05)
        assert n.node.end_goals(timeout_s=10.0)
        res = result_of(gh, 30.0)
        assert res.status == GoalStatus.STATUS_ABORTED
        assert res.result.error_code == INVALID_GOAL and 'shutting down' in res.result.error_string
        gres = wait_future(ggh.get_result_async())
        assert gres.status == GoalStatus.STATUS_ABORTED
        # new goals are refused while the node closes
        late = send_goal(fjt, goal_message(goal_dict(tr, n.cfg.joint_names)))
        assert not late.accepted
    finally:
        n.close()
