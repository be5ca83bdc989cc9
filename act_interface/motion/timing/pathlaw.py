"""The time-optimal jerk-limited time law of a joint path: TOPP profile, moving average, check.

1. :func:`~act_interface.motion.timing.topp.max_speed_profile` gives the fastest speed profile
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

import math

import numpy as np

from act_interface.errors import ActValueError
from act_interface.geometry import FloatArray
from act_interface.motion.arm import JointPath, JointRates, ULimits
from act_interface.motion.timing.smoothed import SmoothedLaw
from act_interface.motion.timing.topp import SpeedProfile, profile_times

__all__ = ['ENDS_FIRST', 'PATH_LAW_ITERS', 'SmoothedLaw', 'brake_path_law', 'law_peaks',
           'path_time_law']

#: re-makes of the law after a limit was exceeded, before the uniform time scaling
PATH_LAW_ITERS = 2
#: a jerk peak of the window this near an end of the path (fraction of u) widens the window
REST_STRETCH = 0.15
#: the second way is not tried when the first is within this of its TOPP profile + A / J
GOOD_ENOUGH = 0.02
#: margin on the sampled peaks (as the Ruckig law's fit)
MARGIN = 0.005
#: grid intervals of the TOPP profile per spline segment, and their bounds
GRID_PER_SEGMENT = 3
GRID_MIN, GRID_MAX = 60, 240
#: the law is checked every ... s (at least / at most that many samples)
CHECK_DT = 0.004
CHECK_MIN, CHECK_MAX = 200, 1500
#: the checks that guide the re-makes are this many times sparser
COARSE_CHECK = 2.0
#: a brake's sampled peaks may use the margin the law leaves (the test bound is 1 %)
BRAKE_TOL = 1.0 + MARGIN
#: what :func:`brake_path_law` answers when the law reaches its end before a stop would
ENDS_FIRST = 'ends first'


def law_peaks(spline: JointPath, states: tuple[FloatArray, ...], limits: JointRates
              ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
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


def path_time_law(spline: JointPath, u_limits: ULimits, joint_limits: JointRates,
                  u_start: float = 0.0) -> tuple[SmoothedLaw, dict]:
    """The jerk-limited near-time-optimal law of ``spline`` from rest at ``u_start`` to rest at
    ``u = 1`` (see the module docstring): the faster of the two ways of meeting the jerk
    limits where the window's own jerk is too high inside the path (lower the accelerations
    there, or widen the window); the second is tried only when the first is not already
    within :data:`GOOD_ENOUGH` of its TOPP profile plus the shortest window.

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
    best = None
    for rest_stretch in (REST_STRETCH, 0.5):
        law, info = _path_law(spline, grid, du, profile, (v, a, j), A / J, rest_stretch)
        if best is None or law.duration < best[0].duration:
            best = law, info
        if law.duration <= (info['topp_duration_s'] + A / J) * (1.0 + GOOD_ENOUGH):
            break
    assert best is not None                  # the loop ran
    return best


def _path_law(spline, grid, du, profile, limits, window, rest_stretch):
    """One way of :func:`path_time_law`: re-makes, then the uniform time scaling."""
    v, a, j = limits
    N = len(grid) - 1
    x_cap = np.full(N + 1, np.inf)
    a_scale = np.ones(N + 1)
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
        window = _correct(grid, states, rv * m, ra * m, rj * m, dom, x_cap, a_scale, window,
                          rest_stretch)
    info = {'topp_duration_s': float(law.t_end), 'fir_window_s': window,
            'path_law_remakes': it, 'joint_peaks_unscaled': peaks}
    law.a_scale = (grid, a_scale)    # what the re-makes lowered: a brake keeps it
    rv_, ra_, rj_ = (p * m for p in peaks)
    if max(rv_, ra_, rj_) > 1.0:
        c = min(1.0, 1.0 / rv_, 1.0 / math.sqrt(ra_), 1.0 / rj_ ** (1.0 / 3.0))
        law = law.scaled(c)
        law.a_scale = (grid, a_scale)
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


def _correct(grid, states, rv, ra, rj, dom, x_cap, a_scale, window, rest_stretch) -> float:
    """Cap the profile where the averaged law exceeds a limit (in place: the speed cap
    ``x_cap`` and the acceleration factors ``a_scale`` over the stretch each sample averages);
    returns the new window."""
    U, UD = states[0], states[1]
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
    # the window's own jerk: near the ends (from and to rest) the window is widened, as an
    # S-curve's ramps; inside, the accelerations there are lowered (the window stays short)
    s = bad & (dom == 2)
    inner = s & (U > rest_stretch) & (U < 1.0 - rest_stretch)
    _spread(lo[inner], hi[inner], 1.0 / rj[inner], a_scale)
    s &= ~inner
    if s.any():     # overshoot: it settles in fewer re-makes (the changes averaged grow with it)
        window *= min(float(rj[s].max()) ** 1.5, 4.0)
    return window


def brake_path_law(law: SmoothedLaw, t: float, spline: JointPath, joint_limits: JointRates,
                   u_limits: ULimits) -> SmoothedLaw | str | None:
    """A law from the state of the path law ``law`` at its time ``t`` to rest on the path, as
    fast as the joint limits allow: the averaged chain is kept up to now and continued by the
    fastest stop of the TOPP constraints (the average is causal, so the law is unchanged up
    to ``t`` and position, speed and acceleration stay continuous), with the accelerations
    the law's re-makes lowered, checked like the law itself.

    :returns: the brake (a :class:`SmoothedLaw` continuing the clock), :data:`ENDS_FIRST`
        when the law comes to rest at its end before any stop could, or ``None`` when the
        stop exceeds a limit (the caller decides).
    """
    k, h, u_c, ud_c = law.raw_state(t)
    if u_c >= 1.0 - 1e-12 or ud_c <= 0.0:
        return ENDS_FIRST
    V, A, _ = (float(x) for x in u_limits)
    v, a, j = (np.asarray(x, dtype=float) for x in joint_limits)
    du0 = float(np.min(np.diff(law.u))) if len(law.u) > 1 else 0.01
    N = max(8, math.ceil((1.0 - u_c) / max(du0, 1e-6)))
    grid = np.linspace(u_c, 1.0, N + 1)
    profile = SpeedProfile(*spline.eval_many(grid), (1.0 - u_c) / N, v, a, j, V, A)
    a_scale = None
    if law.a_scale is not None:     # the law's own lowered accelerations (the lower of the
        g0, s0 = law.a_scale        # two neighbouring grid points)
        i = np.clip(np.searchsorted(g0, grid) - 1, 0, len(g0) - 2)
        a_scale = np.minimum(s0[i], s0[i + 1])
    stop = profile.stop(ud_c * ud_c, a_scale)
    if stop is None:
        return ENDS_FIRST
    us, xs = stop
    dus = np.diff(us)
    r = np.sqrt(xs)
    tb = np.concatenate([[0.0], np.cumsum(2.0 * dus / np.maximum(r[1:] + r[:-1], 1e-300))])
    brake = SmoothedLaw(np.concatenate([law.t[:k + 1], law.t[k] + h + tb]),
                        np.concatenate([law.u[:k + 1], u_c + us]),
                        np.concatenate([law.ud[:k + 1], r]),
                        np.concatenate([law.udd[:k + 1], np.diff(xs) / (2.0 * dus)]),
                        law.window, law.rate, law.start + t)
    brake.a_scale = law.a_scale
    states = brake.states(_check_times(brake.duration))
    if max(float(x.max()) for x in law_peaks(spline, states, (v, a, j))[:3]) <= BRAKE_TOL:
        return brake
    return None
