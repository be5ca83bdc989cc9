"""The trajectory controller of one arm on the ROS graph, as ros2_controllers'
joint_trajectory_controller (JTC): the ``follow_joint_trajectory`` action
(control_msgs/FollowJointTrajectory) and the ``joint_trajectory`` topic
(trajectory_msgs/JointTrajectory), beside them ``controller_state`` and ``query_state``
(:mod:`~act_interface.ros.trajectory_state`); the ROS adapter of
:class:`act_interface.core.trajectories.TrajectoryOps`.

A goal JTC would reject (and one this node cannot run whatever the arm's state, or one sent
while the servos are off or an alarm is active) is **rejected at the goal response**, the
reason logged (and recorded in ``act_calls``).  An accepted goal replaces the trajectory that
runs or waits at the end of the queue (that goal ends aborted, "preempted", as in JTC) or
queues behind the ACT motions; one that cannot run after all (a limit, a collision) ends at
once aborted with its code and reason.  A ``joint_trajectory`` message does the same without
a goal; a goal whose trajectory it replaces goes on with the new one (JTC).  While a trajectory
runs the control loop sends the feedback (desired, actual, error); a cancel is passed on to
the core (the arm decelerates on the trajectory's path).
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass

from control_msgs.action import FollowJointTrajectory
from rclpy.callback_groups import ReentrantCallbackGroup
from trajectory_msgs.msg import JointTrajectory

from act_interface import errors
from act_interface.core.trajectory_goal import (
    FJT_CODE_NAMES,
    INVALID_GOAL,
    SUCCESSFUL,
    JointTolerance,
    TrajectoryDefaults,
    TrajectoryGoal,
    TrajectoryGoalError,
    TrajectoryPoint,
)
from act_interface.core.trajectory_monitor import PREEMPTED_TEXT
from act_interface.ros import params
from act_interface.ros.convert import return_id
from act_interface.ros.goals import SHUTDOWN_TEXT, GoalTracker
from act_interface.ros.trajectory_state import TrajectoryState, point_msg

__all__ = ['StandardAction', 'TrajectoryAction', 'action_name', 'defaults_from_params',
           'goal_from_msg']


@dataclass(frozen=True)
class StandardAction:
    """What ``NodeRecording.log_call`` needs to know of a non-ACT action."""

    idl: str
    action_type: str
    srv_type: str = ''


FJT_ACTION = StandardAction('FollowJointTrajectory', 'control_msgs/action/FollowJointTrajectory')


def action_name(prefix: str, name: str) -> str:
    """``prefix/name`` relative to the namespace (``name`` alone without a prefix)."""
    prefix = prefix.strip('/')
    return f'{prefix}/{name}' if prefix else name


def defaults_from_params(values: dict, joint_names) -> TrajectoryDefaults:
    """The core's tolerance defaults from the node parameters (JTC's names:
    ``constraints.<joint>.trajectory / goal``, ``constraints.goal_time``,
    ``constraints.stopped_velocity_tolerance``, ``allow_partial_joints_goal``; ours:
    ``trajectory_start_tolerance_rad / _m``, ``trajectory_limit_tolerance``)."""
    return TrajectoryDefaults(
        trajectory={j: float(values.get(f'constraints.{j}.trajectory', 0.0))
                    for j in joint_names},
        goal={j: float(values.get(f'constraints.{j}.goal', 0.0)) for j in joint_names},
        stopped_velocity_tolerance=float(values['constraints.stopped_velocity_tolerance']),
        goal_time_s=float(values['constraints.goal_time']),
        allow_partial_joints_goal=bool(values['allow_partial_joints_goal']),
        start_tolerance_rad=float(values['trajectory_start_tolerance_rad']),
        start_tolerance_m=float(values['trajectory_start_tolerance_m']),
        limit_tolerance=float(values['trajectory_limit_tolerance']))


def _seconds(d) -> float:
    return d.sec + d.nanosec * 1e-9


def _tolerances(items) -> list[JointTolerance]:
    return [JointTolerance(t.name, t.position, t.velocity, t.acceleration) for t in items]


def trajectory_from_msg(traj, **extra) -> TrajectoryGoal:
    """The core's plain goal of a trajectory_msgs/JointTrajectory (stamp in ns)."""
    stamp = traj.header.stamp
    points = [TrajectoryPoint(_seconds(p.time_from_start), list(p.positions),
                              list(p.velocities), list(p.accelerations), list(p.effort))
              for p in traj.points]
    return TrajectoryGoal(list(traj.joint_names), points,
                          start_stamp_ns=stamp.sec * 1_000_000_000 + stamp.nanosec, **extra)


def goal_from_msg(msg) -> TrajectoryGoal:
    """The core's plain goal of a FollowJointTrajectory goal message."""
    multi = list(msg.multi_dof_trajectory.joint_names)
    if msg.multi_dof_trajectory.points and not multi:
        multi = ['(unnamed)']
    components = [t.joint_name for t in (*msg.component_path_tolerance,
                                         *msg.component_goal_tolerance)]
    return trajectory_from_msg(msg.trajectory, path_tolerance=_tolerances(msg.path_tolerance),
                               goal_tolerance=_tolerances(msg.goal_tolerance),
                               goal_time_tolerance_s=_seconds(msg.goal_time_tolerance),
                               multi_dof_joint_names=multi,
                               component_tolerance_joints=components)


class TrajectoryAction:
    """The FollowJointTrajectory server, the joint_trajectory subscription, controller_state
    and query_state of one node.

    Goals start and end by callback (:class:`~act_interface.ros.goals.GoalTracker`): the
    start places the trajectory's motion, the motion record's end (the control loop) ends
    the goal, the control loop sends the feedback (:meth:`publish_feedback`); nothing waits
    for a trajectory.
    """

    def __init__(self, node, core, values: dict, recorder=None, rates: dict | None = None):
        self.node = node
        self.core = core
        self.recorder = recorder
        self.log = node.get_logger()
        self.joint_names = list(core.cfg.joint_names)
        # JTC's per-joint tolerances, for this arm's joints; like JTC's, they may change at
        # run time (for the goals that come next)
        self._values = {**values, **params.declare_joint_constraints(node, self.joint_names)}
        core.trajectories.defaults = defaults_from_params(self._values, self.joint_names)
        core.trajectories.now_ns = node.clock.now_ns
        node.add_post_set_parameters_callback(self._on_parameters_set)
        prefix = values['trajectory_controller_prefix']
        self.name = action_name(prefix, values['trajectory_action_name'])
        self.state = TrajectoryState(node, core, lambda n: action_name(prefix, n),
                                     rates if rates is not None else {})
        # Goals whose trajectory is queued or runs (their data: the TrajectoryRun); a cancel
        # reaches the motion while the run's outcome is open
        self.goals = GoalTracker(
            node, core, node.closing,
            motion_to_cancel=lambda run: run.motion_id if run.error_code is None else None)
        group = ReentrantCallbackGroup()
        self.server = self.goals.serve(
            FollowJointTrajectory, self.name, self._start, self._shutdown_result,
            goal_callback=self._goal_received, callback_group=group)
        self.topic = action_name(prefix, 'joint_trajectory')
        self.sub = node.create_subscription(JointTrajectory, self.topic, self._on_trajectory,
                                            10, callback_group=group)
        self.rejected = 0
        self._topic_serial = 0     # joint_trajectory messages received (the newest wins)
        self._topic_lock = threading.Lock()

    @property
    def published_states(self) -> int:
        return self.state.published

    def _on_parameters_set(self, changed) -> None:
        """New tolerance defaults (parameters changed, checked by the node): for the goals
        that come next."""
        mine = {p.name: p.value for p in changed if p.name in params.TRAJECTORY_PARAMETERS
                or params.JOINT_CONSTRAINT.match(p.name)}
        if mine:
            self._values.update(mine)
            self.core.trajectories.defaults = defaults_from_params(self._values,
                                                                   self.joint_names)

    # ------------------------------------------------------------------ goals
    def _goal_received(self, goal_msg) -> bool:
        """Accept or reject at the goal response (JTC's goal_received_callback)."""
        t0 = time.monotonic()
        try:
            prepared = self.core.trajectories.check(goal_from_msg(goal_msg))
        except TrajectoryGoalError as exc:
            self.rejected += 1
            self.log.error(f'{self.name}: goal rejected: {exc.message}')
            self._log(goal_msg, FollowJointTrajectory.Result(
                error_code=exc.error_code, error_string=f'rejected: {exc.message}'),
                time.monotonic() - t0)
            return False
        for note in prepared.notes:
            self.log.error(f'{self.name}: {note}')
        return True

    def _start(self, goal) -> None:
        """Place the goal's trajectory; its motion's end (or its successor's) ends the goal."""
        t0 = time.monotonic()
        run = goal.data = self.core.trajectories.follow(goal_from_msg(goal.handle.request))

        def conclude(gh):
            result = self.conclude(gh, goal.data)
            self._log(gh.request, result, time.monotonic() - t0)
            return result
        if not run.accepted:
            self.log.error(f'{self.name}: goal aborted before it moved: {run.error_string}')
            goal.end(conclude)
            return
        if not self.goals.follow(goal, run, run.motion_id):
            return

        def motion_ended(_rec):   # the control loop (or a service) ended the motion
            successor = goal.data.successor
            if successor is not None:      # a joint_trajectory message carries it on
                goal.data = successor
                successor.record.add_done_callback(motion_ended)
                return
            self.goals.finish(goal, conclude)
        run.record.add_done_callback(motion_ended)

    @staticmethod
    def conclude(goal_handle, run) -> FollowJointTrajectory.Result:
        """End the goal as its trajectory ended (or was refused); its result."""
        result = FollowJointTrajectory.Result()
        if not run.accepted:
            result.error_code, result.error_string = run.error_code, run.error_string
            goal_handle.abort()
            return result
        code, text = run.result()
        if goal_handle.is_cancel_requested and code != SUCCESSFUL:
            # JTC's canceled result: SUCCESSFUL; the text says what the arm did
            result.error_code = SUCCESSFUL
            result.error_string = text if text.startswith('cancelled') else f'cancelled: {text}'
            goal_handle.canceled()
        else:
            result.error_code, result.error_string = code, text
            (goal_handle.succeed if code == SUCCESSFUL else goal_handle.abort)()
        return result

    @staticmethod
    def _shutdown_result() -> FollowJointTrajectory.Result:
        """The result of a goal in flight at shutdown (the control loop has stopped)."""
        return FollowJointTrajectory.Result(error_code=INVALID_GOAL, error_string=SHUTDOWN_TEXT)

    def _log(self, request, result, duration_s: float) -> None:
        if self.recorder is None:
            return
        ok = result.error_code == SUCCESSFUL
        rid = return_id(errors.OK if ok else errors.NG,
                        f'{FJT_CODE_NAMES.get(result.error_code, result.error_code)}: '
                        f'{result.error_string}')
        self.recorder.log_call(FJT_ACTION, 'action', self.node.clock.now_msg(), request,
                               result, duration_s, return_id=rid)

    # ------------------------------------------------------------------ the topic
    def _on_trajectory(self, msg) -> None:
        """A joint_trajectory message: replaces the trajectory as a goal would (JTC's
        topic_callback: an invalid message is logged and changes nothing)."""
        traj = self.core.trajectories
        try:
            prepared = traj.check(trajectory_from_msg(msg))
        except TrajectoryGoalError as exc:
            self.log.error(f'{self.topic}: message ignored: {exc.message}')
            return
        with self._topic_lock:
            self._topic_serial += 1
            serial = self._topic_serial
        run = traj.follow(prepared, source='topic',
                          superseded=lambda: self._topic_serial != serial)
        if run.superseded:
            return
        if not run.accepted:
            self.log.error(f'{self.topic}: the trajectory cannot run: {run.error_string}')
            return

        def ended(_rec):
            code, text = run.result()
            # ended by a newer trajectory: how a streaming client works (JTC logs nothing)
            if code != SUCCESSFUL and run.successor is None and text != PREEMPTED_TEXT:
                self.log.warning(f'{self.topic}: {FJT_CODE_NAMES.get(code, code)}: {text}')
        run.record.add_done_callback(ended)

    # ------------------------------------------------------------------ the control loop
    def publish_feedback(self, snap, now: float) -> None:
        """controller_state when due, and the feedback of the running goal every
        ``goals.FEEDBACK_PERIOD_S`` (the control loop calls it each cycle, after the cycle's
        topics; ``now``: monotonic s)."""
        self.state.publish(snap, now)
        self.goals.publish_feedback(now, lambda goal: self._feedback(goal.data))

    def _feedback(self, run):
        """The feedback of the goal following ``run`` (``None`` unless its motion runs)."""
        fb = run.feedback() if run.motion_id == self.core.executor.active_id else None
        if fb is None:
            return None
        msg = FollowJointTrajectory.Feedback()
        msg.header.stamp = self.node.clock.now_msg()
        msg.joint_names = self.joint_names
        msg.desired = point_msg(*fb.desired, t_s=fb.t_s)
        # as JTC with position + velocity state interfaces: no measured accelerations
        msg.actual = point_msg(fb.actual[0], fb.actual[1], t_s=fb.t_s)
        msg.error = point_msg(fb.error[0], fb.error[1], t_s=fb.t_s)
        return msg
