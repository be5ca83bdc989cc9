"""The time-optimal jerk-limited time law of a joint path: TOPP profile, moving average, check.

1. :func:`~act_interface.motion.topp.max_speed_profile` gives the fastest speed profile
   ``ud(u)`` under every joint's velocity and acceleration limits and the path's own (the
   Cartesian) limits; on each grid interval ``udd`` is constant, so in time it is a chain of
   constant-acceleration pieces (:class:`SmoothedLaw` holds it exactly).
2. Its acceleration jumps; a moving average over a window ``W`` (an FIR filter, as CNC
   interpolators limit jerk) makes it jerk-limited: ``u_W(t) = mean of u over [t - W, t]``, so
   ``ud_W = (u(t) - u(t - W)) / W``, ``udd_W = (ud(t) - ud(t - W)) / W`` and the jerk
   ``(udd(t) - udd(t - W)) / W`` is bounded.  A trapezoidal speed profile averaged over
   ``W = A / J`` is exactly the time-optimal jerk-limited S-curve; in general the law takes
   ``W`` longer than the TOPP profile.
3. The law is evaluated on the real joint path (:func:`law_peaks`: every joint's velocity,
   acceleration and jerk, sampled in time); where the averaging pushed a joint over a limit,
   the profile is capped there (speed, acceleration) or the window widened (jerk) and the law
   re-made; what remains is removed by one uniform time scaling of the law (exact: the joint
   quantities scale by ``c, c^2, c^3``).
"""

from __future__ import annotations

import bisect
import math

import numpy as np

from act_interface.errors import ActValueError
from act_interface.motion.topp import SpeedProfile, profile_times

__all__ = ['PATH_LAW_ITERS', 'SmoothedLaw', 'law_peaks', 'path_time_law']

#: re-makes of the law after a limit was exceeded, before the uniform time scaling
PATH_LAW_ITERS = 3
LOCAL = 0.0
#: margin on the sampled peaks (as the Ruckig law's fit)
MARGIN = 0.005
#: grid intervals of the TOPP profile per spline segment, and their bounds
GRID_PER_SEGMENT = 3
GRID_MIN, GRID_MAX = 60, 240
#: the law is checked every ... s (at least / at most that many samples)
CHECK_DT = 0.0025
CHECK_MIN, CHECK_MAX = 200, 1500
#: the checks that guide the re-makes are this many times sparser
COARSE_CHECK = 3.0


class SmoothedLaw:
    """``t -> (u, du/dt, d2u/dt2)``: the moving average over ``window`` s of a chain of
    constant-acceleration pieces, played at ``rate`` (1 = as planned, < 1 slower).

    :param t: ``(N + 1,)`` start times of the pieces (the last: the end of the chain).
    :param u, ud: ``(N + 1,)`` position and speed at those times; :param udd: ``(N,)`` the
        acceleration of each piece.
    """

    def __init__(self, t, u, ud, udd, window: float, rate: float = 1.0):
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
        self.duration = (self.t_end + self.window) / self.rate
        #: no state of the law is faster (the average of the chain's speeds)
        self.max_speed = float(self.ud.max()) * self.rate
        self._lists = (self.t.tolist(), self.u.tolist(), self.ud.tolist(), self.udd.tolist(),
                       self.F.tolist())

    def scaled(self, c: float) -> SmoothedLaw:
        """The same law played ``c`` times as fast (``c < 1``: slower)."""
        return SmoothedLaw(self.t, self.u, self.ud, self.udd, self.window, self.rate * c)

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
        tau = min(max(t, 0.0), self.duration) * r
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

    def states(self, times):
        """``(u, ud, udd, uddd)`` at many times, and the range of the raw chain each one
        averages (``u`` at ``t - W`` and at ``t``), each ``(len(times),)``."""
        W, r = self.window, self.rate
        tau = np.clip(np.asarray(times, dtype=float), 0.0, self.duration) * r
        F1, u1, v1, a1 = self._raw_many(tau)
        F0, u0, v0, a0 = self._raw_many(tau - W)
        return ((F1 - F0) / W, r * (u1 - u0) / W, r * r * (v1 - v0) / W,
                r ** 3 * (a1 - a0) / W, u0, u1)


def law_peaks(spline, states, limits):
    """Each sample's largest joint ratios to the limits (velocity, acceleration, jerk) when the
    joint path ``spline`` runs with ``states = (u, ud, udd, uddd)`` samples; and per sample
    which jerk term dominates (0: ``q''' ud^3``, 1: ``3 q'' ud udd``, 2: ``q' uddd``)."""
    vj, aj, jj = limits
    U, UD, UDD, UDDD = (np.asarray(s)[:, None] for s in states[:4])
    d1, d2, d3 = spline.eval_many(U[:, 0])
    rv = np.max(np.abs(d1 * UD) / vj, axis=1)
    ra = np.max(np.abs(d2 * UD * UD + d1 * UDD) / aj, axis=1)
    terms = np.stack([d3 * UD ** 3, 3.0 * d2 * UD * UDD, d1 * UDDD])
    jerk = np.abs(terms.sum(axis=0)) / jj
    worst = np.argmax(jerk, axis=1)
    rows = np.arange(len(U))
    dominant = np.argmax(np.abs(terms[:, rows, worst]), axis=0)
    return rv, ra, np.max(jerk, axis=1), dominant


def _check_times(duration: float, coarse: float = 1.0) -> np.ndarray:
    m = int(min(max(math.ceil(duration / (CHECK_DT * coarse)), CHECK_MIN / coarse),
                CHECK_MAX))
    return np.linspace(0.0, duration, m + 1)


def _make_law(grid, x, du, window) -> SmoothedLaw:
    t = profile_times(x, du)
    if not np.all(np.isfinite(t)):
        k = int(np.argmax(~np.isfinite(t)))
        raise ActValueError(f'the path cannot be traversed within the joint limits near '
                            f'{grid[k] * 100:.1f} % (no speed is allowed there)')
    udd = np.diff(x) / (2.0 * du)
    return SmoothedLaw(t, grid, np.sqrt(x), udd, window)


def path_time_law(spline, u_limits, joint_limits, u_start: float = 0.0):
    """The jerk-limited near-time-optimal law of ``spline`` from rest at ``u_start`` to rest at
    ``u = 1`` (see the module docstring).

    :param u_limits: ``(V, A, J)``: the path's own limits of ``ud``, ``udd`` and the jerk
        (the Cartesian limits in ``u``).
    :param joint_limits: ``(v, a, j)`` per-joint arrays.
    :returns: ``(law, info)``; ``info`` holds the peaks (ratios to the limits), the TOPP
        profile's own duration, the window and the re-makes.
    """
    V, A, J = (float(x) for x in u_limits)
    v, a, j = (np.asarray(x, dtype=float) for x in joint_limits)
    N = int(min(max(GRID_PER_SEGMENT * spline.segments, GRID_MIN), GRID_MAX))
    grid = np.linspace(u_start, 1.0, N + 1)
    du = (1.0 - u_start) / N
    profile = SpeedProfile(*spline.eval_many(grid), du, v, a, j, V, A)
    x_cap = np.full(N + 1, np.inf)
    a_scale = np.ones(N + 1)
    window = A / J
    m = 1.0 + MARGIN
    for it in range(PATH_LAW_ITERS + 1):
        law = _make_law(grid, profile.solve(0.0, 0.0, x_cap, a_scale), du, window)
        last = it == PATH_LAW_ITERS
        # the re-makes are guided by a coarser check; the law returned gets the full one
        states = law.states(_check_times(law.duration, 1.0 if last else COARSE_CHECK))
        rv, ra, rj, dom = law_peaks(spline, states, (v, a, j))
        peaks = (float(rv.max()), float(ra.max()), float(rj.max()))
        if max(peaks) * m <= 1.0 and not last:
            states = law.states(_check_times(law.duration))
            rv, ra, rj, dom = law_peaks(spline, states, (v, a, j))
            peaks = (float(rv.max()), float(ra.max()), float(rj.max()))
            if max(peaks) * m <= 1.0:
                break
        if last:
            break
        window = _correct(grid, states, rv * m, ra * m, rj * m, dom, x_cap, a_scale, window)
    info = {'topp_duration_s': float(law.t_end), 'fir_window_s': window,
            'path_law_remakes': it, 'joint_peaks_unscaled': peaks}
    rv_, ra_, rj_ = (p * m for p in peaks)
    if max(rv_, ra_, rj_) > 1.0:
        c = min(1.0, 1.0 / rv_, 1.0 / math.sqrt(ra_), 1.0 / rj_ ** (1.0 / 3.0))
        law = law.scaled(c)
        peaks = (peaks[0] * c, peaks[1] * c * c, peaks[2] * c ** 3)
        info['time_scale'] = c
    info['joint_peaks'] = peaks
    return law, info


def _spread(lo, hi, values, out) -> None:
    """``out[k] = min(out[k], value)`` for every ``k`` in each range ``[lo, hi)``."""
    lengths = np.maximum(hi - lo, 0)
    total = int(lengths.sum())
    if total == 0:
        return
    starts = np.cumsum(lengths) - lengths
    idx = np.repeat(lo, lengths) + (np.arange(total) - np.repeat(starts, lengths))
    np.minimum.at(out, idx, np.repeat(values, lengths))


def _correct(grid, states, rv, ra, rj, dom, x_cap, a_scale, window) -> float:
    """Cap the profile where the averaged law exceeds a limit (in place: the speed cap
    ``x_cap`` and the acceleration factors ``a_scale`` over the stretch each sample averages);
    returns the new window."""
    UD = states[1]
    lo = np.clip(np.searchsorted(grid, states[4], side='right') - 2, 0, len(grid) - 1)
    hi = np.clip(np.searchsorted(grid, states[5], side='left') + 2, 0, len(grid))
    s = rv > 1.0
    _spread(lo[s], hi[s], (UD[s] / rv[s]) ** 2, x_cap)
    s = ra > 1.0
    _spread(lo[s], hi[s], 1.0 / ra[s], a_scale)
    bad = rj > 1.0
    s = bad & (dom == 0)            # steady-motion jerk of a curved path: slower there
    _spread(lo[s], hi[s], (UD[s] / np.cbrt(rj[s])) ** 2, x_cap)
    s = bad & (dom == 1)
    _spread(lo[s], hi[s], 1.0 / rj[s], a_scale)
    s = bad & (dom == 2)            # the window's own jerk: widen it (overshoot: it settles
    if LOCAL:
        U = states[0]
        inner = s & (U > LOCAL) & (U < 1 - LOCAL)
        _spread(lo[inner], hi[inner], 1.0 / rj[inner], a_scale)
        s = s & ~inner
    if s.any():                     # in fewer re-makes, the changes it averages grow with it)
        window *= min(float(rj[s].max()) ** 1.5, 4.0)
    return window
