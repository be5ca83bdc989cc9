"""Motion queueing: plan outside the state lock, enqueue, end each motion's record.

Motion commands are serialised by one lock and plan *outside* the core's state lock, so a long
plan never stalls the control loop; a motion planned while the queue was discarded (stop,
servo off, alarm, cancel: the epoch changed) is planned again from the new end of the queue.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

import numpy as np

from act_interface import errors
from act_interface.core.types import Answer, MotionRecord
from act_interface.errors import QueueFullError, StatusError
from act_interface.executor import MotionExecutor, Setpoint
from act_interface.geometry import FloatArray
from act_interface.motion import Motion, MotionSettings

__all__ = ['MotionQueue']


class MotionQueue:
    """The records of queued motions and the way motions get into the executor.

    :param lock: the core's state lock.
    :param check_can_move: ``(ratio_field | None) -> None``: raises when the state refuses
        motions, the speed ratio ``ratio_field`` of the settings at 0 % among them (call under
        the lock).
    :param planner_settings: ``(q_start) -> MotionSettings``: the settings a plan from
        ``q_start`` is made with (its soft limits widened when the start is outside them:
        :meth:`~act_interface.motion.MotionSettings.recovering_from`).
    :param check_motion: ``(motion, gripper_start, idl) -> None``: raises when a planned
        motion may not be queued (the planning-time collision check); called outside the
        state lock, one plan at a time.
    :param blend: ``(motion_before, motion, gripper_start) -> Motion | None``: the blend of a
        planned motion with the one it starts after (``None``: no blend), same conditions.
    """

    def __init__(self, executor: MotionExecutor, lock: threading.RLock,
                 check_can_move: Callable[[str | None], None],
                 planner_settings: Callable[[FloatArray], MotionSettings],
                 check_motion: Callable[[Motion, float | None, str], None] | None = None,
                 blend: Callable[[Motion, Motion, float | None], Motion | None] | None = None
                 ) -> None:
        self.executor = executor
        self._lock = lock
        self._motion_lock = threading.Lock()
        self._check_can_move = check_can_move
        self._planner_settings = planner_settings
        self._check_motion = check_motion
        self._blend = blend
        self.records: dict[int, MotionRecord] = {}
        self.epoch = 0           # bumps when the queue is discarded (stop, servo off, alarm)

    def discard(self) -> None:
        """Plans in progress are stale (call under the lock)."""
        self.epoch += 1

    def queue(self, idl: str, plan: Callable[[FloatArray, float | None, MotionSettings], Motion],
              ratio_field: str | None,
              on_queued: Callable[[int, Motion, MotionRecord], None] | None = None) -> Answer:
        """Plan outside the state lock, then enqueue if nothing discarded the queue meanwhile.

        :param plan: ``plan(q_start, gripper_start, settings) -> Motion``.
        :param on_queued: ``(motion_id, motion, record) -> None``, called under the lock right
            after the motion is queued (before the control loop can step it).
        """
        with self._motion_lock:
            for _attempt in range(3):
                with self._lock:
                    self._check_can_move(ratio_field)
                    epoch = self.epoch
                    q_start, g_start = self.executor.end_state()[:2]
                    before = self.executor.blend_candidate() if self._blend else None
                    settings = self._planner_settings(q_start)
                motion = plan(np.array(q_start, dtype=float), g_start, settings)
                if self._check_motion is not None:
                    self._check_motion(motion, g_start, idl)
                blend = (self._blend(before, motion, g_start)
                         if before is not None and self._blend is not None else None)
                with self._lock:
                    if epoch != self.epoch:
                        continue  # stopped while planning: plan again from the new state
                    self._check_can_move(ratio_field)
                    if blend is not None and self.executor.blend_candidate() is not before:
                        blend = None      # that motion was paused or has ended meanwhile
                    mid = self.executor.enqueue(motion, blend)
                    rec = self.records[mid] = MotionRecord(mid, idl)
                    if on_queued is not None:
                        on_queued(mid, motion, rec)
                    return Answer(f'{idl} queued (motion {mid}, {motion.duration:.3f} s)',
                                  motion_id=mid, record=rec)
            raise StatusError('the queue kept being discarded while planning; try again')

    def replace(self, idl: str,
                prepare: Callable[[], tuple[Any, float | None,
                                            Callable[[Motion], int | None], bool]],
                plan: Callable[[Any, MotionSettings], Motion],
                on_queued: Callable[[int, Motion, MotionRecord], None] | None = None,
                attempts: int = 6) -> Answer:
        """Queue a motion whose start and place the caller decides (a FollowJointTrajectory
        goal that replaces the trajectory running or waiting, as joint_trajectory_controller
        does); planned outside the state lock like :meth:`queue`.

        :param prepare: ``() -> (start, gripper, commit, grows)``, under the lock: the state
            the motion starts from, the gripper position meanwhile, ``commit(motion) -> id |
            None`` (under the lock: places it, ``None`` when the start no longer holds) and
            whether it lengthens the queue (a queue full of what it replaces is not full).
        :param plan: ``plan(start, settings) -> Motion``.
        :param attempts: plans at most (a start that no longer holds is planned again).
        """
        def check(grows: bool) -> None:
            try:
                self._check_can_move(None)
            except QueueFullError:
                if grows:
                    raise
        with self._motion_lock:
            for _attempt in range(attempts):
                with self._lock:
                    start, gripper, commit, grows = prepare()
                    check(grows)
                    epoch = self.epoch
                    q_start = start[0] if isinstance(start, tuple) else start
                    settings = self._planner_settings(np.asarray(q_start, dtype=float))
                motion = plan(start, settings)
                if self._check_motion is not None:
                    self._check_motion(motion, gripper, idl)
                with self._lock:
                    if epoch != self.epoch:
                        continue
                    check(grows)
                    mid = commit(motion)
                    if mid is None:
                        continue   # the arm went on meanwhile: plan again from its state
                    rec = self.records[mid] = MotionRecord(mid, idl)
                    if on_queued is not None:
                        on_queued(mid, motion, rec)
                    return Answer(f'{idl} queued (motion {mid}, {motion.duration:.3f} s)',
                                  motion_id=mid, record=rec)
            raise StatusError('the arm kept changing its state while the trajectory was '
                              'planned; send it again')

    def finish(self, sp: Setpoint) -> None:
        """End the records of the motions a setpoint reports finished or aborted."""
        for mid in sp.finished:
            rec = self.records.pop(mid, None)
            if rec:
                rec.end(errors.OK, 'motion finished')
        for mid in sp.aborted:
            rec = self.records.pop(mid, None)
            if rec:
                rec.end(errors.NG, rec.abort_reason)

    def abort_all(self, reason: str) -> None:
        """End every record at once (servo off, alarm)."""
        records = list(self.records.values())
        self.records.clear()
        for rec in records:
            rec.end(errors.NG, reason)

    def stop(self) -> None:
        """Stop: decelerate along the path, discard the queue (the next steps report every
        discarded id)."""
        for rec in self.records.values():
            rec.abort_reason = 'stopped by stop'
        self.executor.stop()
        self.discard()

    def cancel(self, motion_id: int, reason: str | None = None) -> bool:
        """Cancel one motion (action cancel): decelerate if it runs, drop it if it waits.

        :param reason: the running motion's abort reason (default: cancelled).
        """
        with self._lock:
            rec = self.records.get(motion_id)
            if rec is None:
                return False
            if motion_id == self.executor.active_id:
                rec.abort_reason = reason or 'cancelled: decelerated to a stop on the path'
                dropped = self.executor.stop_current()
            else:
                rec.abort_reason = 'cancelled before it started'
                dropped = self.executor.remove(motion_id)
            for mid in dropped:
                if mid != motion_id and mid in self.records:
                    self.records[mid].abort_reason = (
                        f'dropped: it was queued after motion {motion_id}, which was cancelled')
            # Later queued motions started from this one's end; their plan is no longer valid.
            self.discard()
            return True
