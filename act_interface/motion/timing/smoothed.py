"""A time law made by averaging: the jerk-limited law of a joint-limited path.

:class:`SmoothedLaw` holds a chain of constant-acceleration pieces of the path parameter (the
TOPP profile in time) and evaluates its moving average over a window, exactly: with ``F`` the
integral of the chain's ``u``, ``u_W(t) = (F(t) - F(t - W)) / W``, ``ud_W = (u(t) - u(t - W)) /
W``, ``udd_W = (ud(t) - ud(t - W)) / W`` and the jerk ``(udd(t) - udd(t - W)) / W``.  The average
is causal: replacing the chain after some time (a brake) leaves the law unchanged before it.
"""

from __future__ import annotations

import bisect

import numpy as np
import numpy.typing as npt

from act_interface.geometry import FloatArray

__all__ = ['SmoothedLaw']


class SmoothedLaw:
    """``t -> (u, du/dt, d2u/dt2)``: the moving average over ``window`` s of a chain of
    constant-acceleration pieces, played at ``rate`` (1 = as planned, < 1 slower).

    :param t: ``(N + 1,)`` start times of the pieces (the last: the end of the chain).
    :param u, ud: ``(N + 1,)`` position and speed at those times; :param udd: ``(N,)`` the
        acceleration of each piece.
    :param start: the law begins this many seconds into the averaged chain (a brake made
        from a running law continues its clock).
    """

    def __init__(self, t: npt.ArrayLike, u: npt.ArrayLike, ud: npt.ArrayLike, udd: npt.ArrayLike,
                 window: float, rate: float = 1.0, start: float = 0.0) -> None:
        self.t = np.asarray(t, dtype=float)
        self.u = np.asarray(u, dtype=float)
        self.ud = np.asarray(ud, dtype=float)
        self.udd = np.asarray(udd, dtype=float)
        h = np.diff(self.t)
        self.F = np.concatenate([[0.0], np.cumsum(self.u[:-1] * h + self.ud[:-1] * h * h / 2
                                                  + self.udd * h ** 3 / 6)])
        self.window = float(window)
        self.rate = float(rate)
        self.t_end = float(self.t[-1])
        self.start = float(start)
        self.duration = (self.t_end + self.window) / self.rate - self.start
        #: where the law comes to rest
        self.end_u = float(self.u[-1])
        #: ``(grid, factors)``: accelerations the planner lowered (a brake keeps them)
        self.a_scale = None
        #: no state of the law is faster (the average of the chain's speeds)
        self.max_speed = float(self.ud.max()) * self.rate
        self._lists = (self.t.tolist(), self.u.tolist(), self.ud.tolist(), self.udd.tolist(),
                       self.F.tolist())

    def scaled(self, c: float) -> SmoothedLaw:
        """The same law played ``c`` times as fast (``c < 1``: slower)."""
        out = SmoothedLaw(self.t, self.u, self.ud, self.udd, self.window, self.rate * c,
                          self.start * self.rate / (self.rate * c))
        out.a_scale = self.a_scale
        return out

    def _raw(self, tau: float):
        t, u, ud, udd, F = self._lists
        if tau <= 0.0:
            return u[0] * tau, u[0], 0.0, 0.0
        if tau >= self.t_end:
            return F[-1] + u[-1] * (tau - self.t_end), u[-1], 0.0, 0.0
        k = min(bisect.bisect_right(t, tau) - 1, len(udd) - 1)
        h = tau - t[k]
        a, v, p = udd[k], ud[k], u[k]
        return F[k] + h * (p + h * (v / 2 + h * a / 6)), p + h * (v + h * a / 2), v + a * h, a

    def at(self, t: float) -> tuple[float, float, float]:
        """Position, speed and acceleration of ``u`` at ``t`` (clamped to the law)."""
        W, r = self.window, self.rate
        tau = (min(max(t, 0.0), self.duration) + self.start) * r
        F1, u1, v1, _ = self._raw(tau)
        F0, u0, v0, _ = self._raw(tau - W)
        return (F1 - F0) / W, r * (u1 - u0) / W, r * r * (v1 - v0) / W

    def _raw_many(self, tau):
        k = np.clip(np.searchsorted(self.t, tau, side='right') - 1, 0, len(self.udd) - 1)
        h = tau - self.t[k]
        a, v, p = self.udd[k], self.ud[k], self.u[k]
        F = self.F[k] + h * (p + h * (v / 2 + h * a / 6))
        U, UD, UDD = p + h * (v + h * a / 2), v + a * h, a
        before, after = tau <= 0.0, tau >= self.t_end
        u0, u1 = self.u[0], self.u[-1]
        F = np.where(before, u0 * tau, np.where(after, self.F[-1] + u1 * (tau - self.t_end), F))
        U = np.where(before, u0, np.where(after, u1, U))
        rest = before | after
        return F, U, np.where(rest, 0.0, UD), np.where(rest, 0.0, UDD)

    def states(self, times: npt.ArrayLike) -> tuple[FloatArray, ...]:
        """``(u, ud, udd, uddd)`` at many times, and the range of the raw chain each one
        averages (``u`` at ``t - W`` and at ``t``), each ``(len(times),)``."""
        W, r = self.window, self.rate
        tau = (np.clip(np.asarray(times, dtype=float), 0.0, self.duration) + self.start) * r
        F1, u1, v1, a1 = self._raw_many(tau)
        F0, u0, v0, a0 = self._raw_many(tau - W)
        return ((F1 - F0) / W, r * (u1 - u0) / W, r * r * (v1 - v0) / W,
                r ** 3 * (a1 - a0) / W, u0, u1)


    def raw_state(self, t: float) -> tuple[int, float, float, float]:
        """The chain at the law's time ``t``: its piece, the time into it (chain seconds), the
        position and speed there."""
        tau = (min(max(t, 0.0), self.duration) + self.start) * self.rate
        k = min(max(int(np.searchsorted(self.t, tau, side='right')) - 1, 0), len(self.udd) - 1)
        _, u, ud, _ = self._raw(tau)
        return k, tau - float(self.t[k]), u, ud
