"""Plain values and constants of the ACT core (ACT units at the node boundary, SI inside).

The small dataclasses the node converts messages to and from, what the core records per
motion, and the margins of its safety checks.  State bits and alarm codes are in
:mod:`act_interface.codes`.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from act_interface import errors
from act_interface.units import PRISMATIC, REVOLUTE

__all__ = ['ACCEL_TIME_MAX_S', 'AlarmInfo', 'Answer', 'CART_LIMIT_MARGIN_M', 'CarPos',
           'CartSpeed', 'Limit', 'ManipInfoData', 'MotionRecord', 'SOFT_LIMIT_MARGIN', 'Snapshot',
           'TRACKING_LIMIT']

# Measured joints may overshoot a soft limit by this much before alarm 0x4 (SI).
SOFT_LIMIT_MARGIN = {REVOLUTE: math.radians(0.5), PRISMATIC: 0.0005}
CART_LIMIT_MARGIN_M = 0.0005
# Measured further than this from the command raises alarm 0x400 (the simulation tracks
# within 0.004 mm / 0.002 deg; a blocked or overloaded axis lags far more).
TRACKING_LIMIT = {REVOLUTE: math.radians(1.0), PRISMATIC: 0.001}
# Longest accel time accepted by setAccelTime* (s): beyond this a typo is likelier than intent.
ACCEL_TIME_MAX_S = 60.0


# --- plain values exchanged with the node (ACT units) -----------------------------------------

@dataclass
class CarPos:
    """CarPosWithElbow in ACT units: 12 HgMatrix values, elbow, struct_flag."""

    hg: list
    elbow: float = 0.0
    struct_flag: int = 0


@dataclass
class Limit:
    upper: float
    lower: float


@dataclass
class CartSpeed:
    translation: float
    rotation: float


@dataclass
class AlarmInfo:
    code: int
    type: int
    description: str


@dataclass
class ManipInfoData:
    manufactur: str
    type: str
    axis_num: int
    cmd_cycle: int
    is_gripper: bool


@dataclass
class Answer:
    """The outcome of an accepted operation: OK, a comment, out-values, a motion id."""

    comment: str = ''
    values: dict = field(default_factory=dict)
    motion_id: int | None = None
    code: int = errors.OK
    record: MotionRecord | None = None


@dataclass
class MotionRecord:
    """What the core knows of a queued motion (for actions and the status topic).

    Its end is told twice: ``done`` is set, and every done callback runs (in the thread that
    ends it, the control loop's mostly: a callback must return at once).
    """

    motion_id: int
    op: str
    done: threading.Event = field(default_factory=threading.Event)
    code: int = errors.OK
    comment: str = ''
    abort_reason: str = 'aborted'
    _callbacks: list = field(default_factory=list, repr=False)
    _callbacks_lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def end(self, code: int, comment: str) -> None:
        """The motion ended (finished, aborted): set its outcome, then tell."""
        self.code, self.comment = code, comment
        with self._callbacks_lock:
            self.done.set()
            callbacks, self._callbacks = self._callbacks, []
        for callback in callbacks:
            callback(self)

    def add_done_callback(self, callback: Callable[[MotionRecord], None]) -> None:
        """``callback(record)`` once the motion ended (at once if it has)."""
        with self._callbacks_lock:
            if not self.done.is_set():
                self._callbacks.append(callback)
                return
        callback(self)


@dataclass
class Snapshot:
    """The robot's state after the last control cycle (SI unless named)."""

    stamp_ns: int
    q: np.ndarray
    qd: np.ndarray
    effort: np.ndarray
    gripper_q: np.ndarray
    gripper_qd: np.ndarray
    gripper_effort: np.ndarray
    tcp_in_robot: np.ndarray
    state: int
    alarms: list
    queue_length: int
    progress: float
    cycle: int
    gripper_blocked: bool = False
    #: the backend's feedback is fresh (a stale one: ``feedback_stale`` says why; alarm 0x404)
    feedback_fresh: bool = True
    feedback_stale: str = ''
