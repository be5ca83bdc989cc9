"""Sampling a joint path densely enough to check it configuration by configuration.

:func:`densify` turns a path (a function ``u -> q`` on ``0 <= u <= 1``, or a list of waypoints
joined by straight joint-space segments) into configurations such that between any two
consecutive ones

- no revolute joint moves by more than ``max_step_rad`` (default 1 deg),
- no prismatic joint moves by more than ``max_step_m`` (default 2 mm), and
- no link origin moves by more than ``max_link_step_m`` (default 2 mm, straight-line distance
  between its two positions, from the forward kinematics given).

The bound holds for the samples returned: the refinement stops only when every interval meets
it (for the links: the bound less twice the forward kinematics' error ``fk_error_m``, so that
it holds for the exact kinematics too).  A point of a link's geometry at a distance ``r`` from
the link origin moves by at most ``max_link_step_m + r * (sum of the revolute steps
upstream)`` between two samples.  Between the samples the configurations are those of the
path; a path function is assumed to be continuous and not to turn back within one interval
of the initial grid (``min_intervals``).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from act_interface import errors, units

__all__ = ['DEFAULT_MAX_LINK_STEP_M', 'DEFAULT_MAX_STEP_M', 'DEFAULT_MAX_STEP_RAD', 'MAX_SAMPLES',
           'JointPath', 'MonotonePieces', 'SampledPath', 'SamplingBound', 'densify', 'densify_with',
           'joint_step_limits', 'parametrise', 'sampling_bound', 'split_interval']

#: default largest step of a revolute joint between two checked configurations (1 deg).
DEFAULT_MAX_STEP_RAD = math.radians(1.0)
#: default largest step of a prismatic joint (2 mm).
DEFAULT_MAX_STEP_M = 2e-3
#: default largest displacement of any link origin (2 mm).
DEFAULT_MAX_LINK_STEP_M = 2e-3
#: a path function is first evaluated on this many equal intervals of u.
DEFAULT_MIN_INTERVALS = 16
# Refinement gives up (the path jumps: it is not continuous) when an interval needing a split
# is narrower than this in u, or the samples exceed MAX_SAMPLES.
_MIN_DU = 1e-12
MAX_SAMPLES = 1_000_000
# Pieces per split interval are ceil(ratio * _SPLIT_SAFETY), so that an interval exactly at an
# integer multiple of the bound is not split again because of rounding.
_SPLIT_SAFETY = 1.0 + 1e-9


@dataclass(frozen=True)
class SampledPath:
    """Configurations of a path that meet the sampling bound.

    :ivar u: path parameter of every sample, increasing from 0 to 1 (waypoints: waypoint ``i``
        of ``m`` is at ``u = i / (m - 1)``).
    :ivar q: ``(k, n)`` joint values (rad | m), one row per sample.
    :ivar max_joint_step: per joint, the largest change between consecutive samples.
    :ivar max_link_step_m: the largest displacement of a link origin between consecutive
        samples.
    """

    u: np.ndarray
    q: np.ndarray
    max_joint_step: np.ndarray
    max_link_step_m: float

    def __len__(self) -> int:
        return len(self.u)


def joint_step_limits(joint_kinds, max_step_rad: float = DEFAULT_MAX_STEP_RAD,
                      max_step_m: float = DEFAULT_MAX_STEP_M) -> np.ndarray:
    """Largest step per joint: ``max_step_rad`` for revolute, ``max_step_m`` for prismatic."""
    for name, v in (('max_step_rad', max_step_rad), ('max_step_m', max_step_m)):
        if not (math.isfinite(v) and v > 0.0):
            raise errors.ActValueError(f'{name} must be finite and > 0 (got {v})')
    return np.array([max_step_rad if k == units.REVOLUTE else max_step_m for k in joint_kinds])


class SamplingBound:
    """The sampling bound as a ratio: how many times an interval breaks it.

    :param limits: largest step per joint (:func:`joint_step_limits`).
    :param link_step_m: largest link-origin displacement the samples aim for, m.
    """

    def __init__(self, limits: np.ndarray, link_step_m: float):
        self.limits = limits
        self.link_step_m = link_step_m

    def ratios(self, q: np.ndarray, p: np.ndarray) -> np.ndarray:
        """Per interval between consecutive rows of ``q`` ``(k, n)`` and link origins ``p``
        ``(k, L, 3)``: the largest step over its bound (``<= 1``: the interval meets it)."""
        dq = np.abs(np.diff(q, axis=0)) / self.limits
        dp = np.linalg.norm(np.diff(p, axis=0), axis=2) / self.link_step_m
        return np.maximum(dq.max(axis=1, initial=0.0), dp.max(axis=1, initial=0.0))


def sampling_bound(joint_kinds, max_step_rad: float = DEFAULT_MAX_STEP_RAD,
                   max_step_m: float = DEFAULT_MAX_STEP_M,
                   max_link_step_m: float = DEFAULT_MAX_LINK_STEP_M,
                   fk_error_m: float = 0.0) -> SamplingBound:
    """The bound of the module docstring, checked (``ActValueError`` names a bad value)."""
    limits = joint_step_limits(joint_kinds, max_step_rad, max_step_m)
    if not (math.isfinite(max_link_step_m) and max_link_step_m > 0.0):
        raise errors.ActValueError(f'max_link_step_m must be finite and > 0 '
                                   f'(got {max_link_step_m})')
    if not 0.0 <= fk_error_m < max_link_step_m / 4:
        raise errors.ActValueError(f'fk_error_m {fk_error_m} must be >= 0 and below a quarter '
                                   f'of max_link_step_m')
    return SamplingBound(limits, max_link_step_m - 2.0 * fk_error_m)  # two positions per step


def densify(path, link_origins: Callable[[np.ndarray], np.ndarray], joint_kinds,
            max_step_rad: float = DEFAULT_MAX_STEP_RAD, max_step_m: float = DEFAULT_MAX_STEP_M,
            max_link_step_m: float = DEFAULT_MAX_LINK_STEP_M,
            min_intervals: int = DEFAULT_MIN_INTERVALS, fk_error_m: float = 0.0) -> SampledPath:
    """Sample ``path`` so that consecutive samples meet the bound of the module docstring.

    :param path: a function ``u -> q`` (``0 <= u <= 1``), a :class:`MonotonePieces`, or
        ``(m, n)`` waypoints joined by straight joint-space segments (every waypoint is a
        sample).
    :param link_origins: forward kinematics, ``q -> (L, 3)`` positions of the link origins, m.
    :param joint_kinds: ``'revolute'`` / ``'prismatic'`` per joint.
    :param min_intervals: a path function is first evaluated on this many equal intervals.
    :param fk_error_m: absolute error of ``link_origins``, m (``< max_link_step_m / 4``).
    :raises errors.ActValueError: malformed path or bounds, NaN or infinity, or a path that
        jumps (no sampling meets the bound).
    """
    bound = sampling_bound(joint_kinds, max_step_rad, max_step_m, max_link_step_m, fk_error_m)
    return densify_with(path, link_origins, bound, min_intervals)


def densify_with(path, link_origins: Callable[[np.ndarray], np.ndarray], bound: SamplingBound,
                 min_intervals: int = DEFAULT_MIN_INTERVALS) -> SampledPath:
    """:func:`densify` with its bound given."""
    jp = parametrise(path, len(bound.limits), int(min_intervals))
    u = jp.grid
    q = jp.grid_q
    p = np.array([link_origins(row) for row in q])
    while True:
        ratio = bound.ratios(q, p)
        bad = np.flatnonzero(ratio > 1.0)
        if bad.size == 0:
            break
        u_new = np.concatenate([split_interval(float(u[i]), float(u[i + 1]), float(ratio[i]))
                                for i in bad])
        if len(u) + len(u_new) > MAX_SAMPLES:
            raise errors.ActValueError(f'the path needs more than {MAX_SAMPLES} samples to '
                                       f'meet the sampling bound (does it jump?)')
        q_new = jp.evaluate(u_new)
        p_new = np.array([link_origins(row) for row in q_new])
        order = np.argsort(np.concatenate([u, u_new]), kind='stable')
        u = np.concatenate([u, u_new])[order]
        q = np.concatenate([q, q_new])[order]
        p = np.concatenate([p, p_new])[order]
    steps = np.abs(np.diff(q, axis=0))
    link_steps = np.linalg.norm(np.diff(p, axis=0), axis=2)
    return SampledPath(u, q, steps.max(axis=0, initial=0.0),
                       float(link_steps.max(initial=0.0)))


def split_interval(lo: float, hi: float, ratio: float) -> np.ndarray:
    """The interior points that cut ``[lo, hi]``, which breaks the bound ``ratio`` times,
    into ``ceil(ratio)`` (at least 2) equal pieces: the refinement's one step."""
    w = hi - lo
    if w < _MIN_DU:
        raise errors.ActValueError(f'the path jumps near u = {lo:.9g}: no sampling meets '
                                   f'the bound there')
    pieces = max(2, math.ceil(ratio * _SPLIT_SAFETY))
    return lo + w * np.arange(1, pieces) / pieces


@dataclass(frozen=True)
class MonotonePieces:
    """A path ``u -> q`` given by a batched evaluation and the path parameters between which
    every joint is monotone (so that a joint's travel between two configurations is known
    exactly: :meth:`JointPath.travel`).

    :ivar q_many: ``(k,) u -> (k, n)`` joint values.
    :ivar breaks: increasing path parameters from 0 to 1 (knots, turning points).
    """

    q_many: Callable[[np.ndarray], np.ndarray]
    breaks: np.ndarray


class JointPath:
    """A checked path: its evaluation, its initial grid and each joint's travel.

    Each joint is monotone between consecutive :attr:`breaks`: the waypoints, the breaks of a
    :class:`MonotonePieces`, or (a plain function) the initial grid, as assumed above.
    """

    def __init__(self, evaluate, grid: np.ndarray, breaks: np.ndarray | None = None):
        self.evaluate = evaluate
        self.grid = grid
        self.grid_q = evaluate(grid)
        self.breaks = grid if breaks is None else breaks
        self.breaks_q = self.grid_q if breaks is None else evaluate(self.breaks)
        self._breaks = self.breaks.tolist()     # bisect on a list: faster for one value
        steps = np.abs(np.diff(self.breaks_q, axis=0))
        self._cum = np.concatenate([np.zeros((1, self.breaks_q.shape[1])),
                                    np.cumsum(steps, axis=0)])

    def travel(self, u0: float, q0: np.ndarray, u1: float, q1: np.ndarray) -> np.ndarray:
        """Per joint, the distance it travels from ``q0 = q(u0)`` to ``q1 = q(u1)``
        (``u0 <= u1``): the sum of its monotone stretches."""
        k0 = bisect.bisect_right(self._breaks, u0)
        k1 = bisect.bisect_left(self._breaks, u1)
        if k0 >= k1:   # no turning point between them
            return np.abs(q1 - q0)
        bq = self.breaks_q
        return (np.abs(bq[k0] - q0) + (self._cum[k1 - 1] - self._cum[k0])
                + np.abs(q1 - bq[k1 - 1]))


def parametrise(path, n: int, min_intervals: int = DEFAULT_MIN_INTERVALS) -> JointPath:
    """The :class:`JointPath` of a path function, a :class:`MonotonePieces` or a waypoint
    array (``ActValueError`` for a malformed one)."""
    if isinstance(path, MonotonePieces):
        return _pieces(path, n, min_intervals)
    if callable(path):
        if min_intervals < 1:
            raise errors.ActValueError(f'min_intervals must be >= 1 (got {min_intervals})')

        def evaluate(u):
            return np.array([_row(path(float(x)), n, f'path({float(x):.6g})') for x in u])

        return JointPath(evaluate, np.linspace(0.0, 1.0, min_intervals + 1))
    try:
        w = np.asarray(path, dtype=float)
    except (TypeError, ValueError):
        raise errors.ActValueError('path must be a function u -> q or (m, n) waypoints of '
                                   'numbers') from None
    if w.ndim != 2 or w.shape[1] != n or w.shape[0] < 1:
        raise errors.ActValueError(f'waypoints must have shape (m >= 1, {n}), got '
                                   f'{w.shape}')
    if not np.all(np.isfinite(w)):
        raise errors.ActValueError('waypoints must be finite (NaN or infinity given)')
    m = w.shape[0]
    if m == 1:
        return JointPath(lambda u: np.repeat(w, len(u), axis=0), np.zeros(1))
    knots = np.linspace(0.0, 1.0, m)

    def evaluate(u):     # per segment (1 - t) w[i] + t w[i + 1]: exact at the waypoints
        u = np.asarray(u, dtype=float)
        i = np.clip(np.searchsorted(knots, u, side='right') - 1, 0, m - 2)
        t = ((u - knots[i]) / (knots[i + 1] - knots[i]))[:, None]
        return w[i] * (1.0 - t) + w[i + 1] * t

    return JointPath(evaluate, knots)


def _pieces(path: MonotonePieces, n: int, min_intervals: int) -> JointPath:
    if min_intervals < 1:
        raise errors.ActValueError(f'min_intervals must be >= 1 (got {min_intervals})')
    b = np.asarray(path.breaks, dtype=float).reshape(-1)
    if b.size < 2 or b[0] != 0.0 or b[-1] != 1.0 or np.any(np.diff(b) <= 0.0):
        raise errors.ActValueError('MonotonePieces.breaks must increase from 0 to 1')

    def evaluate(u):
        q = np.asarray(path.q_many(np.asarray(u, dtype=float)), dtype=float)
        if q.shape != (len(u), n):
            raise errors.ActValueError(f'MonotonePieces.q_many returned shape {q.shape}, '
                                       f'expected ({len(u)}, {n})')
        if not np.all(np.isfinite(q)):
            raise errors.ActValueError('the path is not finite (NaN or infinity)')
        return q

    return JointPath(evaluate, np.linspace(0.0, 1.0, min_intervals + 1), b)


def _row(q, n: int, what: str) -> np.ndarray:
    try:
        row = np.asarray(q, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise errors.ActValueError(f'{what} must return {n} numbers') from None
    if row.size != n:
        raise errors.ActValueError(f'{what} returned {row.size} joint values, expected {n}')
    if not np.all(np.isfinite(row)):
        raise errors.ActValueError(f'{what} is not finite: {row.tolist()}')
    return row
