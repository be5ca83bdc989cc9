"""The goals of the node's action servers, from start to result, in one place.

The node's three adapters (the 12 ACT motion actions, FollowJointTrajectory, GripperCommand)
serve their goals the same way: a goal starts by callback and follows a core motion
(:class:`~act_interface.ros.actions.CallbackActionServer`: nothing waits for it), the control
loop sends its feedback at a fixed period, a cancel is passed on to the core, the motion's end
concludes the goal with a result exactly once, and at shutdown every goal in flight ends
aborted with :data:`SHUTDOWN_TEXT`.  :class:`GoalTracker` holds those rules; an adapter says
only what its goal follows, what its feedback and results hold, and when it has ended.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from act_interface.ros.actions import CallbackActionServer

__all__ = ['FEEDBACK_PERIOD_S', 'SHUTDOWN_TEXT', 'GoalTracker', 'LiveGoal', 'end_goals']

#: feedback period of every goal, s: 20 Hz, the ACT actions' (README) and the one ros2_controllers
#: send FollowJointTrajectory and GripperCommand feedback at (``action_monitor_rate`` 20.0)
FEEDBACK_PERIOD_S = 0.05
#: why a goal in flight ended when the node shut down (the control loop had stopped)
SHUTDOWN_TEXT = 'aborted: the node is shutting down'

#: ``conclude(goal_handle) -> Result``: sets the goal's terminal state, returns its result
Conclude = Callable[[Any], Any]


@dataclass(eq=False)
class LiveGoal:
    """One accepted goal between its start and its result.

    :ivar handle: rclpy's ``ServerGoalHandle``.
    :ivar action_type: the goal's action class (its ``Feedback`` and ``Result``).
    :ivar end: the server's ``end(conclude)`` (once, from any thread).
    :ivar at_shutdown: the conclusion of this goal at shutdown (aborted, SHUTDOWN_TEXT).
    :ivar data: what the goal follows, the adapter's (a motion record, a trajectory run...).
    """

    handle: Any
    action_type: type
    end: Callable[[Conclude], None]
    at_shutdown: Conclude
    data: Any = None

    @property
    def key(self) -> bytes:
        """The goal's UUID."""
        return bytes(self.handle.goal_id.uuid)


class GoalTracker:
    """The live goals of one or more callback action servers of a node, by goal UUID.

    :param node: the rclpy node that owns the servers.
    :param core: the :class:`~act_interface.core.ActCore` whose motions the goals follow.
    :param closing: set when the node shuts down: goals are refused from then on, and one
        starting then ends at once aborted (its motion cancelled).
    :param motion_to_cancel: ``(data) -> motion id | None``: the core motion a cancel of the
        goal stops (``None``: none any more); default ``data.motion_id``.
    """

    def __init__(self, node, core, closing: threading.Event,
                 motion_to_cancel: Callable[[Any], int | None] | None = None):
        self.node = node
        self.core = core
        self.closing = closing
        self._motion_to_cancel = motion_to_cancel or (lambda data: data.motion_id)
        self.live: dict[bytes, LiveGoal] = {}   # goals that follow a motion, by UUID
        self.servers: list[tuple[CallbackActionServer, Conclude]] = []  # (server, at shutdown)
        self._feedback_due = 0.0   # monotonic s (the control loop's clock)

    def serve(self, action_type, name: str, start: Callable[[LiveGoal], None],
              shutdown_result: Callable[[], Any], goal_callback=None,
              callback_group=None) -> CallbackActionServer:
        """A new server of ``action_type`` on ``name`` whose goals this tracker follows.

        :param start: ``(goal) -> None``, on the executor when a goal starts (must not block):
            ends the goal (``goal.end``) or has it followed (:meth:`follow`).
        :param shutdown_result: ``() -> Result``, the result of a goal aborted at shutdown.
        :param goal_callback: ``(goal msg) -> bool``: accept the goal (default: every one).
        """
        def at_shutdown(goal_handle):
            goal_handle.abort()
            return shutdown_result()

        def start_goal(goal_handle, end) -> None:
            start(LiveGoal(goal_handle, action_type, end, at_shutdown))

        server = CallbackActionServer(self.node, action_type, name, start_callback=start_goal,
                                      cancel_requested_callback=self._cancel_requested,
                                      closing=self.closing, goal_callback=goal_callback,
                                      callback_group=callback_group)
        self.servers.append((server, at_shutdown))
        return server

    def follow(self, goal: LiveGoal, data, motion_id: int) -> bool:
        """Follow ``goal`` (``data``: what it follows, core motion ``motion_id``) until
        :meth:`finish`.  False if the node shuts down: the motion is cancelled and the goal
        ends aborted."""
        if self.closing.is_set():   # queued as the node shuts down: it will not run
            self.core.cancel_motion(motion_id)
            goal.end(goal.at_shutdown)
            return False
        goal.data = data
        self.live[goal.key] = goal
        return True

    def finish(self, goal: LiveGoal, conclude: Conclude) -> None:
        """Stop following ``goal`` and end it with ``conclude`` (once: the server ignores a
        second end)."""
        self.live.pop(goal.key, None)
        goal.end(conclude)

    def _cancel_requested(self, goal_handle) -> None:
        """A cancel: the goal's motion decelerates (or is dropped if it waits)."""
        goal = self.live.get(bytes(goal_handle.goal_id.uuid))
        motion_id = None if goal is None else self._motion_to_cancel(goal.data)
        if motion_id is not None:
            self.core.cancel_motion(motion_id)

    def feedback_due(self, now: float) -> bool:
        """Whether the live goals get feedback at ``now`` (monotonic s); if so the next is due
        one period later."""
        if not self.live or now < self._feedback_due:
            return False
        self._feedback_due = now + FEEDBACK_PERIOD_S
        return True

    def publish_feedback(self, now: float, message_of: Callable[[LiveGoal], Any]) -> None:
        """When due, send each live goal ``message_of(goal)`` (``None``: none to this one).

        The control loop calls it each cycle (an executor timer starves while the loop runs
        behind its cycle, ``ros/executors.py`` rough edge 8)."""
        if not self.feedback_due(now):
            return
        for goal in list(self.live.values()):
            msg = message_of(goal)
            if msg is not None:
                goal.handle.publish_feedback(msg)

    def end_all(self, deadline: float) -> bool:
        """Shutdown: end every goal in flight aborted and wait until its servers are idle
        (results sent) until ``deadline`` (monotonic s); False on timeout."""
        for server, at_shutdown in self.servers:
            # A goal whose start was already scheduled may join ``running`` meanwhile: again
            # until the server is idle.
            while True:
                server.end_all(at_shutdown)
                if server.wait_idle(min(0.1, max(0.0, deadline - time.monotonic()))):
                    break
                if time.monotonic() >= deadline:
                    return False
        return True


def end_goals(trackers: Iterable[GoalTracker], timeout_s: float) -> bool:
    """Shutdown, with the control loop stopped: refuse new goals, abort every goal in flight
    (its client gets the result), and wait until every result asked for was sent.

    Call it while the executor still spins (it sends the results); False on timeout.
    """
    trackers = list(trackers)
    for tracker in trackers:
        tracker.closing.set()
    deadline = time.monotonic() + timeout_s
    return all(tracker.end_all(deadline) for tracker in trackers)
