"""The ACT operations as ROS endpoints: a service per operation, an action per motion.

Each callback converts the request to plain values, calls ``ActCore.call`` and converts the
answer back; any exception becomes a ReturnId (the node always answers).  An action goal
queues its motion and returns; the motion's end (told by the control loop through the
record's done callback) ends the goal on the executor.  Nothing waits for a motion: the
control loop sends the feedback of the goals that run
(:meth:`OperationEndpoints.publish_feedback`), a cancel is passed on to the core when it comes.
"""

from __future__ import annotations

import threading
import time

from rclpy.callback_groups import ReentrantCallbackGroup

from act_interface import errors
from act_interface.ros.convert import carpos_msg, fill_response, request_to_args, return_id
from act_interface.ros.goals import SHUTDOWN_TEXT, GoalTracker, end_goals
from act_interface.ros.operations import OPERATIONS, action_class, srv_class

__all__ = ['OperationEndpoints']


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
        self.closing = threading.Event()  # shutdown: new goals refused, running ones end
        self.services = [
            node.create_service(srv_class(op), op.service, self._service_callback(op),
                                callback_group=self._services_group)
            for op in OPERATIONS]
        # Motion goals that run (their data: the MotionRecord), feedback every 50 ms
        self.goals = GoalTracker(node, core, self.closing)
        self.actions = [
            self.goals.serve(action_class(op), op.service, self._action_start(op),
                             self._shutdown_result(action_class(op)),
                             callback_group=self._actions_group)
            for op in OPERATIONS if op.motion]

    def end_goals(self, timeout_s: float, others=()) -> bool:
        """Shutdown, with the control loop stopped: abort every goal in flight, of these
        actions and of ``others`` (the node's other :class:`GoalTracker`), and wait until
        every result asked for was sent (:func:`~act_interface.ros.goals.end_goals`)."""
        return end_goals([self.goals, *others], timeout_s)

    @staticmethod
    def _shutdown_result(cls):
        return lambda: cls.Result(return_id=return_id(errors.NG, SHUTDOWN_TEXT))

    def _service_callback(self, op):
        def callback(request, response):
            t0 = time.monotonic()
            stamp = self._stamp()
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

    def _stamp(self):
        """The call's time for the recording (``None`` without one: not needed)."""
        # wall or simulated time, as every stamp of the node
        return None if self.recorder is None else self.node.clock.now_msg()

    def _action_start(self, op):
        cls = action_class(op)

        def start(goal) -> None:
            """Queue the motion; its record's end (the control loop) ends the goal."""
            t0 = time.monotonic()
            stamp = self._stamp()
            try:
                code, comment, ans = self.core.call(op.idl, **request_to_args(goal.handle.request))
            except Exception as exc:  # noqa: BLE001
                (code, comment), ans = errors.to_return_id(exc), None

            def conclude(gh):
                if code != errors.OK:
                    result_id = return_id(code, comment)
                    gh.abort()
                else:
                    result_id = self._end_as_motion(gh, ans.record)
                result = cls.Result(return_id=result_id)
                if self.recorder is not None:
                    self.recorder.log_call(op, 'action', stamp, gh.request, result,
                                           time.monotonic() - t0)
                return result
            if code != errors.OK:
                goal.end(conclude)
            elif self.goals.follow(goal, ans.record, ans.record.motion_id):
                # the control loop (or a service) ends the motion
                ans.record.add_done_callback(lambda _rec: self.goals.finish(goal, conclude))
        return start

    @staticmethod
    def _end_as_motion(goal_handle, rec):
        """End the goal as its motion ``rec`` ended; its ReturnId."""
        if goal_handle.is_cancel_requested:
            goal_handle.canceled()
            return return_id(errors.OK, f'cancelled: {rec.comment}')
        if rec.code == errors.OK:
            goal_handle.succeed()
        else:
            goal_handle.abort()
        return return_id(rec.code, rec.comment)

    def publish_feedback(self, snap, now: float) -> None:
        """Feedback of every motion goal that runs, when due (the control loop calls it each
        cycle with its snapshot, as it publishes the topics)."""
        self.goals.publish_feedback(now, lambda goal: None if goal.data.done.is_set() else
                                    self._feedback(goal.action_type, goal.data.motion_id, snap))

    def _feedback(self, cls, motion_id: int, snap):
        fb = cls.Feedback()
        ex = self.core.executor
        fb.progress = float(ex.progress) if ex.active_id == motion_id else 0.0
        fb.joint_pos = self.core.joints_from_si(snap.q)
        fb.car_pos = carpos_msg(self.core.carpos_of(snap))
        return fb
