"""GoalTracker's own rules (ros/goals.py), without DDS: the feedback throttle, a cancel passed
on to the goal's motion, a goal started while the node shuts down, finish.

The node tests (test_node*.py, test_trajectory_action.py, test_shutdown.py) hold the same
rules through real action servers; these pin each rule on its own.
"""

from __future__ import annotations

import threading

from act_interface.ros.goals import (
    FEEDBACK_PERIOD_S,
    SHUTDOWN_TEXT,
    GoalTracker,
    LiveGoal,
)


class _Core:
    """Records the motions cancelled."""

    def __init__(self):
        self.cancelled: list[int] = []

    def cancel_motion(self, motion_id: int) -> None:
        self.cancelled.append(motion_id)


class _GoalId:
    def __init__(self, number: int):
        self.uuid = bytes([number] * 16)


class _Handle:
    """A goal handle as rclpy's: its id, its feedback, its terminal state."""

    def __init__(self, number: int):
        self.goal_id = _GoalId(number)
        self.feedback: list = []
        self.state = 'executing'

    def publish_feedback(self, msg) -> None:
        self.feedback.append(msg)

    def abort(self) -> None:
        self.state = 'aborted'


class _Motion:
    def __init__(self, motion_id: int):
        self.motion_id = motion_id


def _goal(number: int, ends: list) -> LiveGoal:
    """A goal whose server's end concludes at once (as CallbackActionServer, on the executor)."""
    handle = _Handle(number)

    def at_shutdown(goal_handle):
        goal_handle.abort()
        return SHUTDOWN_TEXT
    return LiveGoal(handle, object, lambda conclude: ends.append(conclude(handle)), at_shutdown)


def _tracker(**kwargs) -> tuple[GoalTracker, _Core]:
    core = _Core()
    return GoalTracker(None, core, threading.Event(), **kwargs), core


def test_the_period_is_the_documented_one():
    # README: every action's feedback at 20 Hz (50 ms), as ros2_controllers' action_monitor_rate
    assert FEEDBACK_PERIOD_S == 0.05


def test_feedback_once_per_period_and_only_to_live_goals():
    tracker, _ = _tracker()
    ends: list = []
    assert not tracker.feedback_due(0.0)              # no live goal: nothing due, no schedule
    first, second = _goal(1, ends), _goal(2, ends)
    assert tracker.follow(first, _Motion(7), 7) and tracker.follow(second, _Motion(8), 8)
    # a loop at 4 ms: feedback at the first cycle, then at the first cycle 50 ms after the last
    sent_at = []
    for cycle in range(40):
        now = 10.0 + cycle * 0.004
        before = len(first.handle.feedback)
        tracker.publish_feedback(now, lambda goal: goal.data.motion_id)
        if len(first.handle.feedback) > before:
            sent_at.append(now)
    assert sent_at[0] == 10.0
    gaps = [later - earlier for earlier, later in zip(sent_at, sent_at[1:])]
    assert gaps and all(FEEDBACK_PERIOD_S - 1e-9 <= gap < FEEDBACK_PERIOD_S + 0.004
                        for gap in gaps), gaps
    assert first.handle.feedback == [7] * len(sent_at)
    assert second.handle.feedback == [8] * len(sent_at)
    # a goal whose message is None gets none; a finished goal gets none
    tracker.finish(first, lambda handle: 'done')
    tracker.publish_feedback(20.0, lambda goal: None)
    tracker.publish_feedback(30.0, lambda goal: 'late')
    assert first.handle.feedback == [7] * len(sent_at)
    assert second.handle.feedback == [8] * len(sent_at) + ['late']


def test_cancel_reaches_the_motion_the_adapter_names():
    settled = set()
    tracker, core = _tracker(
        motion_to_cancel=lambda motion: None if motion.motion_id in settled else motion.motion_id)
    ends: list = []
    goal = _goal(3, ends)
    tracker.follow(goal, _Motion(11), 11)
    tracker._cancel_requested(goal.handle)
    assert core.cancelled == [11]
    settled.add(11)                                    # e.g. the gripper's motion has ended
    tracker._cancel_requested(goal.handle)
    tracker._cancel_requested(_Handle(4))              # unknown goal (already ended)
    assert core.cancelled == [11]


def test_a_goal_starting_at_shutdown_ends_aborted_and_its_motion_is_cancelled():
    tracker, core = _tracker()
    tracker.closing.set()
    ends: list = []
    goal = _goal(5, ends)
    assert not tracker.follow(goal, _Motion(21), 21)
    assert core.cancelled == [21] and ends == [SHUTDOWN_TEXT]
    assert goal.handle.state == 'aborted' and not tracker.live


def test_finish_forgets_the_goal_and_concludes_it():
    tracker, _ = _tracker()
    ends: list = []
    goal = _goal(6, ends)
    tracker.follow(goal, _Motion(31), 31)
    assert list(tracker.live) == [goal.key]
    tracker.finish(goal, lambda handle: ('result of', handle.goal_id.uuid[0]))
    assert ends == [('result of', 6)] and not tracker.live
    assert not tracker.feedback_due(100.0)            # nothing live: nothing due
