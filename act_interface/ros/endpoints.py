"""The ACT operations as ROS endpoints: a service per operation, an action per motion.

Each callback converts the request to plain values, calls ``ActCore.call`` and converts the
answer back; any exception becomes a ReturnId (the node always answers).  An action's execute
callback waits for the motion's end, sending feedback and passing a cancel on to the core.
"""

from __future__ import annotations

import threading
import time

from rclpy.action import CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup

from act_interface import errors
from act_interface.operations import OPERATIONS, action_class, srv_class
from act_interface.ros.actions import ReliableActionServer
from act_interface.ros.convert import carpos_msg, fill_response, request_to_args, return_id

__all__ = ['FEEDBACK_PERIOD_S', 'OperationEndpoints']

#: How often an action's execute callback sends feedback (and looks for a cancel request).
FEEDBACK_PERIOD_S = 0.05


class OperationEndpoints:
    """The 44 services and 12 actions of one node, served by ``core``.

    :param node: the rclpy node that owns the endpoints.
    :param core: the :class:`~act_interface.core.ActCore` answering them.
    :param recorder: a :class:`~act_interface.ros.recording.NodeRecording` logging every
        call, or ``None``.
    """

    def __init__(self, node, core, recorder=None):
        self.node = node
        self.core = core
        self.recorder = recorder
        self._services_group = ReentrantCallbackGroup()
        self._actions_group = ReentrantCallbackGroup()
        self._closing = threading.Event()  # shutdown: new goals refused, running ones end
        self.services = [
            node.create_service(srv_class(op), op.service, self._service_callback(op),
                                callback_group=self._services_group)
            for op in OPERATIONS]
        self.actions = [
            ReliableActionServer(node, action_class(op), op.service,
                                 execute_callback=self._action_callback(op),
                                 goal_callback=self._accept_goal,
                                 cancel_callback=lambda _g: CancelResponse.ACCEPT,
                                 callback_group=self._actions_group)
            for op in OPERATIONS if op.motion]

    def _accept_goal(self, _goal) -> GoalResponse:
        return GoalResponse.REJECT if self._closing.is_set() else GoalResponse.ACCEPT

    def end_goals(self, timeout_s: float) -> bool:
        """Shutdown, with the control loop stopped: refuse new goals, abort every goal in
        flight (its client gets the result), and wait until every result asked for was sent.

        Call it while the executor still spins (it sends the results); False on timeout.
        """
        self._closing.set()
        t_end = time.monotonic() + timeout_s
        return all(server.wait_idle(max(0.0, t_end - time.monotonic()))
                   for server in self.actions)

    def _service_callback(self, op):
        def callback(request, response):
            t0 = time.monotonic()
            stamp = self.node.get_clock().now().to_msg()
            try:
                code, comment, ans = self.core.call(op.idl, **request_to_args(request))
                if ans is not None:
                    fill_response(response, ans.values)
            except Exception as exc:  # noqa: BLE001 - the node must answer, whatever happens
                code, comment = errors.to_return_id(exc)
            response.return_id = return_id(code, comment)
            if self.recorder is not None:
                self.recorder.log_call(op, 'service', stamp, request, response,
                                       time.monotonic() - t0)
            return response
        return callback

    def _action_callback(self, op):
        cls = action_class(op)

        def execute(goal_handle):
            t0 = time.monotonic()
            stamp = self.node.get_clock().now().to_msg()
            result = cls.Result()
            try:
                code, comment, ans = self.core.call(op.idl, **request_to_args(goal_handle.request))
            except Exception as exc:  # noqa: BLE001
                (code, comment), ans = errors.to_return_id(exc), None
            if code != errors.OK:
                result.return_id = return_id(code, comment)
                goal_handle.abort()
            else:
                result.return_id = self._follow_motion(cls, goal_handle, ans.record)
            if self.recorder is not None:
                self.recorder.log_call(op, 'action', stamp, goal_handle.request, result,
                                       time.monotonic() - t0)
            return result
        return execute

    def _follow_motion(self, cls, goal_handle, rec):
        """Feedback until the queued motion ``rec`` ends; end the goal as it did (ReturnId)."""
        cancelled = False
        while not rec.done.wait(FEEDBACK_PERIOD_S):
            if self._closing.is_set():  # the control loop has stopped: the motion cannot end
                goal_handle.abort()
                return return_id(errors.NG, 'aborted: the node is shutting down')
            if goal_handle.is_cancel_requested and not cancelled:
                cancelled = True
                self.core.cancel_motion(rec.motion_id)
            goal_handle.publish_feedback(self._feedback(cls, rec.motion_id))
        if goal_handle.is_cancel_requested:
            goal_handle.canceled()
            return return_id(errors.OK, f'cancelled: {rec.comment}')
        if rec.code == errors.OK:
            goal_handle.succeed()
        else:
            goal_handle.abort()
        return return_id(rec.code, rec.comment)

    def _feedback(self, cls, motion_id: int):
        snap = self.core.snapshot()
        fb = cls.Feedback()
        ex = self.core.executor
        fb.progress = float(ex.progress) if ex.active_id == motion_id else 0.0
        fb.joint_pos = self.core.joints_from_si(snap.q)
        fb.car_pos = carpos_msg(self.core.carpos_of(snap))
        return fb
