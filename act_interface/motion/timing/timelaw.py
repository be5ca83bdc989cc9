"""Time laws of the path parameter ``u``, and their fit to each joint's own limits.

- :class:`TimeLaw`: ``t -> (u, du/dt, d2u/dt2)`` read from a Ruckig profile.
- :func:`joint_peaks`: how close a joint path run with a 1-D law comes to each joint's limits.
- :func:`fit_to_joints`: lower only the binding ``u`` limit and re-plan until every joint fits
  (the Cartesian time law, and the brake / resume of a Cartesian motion).
- :func:`cartesian_time_law`: the law of a Cartesian path: its Cartesian limits where no
  joint binds, else the faster of the joint-limited path law and the uniformly lowered one.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Protocol

import numpy as np

from act_interface.errors import TrajectoryError
from act_interface.geometry import FloatArray
from act_interface.motion.arm import JointPath, JointRates, ULimits
from act_interface.motion.timing import trajectory
from act_interface.motion.timing.pathlaw import path_time_law

if TYPE_CHECKING:
    from act_interface.motion.timing.smoothed import SmoothedLaw

__all__ = ['SLOWDOWN_ITERS', 'SLOWDOWN_MARGIN', 'SLOWDOWN_TIME_SAMPLES', 'ProfileClock', 'TimeLaw',
           'cartesian_time_law', 'cartesian_u_limits', 'fit_to_joints', 'joint_peaks']

#: joint-limit slowdown: time samples of the Cartesian time law, and the safety margin on the
#: sampled peaks
SLOWDOWN_TIME_SAMPLES = 200
SLOWDOWN_MARGIN = 0.005
#: re-plans that lower only the binding u limit before falling back to a uniform time scaling
SLOWDOWN_ITERS = 4


class ProfileClock(Protocol):
    """What :class:`TimeLaw` reads of a 1-D profile (trajectory.Profile, the sampled
    motion's clocks)."""

    @property
    def duration(self) -> float: ...
    @property
    def target(self) -> FloatArray: ...

    def at_scalar(self, t: float, dof: int = 0) -> tuple[float, float, float]: ...


class TimeLaw:
    """``t -> (u, du/dt, d2u/dt2)`` read from one DoF of a Ruckig profile.

    ``u = (p_dof(t) - offset) * scale``; for 1-D path profiles offset 0 and scale 1.
    """

    def __init__(self, profile: ProfileClock, dof: int = 0, offset: float = 0.0,
                 scale: float = 1.0):
        self.profile = profile
        self.dof = dof
        self.offset = offset
        self.scale = scale
        self.duration = profile.duration

    def at(self, t: float) -> tuple[float, float, float]:
        p, v, a = self.profile.at_scalar(t, self.dof)
        return (p - self.offset) * self.scale, v * self.scale, a * self.scale

    @property
    def end_u(self) -> float:
        return (float(self.profile.target[self.dof]) - self.offset) * self.scale

    def states(self, times: FloatArray
               ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(u, ud, udd, uddd)`` at many times (clamped to the law), each ``(len(times),)``."""
        if not isinstance(self.profile, trajectory.Profile):
            raise TrajectoryError(f'{type(self.profile).__name__} has no states at many times '
                                  '(a law read from a Ruckig profile has)')
        S = self.profile.states_with_jerk(times, self.dof)
        return ((S[:, 0] - self.offset) * self.scale, S[:, 1] * self.scale,
                S[:, 2] * self.scale, S[:, 3] * self.scale)


def joint_peaks(spline: JointPath, prof: trajectory.Profile, Jk: float,
                limits: JointRates) -> tuple[float, float, float]:
    """Largest ratios (velocity, acceleration, jerk) of any joint to its own limit when the
    joint path ``spline`` is run with the 1-D time law ``prof`` (over the ``u`` range it
    covers).

    The law is sampled in time (its exact states, at least :data:`SLOWDOWN_TIME_SAMPLES` and
    three per spline segment); at each sample each joint's velocity ``q1 ud``, acceleration
    ``q2 ud^2 + q1 udd`` and a jerk bound ``|q3| ud^3 + 3 |q2| ud |udd| + |q1| J`` are
    evaluated (``qk`` = k-th derivative of the joint spline in ``u``, ``J`` the law's jerk
    limit).

    :param limits: ``(v, a, j)`` per-joint arrays (:meth:`MotionSettings.joint_limits`).
    """
    vj, aj, jj = limits
    m = max(SLOWDOWN_TIME_SAMPLES, 3 * getattr(spline, 'segments', 0))
    pva = prof.states(np.linspace(0.0, prof.duration, m))
    ud = np.abs(pva[:, 1])[:, None]
    udd = pva[:, 2][:, None]
    d1, d2, d3 = spline.eval_many(pva[:, 0])
    rv = float(np.max(np.abs(d1) * ud / vj))
    ra = float(np.max(np.abs(d2 * ud * ud + d1 * udd) / aj))
    rj = float(np.max((np.abs(d3) * ud ** 3 + 3.0 * np.abs(d2) * ud * np.abs(udd)
                       + np.abs(d1) * Jk) / jj))
    return rv, ra, rj


def fit_to_joints(make: Callable[[float, float, float], trajectory.Profile], spline: JointPath,
                  limits: JointRates, V: float, A: float, J: float, lower_v: bool = True,
                  check_last: bool = True
                  ) -> tuple[trajectory.Profile, ULimits, tuple[float, float, float] | None,
                             tuple[float, float, float]]:
    """Plan ``make(V, A, J)`` and lower only the ``u`` limit whose joint quantity is too high,
    re-plan, re-check (at most :data:`SLOWDOWN_ITERS` times).

    :param lower_v: the velocity limit may be lowered (not for a brake: it cannot lower the
        speed it starts from).
    :param check_last: measure the peaks of the last re-plan too (else they are ``None``).
    :returns: ``(profile, (V, A, J), peaks, first_peaks)``: the peaks (unscaled joint ratios)
        of the profile returned and of the first one.
    """
    m = 1.0 + SLOWDOWN_MARGIN
    prof = make(V, A, J)
    first = joint_peaks(spline, prof, J, limits)
    peaks: tuple[float, float, float] | None = first
    for it in range(SLOWDOWN_ITERS):
        assert peaks is not None                 # None only after the last re-plan
        rv, ra, rj = (x * m for x in peaks)
        if ra <= 1.0 and rj <= 1.0 and (rv <= 1.0 or not lower_v):
            break
        # the other terms of each joint quantity do not shrink with its own u limit:
        # after the first re-plan, overshoot (power 2) so it settles in few re-plans
        k = 1.0 if it == 0 else 2.0
        V = V / rv ** k if (lower_v and rv > 1.0) else V
        A = A / ra ** k if ra > 1.0 else A
        J = J / rj ** k if rj > 1.0 else J
        prof = make(V, A, J)
        last = it == SLOWDOWN_ITERS - 1
        peaks = joint_peaks(spline, prof, J, limits) if (check_last or not last) else None
    return prof, (V, A, J), peaks, first


def cartesian_u_limits(length_m: float, angle_rad: float,
                       cart_limits: tuple[float, ...]) -> tuple[float, float, float]:
    """The ``u`` limits ``(V, A, J)`` of a path of translation ``length_m`` and rotation
    ``angle_rad`` (both proportional to ``u``) at the Cartesian limits (the tighter decides)."""
    vt, vr, tau, jt, jr = cart_limits
    cand_v, cand_a, cand_j = [], [], []
    if length_m > 1e-9:
        cand_v.append(vt / length_m)
        cand_a.append(vt / tau / length_m)
        cand_j.append(jt / length_m)
    if angle_rad > 1e-9:
        cand_v.append(vr / angle_rad)
        cand_a.append(vr / tau / angle_rad)
        cand_j.append(jr / angle_rad)
    return min(cand_v), min(cand_a), min(cand_j)


def _uniform_fit(plan, spline, joint_limits, V0, A0, J0, lower_v=True):
    """The Ruckig law lowered until every joint fits: only the binding ``u`` limit, then one
    uniform time scaling if it has not settled.  ``(profile, (V, A, J), peaks, first)``."""
    prof, (V, A, Jk), peaks, first_peaks = fit_to_joints(plan, spline, joint_limits,
                                                         V0, A0, J0, lower_v)
    rv, ra, rj = (x * (1.0 + SLOWDOWN_MARGIN) for x in peaks)
    if max(rv, ra, rj) > 1.0:
        # not settled: a uniform time scaling of the last law is exact in one step
        c = min(1.0 / rv if rv > 0 else 1.0, 1.0 / math.sqrt(ra) if ra > 0 else 1.0,
                1.0 / rj ** (1.0 / 3.0) if rj > 0 else 1.0, 1.0)
        V, A, Jk = V * c, A * c * c, Jk * c ** 3
        prof = plan(V, A, Jk)
        peaks = (peaks[0] * c, peaks[1] * c * c, peaks[2] * c ** 3)
    return prof, (V, A, Jk), peaks, first_peaks


def cartesian_time_law(spline: JointPath, length_m: float, angle_rad: float,
                       cart_limits: tuple[float, ...], joint_limits: JointRates
                       ) -> tuple[TimeLaw | SmoothedLaw, ULimits, dict]:
    """The time law of a Cartesian path: time-optimal for its Cartesian limits where no joint
    limit binds; else the faster of the joint-limited path law (TOPP profile made
    jerk-limited, :func:`~act_interface.motion.timing.pathlaw.path_time_law`) and the Ruckig law
    lowered uniformly until every joint fits.

    - no joint above a limit at the Cartesian limits: that Ruckig law (time-optimal);
    - only a joint's jerk above its limit: the Ruckig law with its jerk limit lowered (cheap
      in time: jerk shapes only the ramps);
    - a joint's velocity or acceleration above its limit: both laws, the shorter one.

    :param cart_limits: ``(v_trans, v_rot, accel_time, jerk_trans, jerk_rot)``.
    :returns: ``(law, (V, A, J), info)``: the law, the ``u`` limits brake and resume use, and
        the planning figures.
    """
    V0, A0, J0 = cartesian_u_limits(length_m, angle_rad, cart_limits)
    plan = lambda V, A, J: trajectory.plan_position(0.0, 1.0, V, A, J)
    prof0 = plan(V0, A0, J0)
    first = joint_peaks(spline, prof0, J0, joint_limits)
    m = 1.0 + SLOWDOWN_MARGIN
    info = {'joint_peaks_cartesian': first, 'duration_cartesian_s': prof0.duration}
    if max(first) * m <= 1.0:
        info.update(time_law='cartesian', slowdown=1.0, slowdown_vaj=(1.0, 1.0, 1.0),
                    joint_peaks=first)
        return TimeLaw(prof0), (V0, A0, J0), info
    prof, (V, A, Jk), peaks, _ = _uniform_fit(plan, spline, joint_limits, V0, A0, J0)
    info.update(time_law='uniform', slowdown=min(V / V0, A / A0, Jk / J0),
                slowdown_vaj=(V / V0, A / A0, Jk / J0), joint_peaks=peaks,
                duration_uniform_s=prof.duration)
    if first[0] * m <= 1.0 and first[1] * m <= 1.0:
        return TimeLaw(prof), (V, A, Jk), info
    law, path_info = path_time_law(spline, (V0, A0, J0), joint_limits)
    info['duration_path_law_s'] = law.duration
    if law.duration >= prof.duration:
        return TimeLaw(prof), (V, A, Jk), info
    info.update(path_info, time_law='path', slowdown=prof0.duration / law.duration,
                uniform_slowdown_vaj=info.pop('slowdown_vaj'))
    # brake and resume: Ruckig from the state reached, at the Cartesian limits lowered until
    # every joint fits (Motion.plan_brake / plan_resume); the law never exceeds these speeds
    return law, (max(V0, law.max_speed), A0, J0), info
