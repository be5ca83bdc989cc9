"""A planned motion: a geometric path ``u in [0, 1] -> q`` plus a time law ``t -> u``.

So the executor can pause and stop *along the path* (brake the time law, keep the path) and
resume the same path to the same target (:meth:`Motion.plan_brake`, :meth:`Motion.plan_resume`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, cast

import numpy as np

from act_interface.geometry import FloatArray
from act_interface.motion.timing import trajectory
from act_interface.motion.timing.pathlaw import ENDS_FIRST, brake_path_law, path_time_law
from act_interface.motion.timing.smoothed import SmoothedLaw
from act_interface.motion.timing.timelaw import ProfileClock, TimeLaw, fit_to_joints

if TYPE_CHECKING:
    from act_interface.motion.arm import JointPath, JointRates
    from act_interface.motion.path import ArcPath, LinePath

__all__ = ['GripperPath', 'Motion', 'MotionLaw', 'MotionPath', 'null_motion']


class MotionLaw(Protocol):
    """A time law ``t -> (u, du/dt, d2u/dt2)`` (TimeLaw, SmoothedLaw, the blend's Clock)."""

    @property
    def duration(self) -> float: ...

    def at(self, t: float) -> tuple[float, float, float]: ...


class MotionPath(Protocol):
    """``u -> (q, dq/du, d2q/du2)``: a joint path, or the gripper's (floats)."""

    def eval(self, u: float) -> tuple[Any, Any, Any]: ...


class GripperPath:
    """The gripper axis on a line ``g(u) = g0 + u (g1 - g0)`` (m)."""

    def __init__(self, g0: float, g1: float):
        self.g0 = float(g0)
        self.g1 = float(g1)
        self.dg = self.g1 - self.g0

    def eval(self, u: float) -> tuple[float, float, float]:
        return self.g0 + u * self.dg, self.dg, 0.0


@dataclass(frozen=True)
class Motion:
    """A planned, checked motion (treat as immutable).

    :ivar kind: ``'ptp' | 'linear' | 'circular' | 'gripper'``.
    :ivar law: time law of the path parameter ``u`` (0 -> 1).
    :ivar path: ``u -> (q, dq/du, d2q/du2)`` (arm) or gripper position.
    :ivar u_limits: (velocity, acceleration, jerk) limits of ``u`` the law was planned with
        (the executor brakes and resumes with them).
    :ivar cart_path: the Cartesian path (linear / circular) or ``None``.
    :ivar corrector: ``(q, u) -> q`` one Gauss-Newton step onto the Cartesian path, or None.
    :ivar info: planning figures (samples, slowdown factor, ...).
    """

    kind: str
    law: MotionLaw
    path: MotionPath
    duration: float
    u_limits: tuple[float, float, float]
    q_start: np.ndarray | None
    q_end: np.ndarray | None
    tcp_start: np.ndarray | None = None
    tcp_end: np.ndarray | None = None
    gripper_start: float | None = None
    gripper_end: float | None = None
    cart_path: LinePath | ArcPath | None = None
    corrector: Callable[[FloatArray, float], FloatArray] | None = None
    info: dict[str, Any] = field(default_factory=dict)
    #: each joint's own (v, a, j) limits, for Cartesian motions whose brake / resume profiles
    #: must be checked against them (None: the u limits already bound every joint exactly)
    joint_limits: JointRates | None = None

    def plan_brake(self, u: float, ud: float, udd: float) -> trajectory.Profile:
        """A 1-D brake of ``u`` from ``(u, ud, udd)`` to rest, within every joint's limits.

        The ``u`` limits of the motion bound the joints on its own time law; a brake (or a
        resume) puts decelerations where the law had none, so for Cartesian paths the profile
        is checked and its acceleration / jerk lowered until no joint exceeds its limit (a
        brake cannot lower the speed it starts from).
        """
        return self._within_joint_limits(
            lambda V, A, J: trajectory.plan_brake(u, ud, udd, V, A, J), lower_v=False)

    def plan_resume(self, u: float, ud: float = 0.0, udd: float = 0.0) -> ProfileClock:
        """A 1-D profile of ``u`` from ``(u, ud, udd)`` to rest at ``u = 1`` (the same path to
        the same target), within every joint's limits (see :meth:`plan_brake`)."""
        return self._within_joint_limits(
            lambda V, A, J: trajectory.plan_position(u, 1.0, V, A, J, ud, udd), lower_v=True)

    def brake_law(self, law: MotionLaw, t: float) -> MotionLaw | None:
        """The time law from the state of ``law`` at its time ``t`` to rest on the path (pause,
        stop), or ``None`` when the motion's own deceleration ends it at its target first.

        A joint-limited path law brakes by its own constraints (:func:`~act_interface.motion.
        pathlaw.brake_path_law`); any other law, or when that finds no checked stop, by a 1-D
        Ruckig brake (:meth:`plan_brake`).
        """
        if isinstance(law, SmoothedLaw) and self.joint_limits is not None:
            brake = brake_path_law(law, t, cast('JointPath', self.path), self.joint_limits,
                                   self.u_limits)
            if brake is ENDS_FIRST:
                return None
            if isinstance(brake, SmoothedLaw):
                return brake
        u, ud, udd = law.at(t)
        prof = self.plan_brake(u, ud, udd)
        if float(prof.target[0]) >= 1.0 - 1e-9:
            return None
        return TimeLaw(prof)

    def resume_law(self, law: MotionLaw | None, t: float, u_held: float) -> MotionLaw:
        """The time law that continues the motion to its target: from rest at ``u_held``
        (``law`` is ``None``) or from the state of a braking ``law`` at ``t``.  A motion on a
        joint-limited path law resumes on a new one from rest; else a 1-D Ruckig profile
        (:meth:`plan_resume`)."""
        if law is None:
            u, ud, udd = min(u_held, 1.0), 0.0, 0.0
            if (self.info.get('time_law') == 'path' and self.joint_limits is not None
                    and u < 1.0 - 1e-6):
                return path_time_law(cast('JointPath', self.path), self.u_limits,
                                     self.joint_limits, u)[0]
        else:
            u, ud, udd = law.at(t)
        if u >= 1.0 - 1e-12:
            u = 1.0
        return TimeLaw(self.plan_resume(u, max(ud, 0.0), udd))

    def _within_joint_limits(self, make, lower_v: bool) -> trajectory.Profile:
        if self.joint_limits is None or not hasattr(self.path, 'eval_many'):
            return make(*self.u_limits)  # PTP / gripper: the u limits bound every axis exactly
        return fit_to_joints(make, cast('JointPath', self.path), self.joint_limits, *self.u_limits,
                             lower_v=lower_v, check_last=False)[0]

    def joints_at(self, u: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint position and its first two derivatives in ``u`` (corrected if Cartesian)."""
        q, dq, ddq = self.path.eval(u)
        if self.corrector is not None:
            q = self.corrector(q, u)
        return q, dq, ddq


def null_motion(kind: str, q0: FloatArray, tcp0: FloatArray | None,
                path: MotionPath) -> Motion:
    """An arm motion of zero length and duration (the target is where it starts)."""
    prof = trajectory.plan_position(0.0, 0.0, 1.0, 1.0, 1.0)
    return Motion(kind, TimeLaw(prof), path, 0.0, (1.0, 1.0, 1.0), q0.copy(), q0.copy(),
                  tcp0, tcp0, info={'null': True})
