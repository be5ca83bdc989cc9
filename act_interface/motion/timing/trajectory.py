"""The one Ruckig wrapper of act_interface.

Every call into Ruckig goes through this module, which maps Ruckig's exceptions
(``RuckigError`` for invalid input) and its negative result codes onto
:class:`act_interface.errors.TrajectoryError` with a reason a person can read.

Three kinds of profile are used by the planner and the executor:

- :func:`plan_phase_synchronized` -- one multi-DoF, rest-to-rest trajectory with
  ``Synchronization.Phase`` (PTP joint motions: every axis starts, accelerates, cruises,
  decelerates and stops together, so the joint path is a straight line);
- :func:`plan_position` -- a 1-D, time-optimal, jerk-limited profile of a path parameter
  (rest to rest, or from any current state to rest at a target: resume);
- :func:`plan_brake` -- a 1-D velocity-interface profile from the current state to zero
  velocity and acceleration (pause and stop along the path).

All values are SI; the wrapper neither knows nor cares what the DoFs are.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import ruckig

from act_interface.errors import TrajectoryError
from act_interface.geometry import FloatArray

__all__ = ['Profile', 'plan_brake', 'plan_phase_synchronized', 'plan_position']

_RESULT_REASONS = {
    ruckig.Result.Error: 'unclassified Ruckig error',
    ruckig.Result.ErrorInvalidInput: 'invalid input (limits must be positive and finite)',
    ruckig.Result.ErrorPositionalLimits: 'the trajectory would leave the positional limits',
    ruckig.Result.ErrorExecutionTimeCalculation: 'no time-optimal profile was found',
    ruckig.Result.ErrorSynchronizationCalculation: 'the axes could not be synchronised',
}


def _reason(exc: Exception) -> str:
    """The first meaningful line of a Ruckig error message."""
    for line in str(exc).splitlines():
        line = line.strip()
        if line:
            return line.replace('[ruckig] ', '')
    return type(exc).__name__


def _check_finite(name: str, values) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(values, dtype=float))
    if not np.isfinite(arr).all():   # (the method: no np.all wrapper, every plan does this)
        raise TrajectoryError(f'trajectory: {name} must be finite numbers (got {arr.tolist()})')
    return arr


def _check_positive(name: str, values) -> np.ndarray:
    arr = _check_finite(name, values)
    if (arr <= 0.0).any():
        raise TrajectoryError(f'trajectory: {name} must be > 0 (got {arr.tolist()})')
    return arr


def _scalar(name: str, value, positive: bool = False) -> float:
    """One finite (and, if asked, positive) number; plain floats keep the 1-D paths cheap."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise TrajectoryError(f'trajectory: {name} must be a number (got {value!r})') from None
    if not math.isfinite(x):
        raise TrajectoryError(f'trajectory: {name} must be finite numbers (got {x})')
    if positive and x <= 0.0:
        raise TrajectoryError(f'trajectory: {name} must be > 0 (got {x})')
    return x


def _calculate(inp: ruckig.InputParameter, dofs: int, what: str) -> ruckig.Trajectory:
    """Offline calculation with every failure mode mapped to TrajectoryError."""
    gen = ruckig.Ruckig(dofs)
    traj = ruckig.Trajectory(dofs)
    try:
        result = gen.calculate(inp, traj)
    except ruckig.RuckigError as exc:
        raise TrajectoryError(f'trajectory ({what}): {_reason(exc)}') from None
    except (TypeError, ValueError) as exc:  # e.g. wrong vector length
        raise TrajectoryError(f'trajectory ({what}): {exc}') from None
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        code = int(result.value) if hasattr(result, 'value') else result
        raise TrajectoryError(
            f'trajectory ({what}): {_RESULT_REASONS.get(result, str(result))} '
            f'(Ruckig result {code})')
    if not math.isfinite(traj.duration):
        raise TrajectoryError(f'trajectory ({what}): Ruckig returned a non-finite duration')
    return traj


@dataclass
class Profile:
    """A calculated Ruckig trajectory (immutable once made).

    :ivar dofs: number of degrees of freedom.
    :ivar duration: s.
    :ivar start: start positions (SI).
    :ivar target: target positions (SI).
    """

    _traj: ruckig.Trajectory
    dofs: int
    duration: float
    start: np.ndarray
    target: np.ndarray
    _pieces: dict | None = None

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at time ``t`` (clamped to [0, duration])."""
        t = min(max(t, 0.0), self.duration)
        p, v, a = self._traj.at_time(t)
        return np.asarray(p), np.asarray(v), np.asarray(a)

    def at_scalar(self, t: float, dof: int = 0) -> tuple[float, float, float]:
        """Position, velocity, acceleration of one DoF at ``t`` (the executor's fast path)."""
        if t <= 0.0:
            t = 0.0
        elif t >= self.duration:
            t = self.duration
        p, v, a = self._traj.at_time(t)
        return p[dof], v[dof], a[dof]

    def states(self, times: FloatArray, dof: int = 0) -> FloatArray:
        """``(len(times), 3)``: position, velocity, acceleration of one DoF at each time (the
        times are not clamped: inside [0, duration])."""
        if self.dofs == 1:
            return self.states_with_jerk(times)[:, :3]
        traj = self._traj
        return np.array([traj.at_time(float(t)) for t in times])[:, :, dof]

    def pieces(self, dof: int = 0) -> tuple[np.ndarray, ...]:
        """One DoF of the profile as constant-jerk pieces: start times, and position,
        velocity, acceleration at each start, jerk of each (the brake / accel pre-phases
        first)."""
        if self._pieces is None:
            self._pieces = {}
        if dof not in self._pieces:
            pr = self._traj.profiles[0][dof]
            t0, p0, v0, a0, jk = [], [], [], [], []
            t = 0.0
            # the brake and accel pre-trajectories (2 pieces each, when present), then the
            # profile's 7 pieces
            parts = [(pre, 2) for pre in (pr.brake, pr.accel) if pre.duration > 0.0]
            for part, count in parts + [(pr, 7)]:
                for k in range(count):
                    t0.append(t)
                    p0.append(part.p[k])
                    v0.append(part.v[k])
                    a0.append(part.a[k])
                    jk.append(part.j[k])
                    t += part.t[k]
            self._pieces[dof] = tuple(np.array(x) for x in (t0, p0, v0, a0, jk))
        return self._pieces[dof]

    def states_with_jerk(self, times: FloatArray, dof: int = 0) -> FloatArray:
        """``(len(times), 4)``: position, velocity, acceleration and jerk of one DoF at each
        time (clamped to [0, duration]), from its constant-jerk pieces at once."""
        t0, p0, v0, a0, jk = self.pieces(dof)
        t = np.clip(np.asarray(times, dtype=float), 0.0, self.duration)
        k = np.maximum(np.searchsorted(t0, t, side='right') - 1, 0)
        h = t - t0[k]
        j, a, v = jk[k], a0[k], v0[k]
        end = t >= self.duration
        out = np.empty((len(t), 4))
        out[:, 0] = p0[k] + h * (v + h * (a / 2.0 + h * j / 6.0))
        out[:, 1] = v + h * (a + h * j / 2.0)
        out[:, 2] = a + h * j
        out[:, 3] = np.where(end, 0.0, j)
        return out

    def sample(self, times: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Arrays ``(len(times), dofs)`` of position, velocity and acceleration."""
        times = np.asarray(times, dtype=float)
        P = np.empty((len(times), self.dofs))
        V = np.empty_like(P)
        A = np.empty_like(P)
        for i, t in enumerate(times):
            P[i], V[i], A[i] = self.at(float(t))
        return P, V, A

    def phase_times(self) -> np.ndarray:
        """(dofs, 7) durations of the seven jerk phases of each DoF's profile (s)."""
        profiles = self._traj.profiles[0]
        return np.array([list(p.t) for p in profiles])

    def independent_min_durations(self) -> np.ndarray:
        """The time-optimal duration of each DoF alone (s)."""
        return np.asarray(self._traj.independent_min_durations, dtype=float)


def _input(dofs: int, p0, p1, v_max, a_max, j_max) -> ruckig.InputParameter:
    inp = ruckig.InputParameter(dofs)
    inp.current_position = list(p0)
    inp.target_position = list(p1)
    inp.max_velocity = list(v_max)
    inp.max_acceleration = list(a_max)
    inp.max_jerk = list(j_max)
    return inp


def plan_phase_synchronized(q_start: npt.ArrayLike, q_goal: npt.ArrayLike, v_max: npt.ArrayLike,
                            a_max: npt.ArrayLike, j_max: npt.ArrayLike) -> Profile:
    """One rest-to-rest trajectory over all DoFs with ``Synchronization.Phase``.

    :param q_start: start positions (SI), shape (n,).
    :param q_goal: goal positions.
    :param v_max: per-DoF velocity limits (> 0).
    :param a_max: per-DoF acceleration limits (> 0).
    :param j_max: per-DoF jerk limits (> 0).
    :raises TrajectoryError: invalid input or no profile.
    """
    q0 = _check_finite('start position', q_start)
    q1 = _check_finite('target position', q_goal)
    n = len(q0)
    if len(q1) != n:
        raise TrajectoryError(f'trajectory: start has {n} values, target {len(q1)}')
    v = _check_positive('max velocity', np.broadcast_to(v_max, (n,)))
    a = _check_positive('max acceleration', np.broadcast_to(a_max, (n,)))
    j = _check_positive('max jerk', np.broadcast_to(j_max, (n,)))
    inp = _input(n, q0, q1, v, a, j)
    inp.synchronization = ruckig.Synchronization.Phase
    traj = _calculate(inp, n, 'phase-synchronised PTP')
    return Profile(traj, n, float(traj.duration), q0.copy(), q1.copy())


def plan_position(p_start: float, p_goal: float, v_max: float, a_max: float, j_max: float,
                  v_start: float = 0.0, a_start: float = 0.0) -> Profile:
    """A 1-D time-optimal jerk-limited profile from ``(p, v, a)`` to rest at ``p_goal``.

    :raises TrajectoryError: invalid input or no profile.
    """
    p0 = _scalar('start position', p_start)
    p1 = _scalar('target position', p_goal)
    v0 = _scalar('start velocity', v_start)
    a0 = _scalar('start acceleration', a_start)
    inp = ruckig.InputParameter(1)
    inp.current_position = [p0]
    inp.target_position = [p1]
    inp.current_velocity = [v0]
    inp.current_acceleration = [a0]
    inp.max_velocity = [_scalar('max velocity', v_max, True)]
    inp.max_acceleration = [_scalar('max acceleration', a_max, True)]
    inp.max_jerk = [_scalar('max jerk', j_max, True)]
    traj = _calculate(inp, 1, 'path profile')
    return Profile(traj, 1, float(traj.duration), np.array([p0]), np.array([p1]))


def plan_brake(p: float, v: float, a: float, v_max: float, a_max: float,
               j_max: float) -> Profile:
    """A 1-D profile from the state ``(p, v, a)`` to zero velocity and acceleration.

    Time-optimal under the given acceleration and jerk limits (velocity-control interface);
    the position where it ends is ``profile.target``.

    :raises TrajectoryError: invalid input or no profile.
    """
    p = _scalar('brake position', p)
    v = _scalar('brake velocity', v)
    a = _scalar('brake acceleration', a)
    vm = _scalar('max velocity', v_max, True)
    am = _scalar('max acceleration', a_max, True)
    jm = _scalar('max jerk', j_max, True)
    inp = ruckig.InputParameter(1)
    inp.control_interface = ruckig.ControlInterface.Velocity
    inp.current_position = [p]
    inp.current_velocity = [v]
    inp.current_acceleration = [a]
    inp.target_velocity = [0.0]
    inp.target_acceleration = [0.0]
    # Ruckig requires the limits to hold the current state; widen them if a motion is being
    # braked from a state planned with other limits (a brake must never fail).
    inp.max_velocity = [max(vm, abs(v))]
    inp.max_acceleration = [max(am, abs(a))]
    inp.max_jerk = [jm]
    traj = _calculate(inp, 1, 'brake')
    end = np.asarray(traj.at_time(traj.duration)[0], dtype=float)
    return Profile(traj, 1, float(traj.duration), np.array([p]), end)
