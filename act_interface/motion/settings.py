"""The planner's settings: speeds, accel times, jerks, soft limits and frames of one plan (SI).

:class:`MotionSettings` is what a plan is computed from.  The core builds one from its frozen
settings for every motion (:meth:`act_interface.core.settings.CoreSettings.for_planner`);
tests and benchmarks start from :meth:`MotionSettings.from_config`.  The checks of the values
a motion type needs (ratio, accel time, positive speeds) and the limits they give are here.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from act_interface.errors import ActValueError, StatusError
from act_interface.geometry import FloatArray
from act_interface.motion.limits import CartesianBox, JointLimits
from act_interface.robot import RobotConfig
from act_interface.units import MM_PER_M

__all__ = ['MotionSettings', 'check_vector']


def check_vector(name: str, v: npt.ArrayLike, n: int) -> FloatArray:
    """``v`` as a finite vector of ``n`` values (ActValueError otherwise)."""
    arr = np.asarray(v, dtype=float).reshape(-1)
    if arr.shape[0] != n:
        raise ActValueError(f'{name} has {arr.shape[0]} values; this robot has {n} axes')
    if not np.all(np.isfinite(arr)):
        raise ActValueError(f'{name} contains NaN or infinity: {arr.tolist()}')
    return arr


def _check_ratio(ratio: float, what: str, op: str) -> float:
    if not math.isfinite(ratio):
        raise ActValueError(f'{what} speed ratio is {ratio} (must be 1 .. 100 %, see {op})')
    if ratio > 1.0 + 1e-12 or ratio < 0.0:
        raise ActValueError(f'{what} speed ratio {ratio * 100:.4g} % is outside 0 .. 100 % '
                            f'(see {op})')
    if ratio <= 0.0:
        raise StatusError(f'{what} speed ratio is 0 %: set it with {op} before moving')
    return ratio


def _check_accel_time(t: float, t_min: float, what: str, op: str) -> float:
    if not math.isfinite(t) or t <= 0.0:
        raise ActValueError(f'{what} accel time {t} s must be a positive number (see {op})')
    if t < t_min - 1e-12:
        raise ActValueError(f'{what} accel time {t:.4g} s is below the minimum '
                            f'{t_min:.4g} s (see {op} / its setMinAccelTime)')
    return t


@dataclass
class MotionSettings:
    """What the ACT set* operations configure, SI.

    Ratios are fractions (0..1; the ACT % / 100).  Accel times are the time to reach the
    commanded speed from rest (the decel time is the same).  ``joint_soft_limits`` and
    ``cart_soft_limits`` are the limits a plan keeps; for a motion that starts outside them
    (limit recovery, :meth:`recovering_from`) they are widened to the start and
    ``*_configured`` hold the limits as set, which the errors name.
    """

    joint_max_speed: np.ndarray
    joint_speed_ratio: float
    joint_accel_time: float
    joint_min_accel_time: float
    joint_max_jerk: np.ndarray
    cart_max_speed: tuple[float, float]
    cart_speed_ratio: float
    cart_accel_time: float
    cart_min_accel_time: float
    cart_max_jerk: tuple[float, float]
    joint_soft_limits: np.ndarray
    cart_soft_limits: np.ndarray
    robot_in_base: np.ndarray = field(default_factory=lambda: np.eye(4))
    tcp_in_flange: np.ndarray = field(default_factory=lambda: np.eye(4))
    joint_soft_limits_configured: np.ndarray | None = None
    cart_soft_limits_configured: np.ndarray | None = None

    @classmethod
    def from_config(cls, cfg: RobotConfig, joint_speed_ratio: float = 0.0,
                    cart_speed_ratio: float = 0.0) -> MotionSettings:
        """The settings of a freshly started robot (ratios 0 % as the spec says)."""
        min_acc = float(max(j.min_accel_time for j in cfg.joints))
        return cls(
            joint_max_speed=np.array([j.max_speed for j in cfg.joints], dtype=float),
            joint_speed_ratio=float(joint_speed_ratio),
            joint_accel_time=min_acc,
            joint_min_accel_time=min_acc,
            joint_max_jerk=np.array([j.max_jerk for j in cfg.joints], dtype=float),
            cart_max_speed=(float(cfg.max_speed_cartesian[0]), float(cfg.max_speed_cartesian[1])),
            cart_speed_ratio=float(cart_speed_ratio),
            cart_accel_time=float(cfg.min_accel_time_cartesian),
            cart_min_accel_time=float(cfg.min_accel_time_cartesian),
            cart_max_jerk=(float(cfg.max_jerk_cartesian[0]), float(cfg.max_jerk_cartesian[1])),
            joint_soft_limits=np.array([[j.soft_lower, j.soft_upper] for j in cfg.joints],
                                       dtype=float),
            cart_soft_limits=np.array(cfg.cartesian_soft_limits, dtype=float).copy(),
        )

    # ---- soft limits (the checks themselves: motion/limits.py)
    def soft_joint_limits(self, joints: JointLimits) -> JointLimits:
        """The joint soft limits a plan keeps, with the names and units of ``joints``."""
        return joints.with_array(self.joint_soft_limits, self.joint_soft_limits_configured)

    def cartesian_box(self, length: float = MM_PER_M, unit: str = 'mm') -> CartesianBox:
        """The Cartesian box a plan keeps (robot frame, SI), its errors in ``unit``."""
        return CartesianBox(self.cart_soft_limits, length, unit,
                            self.cart_soft_limits_configured)

    def recovering_from(self, q_start: FloatArray,
                        tcp_start_in_robot: FloatArray | None = None) -> MotionSettings:
        """The settings of a motion that starts at ``q_start`` (control point at
        ``tcp_start_in_robot``, a 4x4 or ``None`` for robots without one): these, with every
        soft limit the start lies outside widened to the start (shared spec section 9: no
        sample of the path may be further outside than its start).  ``self`` when inside."""
        joints = JointLimits(self.joint_soft_limits).recovering_from(q_start)
        box = CartesianBox(self.cart_soft_limits)
        if tcp_start_in_robot is not None:
            box = box.recovering_from(np.asarray(tcp_start_in_robot)[:3, 3])
        if joints.configured is None and box.configured is None:
            return self
        changes: dict[str, Any] = {}
        if joints.configured is not None:
            changes.update(joint_soft_limits=joints.array,
                           joint_soft_limits_configured=joints.configured)
        if box.configured is not None:
            changes.update(cart_soft_limits=box.array, cart_soft_limits_configured=box.configured)
        return dataclasses.replace(self, **changes)

    def joint_limits(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each joint's own limits (velocity, acceleration, jerk), independent of the ratio."""
        v = np.asarray(self.joint_max_speed, dtype=float)
        return v, v / self.joint_min_accel_time, np.asarray(self.joint_max_jerk, dtype=float)

    def ptp_limits(self, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per-joint (velocity, acceleration, jerk) of a PTP motion: checked, ratio applied."""
        ratio = _check_ratio(self.joint_speed_ratio, 'joint', 'setSpeedJoint')
        tau = _check_accel_time(self.joint_accel_time, self.joint_min_accel_time,
                                'joint', 'setAccelTimeJoint')
        vmax = check_vector('joint max speed', self.joint_max_speed, n)
        if np.any(vmax <= 0.0):
            raise ActValueError(f'joint max speeds must be > 0 (got {vmax.tolist()})')
        jerk = check_vector('joint max jerk', self.joint_max_jerk, n)
        v = vmax * ratio
        return v, v / tau, jerk

    def cartesian_limits(self) -> tuple[float, float, float, float, float]:
        """``(v_trans, v_rot, accel_time, jerk_trans, jerk_rot)`` of a Cartesian motion:
        checked, ratio applied."""
        ratio = _check_ratio(self.cart_speed_ratio, 'Cartesian', 'setSpeedCartesian')
        tau = _check_accel_time(self.cart_accel_time, self.cart_min_accel_time,
                                'Cartesian', 'setAccelTimeCartesian')
        vt, vr = (float(x) for x in self.cart_max_speed)
        jt, jr = (float(x) for x in self.cart_max_jerk)
        for name, x in (('translation speed', vt), ('rotation speed', vr),
                        ('translation jerk', jt), ('rotation jerk', jr)):
            if not math.isfinite(x) or x <= 0.0:
                raise ActValueError(f'Cartesian max {name} must be > 0 (got {x})')
        return vt * ratio, vr * ratio, tau, jt, jr
