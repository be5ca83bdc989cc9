"""The "sampled joint trajectory" motion: timed points -> a path in ``u`` plus its own clock.

Pipeline (as for the other motion types): validate the start and end states -> interpolate
(:mod:`~act_interface.motion.sampled`) -> check the interpolated reference against the joint
soft limits, the Cartesian box and each joint's speed and acceleration limit -> time law.

A trajectory starts from the state it takes over from (at rest where the queue ends, or the
commanded state of a trajectory it replaces, velocities included).  The time law is the
trajectory's own clock, ``u = t / T`` (:class:`ReferenceClock`), so the
executor plays the reference exactly as timed; it then holds ``u = 1`` for a settling time
(the goal time tolerance), which the caller ends early once the arm is within its goal
tolerance (``MotionExecutor.end_settle``).  Pause and stop brake ``u`` (a 1-D Ruckig profile,
checked against each joint's speed and acceleration limit like a Cartesian motion's), so the
joints decelerate on the trajectory's path; resume plays the rest of the path at the
trajectory's own rate (``du/dt = 1 / T``) and stops at its end.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from act_interface.errors import ActValueError
from act_interface.geometry import FloatArray, none_if_identity
from act_interface.motion.arm import ArmKinematics
from act_interface.motion.limits import JointLimits
from act_interface.motion.motion import Motion
from act_interface.motion.sampled import SampledPath, knots_from_points
from act_interface.motion.settings import MotionSettings
from act_interface.motion.timing.timelaw import ProfileClock, TimeLaw

__all__ = ['LIMIT_SAMPLES_PER_SEGMENT', 'ReferenceClock', 'SampledChecks', 'SampledMotion',
           'SampledPlanner', 'SettledProfile', 'TimedPoints']

#: samples per piece at which the interpolated reference is checked against the limits
LIMIT_SAMPLES_PER_SEGMENT = 16
#: of those, every k-th is also checked against the Cartesian box (one FK each)
BOX_SAMPLE_STRIDE = 4
#: brake / resume of u: acceleration time of the trajectory's rate, and jerk time (s); the
#: joint check then lowers the acceleration where a joint would exceed its limit
BRAKE_ACCEL_TIME_S = 0.15
BRAKE_JERK_TIME_S = 0.04


@dataclass(frozen=True)
class TimedPoints:
    """The points of a sampled trajectory still ahead, on every joint of the arm (SI).

    :ivar times: (m,) s after the takeover, strictly increasing, ``>= 0``, the last ``> 0``.
    :ivar positions: (m, n) rad | m.
    :ivar velocities: per point (n,) rad/s | m/s, or None (the last point's are 0: checked
        by the caller).
    :ivar accelerations: per point (n,) rad/s^2 | m/s^2, or None.
    """

    times: FloatArray
    positions: Sequence[FloatArray] | FloatArray
    velocities: Sequence[FloatArray | None]
    accelerations: Sequence[FloatArray | None]


@dataclass(frozen=True)
class SampledChecks:
    """What a sampled trajectory is held to.

    :ivar start_tolerance: (n,) how far a point at the takeover may be from the start state
        (rad | m).
    :ivar limit_tolerance: the fraction by which the reference may exceed a joint's speed or
        acceleration limit.
    :ivar settle_s: the settling hold after the end (s; the goal time tolerance).
    """

    start_tolerance: FloatArray
    limit_tolerance: float
    settle_s: float


class ReferenceClock:
    """``u = t / T`` for ``t < T``, then ``u = 1`` at rest for ``settle_s`` (the interface of
    a :class:`~act_interface.motion.timing.trajectory.Profile` that :class:`TimeLaw` reads)."""

    def __init__(self, T: float, settle_s: float):
        self.T = float(T)
        self.rate = 1.0 / self.T
        self.duration = self.T + float(settle_s)
        self.target = np.ones(1)       # it ends at u = 1 (TimeLaw.end_u)

    def at_scalar(self, t: float, dof: int = 0) -> tuple[float, float, float]:
        if t >= self.T:
            return 1.0, 0.0, 0.0
        return max(t, 0.0) * self.rate, self.rate, 0.0


class SettledProfile:
    """A resume profile (to rest at ``u = 1``) followed by the settling hold."""

    def __init__(self, profile: ProfileClock, settle_s: float) -> None:
        self.profile = profile
        self.target = profile.target
        self.duration = profile.duration + float(settle_s)

    def at_scalar(self, t: float, dof: int = 0) -> tuple[float, float, float]:
        if t >= self.profile.duration:
            return float(self.profile.target[0]), 0.0, 0.0
        return self.profile.at_scalar(t, dof)


class SampledMotion(Motion):
    """A sampled joint trajectory: resuming keeps the settling hold at the end."""

    def plan_resume(self, u: float, ud: float = 0.0, udd: float = 0.0) -> SettledProfile:
        return SettledProfile(super().plan_resume(u, ud, udd), self.info['settle_s'])


class SampledPlanner:
    """Plans sampled joint trajectories of one arm.

    :param joint_limits: the joints' names (values come with each plan); the messages of this
        planner are in SI (rad, m), the units of control_msgs.
    """

    def __init__(self, kin: ArmKinematics | None, n: int, joint_limits: JointLimits) -> None:
        self.kin = kin
        self.n = n
        si = {'deg': 'rad', 'mm': 'm'}
        self.joint_limits = JointLimits(joint_limits.array, joint_limits.names, None,
                                        [si.get(u, u) for u in joint_limits.units])

    def plan(self, start: FloatArray | tuple[FloatArray, FloatArray, FloatArray],
             points: TimedPoints, settings: MotionSettings, checks: SampledChecks,
             time_offset_s: float = 0.0) -> SampledMotion:
        """The motion through the points, taking over from the state ``start``.

        :param start: ``q`` (at rest) or ``(q, qd, qdd)`` at the takeover (every joint, SI).
        :param points: the points ahead, timed from the takeover.
        :param checks: the start tolerance, the limit tolerance and the settling time.
        :param time_offset_s: the trajectory's own time at the takeover (``header.stamp`` to
            the takeover; feedback counts ``time_from_start`` from the stamp, as JTC).
        :raises ActValueError / JointLimitError / CartesianLimitError: the reason and where.
        """
        times, positions = points.times, points.positions
        limit_tolerance, settle_s = checks.limit_tolerance, checks.settle_s
        state = start if isinstance(start, tuple) else (start, None, None)
        q0 = np.asarray(state[0], dtype=float)
        self._check_edges(q0, times, positions, checks.start_tolerance)
        path = SampledPath(knots_from_points(start, times, positions, points.velocities,
                                             points.accelerations))
        v, a, _ = settings.joint_limits()
        self._check_reference(path, settings, v * (1.0 + limit_tolerance),
                              a * (1.0 + limit_tolerance), limit_tolerance, state, points)
        V = 1.0 / path.T
        A = V / BRAKE_ACCEL_TIME_S
        J = A / BRAKE_JERK_TIME_S
        kin = self.kin
        tcp = ((lambda q: None) if kin is None else
               (lambda q: kin.tcp_in_robot(q, settings.robot_in_base, settings.tcp_in_flange)))
        info = {'settle_s': float(settle_s), 'reference_s': path.T, 'points': len(times),
                'segment_kinds': sorted(set(path.kinds)), 'time_offset_s': float(time_offset_s)}
        # joint check of brake / resume: speed and acceleration as accepted; no jerk limit
        # (the reference's own jerk is the trajectory's, a brake cannot lower it)
        inf = np.full(self.n, math.inf)
        return SampledMotion(
            'trajectory', TimeLaw(ReferenceClock(path.T, settle_s)), path, path.T, (V, A, J),
            q0.copy(), path.q_end.copy(), tcp(q0), tcp(path.q_end), info=info,
            joint_limits=(v * (1.0 + limit_tolerance), a * (1.0 + limit_tolerance), inf))

    def _check_edges(self, q0, times, positions, start_tolerance):
        lim = self.joint_limits
        if times[0] <= 0.0:
            d = np.abs(np.asarray(positions[0], dtype=float) - q0)
            bad = np.nonzero(d > start_tolerance)[0]
            if len(bad):
                i = int(bad[0])
                raise ActValueError(
                    f'the point at the start of the trajectory must be the state it starts '
                    f'from (where the arm stands, where the queued motions end, or where the '
                    f'trajectory it replaces has brought the arm): joint {lim.names[i]} is '
                    f'{d[i]:.4g} {lim.units[i]} away, more than the start tolerance '
                    f'{start_tolerance[i]:.4g} {lim.units[i]} (start the trajectory with a '
                    f'point in the future, or at the current state)')

    def _check_reference(self, path: SampledPath, settings, v_max, a_max, tol: float,
                         state=None, points: TimedPoints | None = None):
        """Soft limits, speeds and accelerations of the interpolated reference; the Cartesian
        box at every ``BOX_SAMPLE_STRIDE``-th sample.  A speed or acceleration beyond its limit
        on the way from the state taken over to the first point names both (the takeover's
        join: the arm's state and the new trajectory disagree there)."""
        ts = path.sample_times(LIMIT_SAMPLES_PER_SEGMENT)
        q, qd, qdd, _ = path.states(ts)
        lim = settings.soft_joint_limits(self.joint_limits)
        for k in np.flatnonzero(lim.rows_outside(q))[:1]:
            raise lim.worst_error(q[k], f'at t = {ts[k]:.4g} s of the trajectory:')
        for values, limit, what in ((qd, v_max, 'speed'), (qdd, a_max, 'acceleration')):
            ratio = np.abs(values) / limit
            k, i = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
            if ratio[k, i] > 1.0:
                unit = lim.units[i]
                per = 's' if what == 'speed' else 's^2'
                raise ActValueError(
                    f'joint {lim.names[i]} {what} {values[k, i]:.4g} {unit}/{per} at '
                    f't = {ts[k]:.4g} s (interpolated) is above its limit '
                    f'{limit[i] / (1.0 + tol):.4g} {unit}/{per} by more than '
                    f'{tol * 100:.3g} %' + _join_text(state, points, ts[k], int(i), unit))
        if self.kin is None:
            return
        box = settings.cartesian_box(1.0, 'm')
        frames = [none_if_identity(T) for T in (settings.robot_in_base, settings.tcp_in_flange)]
        for k in range(0, len(ts), BOX_SAMPLE_STRIDE):
            p = self.kin.tcp_in_robot(q[k], *frames)[:3, 3]
            if box.first_outside(p, 1e-9) is not None:
                box.check_point(p, f'trajectory at t = {ts[k]:.4g} s '
                                f'(control point {np.round(p, 6).tolist()} m)')


def _join_text(state, points: TimedPoints | None, t_s: float, joint: int, unit: str) -> str:
    """Where a limit is exceeded before the first point: the state taken over and that point
    (of ``joint``), so that a refusal says how far apart they were."""
    if state is None or points is None or not len(points.times) or t_s > points.times[0]:
        return ''

    def value(values, what):
        return '' if values is None else f', {float(np.asarray(values)[joint]):.6g} {unit}/{what}'
    q0, qd0, _ = state
    t1 = float(points.times[0])
    return (f' (on the way from the state taken over, {float(np.asarray(q0)[joint]):.6g} '
            f'{unit}{value(qd0, "s")}, to the first point, {t1:.4g} s later: '
            f'{float(np.asarray(points.positions[0])[joint]):.6g} {unit}'
            f'{value(points.velocities[0], "s")})')

