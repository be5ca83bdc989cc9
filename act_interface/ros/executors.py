"""The executors that spin the node and the client: the choice, and one way to spin and stop.

``events`` (the default) is rclpy's ``EventsExecutor`` (``rclpy.experimental``): a C++ event
queue fed by rmw callbacks, so a wake-up costs the same whatever the number of entities
(measured here, a Trigger server with 100 extra services: 0.16 ms of server CPU per call
against 0.6 ms on ``SingleThreadedExecutor`` and 0.8 ms on ``MultiThreadedExecutor``,
``docs/benchmarks.md``).  ``multi_threaded`` is rclpy's ``MultiThreadedExecutor`` (the node's
executor before), kept as a switch (node parameter ``executor``).

The rough edges of the ``EventsExecutor`` of Jazzy (rclpy 7.1.6), found by
``test/test_executors.py``, and how this project stays clear of them:

1. ``spin()`` and ``spin_until_future_complete()`` *without a timeout* busy-loop and run (next
   to) no callback (a timer at 100 Hz: 0-1 calls in 2 s, 91 % of a core), and ``shutdown()``
   does not stop them.  :class:`Spinner` spins in slices of :data:`SPIN_SLICE_S` with a
   timeout.
2. ``spin_once()`` re-queues every blocked task on each call, so a loop of ``spin_once`` with
   a coroutine awaiting a pending future busy-loops (80 % of a core).  Not used.
3. A task awaiting a future that another thread completes is not resumed until some rmw event
   or a new spin comes (the same holds for rclpy's own executors without a wake-up).  The
   node's action goals therefore end by a callback the control loop triggers
   (:class:`~act_interface.ros.actions.CallbackActionServer`), not by an awaiting coroutine.
4. Guard conditions are refused (``RuntimeError`` in the executor thread): nothing here
   creates one.
5. An exception raised by a callback leaves ``spin``: :class:`Spinner` logs it and spins on
   (the node's callbacks catch everything; this is the last line).
6. Callback groups are ignored: every callback runs on the one executor thread, in order
   (a blocking action execute callback runs in a thread of its own, ``ros/actions.py``).
7. Its timer list warns on stdout above 8 timers per clock ("the number of timers associated
   with this clock is large"): each action server owns a goal-expiry timer, so a node with 12
   action servers prints it at start; harmless (a linear scan over 12 timers per tick).
8. Its timers stall while other Python threads hold the GIL: with the node's control loop
   behind its cycle (2 kHz asked, ~1 kHz done, so it never sleeps) a 50 ms timer made 0 of
   the 3-4 calls due during a 0.2 s motion in 2 of 3 runs, while the services answered (on
   the MultiThreadedExecutor: 4 of 4).  The node has no timer of its own: the control loop
   sends the action feedback (``ros/endpoints.py``).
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
