"""The core's checks of planned motions before they are queued, and blending.

- the planning-time collision check: every planned motion against self
  collision, the floor and the cell's fixed boxes in a collision world of the core's own
  (:class:`~act_interface.motion.collision.CollisionCheck`); switched by the node parameter
  ``collision_check``;
- blending (section 3, opt-in ``blend_radius_mm``): the blend of a motion with the one it starts
  after (:func:`~act_interface.motion.planners.blend.plan_blend`), its window checked
  against the joints' limits, the Cartesian box and, with the collision check on, collisions.

Both run in the service thread that queues the motion, one plan at a time (the queue's motion
lock), never in the control loop.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np

from act_interface.errors import ActValueError
from act_interface.motion import CartesianBox, Motion, MotionPlanner, MotionSettings
from act_interface.motion.planners.blend import plan_blend
from act_interface.robot import RobotConfig

if TYPE_CHECKING:
    from act_interface.motion.collision import CollisionCheck

__all__ = ['PlanningChecks']

#: largest blend radius accepted (m)
MAX_BLEND_RADIUS_M = 0.5


class PlanningChecks:
    """The collision check and the blend planning of one robot (a component of the core).

    :param planner_settings: ``() -> MotionSettings``: the settings in force.
    :param objects: the cell's boxes (``BoxSpec`` items or the node's ``objects`` text).
    """

    def __init__(self, cfg: RobotConfig, planner: MotionPlanner,
                 planner_settings: Callable[[], MotionSettings],
                 objects: Sequence[object] | str = (), collision_check: bool = True,
                 blend_radius_m: float = 0.0) -> None:
        self.cfg = cfg
        self.planner = planner
        self._settings = planner_settings
        self._objects = objects
        # the CollisionCheck, made when first switched on
        self.collisions: CollisionCheck | None = None
        self.collision_check = False
        self.blend_radius_m = 0.0
        self.set_collision_check(collision_check)
        self.set_blend_radius(blend_radius_m)

    def set_collision_check(self, enabled: bool) -> None:
        if enabled and self.collisions is None:
            from act_interface.collision import CollisionWorld  # PyBullet: only when on
            from act_interface.motion.collision import CollisionCheck
            self.collisions = CollisionCheck(CollisionWorld(self.cfg, self._objects),
                                             self.planner.joint_limits)
        self.collision_check = bool(enabled)

    def set_blend_radius(self, radius_m: float) -> None:
        r = float(radius_m)
        if not (math.isfinite(r) and 0.0 <= r <= MAX_BLEND_RADIUS_M):
            raise ActValueError(f'blend radius {radius_m} m must be within 0 .. '
                                f'{MAX_BLEND_RADIUS_M} m')
        self.blend_radius_m = r

    def check(self, motion: Motion, gripper: float | None, idl: str) -> None:
        """Raise ``CollisionError`` when the planned motion collides (check on)."""
        if self.collision_check and self.collisions is not None:
            self.collisions.check(motion, gripper, what=idl)

    def blend(self, before: Motion, motion: Motion, gripper: float | None) -> Motion | None:
        """The blend of ``motion`` with ``before`` (checked), or ``None`` (off, or unfit)."""
        batch = self.planner.ptp.batch
        if self.blend_radius_m <= 0.0 or batch is None:
            return None
        settings = self._settings()
        tcp_in_flange = settings.tcp_in_flange
        robot_in_base = np.asarray(settings.robot_in_base, dtype=float)
        box = CartesianBox(settings.cart_soft_limits)

        def check_window(path, Q):
            p = batch.positions(Q, tcp_in_flange)
            p = (p - robot_in_base[:3, 3]) @ robot_in_base[:3, :3]   # robot frame
            if np.any(box.rows_outside(p)):
                return False
            if not (self.collision_check and self.collisions is not None):
                return True
            share = path.window / path.T
            hit = self.collisions.world.check_motion(
                lambda x: path.eval_many_q([x * share])[0], gripper)
            return hit is None

        return plan_blend(before, motion, self.blend_radius_m, settings.joint_limits(),
                          lambda Q: batch.positions(Q, tcp_in_flange), self.cfg.cmd_cycle_s,
                          check_window)

    def close(self) -> None:
        """Release the collision world."""
        if self.collisions is not None:
            self.collisions.world.close()
