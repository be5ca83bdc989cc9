"""One FollowJointTrajectory run: its tolerances checked every command cycle, its outcome.

The core calls :meth:`TrajectoryRun.on_setpoint` with every cycle's setpoint (what is
commanded: the interpolated reference, or its brake while pausing) and
:meth:`TrajectoryRun.on_feedback` with the measured state after that cycle.  While the
reference runs (``u < 1``) the path tolerance is checked; once it has ended the goal
tolerance, until it holds (the run asks the executor to end the settling hold) or the goal
time tolerance has passed (the motion ends, the result says GOAL_TOLERANCE_VIOLATED), as
joint_trajectory_controller (JTC) decides.  The result strings begin with JTC's.  The action
thread reads :meth:`TrajectoryRun.feedback` and, once the motion record is done,
:meth:`TrajectoryRun.result`.  A run replaced by a ``joint_trajectory`` message hands its goal
over (:attr:`TrajectoryRun.successor`): the goal goes on with the new trajectory, as in JTC.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Sequence

import numpy as np

from act_interface import errors
from act_interface.core.trajectory_goal import (
    GOAL_TOLERANCE_VIOLATED,
    INVALID_GOAL,
    PATH_TOLERANCE_VIOLATED,
    SUCCESSFUL,
    Tolerances,
)
from act_interface.core.types import MotionRecord
from act_interface.executor import Setpoint
from act_interface.geometry import FloatArray
from act_interface.motion import SampledPath

__all__ = ['PREEMPTED_TEXT', 'SUCCESS_TEXT', 'TrajectoryFeedback', 'TrajectoryRun']

_COMPONENTS = ('position', 'velocity', 'acceleration')
_UNITS = {'position': '', 'velocity': '/s', 'acceleration': '/s^2'}
#: JTC's result strings (joint_trajectory_controller.cpp)
SUCCESS_TEXT = 'Goal successfully reached!'
PREEMPTED_TEXT = 'Current goal preempted by new incoming action.'
PATH_TEXT = 'Aborted due to path tolerance violation'


class TrajectoryFeedback:
    """Desired, actual and error (desired - actual) of one cycle, each ``(q, qd, qdd)``;
    ``t_s``: time along the trajectory from its time 0 (``header.stamp`` or its takeover)."""

    __slots__ = ('t_s', 'desired', 'actual', 'error')

    def __init__(self, t_s: float, desired: tuple[FloatArray, ...],
                 actual: tuple[FloatArray, ...]) -> None:
        self.t_s = t_s
        self.desired = desired
        self.actual = actual
        self.error = tuple(d - a for d, a in zip(desired, actual))


class TrajectoryRun:
    """The run of one accepted trajectory (motion ``motion_id``) or a refusal.

    :ivar error_code: control_msgs code once decided (``None`` while running).
    :ivar errors: per cycle while the reference ran, the largest |desired - actual| position
        error over the joints (rad | m), for figures.
    :ivar reference: the interpolated reference (a :class:`~act_interface.motion.SampledPath`).
    :ivar source: ``'goal'`` (an action goal) or ``'topic'`` (a joint_trajectory message).
    :ivar successor: the run that carries this run's goal on (a joint_trajectory message
        replaced its trajectory), or ``None``.
    :ivar superseded: a joint_trajectory message dropped unplanned: a newer one came first.
    """

    def __init__(self, motion_id: int | None = None, record: MotionRecord | None = None,
                 path: Tolerances | None = None, goal: Tolerances | None = None,
                 names: Sequence[str] = (), units: Sequence[str] = (),
                 reference: SampledPath | None = None, dt: float = 0.0,
                 error_code: int | None = None, error_string: str = '',
                 time_offset_s: float = 0.0, source: str = 'goal',
                 settle_s: float = 0.0) -> None:
        self.motion_id = motion_id
        self.record = record
        self.reference = reference
        self.reference_s = reference.T if reference is not None else 0.0
        self.path = path
        self.goal = goal
        self.names = list(names)
        self.units = list(units)
        self.dt = dt
        self.time_offset_s = float(time_offset_s)
        self.settle_s = float(settle_s)      # the goal time tolerance (s)
        self.source = source
        self.carries_goal = source == 'goal'
        self.error_code = error_code
        self.error_string = error_string
        self.errors: list[float] = []
        self.started = False
        self.stop_reason = ''        # a path violation the core has to act on
        self.duration_s = 0.0        # the motion's duration, settling hold included
        self.notes: list[str] = []   # what the goal asked that JTC passes over (logged)
        self.successor: TrajectoryRun | None = None
        self.superseded = False      # dropped: a newer message came before its turn
        self.predecessor: TrajectoryRun | None = None
        self._desired: tuple[FloatArray, FloatArray, FloatArray] | None = None
        self._progress = 0.0
        self._last_qd: FloatArray | None = None
        self._feedback: TrajectoryFeedback | None = None
        self._lock = threading.Lock()

    @classmethod
    def refused(cls, code: int, message: str) -> TrajectoryRun:
        return cls(error_code=code, error_string=message)

    @property
    def accepted(self) -> bool:
        return self.record is not None

    @property
    def progress(self) -> float:
        """The path parameter of the last setpoint (0..1)."""
        return self._progress

    # ------------------------------------------------------------------ control thread
    def on_setpoint(self, sp: Setpoint) -> None:
        """This cycle's setpoint; decides the outcome when the motion ends in it."""
        if sp.active_id == self.motion_id:
            self.started = True
            self._desired = (sp.q.copy(), sp.qd.copy(), sp.qdd.copy())
            self._progress = float(sp.progress)
        if self.motion_id in sp.finished and self.error_code is None:
            if self.record is not None:
                self.record.comment = 'trajectory finished'
            reason = self._violation(self.goal, self._feedback)
            if reason:
                self._decide(GOAL_TOLERANCE_VIOLATED, 'Aborted due to goal_time_tolerance '
                             f'exceeding by {self.settle_s:.6f} seconds: {reason}')
            else:
                self._decide(SUCCESSFUL, SUCCESS_TEXT)

    def on_feedback(self, q: FloatArray, qd: FloatArray) -> str:
        """The measured joints after this cycle.

        :returns: ``'stop'`` (a path tolerance is violated: stop the motion), ``'settled'``
            (within the goal tolerance after the end: end the settling hold) or ``''``.
        """
        if self._desired is None or self.error_code is not None or self.successor:
            return ''
        qdd = np.zeros_like(qd) if self._last_qd is None else (qd - self._last_qd) / self.dt
        self._last_qd = qd.copy()
        fb = TrajectoryFeedback(self.time_offset_s + self._progress * self.reference_s,
                                self._desired, (q.copy(), qd.copy(), qdd))
        with self._lock:
            self._feedback = fb
        if self._progress < 1.0 - 1e-9:
            self.errors.append(float(np.max(np.abs(fb.error[0]))))
            reason = self._violation(self.path, fb)
            if reason and not self.stop_reason:
                self.stop_reason = (f'{PATH_TEXT}: at t = {fb.t_s:.3f} s of the trajectory, '
                                    f'{reason}')
                return 'stop'
            return ''
        return '' if self._violation(self.goal, fb) else 'settled'

    def aborted(self, reason: str) -> None:
        """The motion was dropped (stop, cancel, servo off, alarm, a path violation)."""
        if self.successor is not None:
            return
        if self.stop_reason:
            self._decide(PATH_TOLERANCE_VIOLATED, self.stop_reason)
        else:
            self._decide(INVALID_GOAL, reason)

    def fail(self, message: str) -> None:
        """End the run as a goal that could not go on (INVALID_GOAL, ``message``)."""
        self._decide(INVALID_GOAL, message)

    def preempted(self) -> None:
        """A newer trajectory replaced this one (JTC's preemption: aborted, INVALID_GOAL)."""
        self._decide(INVALID_GOAL, PREEMPTED_TEXT)

    def hand_over(self, successor: TrajectoryRun) -> None:
        """A joint_trajectory message replaced this trajectory: the goal goes on with it."""
        self.successor = successor
        successor.predecessor = self
        successor.carries_goal = True

    # ------------------------------------------------------------------ action thread
    def feedback(self) -> TrajectoryFeedback | None:
        with self._lock:
            return self._feedback

    def result(self) -> tuple[int | None, str]:
        """``(error_code, error_string)`` once the record is done (or refused)."""
        if self.error_code is None and self.record is not None and self.record.done.is_set():
            # ended without passing through a setpoint (servo off, alarm: abort_all)
            if self.record.code == errors.OK:
                self._decide(SUCCESSFUL, SUCCESS_TEXT)
            else:
                self.aborted(self.record.comment)
        return self.error_code, self.error_string

    def sample(self, t_s: float) -> tuple[FloatArray, FloatArray, FloatArray] | None:
        """The reference at ``t_s`` of the trajectory's own time (as JTC's query_state samples
        its trajectory): ``(q, qd, qdd)``, or ``None`` outside [its takeover, its end)."""
        if self.reference is None:
            return None
        t_ref = t_s - self.time_offset_s
        if t_ref < 0.0 or t_ref >= self.reference_s:
            return None
        return self.reference.at_time(t_ref)

    # ------------------------------------------------------------------ internals
    def _decide(self, code: int, message: str) -> None:
        if self.error_code is None:
            self.error_code, self.error_string = code, message

    def _violation(self, tol: Tolerances | None, fb: TrajectoryFeedback | None) -> str:
        """'' if every joint is within ``tol``, else the first violation in words (SI)."""
        if tol is None or fb is None:
            return ''
        for comp, err in zip(_COMPONENTS, fb.error):
            limit = getattr(tol, comp)
            over = np.abs(err) > limit
            if over.any():
                i = int(np.argmax(np.where(over, np.abs(err) - limit, -math.inf)))
                unit = self.units[i] + _UNITS[comp]
                return (f'joint {self.names[i]} {comp} error {abs(err[i]):.4g} {unit} > '
                        f'tolerance {limit[i]:.4g} {unit}')
        return ''
