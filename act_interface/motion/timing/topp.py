"""Time-optimal path parameterisation (TOPP-RA style) of a joint path under joint limits.

On a grid ``u_0 .. u_N`` of the path, the speed ``x = (du/dt)^2`` and the path acceleration
``udd = d2u/dt2`` obey, at every grid point and for every joint ``j``,

- velocity ``|q'_j| sqrt(x) <= v_j`` and the path's own ``sqrt(x) <= V``,
- acceleration ``|q'_j udd + q''_j x| <= a_j`` and ``|udd| <= A`` (the Cartesian limits in u),
- a jerk cap for steady motion ``|q'''_j| x^1.5 <= eta j_j`` (what a curved path costs in jerk
  even at constant speed; the jerk-limited law built on this profile checks the rest),

with ``x_{k+1} = x_k + 2 du udd_k`` (constant path acceleration on each interval).  As in
TOPP-RA (Pham & Pham 2018): a backward pass computes the largest controllable speed of every
grid point (from which the end can still be reached within the limits), then a forward pass
takes the largest acceleration that keeps the next speed controllable.  For one scalar
``x`` the per-point problem is a minimum over the constraint lines, solved exactly (no LP).
The result is the time-optimal profile of the discretised problem; between grid points the
constraints hold to O(du), which the law's verification
(:mod:`~act_interface.motion.timing.pathlaw`) measures on the real motion.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from act_interface.geometry import FloatArray

__all__ = ['JERK_CAP_SHARE', 'SpeedProfile', 'max_speed_profile', 'profile_times']

#: share of each joint's jerk limit the steady-motion jerk ``q''' ud^3`` may take
JERK_CAP_SHARE = 0.8
_BIG = 1e300
_TINY_D1 = 1e-12


def _constraint_lines(d1, d2, a, A):
    """The lower and upper bounds of ``udd`` as lines in ``x`` at each grid point:
    ``udd >= alpha + beta x`` and ``udd <= gamma + delta x``, each ``(N + 1, n + 1)`` (the
    last column is the path's own ``|udd| <= A``), and the speed caps where a joint stands
    still for an instant (``|q''_j| x <= a_j``)."""
    moving = np.abs(d1) > _TINY_D1
    ad1 = np.where(moving, np.abs(d1), 1.0)
    slope = np.where(moving, -d2 / np.where(moving, d1, 1.0), 0.0)
    half = np.where(moving, a / ad1, _BIG)
    col = np.ones((len(d1), 1))
    alpha = np.concatenate([-half, -A * col], axis=1)
    gamma = np.concatenate([half, A * col], axis=1)
    beta = np.concatenate([slope, 0.0 * col], axis=1)
    with np.errstate(divide='ignore'):
        still_cap = np.where(~moving & (np.abs(d2) > _TINY_D1), a / np.abs(d2), np.inf)
    return alpha, beta, gamma, beta.copy(), still_cap.min(axis=1)


def _acceleration_cap(alpha, beta, gamma, delta):
    """Largest ``x`` at each grid point for which some ``udd`` meets every line."""
    B = beta[:, :, None] - delta[:, None, :]
    G = gamma[:, None, :] - alpha[:, :, None]
    with np.errstate(divide='ignore', invalid='ignore', over='ignore'):
        cap = np.where(B > 1e-300, G / B, np.inf)
    return cap.reshape(len(alpha), -1).min(axis=1)


class SpeedProfile:
    """The time-optimal ``x = ud^2`` at each grid point of one joint path (the constraint
    lines are computed once; :meth:`solve` takes further caps and acceleration factors).

    :param d1, d2, d3: ``(N + 1, n)`` first, second, third derivatives of the joint path in
        ``u`` at the grid points (uniform spacing ``du``).
    :param v, a, j: per-joint velocity, acceleration, jerk limits.
    :param V, A: the path's own limits of ``ud`` and ``|udd|`` (the Cartesian ones in u).
    """

    def __init__(self, d1: npt.ArrayLike, d2: npt.ArrayLike, d3: npt.ArrayLike, du: float,
                 v: FloatArray, a: FloatArray, j: FloatArray, V: float, A: float) -> None:
        d1, d2, d3 = (np.asarray(d, dtype=float) for d in (d1, d2, d3))
        self.du = float(du)
        self.N1 = N1 = len(d1)
        # joints that do not move along the path bound only the speed (their curvature)
        cols = np.flatnonzero(np.any(np.abs(d1) > _TINY_D1, axis=0))
        a = np.asarray(a, dtype=float)
        self.alpha, self.beta, self.gamma, self.delta, still = _constraint_lines(
            d1[:, cols], d2[:, cols], a[None, cols], A * np.ones((N1, 1)))
        with np.errstate(divide='ignore'):
            still_other = np.where(np.abs(d2) > _TINY_D1, a / np.abs(d2), np.inf)
            still_other[:, cols] = np.inf
            v_cap = np.min(np.where(np.abs(d1) > _TINY_D1, (v / np.abs(d1)) ** 2, np.inf), axis=1)
            j_cap = np.min(np.where(np.abs(d3) > _TINY_D1,
                                    (JERK_CAP_SHARE * j / np.abs(d3)) ** (2.0 / 3.0), np.inf),
                           axis=1)
        # caps that scale with the acceleration limits, and those that do not
        self.cap_a = np.minimum.reduce([still, still_other.min(axis=1),
                                        _acceleration_cap(self.alpha, self.beta, self.gamma,
                                                          self.delta)])
        self.cap_v = np.minimum.reduce([np.full(N1, V * V), v_cap, j_cap])

    def solve(self, x_start: float = 0.0, x_end: float = 0.0, x_cap: npt.ArrayLike | None = None,
              a_scale: npt.ArrayLike | None = None) -> FloatArray:
        """``x`` at each grid point, from ``x_start`` to ``x_end``.

        :param x_cap: optional ``(N + 1,)`` further caps of ``x`` per point.
        :param a_scale: optional ``(N + 1,)`` factors (<= 1) on every acceleration limit.
        """
        alpha, gamma, cap_a = self.alpha, self.gamma, self.cap_a
        if a_scale is not None:
            sc = np.asarray(a_scale, dtype=float)
            alpha, gamma, cap_a = alpha * sc[:, None], gamma * sc[:, None], cap_a * sc
        cap = np.minimum(self.cap_v, cap_a)
        if x_cap is not None:
            cap = np.minimum(cap, x_cap)
        K = _controllable(cap, alpha, self.beta, self.du, x_end)
        return _forward(K, gamma, self.delta, self.du, min(x_start, K[0]))


    def stop(self, x_start: float, a_scale: npt.ArrayLike | None = None
             ) -> tuple[FloatArray, FloatArray] | None:
        """The fastest stop from the speed ``x_start`` at the first grid point: at every point
        the largest deceleration the limits allow (the lower bounds of ``udd``).

        :param a_scale: optional ``(N + 1,)`` factors on the acceleration limits per point.
        :returns: ``(u, x)`` of the stop (``u`` from the first grid point; the last entry is
            where it comes to rest), or ``None`` when it does not stop before the end.
        """
        alpha = self.alpha if a_scale is None else self.alpha * np.asarray(a_scale)[:, None]
        al, be = alpha.tolist(), self.beta.tolist()
        du = self.du
        us, xs = [0.0], [x_start]
        xk = x_start
        for k in range(self.N1 - 1):
            udd = max(a + b * xk for a, b in zip(al[k], be[k]))
            nxt = xk + 2.0 * du * udd
            if nxt <= 0.0:
                us.append(k * du + (xk / (-2.0 * udd) if udd < 0.0 else du))
                xs.append(0.0)
                return np.array(us), np.array(xs)
            us.append((k + 1) * du)
            xs.append(nxt)
            xk = nxt
        return None


def max_speed_profile(d1: npt.ArrayLike, d2: npt.ArrayLike, d3: npt.ArrayLike, du: float,
                      v: FloatArray, a: FloatArray, j: FloatArray, V: float, A: float,
                      x_start: float = 0.0, x_end: float = 0.0, x_cap: npt.ArrayLike | None = None,
                      a_scale: npt.ArrayLike | None = None) -> FloatArray:
    """The time-optimal ``x = ud^2`` at each grid point (``(N + 1,)``): a
    :class:`SpeedProfile` solved once (see there for the parameters)."""
    return SpeedProfile(d1, d2, d3, du, v, a, j, V, A).solve(x_start, x_end, x_cap, a_scale)


def _controllable(cap, alpha, beta, du, x_end) -> np.ndarray:
    """Backward pass: the largest speed of each point from which the end is reachable."""
    s = 1.0 + 2.0 * du * beta
    ok = s > 0.0
    inv_s = np.where(ok, 1.0 / np.where(ok, s, 1.0), 1.0).tolist()
    c2 = np.where(ok, 2.0 * du * alpha, -_BIG).tolist()
    capl = cap.tolist()
    N1 = len(capl)
    K = [0.0] * N1
    nxt = K[-1] = min(x_end, capl[-1])
    for k in range(N1 - 2, -1, -1):
        best = capl[k]
        for ci, si in zip(c2[k], inv_s[k]):
            b = (nxt - ci) * si
            if b < best:
                best = b
        nxt = K[k] = best if best > 0.0 else 0.0
    return np.array(K)


def _forward(K, gamma, delta, du, x0) -> np.ndarray:
    """Forward pass: the largest acceleration that keeps the next speed controllable."""
    g, d = gamma.tolist(), delta.tolist()
    Kl = K.tolist()
    two_du = 2.0 * du
    x = [0.0] * len(Kl)
    xk = x[0] = x0
    for k in range(len(Kl) - 1):
        hi = (Kl[k + 1] - xk) / two_du
        for gi, di in zip(g[k], d[k]):
            b = gi + di * xk
            if b < hi:
                hi = b
        nxt = xk + two_du * hi
        xk = x[k + 1] = nxt if nxt > 0.0 else 0.0
    return np.array(x)


def profile_times(x: FloatArray, du: float) -> FloatArray:
    """Time at each grid point of the profile (constant acceleration on each interval)."""
    r = np.sqrt(np.maximum(x, 0.0))
    with np.errstate(divide='ignore'):
        dt = 2.0 * du / (r[1:] + r[:-1])
    return np.concatenate([[0.0], np.cumsum(dt)])
