"""Gripper motions: the gripper axis from its start to its goal position at its max speed."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from act_interface.errors import ActValueError, NotSupportedError
from act_interface.motion.motion import GripperPath, Motion
from act_interface.motion.timing import trajectory
from act_interface.motion.timing.timelaw import TimeLaw
from act_interface.robot import RobotConfig
from act_interface.units import Units

__all__ = ['GRIPPER_ACCEL_TIME', 'GRIPPER_JERK_TIME', 'GripperPlanner']

#: the gripper has no accel/jerk in the config: time to full speed (s), jerk ramp time (s)
GRIPPER_ACCEL_TIME = 0.1
GRIPPER_JERK_TIME = 0.05


class GripperPlanner:
    """Plans the motions of one robot's gripper.

    :param units: the ACT units the messages name lengths in (default mm).
    """

    def __init__(self, cfg: RobotConfig, units: Units | None = None) -> None:
        self.cfg = cfg
        self.units = units or Units('mm_deg')

    def plan(self, pos_start: float | None, pos_goal: float, *,
             q_hold: npt.ArrayLike | None = None, max_effort_n: float | None = None) -> Motion:
        """The gripper from ``pos_start`` to ``pos_goal`` (m); ``q_hold``: the arm joints held
        meanwhile (kept in the motion's record); ``max_effort_n``: the fingers' force limit
        from this motion on (N, ``None`` = the gripper's max force; in ``info``)."""
        g = self.cfg.gripper
        if g is None or pos_start is None:     # no gripper, so no gripper state
            raise NotSupportedError(f'{self.cfg.name} has no gripper')
        g0 = float(pos_start)
        g1 = float(pos_goal)
        if not (math.isfinite(g0) and math.isfinite(g1)):
            raise ActValueError(f'gripper positions must be finite (got {g0}, {g1})')
        lo, hi = min(g.closed, g.open), max(g.closed, g.open)
        if g1 < lo - 1e-9 or g1 > hi + 1e-9:
            length, unit = self.units.length, self.units.length_name
            raise ActValueError(f'gripper target {g1 * length:.4g} {unit} is outside its range '
                                f'{lo * length:.4g} .. {hi * length:.4g} {unit}')
        force = g.max_force if max_effort_n is None else float(max_effort_n)
        if not (0.0 < force <= g.max_force + 1e-9):
            raise ActValueError(f'gripper force limit {force:.4g} N must be > 0 and at most the '
                                f'gripper\'s max force {g.max_force:.4g} N')
        info = {'max_effort_n': force}
        qh = None if q_hold is None else np.asarray(q_hold, dtype=float).copy()
        path = GripperPath(g0, g1)
        d = abs(g1 - g0)
        if d < 1e-12:
            prof = trajectory.plan_position(0.0, 0.0, 1.0, 1.0, 1.0)
            return Motion('gripper', TimeLaw(prof), path, 0.0, (1.0, 1.0, 1.0), qh, qh,
                          gripper_start=g0, gripper_end=g1, info={'null': True, **info})
        vmax = g.max_speed
        amax = vmax / GRIPPER_ACCEL_TIME
        jmax = amax / GRIPPER_JERK_TIME
        V, A, J = vmax / d, amax / d, jmax / d
        prof = trajectory.plan_position(0.0, 1.0, V, A, J)
        return Motion('gripper', TimeLaw(prof), path, prof.duration, (V, A, J), qh, qh,
                      gripper_start=g0, gripper_end=g1, info=info)
