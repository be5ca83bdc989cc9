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
from act_interface.ros.actions import CallbackActionServer
from act_interface.ros.convert import carpos_msg, fill_response, request_to_args, return_id
from act_interface.ros.operations import OPERATIONS, action_class, srv_class

__all__ = ['FEEDBACK_PERIOD_S', 'SHUTDOWN_TEXT', 'OperationEndpoints']

#: How often the goals that run get feedback.
FEEDBACK_PERIOD_S = 0.05
#: why a goal in flight ended when the node shut down (the control loop had stopped)
SHUTDOWN_TEXT = 'aborted: the node is shutting down'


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
        # Motion goals that run: goal UUID -> (goal handle, action class, MotionRecord).
        self._following: dict[bytes, tuple] = {}
        self.actions = [
            CallbackActionServer(node, action_class(op), op.service,
                                 start_callback=self._action_start(op),
                                 cancel_requested_callback=self._cancel_requested,
                                 closing=self.closing, callback_group=self._actions_group)
            for op in OPERATIONS if op.motion]
        self._feedback_due = 0.0   # monotonic s (the control loop's clock)

    def end_goals(self, timeout_s: float, others=()) -> bool:
        """Shutdown, with the control loop stopped: refuse new goals, abort every goal in
        flight (its client gets the result), and wait until every result asked for was sent.

        :param others: ``(server, conclude)`` of the node's other callback action servers
            (the standard actions), ``conclude`` ending one of their goals at shutdown.
        Call it while the executor still spins (it sends the results); False on timeout.
        """
        self.closing.set()
        t_end = time.monotonic() + timeout_s
        ends = [(server, self._shutdown_conclusion(server.action_type))
                for server in self.actions] + list(others)
        for server, conclude in ends:
            # A goal whose start was already scheduled may join ``running`` meanwhile: again
            # until the server is idle.
            while True:
                server.end_all(conclude)
                if server.wait_idle(min(0.1, max(0.0, t_end - time.monotonic()))):
                    break
                if time.monotonic() >= t_end:
                    return False
        return True

    @staticmethod
    def _shutdown_conclusion(cls):
        def conclude(goal_handle):
            goal_handle.abort()
            return cls.Result(return_id=return_id(errors.NG, SHUTDOWN_TEXT))
        return conclude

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

        def start(goal_handle, end) -> None:
            """Queue the motion; its record's end (the control loop) ends the goal."""
            t0 = time.monotonic()
            stamp = self._stamp()
            try:
                code, comment, ans = self.core.call(op.idl, **request_to_args(goal_handle.request))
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
                end(conclude)
                return
            if self.closing.is_set():   # queued as the node shuts down: it will not run
                self.core.cancel_motion(ans.record.motion_id)
                end(self._shutdown_conclusion(cls))
                return
            key = bytes(goal_handle.goal_id.uuid)
            self._following[key] = (goal_handle, cls, ans.record)

            def motion_ended(_rec):   # the control loop (or a service) ended the motion
                self._following.pop(key, None)
                end(conclude)
            ans.record.add_done_callback(motion_ended)
        return start

    def _cancel_requested(self, goal_handle) -> None:
        """An action cancel: decelerate the goal's motion (or drop it if it waits)."""
        following = self._following.get(bytes(goal_handle.goal_id.uuid))
        if following is not None:
            self.core.cancel_motion(following[2].motion_id)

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
        """Feedback of every motion goal that runs, every FEEDBACK_PERIOD_S (the control loop
        calls it each cycle with its snapshot, as it publishes the topics: an executor timer
        starves while the loop runs behind its cycle, ``ros/executors.py`` rough edge 8)."""
        if not self._following or now < self._feedback_due:
            return
        self._feedback_due = now + FEEDBACK_PERIOD_S
        for goal_handle, cls, rec in list(self._following.values()):
            if not rec.done.is_set():
                goal_handle.publish_feedback(self._feedback(cls, rec.motion_id, snap))

    def _feedback(self, cls, motion_id: int, snap):
        fb = cls.Feedback()
        ex = self.core.executor
        fb.progress = float(ex.progress) if ex.active_id == motion_id else 0.0
        fb.joint_pos = self.core.joints_from_si(snap.q)
        fb.car_pos = carpos_msg(self.core.carpos_of(snap))
        return fb
