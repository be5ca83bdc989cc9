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

:class:`CallbackActionServer` ends its goals by a callback instead of an execute coroutine
that waits: no thread and no task waits for the length of a motion (``ros/executors.py``,
rough edge 3: a task awaiting a future that another thread completes is not resumed).
A :class:`ReliableActionServer` with a *blocking* execute callback on a one-thread executor
(the EventsExecutor) runs that callback in a thread of its own, so it does not stall every
other callback of the node for the goal's length.
"""

from __future__ import annotations

import inspect
import threading
import traceback

from rclpy.action import ActionClient, ActionServer, CancelResponse, GoalResponse
from rclpy.clock import Clock, ClockType
from rclpy.executors import MultiThreadedExecutor

__all__ = ['CallbackActionServer', 'ReliableActionClient', 'ReliableActionServer']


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

    A blocking (not ``async``) execute callback runs in a thread of its own unless the node
    is on a ``MultiThreadedExecutor`` (which has threads to spare): on a one-thread executor
    it would hold every other callback of the node for the goal's length.  Its result comes
    back to the executor as a task.

    It also knows when it owes nothing (:meth:`wait_idle`): no goal executing, no result
    request waiting for its answer; a node shutting down waits for that before its executor
    stops (rclpy 7.1.6's ``Executor.shutdown`` does not wait for callbacks).
    """

    def __init__(self, node, *args, **kwargs):
        self._idle = threading.Condition()
        self._executing = 0       # goals scheduled to execute and not ended
        self._results_owed = 0    # result requests of known goals not yet answered
        # rcl gives every action server a goal-expiry timer on the clock it is handed; the
        # node's 14 servers on its one clock made the EventsExecutor print "the number of
        # timers associated with this clock is large" 7 times at every start.  Each server's
        # timer gets a system clock of its own (only while rcl makes the server: the goals'
        # stamps still come from the node's clock).
        self._expiry_clock = Clock(clock_type=ClockType.SYSTEM_TIME)
        node.get_clock = lambda: self._expiry_clock
        try:
            super().__init__(node, *args, **kwargs)
        finally:
            del node.get_clock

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
        callback = execute_callback or self._execute_callback
        if callback is None:
            return
        # Counted when scheduled, not when started: a goal accepted just before a shutdown
        # is waited for too.
        self._count('_executing', 1)
        executor = self._node.executor
        if inspect.iscoroutinefunction(callback) or isinstance(executor, MultiThreadedExecutor):
            return super().notify_execute(goal_handle, execute_callback)
        threading.Thread(target=self._execute_in_thread, args=(callback, goal_handle),
                         name='act_goal', daemon=True).start()

    async def _execute_goal(self, execute_callback, goal_handle):
        try:
            await super()._execute_goal(execute_callback, goal_handle)
        finally:
            self._count('_executing', -1)

    def _execute_in_thread(self, callback, goal_handle) -> None:
        try:
            result = callback(goal_handle)
        except Exception as exc:  # noqa: BLE001 - the goal must still end with a result
            self._logger.error(f'Error raised in execute callback: {exc!r}')
            traceback.print_exc()
            result = None
        executor = self._node.executor
        if executor is not None:   # None: the node left its executor (shutdown)
            executor.create_task(self._set_result, goal_handle, result)
        else:
            self._count('_executing', -1)

    def _set_result(self, goal_handle, result) -> None:
        """End a goal as ``ActionServer._execute_goal`` does (on the executor)."""
        try:
            if result is None:
                result = self._action_type.Result()
            if goal_handle.is_active:   # no terminal state set means aborted
                self._logger.warning('Goal state not set, assuming aborted. Goal ID: '
                                     f'{bytes(goal_handle.goal_id.uuid).hex()}')
                goal_handle.abort()
            response = self._action_type.Impl.GetResultService.Response()
            response.status = goal_handle.status
            response.result = result
            future = self._result_futures.get(bytes(goal_handle.goal_id.uuid))
            if future is not None and not future.done():
                future.set_result(response)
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


class CallbackActionServer(ReliableActionServer):
    """A reliable action server whose goals start and end by callbacks; nothing waits.

    :param start_callback: ``(goal_handle, end) -> None``, called on the executor when a goal
        starts executing; it must not block.  ``end(conclude)`` may be called once, from any
        thread: ``conclude(goal_handle) -> Result`` then runs on the executor, sets the goal's
        terminal state (succeed / abort / canceled) and returns its result.
    :param cancel_requested_callback: ``(goal_handle) -> None``, called on the executor once
        a goal has entered CANCELING (after the cancel answer's state change, so a
        ``conclude`` that follows sees it).
    :param closing: a ``threading.Event`` set when the node shuts down: goals are refused
        from then on; every cancel request is accepted.
    :param goal_callback: ``(goal) -> bool``: accept the goal request (default: every one);
        called on the executor, it must not block.
    Other arguments as ``ActionServer`` (no ``execute_callback`` or ``cancel_callback``).
    """

    def __init__(self, node, action_type, action_name, start_callback,
                 cancel_requested_callback=None, closing: threading.Event | None = None,
                 goal_callback=None, **kwargs):
        closing = closing if closing is not None else threading.Event()
        accept = goal_callback if goal_callback is not None else (lambda _goal: True)
        super().__init__(node, action_type, action_name, execute_callback=self._no_execute,
                         goal_callback=lambda g: (GoalResponse.REJECT if closing.is_set()
                                                  or not accept(g) else GoalResponse.ACCEPT),
                         cancel_callback=lambda _g: CancelResponse.ACCEPT, **kwargs)
        self._start_callback = start_callback
        self._cancel_requested_callback = cancel_requested_callback
        # Cancel handling and goal ends run as executor tasks; a multi-threaded executor
        # could run them at once: they take turns.
        self._end_lock = threading.Lock()
        self.running: dict[bytes, object] = {}   # goal UUID -> goal handle, not ended
        self._started: set[bytes] = set()         # running goals whose start callback returned
        self._cancel_told: set[bytes] = set()     # running goals whose cancel was passed on

    @staticmethod
    def _no_execute(goal_handle):  # pragma: no cover - notify_execute replaces it
        raise RuntimeError('CallbackActionServer goals start by start_callback')

    def notify_execute(self, goal_handle, execute_callback):
        self._count('_executing', 1)   # until _set_result
        self._node.executor.create_task(self._start_goal, goal_handle)

    def _start_goal(self, goal_handle) -> None:
        key = bytes(goal_handle.goal_id.uuid)
        with self._end_lock:
            self.running[key] = goal_handle
        try:
            self._start_callback(goal_handle, lambda conclude: self.end_goal(goal_handle,
                                                                             conclude))
        except Exception as exc:  # noqa: BLE001 - the goal must still end with a result
            self._logger.error(f'start of goal {key.hex()} raised {exc!r}')
            traceback.print_exc()
            self._end_goal(goal_handle, None)
            return
        with self._end_lock:
            # A cancel that came while it started is passed on now (exactly once: a cancel
            # request passes on only what has started, under the same lock).
            if key in self.running:   # (not ended meanwhile)
                self._started.add(key)
        self._tell_cancel([goal_handle])

    def end_goal(self, goal_handle, conclude) -> None:
        """End ``goal_handle`` with ``conclude`` on the executor (thread-safe, returns at once)."""
        executor = self._node.executor
        if executor is not None:   # None: the node left its executor (shutdown)
            executor.create_task(self._end_goal, goal_handle, conclude)

    def end_all(self, conclude) -> None:
        """End every running goal with ``conclude`` (shutdown: the motions cannot end)."""
        with self._end_lock:
            running = list(self.running.values())
        for goal_handle in running:
            self.end_goal(goal_handle, conclude)

    def _end_goal(self, goal_handle, conclude) -> None:
        key = bytes(goal_handle.goal_id.uuid)
        with self._end_lock:
            if self.running.pop(key, None) is None:
                return   # ended before
            self._cancel_told.discard(key)
            self._started.discard(key)
            result = None
            if conclude is not None:
                try:
                    result = conclude(goal_handle)
                except Exception as exc:  # noqa: BLE001
                    self._logger.error(f'end of goal {key.hex()} raised {exc!r}')
                    traceback.print_exc()
            self._set_result(goal_handle, result)

    async def _execute_cancel_request(self, request_header_and_message):
        with self._end_lock:
            # The cancel callback does not await: this runs through without yielding.
            await super()._execute_cancel_request(request_header_and_message)
            canceling = [gh for gh in self.running.values() if gh.is_cancel_requested]
        self._tell_cancel(canceling)

    def _tell_cancel(self, goal_handles) -> None:
        if self._cancel_requested_callback is None:
            return
        with self._end_lock:
            new = [gh for gh in goal_handles if gh.is_cancel_requested
                   and bytes(gh.goal_id.uuid) in self._started
                   and bytes(gh.goal_id.uuid) not in self._cancel_told]
            self._cancel_told.update(bytes(gh.goal_id.uuid) for gh in new)
        for goal_handle in new:
            self._cancel_requested_callback(goal_handle)
