"""Branch selection of IK candidates: the requested posture, inside the limits, nearest.

Each revolute joint of a candidate is first turned by 2 pi k to the value nearest the current
joints, and into the limits when a turn does it (ranges of up to 4 pi); of the candidates in
the requested posture and inside the limits the nearest in time wins: smallest
``max_i |dq_i| / v_max_i`` (the PTP duration), a small Euclidean term breaking ties
(docs/kinematics.md, "Nearest").  A closed form gives at most a few dozen candidates of up to
seven joints: plain Python floats beat numpy's per-call overhead at that size.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np

from act_interface.geometry import FloatArray, VectorLike

if TYPE_CHECKING:
    from act_interface.motion import JointLimits

__all__ = ['LIMIT_TOL', 'Selected', 'Selector']

TWO_PI = 2.0 * math.pi
#: what :meth:`Selector.select` returns: ``(q, None)``, ``(None, (q_best_outside,
#: violation))`` or ``(None, None)``
Selected = tuple[FloatArray | None, tuple[FloatArray, float] | None]
#: a joint inside its limit by this (rad | m) counts as inside
LIMIT_TOL = 1e-12
#: weight of the sum of the joint times against their maximum (the tie-break)
TIE_BREAK = 1e-3


class Selector:
    """Wrap, filter and rank candidates of one arm.

    :param revolute: per joint, whether it turns (its value is an angle, rad).
    :param max_speeds: per joint, the speed limit (rad/s | m/s) that makes distance a time.
    :param posture: ``posture(q) -> struct_flag bits`` of a joint vector.
    """

    def __init__(self, revolute: Sequence[bool] | FloatArray, max_speeds: VectorLike,
                 posture: Callable[[VectorLike], int]) -> None:
        self.revolute = [bool(r) for r in revolute]
        self.inv_speed = [1.0 / float(v) for v in max_speeds]
        self.posture = posture
        self._joints_of: tuple[JointLimits | None, list[tuple[bool, float, float, float]]] = (
            None, [])

    def joints(self, lim: JointLimits) -> list[tuple[bool, float, float, float]]:
        """Per joint ``(revolute, lower, upper, 1 / v_max)`` of a
        :class:`~act_interface.motion.JointLimits` (the last one asked for is kept: the soft
        limits of nearly every call)."""
        last, joints = self._joints_of
        if last is not lim:
            joints = list(zip(self.revolute, lim.lower.tolist(), lim.upper.tolist(),
                              self.inv_speed))
            self._joints_of = (lim, joints)      # one tuple: safe with the node's threads
        return joints

    def wrap(self, c: VectorLike, q_ref: VectorLike, lim: JointLimits) -> list[float]:
        """``c`` with each revolute joint turned by 2 pi k nearest ``q_ref``, then into the
        limits when one more turn does it."""
        return [_wrapped(x, r, rev, low, high)
                for x, r, (rev, low, high, _) in zip(c, q_ref, self.joints(lim))]

    def select(self, cands: Sequence[VectorLike], q_ref: VectorLike, lim: JointLimits,
               want: int, mask: int) -> Selected:
        """Best candidate: in the branch, inside the limits, nearest ``q_ref``.

        :param cands: joint vectors (sequences of floats, SI).
        :param want: the requested posture bits; ``mask``: the pairs they select (0: any).
        :returns: ``(q, None)``; or ``(None, (q_best_outside, violation))`` when the branch
            has solutions only outside the limits; or ``(None, None)`` when it has none.
        """
        if not len(cands):
            return None, None
        joints = self.joints(lim)
        ref = q_ref.tolist() if isinstance(q_ref, np.ndarray) else list(q_ref)
        best, best_d = None, math.inf
        worst, worst_v = None, math.inf          # the candidate least outside the limits
        for c in cands:
            # wrap, limit violation and the time-like distance in one pass
            x = []
            viol = big = tot = 0.0
            for v, r, (rev, low, high, w) in zip(c, ref, joints):
                if rev:
                    d = r - v
                    if d > math.pi or d < -math.pi:      # round(d / 2 pi) is 0 otherwise
                        v = v + TWO_PI * round(d / TWO_PI)
                    if v > high:
                        if v - TWO_PI >= low:
                            v -= TWO_PI
                    elif v < low and v + TWO_PI <= high:
                        v += TWO_PI
                if v < low - LIMIT_TOL or v > high + LIMIT_TOL:
                    viol = max(viol, low - v, v - high)
                    if best is not None:
                        break                # outside: it can neither win nor be the worst
                t = abs(v - r) * w
                tot += t
                if t > big:
                    big = t
                x.append(v)
            else:
                if mask and self.posture(x) & mask != want:
                    continue
                if viol <= LIMIT_TOL:
                    d = big + TIE_BREAK * tot
                    if d < best_d:
                        best, best_d = x, d
                elif best is None and viol < worst_v:
                    worst, worst_v = x, viol
        if best is not None:
            return np.array(best), None
        if worst is None:
            return None, None
        return None, (np.array(worst), worst_v)


def _wrapped(x: float, r: float, rev: bool, low: float, high: float) -> float:
    """One joint value of :meth:`Selector.wrap`."""
    if not rev:
        return x
    d = r - x
    if d > math.pi or d < -math.pi:
        x = x + TWO_PI * round(d / TWO_PI)
    if x > high:
        if x - TWO_PI >= low:
            x -= TWO_PI
    elif x < low and x + TWO_PI <= high:
        x += TWO_PI
    return x
