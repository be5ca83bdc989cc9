"""One FollowJointTrajectory run: its tolerances checked every command cycle, its outcome.

The core calls :meth:`TrajectoryRun.on_setpoint` with every cycle's setpoint (what is
commanded: the interpolated reference, or its brake while pausing) and
:meth:`TrajectoryRun.on_feedback` with the measured state after that cycle.  While the
reference runs (``u < 1``) the path tolerance is checked; once it has ended the goal
tolerance, until it holds (the run asks the executor to end the settling hold) or the goal
time tolerance has passed (the motion ends, the result says GOAL_TOLERANCE_VIOLATED).  The
action thread reads :meth:`TrajectoryRun.feedback` and, once the motion record is done,
:meth:`TrajectoryRun.result`.
"""

from __future__ import annotations

import math
import threading

import numpy as np

from act_interface import errors
from act_interface.core.trajectory_goal import (
    GOAL_TOLERANCE_VIOLATED,
    INVALID_GOAL,
    PATH_TOLERANCE_VIOLATED,
    SUCCESSFUL,
    Tolerances,
)

__all__ = ['TrajectoryFeedback', 'TrajectoryRun']

_COMPONENTS = ('position', 'velocity', 'acceleration')
_UNITS = {'position': '', 'velocity': '/s', 'acceleration': '/s^2'}


class TrajectoryFeedback:
    """Desired, actual and error (desired - actual) of one cycle, each ``(q, qd, qdd)``;
    ``t_s``: time along the reference (``u T``)."""

    __slots__ = ('t_s', 'desired', 'actual', 'error')

    def __init__(self, t_s, desired, actual):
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
    """

    def __init__(self, motion_id=None, record=None, path: Tolerances | None = None,
                 goal: Tolerances | None = None, names=(), units=(), reference=None,
                 dt: float = 0.0, error_code=None, error_string=''):
        self.motion_id = motion_id
        self.record = record
        self.reference = reference
        reference_s = reference.T if reference is not None else 0.0
        self.path = path
        self.goal = goal
        self.names = list(names)
        self.units = list(units)
        self.reference_s = reference_s
        self.dt = dt
        self.error_code = error_code
        self.error_string = error_string
        self.errors: list[float] = []
        self.started = False
        self.stop_reason = ''        # a path violation the core has to act on
        self._desired = None
        self._progress = 0.0
        self._last_qd = None
        self._feedback = None
        self._lock = threading.Lock()

    @classmethod
    def refused(cls, code: int, message: str) -> TrajectoryRun:
        return cls(error_code=code, error_string=message)

    @property
    def accepted(self) -> bool:
        return self.record is not None

    # ------------------------------------------------------------------ control thread
    def on_setpoint(self, sp) -> None:
        """This cycle's setpoint; decides the outcome when the motion ends in it."""
        if sp.active_id == self.motion_id:
            self.started = True
            self._desired = (sp.q.copy(), sp.qd.copy(), sp.qdd.copy())
            self._progress = float(sp.progress)
        if self.motion_id in sp.finished and self.error_code is None:
            if self.record is not None:
                self.record.comment = 'trajectory finished'
            reason = self._violation(self.goal, self._feedback)
            self._decide(SUCCESSFUL, 'trajectory finished, within the goal tolerance')
            if reason:
                self.error_code = None
                self._decide(GOAL_TOLERANCE_VIOLATED, 'goal tolerance not reached within the '
                             f'goal time tolerance: {reason}')

    def on_feedback(self, q, qd) -> str:
        """The measured joints after this cycle.

        :returns: ``'stop'`` (a path tolerance is violated: stop the motion), ``'settled'``
            (within the goal tolerance after the end: end the settling hold) or ``''``.
        """
        if self._desired is None or self.error_code is not None:
            return ''
        qdd = np.zeros_like(qd) if self._last_qd is None else (qd - self._last_qd) / self.dt
        self._last_qd = qd.copy()
        fb = TrajectoryFeedback(self._progress * self.reference_s, self._desired,
                                (q.copy(), qd.copy(), qdd))
        with self._lock:
            self._feedback = fb
        if self._progress < 1.0 - 1e-9:
            self.errors.append(float(np.max(np.abs(fb.error[0]))))
            reason = self._violation(self.path, fb)
            if reason and not self.stop_reason:
                self.stop_reason = (f'path tolerance violated at t = {fb.t_s:.3f} s of the '
                                    f'trajectory: {reason}')
                return 'stop'
            return ''
        return '' if self._violation(self.goal, fb) else 'settled'

    def aborted(self, reason: str) -> None:
        """The motion was dropped (stop, cancel, servo off, alarm, a path violation)."""
        if self.stop_reason:
            self._decide(PATH_TOLERANCE_VIOLATED, self.stop_reason)
        else:
            self._decide(INVALID_GOAL, reason)

    # ------------------------------------------------------------------ action thread
    def feedback(self) -> TrajectoryFeedback | None:
        with self._lock:
            return self._feedback

    def result(self) -> tuple[int, str]:
        """``(error_code, error_string)`` once the record is done (or refused)."""
        if self.error_code is None and self.record is not None and self.record.done.is_set():
            # ended without passing through a setpoint (servo off, alarm: abort_all)
            if self.record.code == errors.OK:
                self._decide(SUCCESSFUL, 'trajectory finished')
            else:
                self.aborted(self.record.comment)
        return self.error_code, self.error_string

    # ------------------------------------------------------------------ internals
    def _decide(self, code: int, message: str) -> None:
        if self.error_code is None:
            self.error_code, self.error_string = code, message

    def _violation(self, tol: Tolerances | None, fb: TrajectoryFeedback | None) -> str:
        """'' if every joint is within ``tol``, else the first violation in words."""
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
