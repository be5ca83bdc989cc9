"""When the feedback lags the command (a remote arm): the commands of the last moments, and the
end of a motion once the arm has arrived.

The simulation measures each cycle's command at once; a ros2_control arm answers a few cycles
later (the command travels to the controller, the measured state back).  So for such a
backend the core

- checks tracking against the commanded *path* (:class:`CommandHistory`): the measured state
  must be near one of the commands of the ``tracking_window_s`` before it was measured (a
  feedback that stops coming is the watchdog's, not a tracking error), else alarm 0x400;
- ends a motion's record only once the arm has arrived (:class:`ArrivalGate`): the measured
  joints within the arrival tolerance of the motion's end, or following a later command
  already (a next motion, a blend); a gripper motion once the gripper controller has answered.
  An arm that does not arrive within ``arrival_timeout_s`` raises alarm 0x400.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from act_interface import errors
from act_interface.codes import ALARM_TRACKING_ERROR, FAULT
from act_interface.geometry import FloatArray, VectorLike

if TYPE_CHECKING:
    from act_interface.backend import Backend
    from act_interface.core.queue import MotionQueue
    from act_interface.core.robot_units import RobotUnits
    from act_interface.executor.values import Setpoint

__all__ = ['GRIPPER_OPS', 'ArrivalGate', 'CommandHistory']

#: the records of these operations are gripper motions
GRIPPER_OPS = frozenset({'moveGripper', 'openGripper', 'closeGripper', 'GripperCommand'})


class CommandHistory:
    """The commanded joints of the last ``size`` cycles (a ring), oldest first.

    :param size: cycles kept (>= 1). :param n: joints.
    """

    def __init__(self, size: int, n: int):
        self.size = max(1, int(size))
        self._q = np.zeros((self.size, n))
        self._cycle = np.full(self.size, -1, dtype=np.int64)
        self._next = 0
        self.count = 0

    def clear(self) -> None:
        self._cycle[:] = -1
        self._next = 0
        self.count = 0

    def push(self, cycle: int, q: FloatArray) -> None:
        self._q[self._next] = q
        self._cycle[self._next] = cycle
        self._next = (self._next + 1) % self.size
        self.count = min(self.count + 1, self.size)

    def window(self, since_cycle: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``(cycles, q)`` of the kept commands (from ``since_cycle`` on), oldest first
        (``(k,)``, ``(k, n)``)."""
        if self.count < self.size:
            idx = np.arange(self.count)
        else:
            idx = (np.arange(self.size) + self._next) % self.size
        cycles, q = self._cycle[idx], self._q[idx]
        if since_cycle is not None:
            keep = cycles >= since_cycle
            if np.any(keep):
                return cycles[keep], q[keep]
            return cycles[-1:], q[-1:]
        return cycles, q

    def best_match(self, q: FloatArray, scale: FloatArray) -> tuple[int, float]:
        """The command nearest ``q`` in units of ``scale`` per joint (the largest joint's
        ratio): ``(its cycle, ratio)``; ``(-1, inf)`` when empty.  Of equal ones the latest."""
        cycles, Q = self.window()
        if not len(cycles):
            return -1, float('inf')
        ratio = np.max(np.abs(Q - q) / scale, axis=1)
        k = len(ratio) - 1 - int(np.argmin(ratio[::-1]))
        return int(cycles[k]), float(ratio[k])


@dataclass
class _Waiting:
    motion_id: int
    gripper: bool
    q_end: np.ndarray
    cycle: int          # the cycle the executor finished it in
    waited: int = 0     # cycles since


class ArrivalGate:
    """Ends the records of finished motions once the (remote) arm has arrived.

    :param queue: the core's :class:`~act_interface.core.queue.MotionQueue` (its records).
    :param backend: the :class:`~act_interface.backend.Backend` (gripper outcomes).
    :param history: the core's :class:`CommandHistory`.
    :param tolerance: per joint, how close (rad | m) to its end the arm has arrived.
    :param timeout_s: how long after the executor's end the arm may take (then alarm 0x400).
    :param cycle_s: the command cycle.
    :param raise_alarm: the core's ``(code, type, description)``.
    :param robot_units: the core's :class:`~act_interface.core.robot_units.RobotUnits` (messages).
    """

    def __init__(self, queue: MotionQueue, backend: Backend, history: CommandHistory,
                 tolerance: VectorLike, timeout_s: float, cycle_s: float,
                 raise_alarm: Callable[[int, int, str], None], robot_units: RobotUnits) -> None:
        self.queue = queue
        self.backend = backend
        self.history = history
        self.tolerance = np.asarray(tolerance, dtype=float)
        self.timeout_cycles = max(1, int(np.ceil(float(timeout_s) / cycle_s)))
        self.timeout_s = float(timeout_s)
        self.raise_alarm = raise_alarm
        self.robot_units = robot_units
        self._waiting: list[_Waiting] = []

    @property
    def waiting(self) -> list[int]:
        """Ids of the finished motions whose arrival is awaited, in order."""
        return [w.motion_id for w in self._waiting]

    def on_setpoint(self, sp: Setpoint, cycle: int) -> None:
        """A step's setpoint (under the core's lock): its aborted motions end now, its
        finished ones wait for the arm."""
        for mid in sp.aborted:
            rec = self.queue.records.pop(mid, None)
            if rec:
                rec.end(errors.NG, rec.abort_reason)
        for mid in sp.finished:
            rec = self.queue.records.get(mid)
            if rec is None:
                continue
            self._waiting.append(_Waiting(mid, rec.op in GRIPPER_OPS, np.array(sp.q), cycle))

    def fail(self, motion_id: int, reason: str) -> bool:
        """End a waiting motion NG (its controller gave up on it); False if none waits."""
        for w in self._waiting:
            if w.motion_id == motion_id:
                self._waiting.remove(w)
                self._end(motion_id, errors.NG, reason)
                return True
        return False

    def poll(self, q_measured: FloatArray) -> None:
        """After the cycle's feedback (fresh): end, in order, the motions the arm reached."""
        while self._waiting:
            w = self._waiting[0]
            rec = self.queue.records.get(w.motion_id)
            if rec is None or rec.done.is_set():   # ended meanwhile (alarm, servo off)
                self._waiting.pop(0)
                continue
            if w.gripper:
                out = self.backend.gripper_outcome(w.motion_id)
                if out is None:
                    if not self._late(w):
                        return
                    self._waiting.pop(0)
                    self._end(w.motion_id, errors.NG, f'the gripper controller did not answer '
                                                      f'within {self.timeout_s:g} s')
                    continue
                self._waiting.pop(0)
                self._end(w.motion_id, errors.OK if out.ok else errors.NG,
                          'motion finished' if out.ok else out.error)
                continue
            if not self._arrived(w, q_measured):
                if self._late(w):
                    self._waiting.clear()
                    self.raise_alarm(ALARM_TRACKING_ERROR, FAULT, self._late_text(w, q_measured))
                return
            self._waiting.pop(0)
            self._end(w.motion_id, errors.OK, 'motion finished')

    def clear(self) -> None:
        self._waiting.clear()

    # ------------------------------------------------------------------ internals

    def _late(self, w: _Waiting) -> bool:
        w.waited += 1
        return w.waited > self.timeout_cycles

    def _arrived(self, w: _Waiting, q) -> bool:
        off = np.abs(q - w.q_end) / self.tolerance
        if np.max(off) <= 1.0:
            return True
        # moved on: the arm follows a command issued after this motion's end, away from it
        cycle, _ = self.history.best_match(q, self.tolerance)
        if cycle <= w.cycle:
            return False
        cycles, Q = self.history.window()
        later = Q[cycles == cycle]
        return bool(len(later)) and float(np.max(np.abs(later[0] - w.q_end)
                                                 / self.tolerance)) > 1.0

    def _late_text(self, w: _Waiting, q) -> str:
        off = np.abs(q - w.q_end)
        i = int(np.argmax(off / self.tolerance))
        s, u = self.robot_units.scales[i], self.robot_units.unit_names[i]
        name = self.robot_units.names[i]
        return (f'tracking error: the arm did not arrive at the end of motion {w.motion_id} '
                f'within {self.timeout_s:g} s: joint {name} is {off[i] * s:.3g} {u} '
                f'from it (arrival tolerance {self.tolerance[i] * s:.3g} {u})')

    def _end(self, motion_id: int, code: int, comment: str) -> None:
        rec = self.queue.records.pop(motion_id, None)
        if rec:
            rec.end(code, comment)
