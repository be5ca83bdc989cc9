"""The ``gripper_cmd`` action (control_msgs/GripperCommand): the ROS adapter of
:meth:`act_interface.core.ActCore.gripper_command`.

``command.position`` is the ACT gripper axis in metres (its ``closed`` .. ``open`` travel),
``command.max_effort`` the fingers' force limit in N (``<= 0``: the gripper's max force).  The
goal's gripper motion waits in the ACT queue; the goal ends (by the control loop, nothing waits)
once the motion ended and the fingers stand at the target
(``reached_goal``) or stall on an object (``stalled``), at most :data:`SETTLE_TIMEOUT_S`; a
stall succeeds with ``gripper_allow_stalling`` (the default).  Refusals abort at once with the
measured state in the result; every goal is logged in ``act_calls`` when recording.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from control_msgs.action import GripperCommand
from rclpy.callback_groups import ReentrantCallbackGroup

from act_interface import errors
from act_interface.ros.actions import CallbackActionServer
from act_interface.ros.convert import return_id
from act_interface.ros.endpoints import SHUTDOWN_TEXT
from act_interface.ros.trajectory_action import FEEDBACK_PERIOD_S, StandardAction, action_name

__all__ = ['GRIPPER_ACTION', 'SETTLE_TIMEOUT_S', 'GripperAction']

GRIPPER_ACTION = StandardAction('GripperCommand', 'control_msgs/action/GripperCommand')
#: after its motion, how long (s of the node's clock: simulated time when simulated) the goal
#: waits for the fingers to reach or stall
SETTLE_TIMEOUT_S = 2.0


class GripperAction:
    """The GripperCommand server of one node (only for a robot with a gripper)."""

    def __init__(self, node, core, values: dict, recorder=None):
        self.node = node
        self.core = core
        self.recorder = recorder
        self.allow_stalling = bool(values['gripper_allow_stalling'])
        self.name = action_name(values['gripper_controller_prefix'],
                                values['gripper_action_name'])
        # Goals not ended: goal UUID -> _GripperGoal (its motion, then the fingers' settling).
        self._following: dict[bytes, _GripperGoal] = {}
        self._feedback_due = 0.0   # monotonic s (the control loop's clock)
        self.server = CallbackActionServer(
            node, GripperCommand, self.name, start_callback=self._start,
            cancel_requested_callback=self._cancel_requested, closing=node.closing,
            callback_group=ReentrantCallbackGroup())

    def _start(self, goal_handle, end) -> None:
        """Queue the gripper motion; the control loop ends the goal once the fingers reached
        the target or stalled (:meth:`publish_feedback`)."""
        cmd = goal_handle.request.command
        g = _GripperGoal(goal_handle, end, float(cmd.position), time.monotonic(),
                         self.node.clock.now_msg())
        g.code, g.comment, ans = self.core.gripper_command(cmd.position, cmd.max_effort)
        if g.code != errors.OK:
            end(lambda gh: self.conclude(gh, g))
            return
        if self.node.closing.is_set():   # queued as the node shuts down: it will not run
            self.core.cancel_motion(ans.record.motion_id)
            end(self.shutdown_conclusion)
            return
        g.record = ans.record
        self._following[bytes(goal_handle.goal_id.uuid)] = g

        def motion_ended(rec):   # the fingers settle next (the control loop looks)
            g.code, g.comment = rec.code, rec.comment
            g.settle_until = self.node.clock.now_ns() + int(SETTLE_TIMEOUT_S * 1e9)
        ans.record.add_done_callback(motion_ended)

    def _cancel_requested(self, goal_handle) -> None:
        g = self._following.get(bytes(goal_handle.goal_id.uuid))
        if g is not None and g.settle_until is None:
            self.core.cancel_motion(g.record.motion_id)

    def publish_feedback(self, now: float) -> None:
        """Each control cycle: end the goals whose fingers reached the target, stalled, or
        did not within SETTLE_TIMEOUT_S; feedback of the others every FEEDBACK_PERIOD_S."""
        if not self._following:
            return
        due = now >= self._feedback_due
        if due:
            self._feedback_due = now + FEEDBACK_PERIOD_S
        for key, g in list(self._following.items()):
            if g.settle_until is None:   # its motion runs (or waits in the queue)
                if due:
                    g.goal_handle.publish_feedback(self._message(GripperCommand.Feedback(),
                                                                 g.target_m))
                continue
            out = self.core.gripper_outcome(g.target_m)
            if (g.code != errors.OK or g.goal_handle.is_cancel_requested or out.reached_goal
                    or out.stalled or self.node.clock.now_ns() > g.settle_until):
                del self._following[key]
                g.end(lambda gh, g=g: self.conclude(gh, g))

    def conclude(self, goal_handle, g) -> GripperCommand.Result:
        """End the goal as its motion and the fingers did; its result (logged when
        recording)."""
        result, code, comment = self._outcome(goal_handle, g)
        if self.recorder is not None:
            self.recorder.log_call(GRIPPER_ACTION, 'action', g.stamp, goal_handle.request,
                                   result, time.monotonic() - g.t0,
                                   return_id=return_id(code, comment))
        return result

    def _outcome(self, goal_handle, g):
        code, comment = g.code, g.comment
        result = self._message(GripperCommand.Result(), g.target_m)
        if goal_handle.is_cancel_requested:
            goal_handle.canceled()
            return result, code, f'cancelled: {comment}'
        if code == errors.OK and (result.reached_goal or (result.stalled and self.allow_stalling)):
            goal_handle.succeed()
            what = 'reached the goal' if result.reached_goal else 'stalled on an object'
            return result, code, f'{what} at {result.position * 1000:.3f} mm'
        goal_handle.abort()
        if code == errors.OK:
            code = errors.NG
            comment = ('stalled on an object (gripper_allow_stalling is false)' if result.stalled
                       else f'the fingers did not reach the goal within {SETTLE_TIMEOUT_S:g} s')
        # GripperCommand's result has no error field: the reason goes to the log
        self.node.get_logger().warning(f'{self.name}: goal aborted: {comment}')
        return result, code, comment

    def shutdown_conclusion(self, goal_handle) -> GripperCommand.Result:
        """End a goal in flight at shutdown (the control loop has stopped)."""
        goal_handle.abort()
        # GripperCommand's result has no error field: the reason goes to the log
        self.node.get_logger().warning(f'{self.name}: goal aborted: {SHUTDOWN_TEXT}')
        return GripperCommand.Result()

    def _message(self, msg, target_m: float):
        out = self.core.gripper_outcome(target_m)
        msg.position, msg.effort = out.position_m, out.effort_n
        msg.stalled, msg.reached_goal = out.stalled, out.reached_goal
        return msg


@dataclass
class _GripperGoal:
    """One gripper goal between its start and its end."""

    goal_handle: object
    end: object                 # CallbackActionServer's end(conclude)
    target_m: float
    t0: float                   # monotonic s at the start
    stamp: object               # the call's time for act_calls
    code: int = errors.OK
    comment: str = ''
    record: object = None       # the gripper motion's MotionRecord
    settle_until: int | None = None     # ns of the node clock; set once the motion ended
