"""Action client and server without lost goals (rclpy 7.1.6, Fast DDS).

Two ways a goal went unanswered, both seen here (``docs/reliability.md``):

1. **A race in rclpy's ActionClient.**  ``send_goal_async`` sends the request and only then
   registers the future of its sequence number; an executor thread that takes the response in
   between drops it ("Ignoring unexpected goal response") and the future never completes.  The
   same holds for result and cancel requests.  :class:`ReliableActionClient` registers under a
   lock that the response handling takes too.
2. **A response sent before the server matched the client's reader.**  Fast DDS waits at most
   the writer's ``max_blocking_time`` (100 ms) for the client's response reader to match, then
   drops the response with a warning.  A client created just before its first goal (the
   client's side matches at once: it already knows the server's endpoints) loses the race on a
   loaded machine.  The client therefore creates its endpoints early and proves the server has
   matched them (``ActClient.wait_for_node``), and a goal request is idempotent by its UUID:
   :class:`ReliableActionServer` answers a repeated request for a goal it already has with the
   same acceptance instead of rejecting it, so the client may ask again with the same UUID
   without the motion being queued twice.
"""

from __future__ import annotations

import threading

from rclpy.action import ActionClient, ActionServer

__all__ = ['ReliableActionClient', 'ReliableActionServer']


class ReliableActionClient(ActionClient):
    """An ``ActionClient`` whose futures always complete when the server answers.

    Also accepts the answer to a repeated goal request (same UUID): the first answer wins, a
    later one resolves its own future with the same goal handle.
    """

    def __init__(self, *args, **kwargs):
        self._pending_lock = threading.RLock()
        super().__init__(*args, **kwargs)

    def send_goal_async(self, goal, feedback_callback=None, goal_uuid=None):
        with self._pending_lock:
            return super().send_goal_async(goal, feedback_callback=feedback_callback,
                                           goal_uuid=goal_uuid)

    def _cancel_goal_async(self, goal_handle):
        with self._pending_lock:
            return super()._cancel_goal_async(goal_handle)

    def _get_result_async(self, goal_handle):
        with self._pending_lock:
            return super()._get_result_async(goal_handle)

    async def execute(self, taken_data):
        answers = {k: taken_data[k] for k in ('goal', 'cancel', 'result') if k in taken_data}
        if answers:
            with self._pending_lock:
                if 'goal' in answers and self._answer_repeated_goal(*answers['goal']):
                    del answers['goal']
                # The goal/cancel/result branches of ActionClient.execute do not await.
                await super().execute(answers)
        rest = {k: v for k, v in taken_data.items() if k not in ('goal', 'cancel', 'result')}
        if rest:
            await super().execute(rest)

    def _answer_repeated_goal(self, sequence_number, goal_response) -> bool:
        """Resolve the answer of a repeated request whose goal already has a handle.

        A late answer whose goal's handle is gone (its caller got the first answer and is
        done with the goal) is dropped: rclpy would raise "Two goals were accepted with the
        same ID" in the executor, which ends the client's spinning.
        """
        goal_id = self._goal_sequence_number_to_goal_id.get(sequence_number)
        if goal_id is None or not goal_response.accepted:
            return False
        uuid = bytes(goal_id.uuid)
        if uuid not in self._goal_handles:
            return False  # the first answer: rclpy makes the handle
        ref = self._goal_handles[uuid]
        handle = ref() if ref is not None else None
        future = self._pending_goal_requests.get(sequence_number)
        if future is not None and not future.done():
            if handle is not None:
                future.set_result(handle)
            else:  # nobody waits for it: forget it
                self._remove_pending_goal_request(future)
        return True


class ReliableActionServer(ActionServer):
    """An ``ActionServer`` for which a goal request is idempotent by the goal's UUID.

    It also knows when it owes nothing (:meth:`wait_idle`): no execute callback running, no
    result request waiting for its answer; a node shutting down waits for that before its
    executor stops (rclpy 7.1.6's ``Executor.shutdown`` does not wait for callbacks).
    """

    def __init__(self, *args, **kwargs):
        self._idle = threading.Condition()
        self._executing = 0       # execute callbacks scheduled or running
        self._results_owed = 0    # result requests of known goals not yet answered
        super().__init__(*args, **kwargs)

    def _count(self, attr: str, delta: int) -> None:
        with self._idle:
            setattr(self, attr, getattr(self, attr) + delta)
            self._idle.notify_all()

    def wait_idle(self, timeout_s: float) -> bool:
        """Wait until no goal executes and every result asked for was sent; False on timeout."""
        with self._idle:
            return self._idle.wait_for(lambda: not self._executing and not self._results_owed,
                                       timeout_s)

    def notify_execute(self, goal_handle, execute_callback):
        # Counted when scheduled, not when started: a goal accepted just before a shutdown
        # is waited for too.
        if execute_callback is None and self._execute_callback is None:
            return
        self._count('_executing', 1)
        super().notify_execute(goal_handle, execute_callback)

    async def _execute_goal(self, execute_callback, goal_handle):
        try:
            await super()._execute_goal(execute_callback, goal_handle)
        finally:
            self._count('_executing', -1)

    async def _execute_get_result_request(self, request_header_and_message):
        _, result_request = request_header_and_message
        if bytes(result_request.goal_id.uuid) in self._goal_handles:
            self._count('_results_owed', 1)  # answered by _send_result_response
        await super()._execute_get_result_request(request_header_and_message)

    def _send_result_response(self, request_header, future):
        try:
            super()._send_result_response(request_header, future)
        finally:
            self._count('_results_owed', -1)

    async def _execute_goal_request(self, request_header_and_message):
        request_header, goal_request = request_header_and_message
        handle = self._goal_handles.get(bytes(goal_request.goal_id.uuid))
        if handle is None:
            return await super()._execute_goal_request(request_header_and_message)
        # The client asks again for a goal it sent before (its first answer was lost):
        # answer with the same acceptance; the goal runs once.
        response = self._action_type.Impl.SendGoalService.Response()
        response.accepted = True
        response.stamp = handle._goal_info.stamp
        self._logger.info(f'repeated goal request {bytes(goal_request.goal_id.uuid).hex()}: '
                          'answered again')
        try:
            self._handle.send_goal_response(request_header, response)
        except Exception as exc:  # noqa: BLE001 - the client may have gone away
            self._logger.warning(f'failed to answer a repeated goal request: {exc}')
