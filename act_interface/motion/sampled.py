"""Sampled joint trajectories: interpolation between timed points as ros2_control's
joint_trajectory_controller does it.

A trajectory is a list of knots ``(t, q, qd?, qdd?)``; between two knots the joints follow

- a **quintic** polynomial when both knots give velocities and accelerations,
- a **cubic** (Hermite) polynomial when both give velocities,
- a **straight line** otherwise,

honouring the knots' times.  :func:`knots_from_points` adds the edges: the trajectory starts
from the state it takes over from (where the arm stands at rest, or, when a trajectory replaces
a running one, the commanded state of that moment with its velocities and accelerations), either
through a first segment to a first point still ahead, or from a point at the takeover that
stands for that state; after the last point the joints hold it.  :class:`SampledPath` is the
result, a path in ``u = t / T`` for the motion executor (``eval`` / ``eval_many`` like
:class:`~act_interface.motion.path.JointSpline`) and in time (``at_time``).
All SI.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from act_interface.geometry import FloatArray

__all__ = ['Knot', 'SampledPath', 'knots_from_points', 'points_ahead', 'segment_coefficients']

#: polynomial coefficients stored per segment (quintic: c0 .. c5)
COEFFS = 6


@dataclass
class Knot:
    """One timed state of every joint: ``qd`` / ``qdd`` ``None`` when the point has none."""

    t: float
    q: np.ndarray
    qd: np.ndarray | None = None
    qdd: np.ndarray | None = None


def segment_coefficients(a: Knot, b: Knot) -> tuple[np.ndarray, str]:
    """``(6, n)`` coefficients of ``q(tau)``, ``tau = t - a.t``, and the kind of segment
    (``'quintic' | 'cubic' | 'linear'``), chosen by the fields both knots give."""
    h = b.t - a.t
    dq = b.q - a.q
    c = np.zeros((COEFFS, len(a.q)))
    c[0] = a.q
    if a.qd is not None and b.qd is not None and a.qdd is not None and b.qdd is not None:
        va, vb, aa, ab = a.qd, b.qd, a.qdd, b.qdd
        c[1] = va
        c[2] = 0.5 * aa
        c[3] = (20.0 * dq - (8.0 * vb + 12.0 * va) * h - (3.0 * aa - ab) * h * h) / (2 * h ** 3)
        c[4] = (-30.0 * dq + (14.0 * vb + 16.0 * va) * h + (3.0 * aa - 2.0 * ab) * h * h) \
            / (2 * h ** 4)
        c[5] = (12.0 * dq - 6.0 * (vb + va) * h - (aa - ab) * h * h) / (2 * h ** 5)
        return c, 'quintic'
    if a.qd is not None and b.qd is not None:
        va, vb = a.qd, b.qd
        c[1] = va
        c[2] = (3.0 * dq / h - 2.0 * va - vb) / h
        c[3] = (-2.0 * dq / h + va + vb) / (h * h)
        return c, 'cubic'
    c[1] = dq / h
    return c, 'linear'


def knots_from_points(start: FloatArray | tuple[FloatArray, FloatArray, FloatArray],
                      times: FloatArray, positions: Sequence[FloatArray] | FloatArray,
                      velocities: Sequence[FloatArray | None],
                      accelerations: Sequence[FloatArray | None]) -> list[Knot]:
    """The knots of a trajectory that takes over from the state ``start`` at time 0.

    - First point at ``t > 0``: a first knot ``(0, q, qd, qdd)`` of the start state (it has
      velocities and accelerations, so the first segment's kind is the first point's, as
      JTC's segment from the state before the trajectory).
    - First point at ``t = 0``: it stands for that state: its positions are replaced by the
      state's, and its velocities / accelerations (where given) by the state's (the caller
      checked it is within the start tolerance), so the command never jumps.
    - Last point: its velocities (if given) are 0 (the caller checked they are), so the
      reference ends at rest; after it, the joints hold.

    :param start: ``q`` (at rest) or ``(q, qd, qdd)``, every joint.
    :param times: (m,) s after the takeover, strictly increasing, ``>= 0``.
    :param positions: (m, n) every joint (the caller fills the joints a goal leaves out).
    :param velocities: per point an (n,) array or ``None``; the same for ``accelerations``.
    """
    if isinstance(start, tuple):
        q0, qd0, qdd0 = (np.asarray(x, dtype=float) for x in start)
    else:
        q0 = np.asarray(start, dtype=float)
        qd0, qdd0 = np.zeros_like(q0), np.zeros_like(q0)
    knots = [Knot(float(t), np.asarray(p, dtype=float).copy(),
                  None if v is None else np.asarray(v, dtype=float).copy(),
                  None if a is None else np.asarray(a, dtype=float).copy())
             for t, p, v, a in zip(times, positions, velocities, accelerations)]
    first = knots[0]
    if times[0] > 0.0:
        knots.insert(0, Knot(0.0, q0.copy(), qd0.copy(), qdd0.copy()))
    else:
        first.t = 0.0
        first.q = q0.copy()
        first.qd = None if first.qd is None else qd0.copy()
        first.qdd = None if first.qdd is None else qdd0.copy()
    if knots[-1].qd is not None:
        knots[-1].qd = np.zeros_like(q0)
    return knots


def points_ahead(times: npt.ArrayLike, takeover_s: float, eps_s: float = 1e-9,
                 min_first_s: float = 0.0) -> tuple[FloatArray, int] | None:
    """Which points a trajectory still has ahead when it takes over at ``takeover_s`` of its
    own time (``times`` count from its time 0: ``header.stamp``, or the takeover when the
    stamp is 0; ``takeover_s < 0``: the stamp is still in the future).

    :param min_first_s: when the takeover falls inside the trajectory (after its time 0),
        the points ahead closer than this (s) are skipped too, except the last: the state,
        read off the trajectory it replaces, differs from the new trajectory there by the
        two plans' disagreement (an interpolation error, time bases a fraction of a
        millisecond apart), and over a short segment a small disagreement is a large
        acceleration (0.3 mrad over 4 ms: ~100 rad/s^2; over 20 ms: ~4); the segment to the
        first point kept absorbs it.
    :returns: ``(times after the takeover, index of the first point kept)``; a point at the
        takeover itself (within ``eps_s``) is kept at time 0 (unless ``min_first_s`` skips
        it: inside the trajectory, the state stands for it); ``None`` when every point is
        behind.  Points already behind are skipped (the trajectory goes from the state to
        the first point ahead: it never jumps into the middle of a segment).
    """
    times = np.asarray(times, dtype=float)
    ahead = np.nonzero(times > takeover_s - eps_s)[0]
    if not len(ahead):
        return None
    first = int(ahead[0])
    if takeover_s > eps_s:
        while first < len(times) - 1 and times[first] - takeover_s < min_first_s:
            first += 1
    rel = times[first:] - takeover_s
    rel[0] = max(rel[0], 0.0) if rel[0] > eps_s else 0.0
    return rel, first


class SampledPath:
    """Piecewise polynomial joint path through knots; ``T`` the time of the last knot.

    :ivar segments: number of polynomial pieces. :ivar kinds: each piece's kind.
    :ivar knot_times: (segments + 1,) s.
    """

    def __init__(self, knots: list[Knot]):
        if len(knots) < 2:
            raise ValueError('a sampled path needs at least two knots')
        self.knot_times = np.array([k.t for k in knots], dtype=float)
        self.T = float(self.knot_times[-1])
        self.segments = len(knots) - 1
        parts = [segment_coefficients(a, b) for a, b in zip(knots[:-1], knots[1:])]
        self.coeffs = np.stack([c for c, _ in parts])         # (S, 6, n)
        self.kinds = [k for _, k in parts]
        self.q_start = knots[0].q.copy()
        self.q_end = knots[-1].q.copy()
        k = np.arange(COEFFS, dtype=float)
        # derivative coefficients: d/dtau of sum c_k tau^k
        self._d1 = self.coeffs[:, 1:] * k[1:, None]
        self._d2 = self._d1[:, 1:] * k[1:-1, None]
        self._d3 = self._d2[:, 1:] * k[1:-2, None]

    # ------------------------------------------------------------------ time
    def _segment(self, t: float) -> tuple[int, float]:
        i = int(np.searchsorted(self.knot_times, t, side='right')) - 1
        i = min(max(i, 0), self.segments - 1)
        return i, t - self.knot_times[i]

    def at_time(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``q, qd, qdd`` at time ``t``: before 0 the start state, after ``T`` the last
        positions at rest (the hold)."""
        if t >= self.T:
            return self.q_end.copy(), np.zeros_like(self.q_end), np.zeros_like(self.q_end)
        i, tau = self._segment(max(t, 0.0))
        return (_horner(self.coeffs[i], tau), _horner(self._d1[i], tau),
                _horner(self._d2[i], tau))

    def states(self, times: npt.ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(len(times), n)`` arrays ``q, qd, qdd, jerk`` at many times in [0, T] (vectorised;
        the time ``T`` itself gives the end of the last piece, not the hold)."""
        times = np.clip(np.asarray(times, dtype=float), 0.0, self.T)
        i = np.clip(np.searchsorted(self.knot_times, times, side='right') - 1, 0,
                    self.segments - 1)
        tau = (times - self.knot_times[i])[:, None]
        return (_horner_many(self.coeffs[i], tau), _horner_many(self._d1[i], tau),
                _horner_many(self._d2[i], tau), _horner_many(self._d3[i], tau))

    # ------------------------------------------------------------------ path parameter u
    def eval(self, u: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``q(u), dq/du, d2q/du2`` with ``u = t / T`` in [0, 1]."""
        T = self.T
        if u >= 1.0:   # the end of the last piece (its velocity is 0 when the goal gives it)
            i, tau = self.segments - 1, self.knot_times[-1] - self.knot_times[-2]
        else:
            i, tau = self._segment(max(u, 0.0) * T)
        return (_horner(self.coeffs[i], tau), _horner(self._d1[i], tau) * T,
                _horner(self._d2[i], tau) * (T * T))

    def eval_many(self, us: npt.ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``dq/du, d2q/du2, d3q/du3`` at many ``u`` at once, each (len(us), n)."""
        T = self.T
        _, d1, d2, d3 = self.states(np.clip(np.asarray(us, dtype=float), 0.0, 1.0) * T)
        return d1 * T, d2 * (T * T), d3 * T ** 3

    def sample_times(self, per_segment: int) -> np.ndarray:
        """``per_segment`` times inside every piece plus every knot (sorted)."""
        h = np.diff(self.knot_times)
        s = np.linspace(0.0, 1.0, per_segment + 1, endpoint=False)[1:]
        inner = (self.knot_times[:-1, None] + h[:, None] * s[None, :]).reshape(-1)
        return np.sort(np.concatenate([self.knot_times, inner]))


def _horner(c: np.ndarray, tau: float) -> np.ndarray:
    """``sum_k c[k] tau^k`` for ``c`` (K, n)."""
    out = c[-1].copy()
    for ck in c[-2::-1]:
        out *= tau
        out += ck
    return out


def _horner_many(c: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """``sum_k c[:, k] tau^k`` for ``c`` (N, K, n) and ``tau`` (N, 1)."""
    out = c[:, -1].copy()
    for k in range(c.shape[1] - 2, -1, -1):
        out *= tau
        out += c[:, k]
    return out
