"""The executors that spin the node and the client: the choice, and one way to spin and stop.

``events`` (the default) is rclpy's ``EventsExecutor`` (``rclpy.experimental``): a C++ event
queue fed by rmw callbacks, so a wake-up costs the same whatever the number of entities, the
cheapest of rclpy's executors per call.  ``multi_threaded`` is rclpy's
``MultiThreadedExecutor``, kept as a switch (node parameter ``executor``).  The measurements
behind the choice: docs/benchmarks.md "The executor: measured and chosen".

The ``EventsExecutor`` of Jazzy has rough edges (found by ``test/test_ros_executors.py``, the
measured symptoms in docs/benchmarks.md); the rules this project keeps because of them:

1. never spin without a timeout (a busy loop that runs no callback and that ``shutdown()``
   cannot stop): :class:`Spinner` spins in slices of :data:`SPIN_SLICE_S`;
2. no loop of ``spin_once`` (it re-runs every blocked task: a busy loop);
3. no coroutine awaits a future another thread completes (it is not resumed): the action
   goals end by a callback the control loop triggers
   (:class:`~act_interface.ros.actions.CallbackActionServer`);
4. no guard condition (refused in the executor thread);
5. a callback's exception leaves ``spin``: :class:`Spinner` logs it and spins on;
6. callback groups are ignored (one thread): a blocking execute callback runs in a thread of
   its own (``ros/actions.py``);
7. no timer of the node's own (timers stall while other threads hold the GIL): the control
   loop sends the action feedback; each action server's expiry timer gets a clock of its own
   (more than 8 timers per clock print a warning).
"""

from __future__ import annotations

import threading

from rclpy.executors import Executor, ExternalShutdownException, MultiThreadedExecutor
from rclpy.experimental.events_executor import EventsExecutor
from rclpy.task import Future

__all__ = ['DEFAULT_EXECUTOR', 'EXECUTORS', 'SPIN_SLICE_S', 'Spinner', 'create_executor']

#: The executor kinds (node parameter ``executor``).
EXECUTORS = ('events', 'multi_threaded')
DEFAULT_EXECUTOR = 'events'
#: An EventsExecutor is spun with this timeout, again and again (rough edge 1).
SPIN_SLICE_S = 1.0


def create_executor(kind: str = DEFAULT_EXECUTOR, context=None, num_threads: int = 4):
    """A new executor of ``kind`` (one of :data:`EXECUTORS`).

    :param num_threads: threads of a ``multi_threaded`` executor (ignored for ``events``).
    """
    if kind == 'events':
        return EventsExecutor(context=context)
    if kind == 'multi_threaded':
        return MultiThreadedExecutor(num_threads=num_threads, context=context)
    raise ValueError(f'executor must be one of {", ".join(EXECUTORS)}, not {kind!r}')


class Spinner:
    """Spins one executor in a daemon thread until :meth:`stop` (or the context goes).

    :param executor: from :func:`create_executor`.
    :param name: the thread's name.
    :param logger: an rclpy logger for callback exceptions (rough edge 5), or ``None``.
    :param on_exit: called in the spinning thread when it ends, for whatever reason.
    """

    def __init__(self, executor, name: str = 'act_executor', logger=None, on_exit=None):
        self.executor = executor
        # rclpy's own executors are Executor subclasses; the EventsExecutor is a C++ class.
        self._events = not isinstance(executor, Executor)
        self._logger = logger
        self._on_exit = on_exit
        self._stopping = threading.Event()
        self._stop_future = Future()   # completing it ends the current spin slice at once
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)

    def start(self) -> Spinner:
        self._thread.start()
        return self

    @property
    def running(self) -> bool:
        return self._thread.is_alive()

    def _run(self) -> None:
        try:
            while not self._stopping.is_set():
                try:
                    if self._events:
                        self.executor.spin_until_future_complete(self._stop_future,
                                                                 timeout_sec=SPIN_SLICE_S)
                    else:
                        self.executor.spin()
                        return  # returns only once shut down
                except (ExternalShutdownException, KeyboardInterrupt):
                    return
                except Exception as exc:  # noqa: BLE001 - a callback's error must not stop it
                    if self._stopping.is_set() or not self.executor.context.ok():
                        return
                    if self._logger is not None:
                        self._logger.error(f'executor: a callback raised {exc!r}; spinning on')
        finally:
            if self._on_exit is not None:
                self._on_exit()

    def stop(self, timeout: float = 5.0) -> bool:
        """Stop spinning, wait for the thread, shut the executor down; True if all ended."""
        self._stopping.set()
        if not self._stop_future.done():
            self._stop_future.set_result(True)
        if self._events:   # first out of spin, then shutdown (it waits for the spin to end)
            self._join(timeout)
        done = self.executor.shutdown(timeout_sec=timeout)
        self._join(timeout)   # (a spin still running ends once shut down)
        return bool(done) and not self._thread.is_alive()

    def _join(self, timeout: float) -> None:
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout)
