"""The ``follow_joint_trajectory`` action (control_msgs/FollowJointTrajectory) and the
``controller_state`` topic of one arm: the ROS adapter of
:meth:`act_interface.core.ActCore.follow_joint_trajectory`.

Every goal is accepted; one the core refuses ends at once as aborted with its control_msgs
error code and reason in the result (control_msgs codes travel only in results).  An accepted
goal's motion waits in the ACT queue; while its trajectory runs the control loop sends feedback
(desired, actual, error) and ``controller_state``; a cancel is passed on to the core (the arm
decelerates on the trajectory's path).  Every goal is logged in ``act_calls`` when recording.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from builtin_interfaces.msg import Duration
from control_msgs.action import FollowJointTrajectory
from control_msgs.msg import JointTrajectoryControllerState
from rclpy.callback_groups import ReentrantCallbackGroup
from trajectory_msgs.msg import JointTrajectoryPoint

from act_interface import errors
from act_interface.core.trajectory_goal import (
    FJT_CODE_NAMES,
    INVALID_GOAL,
    SUCCESSFUL,
    JointTolerance,
    TrajectoryDefaults,
    TrajectoryGoal,
    TrajectoryPoint,
)
from act_interface.ros.actions import CallbackActionServer
from act_interface.ros.convert import return_id
from act_interface.ros.endpoints import SHUTDOWN_TEXT

__all__ = ['FEEDBACK_PERIOD_S', 'StandardAction', 'TrajectoryAction', 'action_name',
           'defaults_from_params', 'goal_from_msg']

#: feedback and controller_state period while a trajectory runs (50 Hz asked: >= 20 Hz with a
#: margin for a loaded machine; measured 47 Hz on 2 shared cores)
FEEDBACK_PERIOD_S = 0.02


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


def defaults_from_params(values: dict) -> TrajectoryDefaults:
    """The core's tolerance defaults from the node parameters ``trajectory_*``."""
    fields = TrajectoryDefaults.__dataclass_fields__
    return TrajectoryDefaults(**{k: float(values[f'trajectory_{k}']) for k in fields})


def _seconds(d) -> float:
    return d.sec + d.nanosec * 1e-9


def _tolerances(items) -> list[JointTolerance]:
    return [JointTolerance(t.name, t.position, t.velocity, t.acceleration) for t in items]


def goal_from_msg(msg, now_ns: int) -> TrajectoryGoal:
    """The core's plain goal of a FollowJointTrajectory goal message received at ``now_ns``."""
    traj = msg.trajectory
    stamp = traj.header.stamp
    points = [TrajectoryPoint(_seconds(p.time_from_start), list(p.positions),
                              list(p.velocities), list(p.accelerations), list(p.effort))
              for p in traj.points]
    multi = list(msg.multi_dof_trajectory.joint_names)
    if msg.multi_dof_trajectory.points and not multi:
        multi = ['(unnamed)']
    components = [t.joint_name for t in (*msg.component_path_tolerance,
                                         *msg.component_goal_tolerance)]
    return TrajectoryGoal(list(traj.joint_names), points,
                          start_stamp_ns=stamp.sec * 1_000_000_000 + stamp.nanosec,
                          received_ns=int(now_ns),
                          path_tolerance=_tolerances(msg.path_tolerance),
                          goal_tolerance=_tolerances(msg.goal_tolerance),
                          goal_time_tolerance_s=_seconds(msg.goal_time_tolerance),
                          multi_dof_joint_names=multi, component_tolerance_joints=components)


def _point(state, t_s: float | None = None) -> JointTrajectoryPoint:
    q, qd, qdd = state
    p = JointTrajectoryPoint(positions=q.tolist(), velocities=qd.tolist(),
                             accelerations=qdd.tolist())
    if t_s is not None:
        p.time_from_start = Duration(sec=int(t_s), nanosec=int((t_s % 1.0) * 1e9))
    return p


class TrajectoryAction:
    """The FollowJointTrajectory server and the controller_state publisher of one node.

    Goals start and end by callback (:class:`~act_interface.ros.actions.CallbackActionServer`):
    the start queues the trajectory's motion, the motion record's end (the control loop)
    ends the goal, the control loop sends the feedback (:meth:`publish_feedback`); nothing
    waits for a trajectory.
    """

    def __init__(self, node, core, values: dict, recorder=None):
        self.node = node
        self.core = core
        self.recorder = recorder
        self.joint_names = list(core.cfg.joint_names)
        core.trajectories.defaults = defaults_from_params(values)
        self.name = action_name(values['trajectory_controller_prefix'],
                                values['trajectory_action_name'])
        state_topic = action_name(values['trajectory_controller_prefix'], 'controller_state')
        self.pub_state = node.create_publisher(JointTrajectoryControllerState, state_topic, 10)
        # Goals whose trajectory is queued or runs: goal UUID -> (goal handle, TrajectoryRun).
        self._following: dict[bytes, tuple] = {}
        self._feedback_due = 0.0   # monotonic s (the control loop's clock)
        self.server = CallbackActionServer(
            node, FollowJointTrajectory, self.name, start_callback=self._start,
            cancel_requested_callback=self._cancel_requested, closing=node.closing,
            callback_group=ReentrantCallbackGroup())
        self.published_states = 0

    def _start(self, goal_handle, end) -> None:
        """Check and queue the goal's trajectory; its motion's end ends the goal."""
        t0 = time.monotonic()
        stamp = self.node.get_clock().now()
        goal = goal_from_msg(goal_handle.request, stamp.nanoseconds)
        run = self.core.follow_joint_trajectory(goal)

        def conclude(gh):
            result = self.conclude(gh, run)
            self._log(gh, stamp, result, time.monotonic() - t0)
            return result
        if not run.accepted:
            end(conclude)
            return
        if self.node.closing.is_set():   # queued as the node shuts down: it will not run
            self.core.cancel_motion(run.motion_id)
            end(self.shutdown_conclusion)
            return
        key = bytes(goal_handle.goal_id.uuid)
        self._following[key] = (goal_handle, run)

        def motion_ended(_rec):   # the control loop (or a service) ended the motion
            self._following.pop(key, None)
            end(conclude)
        run.record.add_done_callback(motion_ended)

    def _cancel_requested(self, goal_handle) -> None:
        """A cancel: the arm decelerates on the trajectory's path (or the motion is dropped)."""
        following = self._following.get(bytes(goal_handle.goal_id.uuid))
        if following is not None:
            self.core.cancel_motion(following[1].motion_id)

    @staticmethod
    def conclude(goal_handle, run) -> FollowJointTrajectory.Result:
        """End the goal as its trajectory ended (or was refused); its result."""
        result = FollowJointTrajectory.Result()
        if not run.accepted:
            result.error_code, result.error_string = run.error_code, run.error_string
            goal_handle.abort()
            return result
        code, text = run.result()
        if goal_handle.is_cancel_requested:
            result.error_code, result.error_string = SUCCESSFUL, f'cancelled: {text}'
            goal_handle.canceled()
        else:
            result.error_code, result.error_string = code, text
            (goal_handle.succeed if code == SUCCESSFUL else goal_handle.abort)()
        return result

    @staticmethod
    def shutdown_conclusion(goal_handle) -> FollowJointTrajectory.Result:
        """End a goal in flight at shutdown (the control loop has stopped)."""
        goal_handle.abort()
        return FollowJointTrajectory.Result(error_code=INVALID_GOAL, error_string=SHUTDOWN_TEXT)

    def _log(self, goal_handle, stamp, result, duration_s: float) -> None:
        if self.recorder is None:
            return
        ok = result.error_code == SUCCESSFUL
        rid = return_id(errors.OK if ok else errors.NG,
                        f'{FJT_CODE_NAMES.get(result.error_code, result.error_code)}: '
                        f'{result.error_string}')
        self.recorder.log_call(FJT_ACTION, 'action', stamp.to_msg(), goal_handle.request,
                               result, duration_s, return_id=rid)

    def publish_feedback(self, now: float) -> None:
        """Feedback and controller_state of the running trajectory, every FEEDBACK_PERIOD_S
        (the control loop calls it each cycle, after the cycle's topics)."""
        if not self._following or now < self._feedback_due:
            return
        self._feedback_due = now + FEEDBACK_PERIOD_S
        active = self.core.executor.active_id
        for goal_handle, run in list(self._following.values()):
            if run.motion_id == active:
                fb = run.feedback()
                if fb is not None:
                    self._publish(goal_handle, fb)

    def _publish(self, goal_handle, fb) -> None:
        header_stamp = self.node.get_clock().now().to_msg()
        msg = FollowJointTrajectory.Feedback()
        msg.header.stamp = header_stamp
        msg.joint_names = self.joint_names
        msg.desired = _point(fb.desired, fb.t_s)
        msg.actual = _point(fb.actual, fb.t_s)
        msg.error = _point(fb.error, fb.t_s)
        goal_handle.publish_feedback(msg)
        st = JointTrajectoryControllerState()
        st.header.stamp = header_stamp
        st.joint_names = self.joint_names
        st.reference = msg.desired
        st.feedback = msg.actual
        st.error = msg.error
        st.output = msg.desired         # position-controlled drives: the command is the reference
        st.speed_scaling_factor = 1.0
        self.pub_state.publish(st)
        self.published_states += 1
