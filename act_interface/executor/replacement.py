"""What a motion that replaces queued or running ones needs of the executor (a
FollowJointTrajectory goal or joint_trajectory message replacing the one before, as
ros2_controllers' joint_trajectory_controller preempts): where a replacing motion starts
(:meth:`~Replacement.takeover`, :meth:`~Replacement.state_before`), when the queue is free
(:meth:`~Replacement.time_to_idle`, :meth:`~Replacement.starts_at`), the switch itself
(:meth:`~Replacement.preempt`) and the end of a settling hold (:meth:`~Replacement.end_settle`).

:class:`Replacement` is a part of :class:`~act_interface.executor.motion_executor.MotionExecutor`
(its base): it works on the executor's queue and running motion, declared here.
"""

from __future__ import annotations

import collections

import numpy as np

from act_interface.errors import StatusError
from act_interface.executor.values import EndState, Takeover
from act_interface.executor.values import PendingSwitch as _Switch
from act_interface.executor.values import RunningMotion as _Active
from act_interface.motion.motion import Motion

__all__ = ['START_MATCH_TOL', 'Replacement']

#: a motion must start where the queue ends, within this (joint units, SI)
START_MATCH_TOL = 1e-6


class Replacement:
    """The executor's operations for replacing motions (see the module docstring)."""

    # the executor's state (MotionExecutor sets it)
    _active: _Active | None
    _switch: _Switch | None
    _queue: collections.deque
    _not_before: dict[int, float]
    _blends: dict[int, Motion]
    _pending_aborted: list[int]
    _next_id: int
    _q: np.ndarray
    _g: float | None
    _zero: np.ndarray
    _tail_q: np.ndarray
    _tail_tcp: np.ndarray | None

    def starts_at(self, motion_id: int) -> float | None:
        """The executor time a waiting motion is held for (``enqueue(not_before=)``), or
        ``None`` (none set, or it is not waiting)."""
        if not any(mid == motion_id for mid, _ in self._queue):
            return None
        return self._not_before.get(motion_id)

    def _drop_waiting(self) -> None:
        """Every motion not yet started (a pending switch, the queue) ends aborted."""
        if self._switch is not None:
            self._pending_aborted.append(self._switch.mid)
            self._switch = None
        self._pending_aborted.extend(mid for mid, _ in self._queue)
        self._queue.clear()
        self._blends.clear()
        self._not_before.clear()

    def end_settle(self, motion_id: int) -> bool:
        """Finish the running motion now if its time law already holds it at rest at the end
        of its path (a sampled trajectory's settling hold, ended once the arm is within its
        goal tolerance); the next step reports it finished.  ``False`` otherwise."""
        a = self._active
        if a is None or a.mid != motion_id or a.after != 'finish' or a.law is None or \
                self._switch is not None:
            return False
        u, ud, _ = a.law.at(a.t)
        if u < 1.0 - 1e-9 or ud != 0.0:
            return False
        a.t = a.law.duration
        return True

    def takeover(self, ahead_s: float) -> Takeover | None:
        """The running arm motion's commanded state ``ahead_s`` from now on its time law (where
        a motion replacing it would start, :meth:`preempt`); at rest where it holds when held
        by pause.  A preemption already under way is replaced in its turn: the time is then no
        later than its switch.  ``None`` when nothing runs that can be replaced: idle, a
        gripper motion, a motion being stopped, a blend, or a motion whose law ends within
        ``ahead_s`` (the next motion then simply starts where it ends)."""
        a = self._active
        if a is None or a.after == 'abort' or a.blend_prev is not None or \
                a.motion.kind in ('gripper', 'blend'):
            return None
        if a.law is None:
            return Takeover(a.mid, None, a.t, self._q.copy(), self._zero.copy(),
                            self._zero.copy(), 0.0)
        if self._switch is not None:
            ahead_s = min(float(ahead_s), self._switch.t_switch - a.t)
        t_switch = a.t + float(ahead_s)
        if t_switch >= a.law.duration - 1e-9:
            return None
        u, ud, udd = a.law.at(t_switch)
        q, dq, ddq = a.motion.joints_at(u)
        return Takeover(a.mid, a.law, t_switch, q, dq * ud, ddq * (ud * ud) + dq * udd,
                        float(ahead_s))

    def preempt(self, takeover: Takeover, motion: Motion) -> int | None:
        """Replace the running motion by ``motion``, planned from ``takeover`` (its state at
        ``t_switch``); the motions queued after it are dropped (reported aborted), the replaced
        one is reported aborted at the switch.  A motion held by pause is replaced at once (the
        new one waits for resume at the head of the queue).

        :returns: the new motion's id, or ``None`` when the takeover no longer holds (the law
            changed: paused, stopped, ended; or its time has passed): plan again.
        """
        a = self._active
        if a is None or a.mid != takeover.motion_id:
            return None
        if takeover.law is None:
            if a.law is not None:
                return None
        elif a.law is not takeover.law or a.t > takeover.t_switch - 1e-12:
            return None
        if float(np.max(np.abs(np.asarray(motion.q_start) - takeover.q))) > START_MATCH_TOL:
            raise StatusError('a replacing motion must start at the takeover state')
        self._drop_waiting()  # a preemption under way is itself replaced
        mid = self._next_id
        self._next_id += 1
        if takeover.law is None:      # held by pause: at rest, replaced now
            self._pending_aborted.append(a.mid)
            self._active = None
            self._queue.append((mid, motion))
        else:
            self._switch = _Switch(a.mid, a.law, takeover.t_switch, mid, motion)
        self._tail_q = np.asarray(motion.q_end, dtype=float).copy()
        self._tail_tcp = None if motion.tcp_end is None else np.array(motion.tcp_end)
        return mid

    def state_before(self, motion_id: int) -> EndState:
        """Where the queue would end without the waiting motion ``motion_id`` and those after
        it (what :meth:`remove` would leave)."""
        ids = [mid for mid, _ in self._queue]
        kept = [m for _, m in list(self._queue)[:ids.index(motion_id)]] \
            if motion_id in ids else [m for _, m in self._queue]
        running = self._switch.motion if self._switch is not None else \
            self._active.motion if self._active is not None else None
        q, tcp, g = self._q.copy(), None, self._g
        for m in ([running] if running is not None else []) + kept:
            if m.kind == 'gripper':
                g = m.gripper_end
            else:
                q = np.array(m.q_end, dtype=float)
                tcp = None if m.tcp_end is None else np.array(m.tcp_end)
        return EndState(q, g, tcp)

    def time_to_idle(self) -> float:
        """Time until every motion queued now has ended on its present time law (s; a held
        motion counts its resume as its remaining planned time)."""
        total = sum(m.duration for _, m in self._queue)
        a = self._active
        if a is not None:
            if self._switch is not None:
                total += max(self._switch.t_switch - a.t, 0.0) + self._switch.motion.duration
            elif a.law is not None:
                total += max(a.law.duration - a.t, 0.0)
            else:
                total += a.motion.duration * max(1.0 - a.u, 0.0)
        return total
