"""Collisions refused at planning time: a planned motion's joint path against a collision world.

The one check of the planning pipeline every motion type goes through before it is queued
(:meth:`CollisionCheck.check`): PTP and home moves (the straight joint line, sampled exactly as
waypoints), linear and circular moves (their joint spline), and any other motion whose path is
``u -> (q, ...)`` (``path.eval``).  The world is any object with the API of
:class:`act_interface.sim.CollisionWorld` (its own PyBullet client: self collision, the floor,
the cell's fixed boxes; the sampling bound: no two checked configurations more than 1 deg per
revolute joint, 2 mm per prismatic joint and 2 mm per link origin apart).

A contact that the arm is already in at the start of a motion (after alarm 0x401, say) is not
held against it while the arm moves out of it: only pairs not touching at the start, or a
start pair touching again after it came free, count.  Gripper motions move no arm joint and
are not checked (closing on a part is a grasp).
"""

from __future__ import annotations

import numpy as np

from act_interface.errors import CollisionError
from act_interface.motion.path import JointLine

__all__ = ['CollisionCheck']


class CollisionCheck:
    """Checks planned motions against one collision world (use it from one thread at a time:
    the core calls it under its motion lock).

    :param world: a :class:`~act_interface.sim.CollisionWorld` (or the same API).
    :param joint_limits: the planner's :class:`~act_interface.motion.JointLimits` (joint names
        and message units).
    """

    def __init__(self, world, joint_limits):
        self.world = world
        self.joint_limits = joint_limits

    @staticmethod
    def path_of(motion):
        """The joint path of a motion as the world samples it, or ``None`` (nothing moves)."""
        if motion.kind == 'gripper' or motion.duration <= 0.0:
            return None
        path = motion.path
        if isinstance(path, JointLine):          # a straight joint line: its two ends
            return np.array([path.q0, path.q1])
        return lambda u: path.eval(u)[0]

    def first_collision(self, motion, gripper=None):
        """The first colliding configuration of the motion's path
        (:class:`~act_interface.sim.PathCollision`), or ``None``."""
        path = self.path_of(motion)
        if path is None:
            return None
        hit = self.world.check_motion(path, gripper)
        if hit is None or hit.index != 0:
            return hit
        return self._leaving_contact(path, gripper)

    def _leaving_contact(self, path, gripper):
        """The start is in contact: the first sample with a pair not touching at the start,
        or with a start pair touching again after it came free."""
        w = self.world
        sampled = w.sample(path, gripper)
        start = {(c.link_a, c.link_b) for c in w.pairs(sampled.q[0], gripper)}
        released = set()
        for i in range(1, len(sampled)):
            q = sampled.q[i]
            pairs = w.pairs(q, gripper)
            keys = {(c.link_a, c.link_b) for c in pairs}
            released |= start - keys
            for c in pairs:
                key = (c.link_a, c.link_b)
                if key not in start or key in released:
                    return _Hit(i, float(sampled.u[i]), q.copy(), c)
        return None

    def check(self, motion, gripper=None, what: str = 'motion') -> None:
        """Raise :class:`~act_interface.errors.CollisionError` (VALUE_ERR) naming the pair and
        where on the path (fraction, joints) when the motion collides."""
        hit = self.first_collision(motion, gripper)
        if hit is None:
            return
        c = hit.collision
        lim = self.joint_limits
        joints = ', '.join(f'{n} {v * s:.2f} {u}' for n, v, s, u in
                           zip(lim.names, hit.q, lim.scales, lim.units))
        raise CollisionError(
            f'{what} would collide at {hit.fraction * 100.0:.1f} % of its path ({joints}): '
            f'{c}; nothing was queued (planning-time collision check: self, floor and the '
            f"cell's fixed objects; node parameter collision_check)",
            c.kind, c.link_a, c.link_b, c.distance_m, hit.fraction, hit.q)


class _Hit:
    """A colliding sample found while leaving a start contact (as a ``PathCollision``)."""

    __slots__ = ('index', 'fraction', 'q', 'collision')

    def __init__(self, index, fraction, q, collision):
        self.index, self.fraction, self.q, self.collision = index, fraction, q, collision
