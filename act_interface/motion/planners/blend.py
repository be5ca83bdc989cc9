"""Blending (beyond the spec, opt-in): two queued arm motions joined without a stop.

A transition window in joint space, as vendor controllers' approximate positioning and Pilz's
transition-window blender do: the next motion ``B`` starts while the current one ``A`` still
decelerates into its target, both on their own planned time laws, and the command is their
sum ``q(tau) = qA(t_leave + tau) + qB(tau) - qB(0)`` (``B`` starts where ``A`` ends).  The
window opens when ``A``'s control point comes within the blend radius of its target and lasts
until ``A`` ends, no longer than ``B`` takes to move the radius away from its start: the tool
leaves ``A``'s path within the radius of its target and joins ``B``'s path within the radius of
it.  Velocities, accelerations and jerks add, so the window is checked (every joint's limits,
the Cartesian box, collisions) before it is accepted; the radius is halved until it passes, or
there is no blend.  Each motion's Cartesian correction fades from ``A``'s to ``B``'s across the
window (a C2 smoothstep), so both ends meet the exact paths.

The blended rest of ``B`` is one :class:`Motion` (kind ``'blend'``) on the path ``tau ->
q(tau)`` with a clock as its time law: pause and stop brake that clock along the blended path
(Ruckig, fitted to every joint's limits like any Cartesian brake), resume continues it to
``B``'s target.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from act_interface.geometry import FloatArray
from act_interface.motion.arm import JointRates
from act_interface.motion.motion import Motion

__all__ = ['BLEND_MARGIN', 'Clock', 'CompositePath', 'plan_blend']

#: tolerance on the sampled joint peaks of a window (the sum of two motions' sampled peaks;
#: each motion's own stay within its limits)
BLEND_MARGIN = 0.005
#: radius halvings tried before giving up the blend
BLEND_TRIES = 3
#: shortest window worth blending (s)
MIN_WINDOW_S = 0.02


class Clock:
    """The time law of a blend: ``u = t / T`` (the blended path is timed by its own clock)."""

    def __init__(self, duration: float):
        self.duration = float(duration)
        self.end_u = 1.0

    def at(self, t: float) -> tuple[float, float, float]:
        T = self.duration
        return min(max(t, 0.0), T) / T, (1.0 / T if t < T else 0.0), 0.0


def _law_states(law, times):
    """``(u, ud, udd, uddd)`` of a motion's time law at many times."""
    return law.states(times)[:4]


def _joint_states(motion, times):
    """Joint position, velocity, acceleration, jerk ``(N, n)`` of a motion on its own law."""
    u, ud, udd, uddd = (np.asarray(x)[:, None] for x in _law_states(motion.law, times))
    path = motion.path
    if hasattr(path, 'eval_many'):
        d1, d2, d3 = path.eval_many(u[:, 0])
        q = path.eval_many_q(u[:, 0])
    else:                                           # a straight joint line
        d1 = np.broadcast_to(path.dq, (len(u), len(path.dq)))
        d2 = d3 = np.zeros_like(d1)
        q = path.q0 + u * path.dq
    return (q, d1 * ud, d2 * ud * ud + d1 * udd,
            d3 * ud ** 3 + 3.0 * d2 * ud * udd + d1 * uddd)


def _smoothstep(s):
    s = np.clip(s, 0.0, 1.0)
    return s * s * s * (10.0 + s * (-15.0 + 6.0 * s))


class CompositePath:
    """``u in [0, 1] -> q``: the window of ``A`` and ``B`` and the rest of ``B`` (``tau = u T_B``).

    :param A, B: the two planned motions; :param t_leave: ``A``'s time at which the window opens;
    :param window: its length (``A`` ends at ``t_leave + window``).
    """

    def __init__(self, A: Motion, B: Motion, t_leave: float, window: float):
        self.A, self.B = A, B
        self.t_leave, self.window = float(t_leave), float(window)
        self.T = float(B.duration)
        self.qB0 = np.asarray(B.q_start, dtype=float)

    def _one(self, m: Motion, t: float):
        u, ud, udd = m.law.at(t)
        q, dq, ddq = m.path.eval(u)
        corr = (m.corrector(q, u) - q) if m.corrector is not None else 0.0
        return q, corr, dq * ud, ddq * ud * ud + dq * udd

    def eval(self, u: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``q(u)`` (the corrections faded across the window), ``dq/du``, ``d2q/du2``."""
        tau = min(max(u, 0.0), 1.0) * self.T
        qB, cB, vB, aB = self._one(self.B, tau)
        if tau >= self.window:
            return qB + cB, vB * self.T, aB * self.T * self.T
        qA, cA, vA, aA = self._one(self.A, self.t_leave + tau)
        w = float(_smoothstep(tau / self.window))
        q = qA + qB - self.qB0 + (1.0 - w) * cA + w * cB
        return q, (vA + vB) * self.T, (aA + aB) * self.T * self.T

    def derivatives(self, taus: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray,
                    FloatArray]:
        """Joint position, velocity, acceleration and jerk of the window at the times ``taus``
        (rate 1; each ``(N, n)``; the corrections, below 0.1 mm, left out)."""
        taus = np.asarray(taus, dtype=float)
        qB, vB, aB, jB = _joint_states(self.B, taus)
        inside = (taus < self.window)[:, None]
        qA, vA, aA, jA = _joint_states(self.A, np.minimum(self.t_leave + taus, self.A.duration))
        z = np.where(inside, 1.0, 0.0)
        return (np.where(inside, qA - self.qB0, 0.0) + qB, vA * z + vB, aA * z + aB,
                jA * z + jB)

    def eval_many(self, us: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``dq/du, d2q/du2, d3q/du3`` at many ``u`` (the brake and resume fit uses them)."""
        _, v, a, j = self.derivatives(np.clip(np.asarray(us, dtype=float), 0.0, 1.0) * self.T)
        return v * self.T, a * self.T ** 2, j * self.T ** 3

    def eval_many_q(self, us: npt.ArrayLike) -> FloatArray:
        return self.derivatives(np.clip(np.asarray(us, dtype=float), 0.0, 1.0) * self.T)[0]

    @property
    def segments(self) -> int:
        return int(getattr(self.B.path, 'segments', 8))


def _window(A: Motion, B: Motion, radius_m: float, positions, dt: float):
    """``(t_leave, window)`` for a radius: ``A``'s control point within ``radius_m`` of its
    target, ``B``'s within it of its start (sampled every ``dt``), or ``None``."""
    tA = np.arange(0.0, A.duration + dt, dt)
    pA = positions(_joint_states(A, np.minimum(tA, A.duration))[0])
    far = np.flatnonzero(np.linalg.norm(pA - pA[-1], axis=1) > radius_m)
    t_in = float(tA[far[-1] + 1]) if far.size and far[-1] + 1 < len(tA) else 0.0
    tB = np.arange(0.0, B.duration + dt, dt)
    pB = positions(_joint_states(B, np.minimum(tB, B.duration))[0])
    out = np.flatnonzero(np.linalg.norm(pB - pB[0], axis=1) > radius_m)
    t_out = float(tB[out[0]]) if out.size else float(B.duration)
    window = min(A.duration - t_in, t_out)
    if window < MIN_WINDOW_S:
        return None
    return A.duration - window, window


def plan_blend(A: Motion, B: Motion, radius_m: float, joint_limits: JointRates,
               positions: Callable[[FloatArray], FloatArray], dt: float,
               check_window: Callable[[CompositePath, FloatArray], bool] | None = None
               ) -> Motion | None:
    """The blended rest of ``B`` after ``A`` (a :class:`Motion` of kind ``'blend'`` with the
    window's ``t_leave`` in its ``info``), or ``None`` when no radius down to an eighth of
    ``radius_m`` gives a window within every joint's limits that ``check_window`` accepts.

    :param joint_limits: ``(v, a, j)`` per joint.
    :param positions: ``Q (N, n) -> (N, 3)`` control point positions (any one frame).
    :param dt: the command cycle (the window's sampling and its shortest length).
    :param check_window: ``(composite path, samples Q) -> bool``: the Cartesian box and the
        collision check of the window (``True``: fine).
    """
    if A.kind in ('gripper', 'blend') or B.kind in ('gripper', 'blend') or \
            A.duration <= 0.0 or B.duration <= 0.0:
        return None
    v, a, j = (np.asarray(x, dtype=float) for x in joint_limits)
    m = 1.0 + BLEND_MARGIN
    r = float(radius_m)
    for _ in range(BLEND_TRIES + 1):
        w = _window(A, B, r, positions, dt)
        if w is not None:
            t_leave, window = w
            path = CompositePath(A, B, t_leave, window)
            taus = np.linspace(0.0, window, max(16, int(window / (dt / 2.0)) + 1))
            q, qd, qdd, qddd = path.derivatives(taus)
            # a motion's own peaks reach its limits exactly (Ruckig's time-optimal profiles):
            # the window may not add to them
            fits = (np.all(np.abs(qd) <= v * m) and np.all(np.abs(qdd) <= a * m)
                    and np.all(np.abs(qddd) <= j * m))
            if fits and (check_window is None or check_window(path, q)):
                return _blend_motion(A, B, path, r, joint_limits)
        r *= 0.5
    return None


def _blend_motion(A, B, path, radius, joint_limits) -> Motion:
    T = path.T
    V = 1.0 / T
    # brake / resume start from these u limits, lowered until every joint fits
    u_limits = (V, V / 0.05, V / 0.05 / 0.05)
    return Motion('blend', Clock(T), path, T, u_limits, path.eval(0.0)[0], B.q_end.copy(),
                  None, B.tcp_end, cart_path=None, corrector=None,
                  joint_limits=(np.asarray(joint_limits[0], dtype=float),
                                np.asarray(joint_limits[1], dtype=float),
                                np.asarray(joint_limits[2], dtype=float)),
                  info={'blend_radius_m': radius, 't_leave_s': path.t_leave,
                        'window_s': path.window, 'saved_s': path.window})
