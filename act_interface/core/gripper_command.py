"""GripperCommand goals (control_msgs) in the ACT motion queue: a position of the ACT gripper
axis in metres and a force limit, queued as a gripper motion like ``moveGripper``.

The outcome is what the simulation measures: ``reached_goal`` when the axis stands within
:data:`GRIPPER_REACHED_TOL_M` of the target, ``stalled`` when it stopped short of the target
on an object while pushing with (nearly) its force limit (the simulation's "blocked").
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from act_interface.core.types import Answer
from act_interface.errors import ActValueError, NotSupportedError
from act_interface.motion import MotionPlanner
from act_interface.robot import RobotConfig
from act_interface.units import MM_PER_M

if TYPE_CHECKING:
    from act_interface.core.queue import MotionQueue
    from act_interface.core.types import Snapshot

__all__ = ['GRIPPER_COMMAND_OP', 'GRIPPER_REACHED_TOL_M', 'GripperCommandOps', 'GripperOutcome']

GRIPPER_COMMAND_OP = 'GripperCommand'
#: the axis is "at the goal" within this (m; the simulation's blocked threshold)
GRIPPER_REACHED_TOL_M = 2e-4


@dataclass
class GripperOutcome:
    position_m: float
    effort_n: float
    stalled: bool
    reached_goal: bool


class GripperCommandOps:
    """GripperCommand goals of one robot."""

    def __init__(self, cfg: RobotConfig, planner: MotionPlanner, queue: MotionQueue) -> None:
        self.cfg = cfg
        self.planner = planner
        self.queue = queue

    def command(self, position_m: float, max_effort_n: float) -> Answer:
        """Queue the gripper axis to ``position_m`` with the force limit ``max_effort_n`` (N;
        ``<= 0``: no limit below the gripper's max force; above it: capped there).

        :raises NotSupportedError: no gripper. :raises ActValueError: bad numbers, a position
            outside the travel.  State refusals as every motion (servo, alarm, queue).
        """
        g = self.cfg.gripper
        if g is None:
            raise NotSupportedError(f'{self.cfg.name} has no gripper')
        pos, effort = float(position_m), float(max_effort_n)
        if not (math.isfinite(pos) and math.isfinite(effort)):
            raise ActValueError(f'position {pos} m and max_effort {effort} N must be finite')
        lo, hi = sorted((g.closed, g.open))
        if not lo - 1e-9 <= pos <= hi + 1e-9:
            raise ActValueError(f'gripper position {pos:.6g} m is outside its travel '
                                f'{lo:.6g} .. {hi:.6g} m (closed {g.closed:.6g}, open '
                                f'{g.open:.6g})')
        force = None if effort <= 0.0 else min(effort, float(g.max_force))
        ans = self.queue.queue(
            GRIPPER_COMMAND_OP,
            lambda q0, g0, s: self.planner.gripper.plan(g0, pos, q_hold=q0,
                                                        max_effort_n=force),
            None)
        note = '' if effort <= g.max_force else f' (max_effort capped at {g.max_force:g} N)'
        ans.comment = (f'gripper to {pos * MM_PER_M:.4g} mm with at most '
                       f'{force or g.max_force:g} N{note}: motion {ans.motion_id}')
        return ans

    @staticmethod
    def outcome(snap: Snapshot, target_m: float) -> GripperOutcome:
        """The measured gripper of a snapshot against the target."""
        pos = float(snap.gripper_q[0])
        return GripperOutcome(pos, float(snap.gripper_effort[0]), bool(snap.gripper_blocked),
                              abs(pos - target_m) <= GRIPPER_REACHED_TOL_M)
