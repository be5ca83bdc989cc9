"""The ``gripper_cmd`` action (control_msgs/GripperCommand): the ROS adapter of
:meth:`act_interface.core.ActCore.gripper_command`.

``command.position`` is the ACT gripper axis in metres (its ``closed`` .. ``open`` travel),
``command.max_effort`` the fingers' force limit in N (``<= 0``: the gripper's max force).  The
goal waits for its gripper motion in the ACT queue, then until the fingers stand at the target
(``reached_goal``) or stall on an object (``stalled``), at most :data:`SETTLE_TIMEOUT_S`; a
stall succeeds with ``gripper_allow_stalling`` (the default).  Refusals abort at once with the
measured state in the result; every goal is logged in ``act_calls`` when recording.
"""

from __future__ import annotations

import time

from control_msgs.action import GripperCommand
from rclpy.action import CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup

from act_interface import errors
from act_interface.ros.actions import ReliableActionServer
from act_interface.ros.convert import return_id
from act_interface.ros.endpoints import SHUTDOWN_TEXT
from act_interface.ros.trajectory_action import FEEDBACK_PERIOD_S, StandardAction, action_name

__all__ = ['GRIPPER_ACTION', 'SETTLE_TIMEOUT_S', 'GripperAction']

GRIPPER_ACTION = StandardAction('GripperCommand', 'control_msgs/action/GripperCommand')
#: after its motion, how long (wall-clock s) the goal waits for the fingers to reach or stall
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
        self.server = ReliableActionServer(
            node, GripperCommand, self.name, execute_callback=self.execute,
            goal_callback=lambda _g: (GoalResponse.REJECT if node.closing.is_set()
                                     else GoalResponse.ACCEPT),
            cancel_callback=lambda _g: CancelResponse.ACCEPT,
            callback_group=ReentrantCallbackGroup())

    def execute(self, goal_handle):
        t0 = time.monotonic()
        stamp = self.node.get_clock().now().to_msg()
        cmd = goal_handle.request.command
        code, comment, ans = self.core.gripper_command(cmd.position, cmd.max_effort)
        result, code, comment = self.follow(goal_handle, code, comment, ans, cmd.position)
        if self.recorder is not None:
            self.recorder.log_call(GRIPPER_ACTION, 'action', stamp, goal_handle.request, result,
                                   time.monotonic() - t0, return_id=return_id(code, comment))
        return result

    def follow(self, goal_handle, code: int, comment: str, ans, target_m: float):
        """Wait for the gripper motion and then for the fingers; ``(result, code, comment)``."""
        if code == errors.OK:
            rec = ans.record
            cancelled = False
            while not rec.done.wait(FEEDBACK_PERIOD_S):
                if self.node.closing.is_set():   # the control loop stopped: no end comes
                    goal_handle.abort()
                    return GripperCommand.Result(), errors.NG, SHUTDOWN_TEXT
                if goal_handle.is_cancel_requested and not cancelled:
                    cancelled = True
                    self.core.cancel_motion(rec.motion_id)
                goal_handle.publish_feedback(self._message(GripperCommand.Feedback(),
                                                           target_m))
            code, comment = rec.code, rec.comment
        t_end = time.monotonic() + SETTLE_TIMEOUT_S
        while (code == errors.OK and not goal_handle.is_cancel_requested
               and not self.node.closing.is_set()):
            out = self.core.gripper_outcome(target_m)
            if out.reached_goal or out.stalled or time.monotonic() > t_end:
                break
            time.sleep(FEEDBACK_PERIOD_S / 5)
        result = self._message(GripperCommand.Result(), target_m)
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

    def _message(self, msg, target_m: float):
        out = self.core.gripper_outcome(target_m)
        msg.position, msg.effort = out.position_m, out.effort_n
        msg.stalled, msg.reached_goal = out.stalled, out.reached_goal
        return msg
