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

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from act_interface import errors, units

__all__ = ['DEFAULT_MAX_LINK_STEP_M', 'DEFAULT_MAX_STEP_M', 'DEFAULT_MAX_STEP_RAD',
           'SampledPath', 'densify', 'joint_step_limits']

#: default largest step of a revolute joint between two checked configurations (1 deg).
DEFAULT_MAX_STEP_RAD = math.radians(1.0)
#: default largest step of a prismatic joint (2 mm).
DEFAULT_MAX_STEP_M = 2e-3
#: default largest displacement of any link origin (2 mm).
DEFAULT_MAX_LINK_STEP_M = 2e-3
#: a path function is first evaluated on this many equal intervals of u.
DEFAULT_MIN_INTERVALS = 16
# Refinement gives up (the path jumps: it is not continuous) when an interval needing a split
# is narrower than this in u, or the samples exceed _MAX_SAMPLES.
_MIN_DU = 1e-12
_MAX_SAMPLES = 1_000_000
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


def densify(path, link_origins: Callable[[np.ndarray], np.ndarray], joint_kinds,
            max_step_rad: float = DEFAULT_MAX_STEP_RAD, max_step_m: float = DEFAULT_MAX_STEP_M,
            max_link_step_m: float = DEFAULT_MAX_LINK_STEP_M,
            min_intervals: int = DEFAULT_MIN_INTERVALS, fk_error_m: float = 0.0) -> SampledPath:
    """Sample ``path`` so that consecutive samples meet the bound of the module docstring.

    :param path: a function ``u -> q`` (``0 <= u <= 1``), or ``(m, n)`` waypoints joined by
        straight joint-space segments (every waypoint is a sample).
    :param link_origins: forward kinematics, ``q -> (L, 3)`` positions of the link origins, m.
    :param joint_kinds: ``'revolute'`` / ``'prismatic'`` per joint.
    :param min_intervals: a path function is first evaluated on this many equal intervals.
    :param fk_error_m: absolute error of ``link_origins``, m (``< max_link_step_m / 4``).
    :raises errors.ActValueError: malformed path or bounds, NaN or infinity, or a path that
        jumps (no sampling meets the bound).
    """
    limits = joint_step_limits(joint_kinds, max_step_rad, max_step_m)
    if not (math.isfinite(max_link_step_m) and max_link_step_m > 0.0):
        raise errors.ActValueError(f'max_link_step_m must be finite and > 0 '
                                   f'(got {max_link_step_m})')
    if not 0.0 <= fk_error_m < max_link_step_m / 4:
        raise errors.ActValueError(f'fk_error_m {fk_error_m} must be >= 0 and below a quarter '
                                   f'of max_link_step_m')
    link_step = max_link_step_m - 2.0 * fk_error_m   # two positions per displacement
    n = len(limits)
    evaluate, u = _parametrise(path, n, int(min_intervals))
    q = evaluate(u)
    p = np.array([link_origins(row) for row in q])
    while True:
        dq = np.abs(np.diff(q, axis=0)) / limits
        dp = np.linalg.norm(np.diff(p, axis=0), axis=2) / link_step
        ratio = np.maximum(dq.max(axis=1, initial=0.0), dp.max(axis=1, initial=0.0))
        bad = np.flatnonzero(ratio > 1.0)
        if bad.size == 0:
            break
        u_new = _split(u, bad, ratio[bad])
        if len(u) + len(u_new) > _MAX_SAMPLES:
            raise errors.ActValueError(f'the path needs more than {_MAX_SAMPLES} samples to '
                                       f'meet the sampling bound (does it jump?)')
        q_new = evaluate(u_new)
        p_new = np.array([link_origins(row) for row in q_new])
        order = np.argsort(np.concatenate([u, u_new]), kind='stable')
        u = np.concatenate([u, u_new])[order]
        q = np.concatenate([q, q_new])[order]
        p = np.concatenate([p, p_new])[order]
    steps = np.abs(np.diff(q, axis=0))
    link_steps = np.linalg.norm(np.diff(p, axis=0), axis=2)
    return SampledPath(u, q, steps.max(axis=0, initial=0.0),
                       float(link_steps.max(initial=0.0)))


def _split(u: np.ndarray, bad: np.ndarray, ratio: np.ndarray) -> np.ndarray:
    """Interior points that cut each interval ``[u[i], u[i+1]]`` of ``bad`` into
    ``ceil(ratio)`` equal pieces."""
    width = u[bad + 1] - u[bad]
    if np.any(width < _MIN_DU):
        where = float(u[bad[np.argmin(width)]])
        raise errors.ActValueError(f'the path jumps near u = {where:.9g}: no sampling meets '
                                   f'the bound there')
    out = []
    for lo, w, r in zip(u[bad], width, ratio):
        pieces = max(2, math.ceil(r * _SPLIT_SAFETY))
        out.append(lo + w * np.arange(1, pieces) / pieces)
    return np.concatenate(out)


def _parametrise(path, n: int, min_intervals: int):
    """``(evaluate, initial u grid)`` of a path function or a waypoint array."""
    if callable(path):
        if min_intervals < 1:
            raise errors.ActValueError(f'min_intervals must be >= 1 (got {min_intervals})')

        def evaluate(u):
            return np.array([_row(path(float(x)), n, f'path({float(x):.6g})') for x in u])

        return evaluate, np.linspace(0.0, 1.0, min_intervals + 1)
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
        return (lambda u: np.repeat(w, len(u), axis=0)), np.zeros(1)
    knots = np.linspace(0.0, 1.0, m)

    def evaluate(u):
        return np.column_stack([np.interp(u, knots, w[:, j]) for j in range(n)])

    return evaluate, knots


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
