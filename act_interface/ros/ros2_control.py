"""The ros2_control backend's ROS side: joint_states in, trajectories and goals out.

:class:`Ros2ControlLink` is the :class:`~act_interface.backend.Transport` of a
:class:`~act_interface.backend.RemoteArm` (the backend the core sees, ROS-free): it subscribes
to the arm's ``joint_states_topic``, publishes ``trajectory_msgs/JointTrajectory`` on the
controller's ``controller_topic`` (``command_mode`` ``stream``) or sends
``control_msgs/FollowJointTrajectory`` goals to ``controller_action`` (``goal``), and
``control_msgs/GripperCommand`` goals to ``gripper_action``.  Goals are built and sent by a
sender thread of its own (a whole trajectory is hundreds of points: not in the control loop);
the control loop only hands them over.  The controllers' presence is looked up in the ROS
graph from the control loop every ``backend.CHECK_PERIOD_S`` (the EventsExecutor's timers
stall under load, ``ros/executors.py``).

Topic and action names follow ROS rules (relative ones resolve in the node's namespace).  The
node's own ``joint_states`` are never published on the topic it reads
(:func:`own_joint_states_clash`): one publisher per joint_states topic.
"""

from __future__ import annotations

import queue
import threading
import time
import uuid
from dataclasses import dataclass

from builtin_interfaces.msg import Duration, Time
from control_msgs.action import FollowJointTrajectory, GripperCommand
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from unique_identifier_msgs.msg import UUID

from act_interface.backend import RemoteArm
from act_interface.core.trajectory_goal import FJT_CODE_NAMES
from act_interface.ros.actions import ReliableActionClient
from act_interface.ros.trajectory_action import action_name
from act_interface.units import MM_PER_M

__all__ = ['Ros2ControlLink', 'backend_reasons', 'own_joint_states_clash']

#: the trajectory topic's QoS: reliable, the newest message only matters (as MoveIt Servo)
TRAJECTORY_QOS = QoSProfile(depth=1)
#: a goal request unanswered this long is sent again with the same UUID (s); a controller
#: answers at once, but a request that DDS delivered before the controller's server had
#: matched this client is lost (the ACT client repeats its requests for the same reason)
GOAL_RETRY_S = 1.0
#: a goal request unanswered this long ends its goal with the reason (s)
GOAL_ANSWER_S = 30.0


@dataclass
class _Request:
    """A goal request on its way: sent at ``first_sent``, last sent at ``last_sent``
    (``time.monotonic()``, s); ``answered`` once its first goal response came (the answers
    to its repeats are dropped)."""

    serial: int
    goal: object
    goal_id: UUID
    first_sent: float
    last_sent: float
    answered: bool = False
# action goal statuses (action_msgs/GoalStatus)
_SUCCEEDED, _CANCELED, _ABORTED = 4, 5, 6


def _duration(t_s: float) -> Duration:
    ns = int(round(t_s * 1e9))
    return Duration(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def _stamp(ns: int) -> Time:
    ns = max(0, int(ns))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def _points(times, q, qd, qdd) -> list:
    return [JointTrajectoryPoint(positions=q[i].tolist(), velocities=qd[i].tolist(),
                                 accelerations=qdd[i].tolist(), time_from_start=_duration(t))
            for i, t in enumerate(times)]


def own_joint_states_clash(node, values: dict) -> bool:
    """The node's own ``joint_states`` topic is the one the backend reads."""
    return (values['backend'] == 'ros2_control' and node.resolve_topic_name('joint_states')
            == node.resolve_topic_name(values['joint_states_topic']))


def backend_reasons(node, values: dict) -> list[str]:
    """Why the ros2_control parameters cannot work in this namespace (names only)."""
    if values['backend'] != 'ros2_control':
        return []
    reasons = []
    resolve = node.resolve_topic_name
    own_fjt = resolve(action_name(values['trajectory_controller_prefix'],
                                  values['trajectory_action_name']))
    own_topic = resolve(action_name(values['trajectory_controller_prefix'], 'joint_trajectory'))
    own_gripper = resolve(action_name(values['gripper_controller_prefix'],
                                      values['gripper_action_name']))
    for key, value in (('controller_action', values['controller_action']),
                       ('controller_topic', values['controller_topic']),
                       ('joint_states_topic', values['joint_states_topic'])):
        if not value.strip('/'):
            reasons.append(f'{key} is empty: name the arm controller\'s {key.split("_")[-1]} '
                           f'(docs/hardware.md)')
    if reasons:
        return reasons
    if resolve(values['controller_action']) == own_fjt:
        reasons.append(f'controller_action {own_fjt} is this node\'s own FollowJointTrajectory '
                       f'action: set trajectory_controller_prefix (or a namespace) apart from '
                       f'the arm controller\'s')
    if resolve(values['controller_topic']) == own_topic:
        reasons.append(f'controller_topic {own_topic} is this node\'s own joint_trajectory '
                       f'topic: set trajectory_controller_prefix apart from the controller\'s')
    if values['gripper_action'] and resolve(values['gripper_action']) == own_gripper:
        reasons.append(f'gripper_action {own_gripper} is this node\'s own GripperCommand '
                       f'action: set gripper_controller_prefix apart from the controller\'s')
    return reasons


class Ros2ControlLink:
    """The ROS side of one ros2_control arm; :attr:`arm` is the backend the core commands.

    :param node: the ACT node. :param cfg: the robot config. :param values: the node's
        parameters (``command_mode``, ``controller_action``, ``controller_topic``,
        ``joint_states_topic``, ``gripper_action``, ``feedback_timeout_s``, ``arrival_*``,
        ``tracking_window_s``, ``command_lead_s``, ``stream_every_cycles``).
    :param now_ns: the node's clock (ns) for the feedback's ages.
    :param record: ``(msg) -> None`` for each joint_states message received, or ``None``
        (the node records them when it publishes none of its own).
    """

    def __init__(self, node, cfg, values: dict, now_ns, record=None):
        self.node = node
        self.names = list(cfg.joint_names)
        self.mode = values['command_mode']
        self.record = record
        resolve = node.resolve_topic_name
        self.action_name = resolve(values['controller_action'])
        self.topic_name = resolve(values['controller_topic'])
        self.joint_states_topic = resolve(values['joint_states_topic'])
        self.gripper_name = resolve(values['gripper_action']) if values['gripper_action'] else ''
        controller = self.topic_name if self.mode == 'stream' else self.action_name
        self.arm = RemoteArm(
            cfg, self, now_ns, self.mode, values['feedback_timeout_s'], self.joint_states_topic,
            controller, has_gripper=bool(self.gripper_name),
            arrival_tolerance_rad=values['arrival_tolerance_rad'],
            arrival_tolerance_m=values['arrival_tolerance_m'],
            arrival_timeout_s=values['arrival_timeout_s'],
            tracking_window_s=values['tracking_window_s'],
            command_lead_s=values['command_lead_s'],
            stream_every=values['stream_every_cycles'])
        group = ReentrantCallbackGroup()
        self.sub = node.create_subscription(JointState, values['joint_states_topic'],
                                            self._on_joint_state, qos_profile_sensor_data,
                                            callback_group=group)
        self.pub = (node.create_publisher(JointTrajectory, values['controller_topic'],
                                          TRAJECTORY_QOS) if self.mode == 'stream' else None)
        self.fjt = (ReliableActionClient(node, FollowJointTrajectory, values['controller_action'],
                                         callback_group=group)
                    if self.mode == 'goal' else None)
        self.gripper = (ReliableActionClient(node, GripperCommand, values['gripper_action'],
                                             callback_group=group)
                        if self.gripper_name else None)
        self.refused_logged = ''
        # the goals accepted and not ended, per kind: serial -> handle (a hold cancels them
        # all: a controller that queues goals instead of preempting has more than one)
        self._live = {'arm': {}, 'gripper': {}}
        self._handles_lock = threading.Lock()
        # goals sent up to a cancel: one accepted after it is cancelled at once
        self._sent = {'arm': 0, 'gripper': 0}
        self._cancelled_upto = {'arm': 0, 'gripper': 0}
        # the newest goal request of each kind not answered yet: sent again with its UUID
        self._unanswered: dict[str, _Request] = {}
        self._outbox: queue.SimpleQueue = queue.SimpleQueue()
        self._sender = threading.Thread(target=self._send_loop, name='act_ros2_control',
                                        daemon=True)
        self._sender.start()

    # ------------------------------------------------------------------ feedback in

    def _on_joint_state(self, msg: JointState) -> None:
        stamp = msg.header.stamp
        why = self.arm.on_joint_state(msg.name, msg.position, msg.velocity, msg.effort,
                                      stamp.sec * 1_000_000_000 + stamp.nanosec)
        if why and why != self.refused_logged:   # once per distinct reason
            self.refused_logged = why
            self.node.get_logger().error(f'joint_states on {self.joint_states_topic} refused: '
                                         f'{why}')
        if self.record is not None:
            self.record(msg)

    def controller_problem(self) -> str:
        """'' when the controller (and the gripper's) are in the graph; else what is not."""
        missing = []
        if self.pub is not None and self.pub.get_subscription_count() == 0:
            missing.append(f'nobody subscribes to {self.topic_name} (is the arm\'s '
                           f'joint_trajectory_controller loaded and active?)')
        if self.fjt is not None and not self.fjt.server_is_ready():
            missing.append(f'no FollowJointTrajectory server {self.action_name} (is the arm\'s '
                           f'joint_trajectory_controller loaded and active?)')
        if self.gripper is not None and not self.gripper.server_is_ready():
            missing.append(f'no GripperCommand server {self.gripper_name} (is the gripper '
                           f'controller loaded and active?)')
        return '; '.join(missing)

    # ------------------------------------------------------------------ Transport (control loop)

    def send_stream(self, stamp_ns: int, times_s, q, qd, qdd) -> None:
        msg = JointTrajectory(joint_names=self.names, points=_points(times_s, q, qd, qdd))
        msg.header.stamp = _stamp(stamp_ns)   # 0: the controller starts it on receipt
        self.pub.publish(msg)

    def hold(self, q, time_s: float) -> None:
        zero = [0.0] * len(self.names)
        point = JointTrajectoryPoint(positions=[float(v) for v in q], velocities=zero,
                                     accelerations=zero, time_from_start=_duration(time_s))
        self.pub.publish(JointTrajectory(joint_names=self.names, points=[point]))

    def send_goal(self, serial: int, stamp_ns: int, times_s, q, qd, qdd) -> None:
        self._outbox.put(('goal', serial, stamp_ns, times_s, q, qd, qdd))

    def cancel_goal(self) -> None:
        self._outbox.put(('cancel',))

    def send_gripper(self, serial: int, position_m: float, max_effort_n: float) -> None:
        self._outbox.put(('gripper', serial, position_m, max_effort_n))

    def cancel_gripper(self) -> None:
        self._outbox.put(('cancel_gripper',))

    # ------------------------------------------------------------------ the sender thread

    def _send_loop(self) -> None:
        while True:
            try:
                item = self._outbox.get(timeout=GOAL_RETRY_S / 4)
            except queue.Empty:
                item = ()
            if item is None:
                return
            if item:
                self._send_item(item)
            try:
                self._repeat_unanswered()
            except Exception as exc:  # noqa: BLE001 - logged; the next pass tries again
                self.node.get_logger().error(f'ros2_control: a goal request repeat failed: '
                                             f'{exc!r}')

    def _send_item(self, item: tuple) -> None:
        try:
            getattr(self, f'_do_{item[0]}')(*item[1:])
        except Exception as exc:  # noqa: BLE001 - a failed send is the goal's failure
            self.node.get_logger().error(f'ros2_control: {item[0]} failed: {exc!r}')
            if item[0] == 'goal':
                self.arm.goal_ended(item[1], False, False, f'could not be sent: {exc}')
            elif item[0] == 'gripper':
                self.arm.gripper_ended(item[1], False, False, f'could not be sent: {exc}')

    def _do_goal(self, serial, stamp_ns, times_s, q, qd, qdd) -> None:
        goal = FollowJointTrajectory.Goal()
        goal.trajectory.header.stamp = _stamp(stamp_ns)
        goal.trajectory.joint_names = self.names
        goal.trajectory.points = _points(times_s, q, qd, qdd)
        self._send_request('arm', serial, goal)

    def _do_gripper(self, serial, position_m, max_effort_n) -> None:
        goal = GripperCommand.Goal()
        goal.command.position = float(position_m)
        goal.command.max_effort = float(max_effort_n)
        self._send_request('gripper', serial, goal)

    def _send_request(self, which: str, serial: int, goal) -> None:
        """Send a goal request with a UUID of its own; :meth:`_repeat_unanswered` sends it
        again while no answer comes (a request that DDS delivered before the controller's
        server matched this client is lost; the same UUID makes a repeat harmless)."""
        goal_id = UUID(uuid=list(uuid.uuid4().bytes))
        now = time.monotonic()
        request = _Request(serial, goal, goal_id, now, now)
        with self._handles_lock:
            self._sent[which] = serial
            self._unanswered[which] = request   # an older one is not repeated any more
        self._send_once(which, request)

    def _send_once(self, which: str, request: _Request) -> None:
        client = self.fjt if which == 'arm' else self.gripper
        future = client.send_goal_async(request.goal, goal_uuid=request.goal_id)
        future.add_done_callback(lambda f: self._goal_answered(f, request, which))

    def _repeat_unanswered(self) -> None:
        """The sender thread, when idle: each newest request unanswered for
        :data:`GOAL_RETRY_S` is sent again; one unanswered for :data:`GOAL_ANSWER_S` ends its
        goal with the reason."""
        now = time.monotonic()
        with self._handles_lock:
            due = [(which, r) for which, r in self._unanswered.items()
                   if now - r.last_sent >= GOAL_RETRY_S]
        for which, request in due:
            name = self.action_name if which == 'arm' else self.gripper_name
            if now - request.first_sent >= GOAL_ANSWER_S:
                with self._handles_lock:
                    if self._unanswered.get(which) is not request:
                        continue
                    del self._unanswered[which]
                ended = self.arm.goal_ended if which == 'arm' else self.arm.gripper_ended
                ended(request.serial, False, False,
                      f'no goal response from {name} in {GOAL_ANSWER_S:g} s (is the '
                      f'controller active, and its DDS on the same network and domain?)')
                continue
            request.last_sent = now
            self.node.get_logger().warning(
                f'{name}: goal request unanswered for {now - request.first_sent:.1f} s: sent '
                f'again (same goal UUID)', throttle_duration_sec=5.0)
            self._send_once(which, request)

    def _do_cancel(self) -> None:
        self._cancel('arm')

    def _do_cancel_gripper(self) -> None:
        self._cancel('gripper')

    def _cancel(self, which: str) -> None:
        with self._handles_lock:
            self._cancelled_upto[which] = self._sent[which]
            self._unanswered.pop(which, None)   # not sent again; a late answer is cancelled
            handles, self._live[which] = list(self._live[which].values()), {}
        for handle in handles:
            handle.cancel_goal_async()

    def _goal_answered(self, future, request: _Request, which: str) -> None:
        """The goal response (executor thread): accepted -> wait for its result.  Of the
        answers to one request sent more than once, the first is taken."""
        ended = self.arm.goal_ended if which == 'arm' else self.arm.gripper_ended
        serial = request.serial
        with self._handles_lock:
            first, request.answered = not request.answered, True
            if self._unanswered.get(which) is request:
                del self._unanswered[which]
        if not first:
            return
        try:
            handle = future.result()
        except Exception as exc:  # noqa: BLE001 - the goal's failure, with the reason
            ended(serial, False, False, f'no goal response: {exc}')
            return
        if handle is None or not handle.accepted:
            ended(serial, False, False, '')
            return
        with self._handles_lock:
            cancelled = serial <= self._cancelled_upto[which]
            if not cancelled:
                self._live[which][serial] = handle
        if cancelled:   # a hold came while its goal response was on its way
            handle.cancel_goal_async()
        handle.get_result_async().add_done_callback(
            lambda f: self._result(f, serial, which))

    def _result(self, future, serial: int, which: str) -> None:
        with self._handles_lock:
            self._live[which].pop(serial, None)
        try:
            response = future.result()
        except Exception as exc:  # noqa: BLE001
            (self.arm.goal_ended if which == 'arm' else self.arm.gripper_ended)(
                serial, True, False, f'no result: {exc}')
            return
        status, result = response.status, response.result
        if which == 'arm':
            code = int(result.error_code)
            ok = status == _SUCCEEDED and code == 0
            name = FJT_CODE_NAMES.get(code, str(code))
            what = {_ABORTED: 'aborted', _CANCELED: 'cancelled'}.get(status, f'status {status}')
            reason = f'{name}: {result.error_string}' if code else what
            self.arm.goal_ended(serial, True, ok, reason)
        else:
            ok = status == _SUCCEEDED
            reason = (f'{"aborted" if status == _ABORTED else f"status {status}"} at '
                      f'{result.position * MM_PER_M:.3f} mm (reached_goal {result.reached_goal}, '
                      f'stalled {result.stalled})')
            self.arm.gripper_ended(serial, True, ok, '' if ok else reason, result.stalled)

    # ------------------------------------------------------------------ end

    def close(self) -> None:
        """Stop the sender thread (the node's endpoints go with the node)."""
        self._outbox.put(None)
        self._sender.join(timeout=2.0)
