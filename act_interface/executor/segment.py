"""The executor's running segment, read ahead: the setpoints of the next cycles as planned now.

A segment is one motion on one time law (a new motion, a pause's brake, a resume, a blend each
start a new one).  A backend that streams (a JointTrajectory of the next few setpoints every
cycle, as MoveIt Servo does, then the rest of the segment: :meth:`LawSegment.later`) or sends
a whole trajectory (one FollowJointTrajectory goal per segment) reads it with
:meth:`LawSegment.samples`: pure evaluations of the motion's path and the segment's time law,
nothing of the executor changes.
"""

from __future__ import annotations

import numpy as np

from act_interface.executor.deferred import DeferredLaw
from act_interface.motion.motion import Motion, MotionLaw
from act_interface.motion.path import JointSpline
from act_interface.motion.tracker import PathTracker

__all__ = ['LawSegment', 'law_breaks']


def law_breaks(law: MotionLaw, t_from: float, t_to: float) -> np.ndarray:
    """The times in ``(t_from, t_to)`` where a time law's jerk steps: the pieces of a Ruckig
    profile, the switch of a deferred law; none for smooth laws."""
    if isinstance(law, DeferredLaw):
        before = law_breaks(law.before, law.t0, law.t0 + law.delay_s) - law.t0
        after = law_breaks(law.after, 0.0, law.after.duration) + law.delay_s
        out = np.concatenate([before, [law.delay_s], after])
    else:
        pieces = getattr(getattr(law, 'profile', None), 'pieces', None)
        if pieces is None:
            return np.empty(0)
        try:
            out = np.asarray(pieces(getattr(law, 'dof', 0))[0], dtype=float)
        except (AttributeError, IndexError, TypeError):
            return np.empty(0)
    return out[(out > t_from) & (out < t_to)]


class LawSegment:
    """The active execution of the executor at one instant (immutable: laws and motions are).

    :param motion_id: the motion's id. :param motion: the :class:`~act_interface.motion.Motion`.
    :param law: its time law in force (``t -> u``). :param t_s: the law's time now.
    :param q_hold: the commanded arm joints (held during a gripper motion).
    :param gripper_hold: the commanded gripper (held during an arm motion), m or ``None``.
    """

    __slots__ = ('motion_id', 'motion', 'kind', 'law', 't_s', '_q', '_g')

    def __init__(self, motion_id: int, motion: Motion, law: MotionLaw, t_s: float,
                 q_hold: np.ndarray, gripper_hold: float | None) -> None:
        self.motion_id = int(motion_id)
        self.motion = motion
        self.kind = motion.kind
        self.law = law
        self.t_s = float(t_s)
        self._q = np.asarray(q_hold, dtype=float)
        self._g = gripper_hold

    @property
    def key(self) -> tuple:
        """Equal for two instants of the same segment (the law object's identity: a holder
        of the key's segment keeps the law alive, so the id is not reused)."""
        return self.motion_id, id(self.law)

    @property
    def remaining_s(self) -> float:
        """Time left on the law, s."""
        return max(0.0, self.law.duration - self.t_s)

    @property
    def gripper_end(self) -> float | None:
        """Where a gripper segment's law brings the gripper (m), ``None`` for an arm one."""
        if self.kind != 'gripper':
            return None
        return float(self.motion.path.eval(self.law.at(self.law.duration)[0])[0])

    def samples(self, dt_s: float, count: int | None = None,
                corrected: bool = True, first: int = 1) -> tuple[np.ndarray, ...]:
        """``(times_s, q, qd, qdd, gripper)`` at ``dt_s, 2 dt_s, ...`` from now: ``count`` of
        them (held at the law's end once it is reached), or every ``dt_s`` until the end of
        the law, whose exact end state is the last (``count=None``; at most one ``dt_s``
        after the law's end).

        ``q``, ``qd``, ``qdd`` are ``(k, axis_num)`` (rad | m and their derivatives),
        ``gripper`` is ``(k,)`` (m; NaN without a gripper).  ``corrected=False`` skips the
        Cartesian correction step (the joint spline alone: within the planner's spline target,
        20 um, of the path; a few hundred us cheaper per call).  ``first=0`` starts at now
        (the law's present state) instead of one ``dt_s`` ahead.
        """
        dt_s = float(dt_s)
        if count is None:
            k = max(1, int(np.ceil(self.remaining_s / dt_s - 1e-6)))
        else:
            k = int(count)
        ahead = dt_s * np.arange(first, first + k)
        law_t = np.clip(self.t_s + ahead, 0.0, self.law.duration)
        if count is None:
            law_t[-1] = self.law.duration   # the exact end state last
        return (ahead, *self._states_at(law_t, corrected))

    def _states_at(self, law_t, corrected: bool) -> tuple[np.ndarray, ...]:
        """``q, qd, qdd, gripper`` at the law's times."""
        k = len(law_t)
        u, ud, udd = self._law_states(law_t)
        n = len(self._q)
        grip = np.full(k, np.nan if self._g is None else float(self._g))
        if self.kind == 'gripper':
            q, qd, qdd = np.tile(self._q, (k, 1)), np.zeros((k, n)), np.zeros((k, n))
            grip = np.array([self.motion.path.eval(float(ui))[0] for ui in u])
        else:
            q, dq, ddq = self._path_states(u, corrected)
            qd = dq * ud[:, None]
            qdd = ddq * (ud * ud)[:, None] + dq * udd[:, None]
        return q, qd, qdd, grip

    def later(self, after_s: float, step_s: float,
              corrected: bool = False) -> tuple[np.ndarray, ...]:
        """The rest of the segment from ``after_s`` from now to its end, every ``step_s`` and
        at every break of the time law (where its jerk steps: a quintic through exact states
        between two breaks reproduces the law, one across a break overshoots):
        ``(times_s from after_s, q, qd, qdd, gripper)``; ``corrected`` as :meth:`samples`."""
        t0 = self.t_s + float(after_s)
        end = self.law.duration
        if end - t0 <= 1e-9:
            return tuple(np.empty((0,) + shape) for shape in ((), (len(self._q),),
                                                               (len(self._q),),
                                                               (len(self._q),), ()))
        k = max(1, int(np.ceil((end - t0) / float(step_s) - 1e-6)))
        grid = t0 + float(step_s) * np.arange(1, k + 1)
        law_t = np.union1d(np.clip(grid, None, end), law_breaks(self.law, t0, end))
        law_t = law_t[law_t > t0 + 1e-6]
        law_t = law_t[np.concatenate([[True], np.diff(law_t) > 1e-4])]   # no near-twins
        law_t[-1] = end
        return (law_t - t0, *self._states_at(law_t, corrected=corrected))

    def _law_states(self, law_t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``u, du/dt, d2u/dt2`` at the law's times (batched where the law can)."""
        batched = getattr(self.law, 'states', None)   # optional: not part of MotionLaw
        if batched is not None:
            try:
                states = batched(law_t)
                return (np.asarray(states[0], dtype=float), np.asarray(states[1], dtype=float),
                        np.asarray(states[2], dtype=float))
            except (AttributeError, TypeError):   # e.g. a sampled trajectory's own clock
                pass
        rows = np.array([self.law.at(float(t)) for t in law_t], dtype=float).reshape(-1, 3)
        return rows[:, 0], rows[:, 1], rows[:, 2]

    def _path_states(self, u, corrected: bool = True) -> tuple[np.ndarray, ...]:
        """``q(u)`` (corrected onto a Cartesian path as the executor does: one Gauss-Newton
        step), ``dq/du``, ``d2q/du2`` at many ``u``."""
        m = self.motion
        if isinstance(m.path, JointSpline):
            q = m.path.eval_many_q(u)
            dq, ddq, _ = m.path.eval_many(u)
            if m.corrector is not None and corrected:
                if isinstance(m.corrector, PathTracker):
                    q = m.corrector.track_many(q, u, iters=1)[0]
                else:
                    q = np.array([m.corrector(qi, float(ui)) for qi, ui in zip(q, u)])
            return q, dq, ddq
        rows = [m.joints_at(float(ui)) for ui in u]
        return tuple(np.array([r[i] for r in rows]) for i in range(3))
