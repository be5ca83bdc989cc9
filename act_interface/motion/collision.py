"""Collisions refused at planning time: a planned motion's joint path against a collision world.

The one check of the planning pipeline every motion type goes through before it is queued
(:meth:`CollisionCheck.check`): PTP and home moves (the straight joint line, as two waypoints),
linear and circular moves (their joint spline), sampled joint trajectories (their piecewise
polynomial), and any other motion whose path is ``u -> (q, ...)`` (``path.eval``).  The world is
any object with the API of :class:`act_interface.collision.CollisionWorld` (its own PyBullet client:
self collision, the floor, the cell's fixed boxes; its swept check proves stretches of the path
free with 1 mm clearance and checks the rest no more than 1 deg per revolute joint, 2 mm per
prismatic joint and 2 mm per link origin apart).  Splines and trajectories are handed over with
the parameters where a joint turns back (:class:`~act_interface.collision.path_sampling.
MonotonePieces`), so that the world knows each joint's travel between two configurations
exactly.

A contact that the arm is already in at the start of a motion (after alarm 0x401, say) is not
held against it while the arm moves out of it: only pairs not touching at the start, or a
start pair touching again after it came free, count (the world's ``leave_start_contacts``).
Gripper motions move no arm joint and are not checked (closing on a part is a grasp).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from act_interface.collision import MonotonePieces
from act_interface.errors import CollisionError
from act_interface.geometry import FloatArray
from act_interface.motion.limits import JointLimits
from act_interface.motion.path import JointLine, JointSpline
from act_interface.motion.sampled import SampledPath

if TYPE_CHECKING:
    from act_interface.collision import CollisionWorld, PathCollision
    from act_interface.motion.motion import Motion

__all__ = ['CollisionCheck', 'turning_points']


class CollisionCheck:
    """Checks planned motions against one collision world (use it from one thread at a time:
    the core calls it under its motion lock).

    :param world: a :class:`~act_interface.collision.CollisionWorld` (or the same API).
    :param joint_limits: the planner's :class:`~act_interface.motion.JointLimits` (joint names
        and message units).
    """

    def __init__(self, world: CollisionWorld, joint_limits: JointLimits) -> None:
        self.world = world
        self.joint_limits = joint_limits

    @staticmethod
    def path_of(motion: Motion
                ) -> FloatArray | MonotonePieces | Callable[[float], FloatArray] | None:
        """The joint path of a motion as the world takes it, or ``None`` (nothing moves)."""
        if motion.kind == 'gripper' or motion.duration <= 0.0:
            return None
        path = motion.path
        if isinstance(path, JointLine):          # a straight joint line: its two ends
            return np.array([path.q0, path.q1])
        if isinstance(path, JointSpline):        # cubic pieces in u
            t0 = np.arange(path.segments) * path.h
            turns = _cubic_turns(path.c1, 2.0 * path.c2, 3.0 * path.c3, t0, path.h)
            return MonotonePieces(path.eval_many_q, _breaks(np.concatenate([t0, turns]), 1.0))
        if isinstance(path, SampledPath):        # polynomial pieces in time, u = t / T
            k = np.arange(path.coeffs.shape[1], dtype=float)
            d1 = path.coeffs[:, 1:] * k[1:, None]
            t0 = path.knot_times[:-1]
            T = path.T
            turns = turning_points(d1, t0, np.diff(path.knot_times))
            return MonotonePieces(lambda us: path.states(np.clip(us, 0.0, 1.0) * T)[0],
                                  _breaks(np.concatenate([t0, turns]), T))
        return lambda u: path.eval(u)[0]

    def first_collision(self, motion: Motion,
                        gripper: float | None = None) -> PathCollision | None:
        """The first colliding configuration of the motion's path
        (:class:`~act_interface.collision.PathCollision`), or ``None``."""
        path = self.path_of(motion)
        if path is None:
            return None
        return self.world.check_motion(path, gripper, leave_start_contacts=True)

    def check(self, motion: Motion, gripper: float | None = None, what: str = 'motion') -> None:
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


def turning_points(d1: FloatArray, t0: FloatArray, h: FloatArray) -> FloatArray:
    """Where some joint's velocity changes sign: ``t0[piece] + tau`` for the real roots ``tau``
    inside ``(0, h[piece])`` of the derivative polynomials ``d1`` ``(pieces, k, n)``
    (coefficients of ``tau**0 .. tau**(k-1)``), by companion-matrix eigenvalues."""
    S, k, n = d1.shape
    rows = np.transpose(d1, (0, 2, 1)).reshape(S * n, k)
    piece = np.repeat(np.arange(S), n)
    big = np.abs(rows) > 1e-12 * np.abs(rows).max(axis=1, keepdims=True)
    degree = np.where(big.any(axis=1), k - 1 - np.argmax(big[:, ::-1], axis=1), 0)
    out = [np.zeros(0)]
    for deg in range(1, k):
        sel = np.flatnonzero(degree == deg)
        if sel.size == 0:
            continue
        c = rows[sel, :deg] / rows[sel, deg:deg + 1]          # monic, low coefficients
        r = _quadratic_roots(c) if deg <= 2 else np.linalg.eigvals(_companion(c))
        p = piece[sel][:, None]
        ok = ((np.abs(r.imag) <= 1e-9 * (1.0 + np.abs(r.real))) & (r.real > 0.0)
              & (r.real < h[p]))
        out.append((t0[p] + r.real)[ok])
    return np.concatenate(out)


def _cubic_turns(a, b, c, t0, h: float) -> np.ndarray:
    """:func:`turning_points` of cubic pieces: roots of ``a + b tau + c tau**2`` (``(S, n)``
    each) inside ``(0, h)``, by the cancellation-free quadratic formula (``c = 0``: linear)."""
    disc = b * b - 4.0 * a * c
    with np.errstate(divide='ignore', invalid='ignore'):
        m = -0.5 * (b + np.copysign(np.sqrt(np.maximum(disc, 0.0)), b))
        roots = np.stack([m / c, a / m])                       # (2, S, n)
    ok = (disc >= 0.0) & (roots > 0.0) & (roots < h)
    return (t0[:, None] + roots)[ok]


def _quadratic_roots(c) -> np.ndarray:
    """Roots of monic ``tau + c0`` or ``tau**2 + c1 tau + c0`` rows (complex, ``(K, deg)``)."""
    if c.shape[1] == 1:
        return -c.astype(complex)
    disc = np.sqrt((c[:, 1] * c[:, 1] - 4.0 * c[:, 0]).astype(complex))
    return np.stack([(-c[:, 1] - disc) / 2.0, (-c[:, 1] + disc) / 2.0], axis=1)


def _companion(c) -> np.ndarray:
    K, deg = c.shape
    comp = np.zeros((K, deg, deg))
    comp[:, 1:, :-1] = np.eye(deg - 1)
    comp[:, :, -1] = -c
    return comp


def _breaks(times, T: float) -> np.ndarray:
    """Path parameters from 0 to 1 of the pieces' starts and turning points (``times / T``)."""
    b = np.unique(np.clip(times / T, 0.0, 1.0))
    return np.concatenate([[0.0], b[(b > 0.0) & (b < 1.0)], [1.0]])
