"""The values the motion executor hands out and keeps: a cycle's :class:`Setpoint`, the end of
the queue (:class:`EndState`), the state a replacing motion starts from (:class:`Takeover`),
and its own bookkeeping of the running motion and of a pending preemption.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from act_interface.motion.motion import Motion, MotionLaw

__all__ = ['EndState', 'PendingSwitch', 'RunningMotion', 'Setpoint', 'Takeover']


@dataclass
class Setpoint:
    """What to command this cycle (SI).

    :ivar q: arm joint positions. :ivar qd: velocities. :ivar qdd: accelerations.
    :ivar gripper: gripper axis position (m), ``None`` for a robot without one.
    :ivar gripper_velocity: m/s.
    :ivar finished: ids of the motions that reached their target during this step.
    :ivar aborted: ids of the motions dropped during this step (stop, halt).
    :ivar active_id: the motion being executed (or held by pause), ``None`` when idle.
    :ivar progress: path parameter of the active motion (0..1), 0 when idle.
    :ivar gripper_force: the fingers' force limit (N) the last gripper motion set, ``None``
        before any (the gripper's max force).
    """

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    gripper: float | None
    gripper_velocity: float
    finished: list = field(default_factory=list)
    aborted: list = field(default_factory=list)
    active_id: int | None = None
    progress: float = 0.0
    gripper_force: float | None = None


class EndState(NamedTuple):
    """End of the queue: ``q`` (SI), ``gripper`` (m or None), ``tcp`` (4x4 or None)."""

    q: np.ndarray
    gripper: float | None
    tcp: np.ndarray | None


class Takeover(NamedTuple):
    """The running motion's state where a motion replacing it would start.

    ``law`` / ``t_switch``: the running law and its time of the switch (``law`` ``None``: the
    motion is held by pause and is replaced at once); ``q``, ``qd``, ``qdd``: the commanded
    state there (SI); ``ahead_s``: from the last step to the switch.
    """

    motion_id: int
    law: object
    t_switch: float
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    ahead_s: float


class PendingSwitch(NamedTuple):
    """A pending preemption: ``motion`` (id ``mid``) replaces ``old`` at ``t_switch`` of its
    ``law``."""

    old: int
    law: object
    t_switch: float
    mid: int
    motion: Motion


class RunningMotion:
    """Execution state of the motion in progress."""

    __slots__ = ('mid', 'motion', 'law', 't', 'after', 'u', 'blend_prev')

    def __init__(self, mid: int, motion: Motion):
        self.mid = mid
        self.motion = motion
        self.law: MotionLaw | None = motion.law   # None: held (paused at rest)
        self.t = 0.0
        self.after = 'finish'  # what happens when the law ends: 'finish' | 'hold' | 'abort'
        self.u = 0.0
        # a blend: the id of the motion still ending in its window
        self.blend_prev: int | None = None

    def ids(self) -> list[int]:
        """The ids this execution ends (a blend: the motion in its window too)."""
        return ([self.blend_prev] if self.blend_prev is not None else []) + [self.mid]
