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
from act_interface.ros.convert import return_id
from act_interface.ros.goals import SHUTDOWN_TEXT, GoalTracker
from act_interface.ros.trajectory_action import StandardAction, action_name
from act_interface.units import MM_PER_M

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
        # Goals not ended (their data: a _GripperGoal: its motion, then the fingers'
        # settling); a cancel reaches the motion until it has ended
        self.goals = GoalTracker(
            node, core, node.closing,
            motion_to_cancel=lambda g: g.record.motion_id if g.settle_until is None else None)
        self.server = self.goals.serve(GripperCommand, self.name, self._start,
                                       self._shutdown_result,
                                       callback_group=ReentrantCallbackGroup())

    def _start(self, goal) -> None:
        """Queue the gripper motion; the control loop ends the goal once the fingers reached
        the target or stalled (:meth:`publish_feedback`)."""
        cmd = goal.handle.request.command
        g = _GripperGoal(float(cmd.position), time.monotonic(), self.node.clock.now_msg())
        g.code, g.comment, ans = self.core.gripper_command(cmd.position, cmd.max_effort)
        if g.code != errors.OK:
            goal.end(lambda gh: self.conclude(gh, g))
            return
        g.record = ans.record
        if not self.goals.follow(goal, g, ans.record.motion_id):
            return

        def motion_ended(rec):   # the fingers settle next (the control loop looks)
            g.code, g.comment = rec.code, rec.comment
            g.settle_until = self.node.clock.now_ns() + int(SETTLE_TIMEOUT_S * 1e9)
        ans.record.add_done_callback(motion_ended)

    def publish_feedback(self, now: float) -> None:
        """Each control cycle: feedback of the goals whose motion runs or waits, when due; end
        those whose fingers reached the target, stalled, or did not within SETTLE_TIMEOUT_S."""
        self.goals.publish_feedback(now, self._feedback)
        for goal in list(self.goals.live.values()):
            g = goal.data
            if g.settle_until is None:   # its motion runs (or waits in the queue)
                continue
            out = self.core.gripper_outcome(g.target_m)
            if (g.code != errors.OK or goal.handle.is_cancel_requested or out.reached_goal
                    or out.stalled or self.node.clock.now_ns() > g.settle_until):
                self.goals.finish(goal, lambda gh, g=g: self.conclude(gh, g))

    def _feedback(self, goal):
        """The feedback of a goal whose motion runs or waits (``None`` once it settles)."""
        if goal.data.settle_until is not None:
            return None
        return self._message(GripperCommand.Feedback(), goal.data.target_m)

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
            return result, code, f'{what} at {result.position * MM_PER_M:.3f} mm'
        goal_handle.abort()
        if code == errors.OK:
            code = errors.NG
            comment = ('stalled on an object (gripper_allow_stalling is false)' if result.stalled
                       else f'the fingers did not reach the goal within {SETTLE_TIMEOUT_S:g} s')
        # GripperCommand's result has no error field: the reason goes to the log
        self.node.get_logger().warning(f'{self.name}: goal aborted: {comment}')
        return result, code, comment

    def _shutdown_result(self) -> GripperCommand.Result:
        """The result of a goal in flight at shutdown (the control loop has stopped)."""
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
    """What one gripper goal follows between its start and its end."""

    target_m: float
    t0: float                   # monotonic s at the start
    stamp: object               # the call's time for act_calls
    code: int = errors.OK
    comment: str = ''
    record: object = None       # the gripper motion's MotionRecord
    settle_until: int | None = None     # ns of the node clock; set once the motion ended
