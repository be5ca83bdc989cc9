"""The settings of one robot: speeds, accel times, jerks, soft limits, frames and home (SI).

:class:`MotionSettings` is the one settings type: what the ACT set* operations configure and
what a plan is computed from.  It is frozen: the core's setters
(:class:`act_interface.core.settings.SettingsOps`) build a new value with
``dataclasses.replace`` and hand the value in force to the planner as it is.  Everything is
SI; speed ratios are fractions (0..1), percent exists only in the ACT operations.  The ACT
values a setter was given (for getters that read back exactly, spec sec. 9) are the core's
business and are kept beside this value, not in it; ``home`` is a field (SI, like the rest).
The checks of the values a motion type needs (ratio, accel time, positive speeds) and the
limits they give are here.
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

__all__ = ['SPEED_RATIOS', 'MotionSettings', 'check_vector']


def check_vector(name: str, v: npt.ArrayLike, n: int) -> FloatArray:
    """``v`` as a finite vector of ``n`` values (ActValueError otherwise)."""
    arr = np.asarray(v, dtype=float).reshape(-1)
    if arr.shape[0] != n:
        raise ActValueError(f'{name} has {arr.shape[0]} values; this robot has {n} axes')
    if not np.all(np.isfinite(arr)):
        raise ActValueError(f'{name} contains NaN or infinity: {arr.tolist()}')
    return arr


#: the speed ratio field of each motion family -> the words and the setter its messages name
SPEED_RATIOS = {'joint_speed_ratio': ('joint', 'setSpeedJoint'),
                'cart_speed_ratio': ('Cartesian', 'setSpeedCartesian')}


def _check_ratio(ratio: float, what: str, op: str) -> float:
    """The speed ratio (a fraction), checked: the one rule of a motion's speed ratio (a
    ratio of 0 is a state error: the motion waits for a setSpeed*, it is not a bad value)."""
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


def _frozen_array(values: npt.ArrayLike) -> FloatArray:
    """A read-only float copy of ``values`` (the settings are shared, never changed)."""
    arr = np.array(values, dtype=float)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class MotionSettings:
    """What the ACT set* operations configure, SI; replaced, never changed.

    Ratios are fractions (0..1; the ACT % / 100; 0 on start, which refuses motion).  Accel
    times are the time to reach the commanded speed from rest (the decel time is the same).
    ``joint_soft_limits`` and ``cart_soft_limits`` are the limits a plan keeps; for a motion
    that starts outside them (limit recovery, :meth:`recovering_from`) they are widened to the
    start and ``*_configured`` hold the limits as set, which the errors name.
    """

    joint_max_speed: FloatArray           # (n,) rad/s | m/s
    joint_speed_ratio: float              # 0..1
    joint_accel_time: float               # s
    joint_min_accel_time: float           # s
    joint_max_jerk: FloatArray            # (n,) rad/s^3 | m/s^3
    cart_max_speed: tuple[float, float]   # m/s, rad/s
    cart_speed_ratio: float               # 0..1
    cart_accel_time: float                # s
    cart_min_accel_time: float            # s
    cart_max_jerk: tuple[float, float]    # m/s^3, rad/s^3
    joint_soft_limits: FloatArray         # (n, 2) lower, upper
    cart_soft_limits: FloatArray          # (3, 2) x, y, z lower, upper (robot frame, m)
    home: FloatArray                      # (n,): the joints goHome moves to
    robot_in_base: FloatArray = field(default_factory=lambda: np.eye(4))   # the base offset
    tcp_in_flange: FloatArray = field(default_factory=lambda: np.eye(4))   # the control point
    joint_soft_limits_configured: FloatArray | None = None
    cart_soft_limits_configured: FloatArray | None = None

    def __post_init__(self) -> None:
        for name in ('joint_max_speed', 'joint_max_jerk', 'joint_soft_limits',
                     'cart_soft_limits', 'robot_in_base', 'tcp_in_flange', 'home',
                     'joint_soft_limits_configured', 'cart_soft_limits_configured'):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, _frozen_array(value))
        for name in ('cart_max_speed', 'cart_max_jerk'):
            trans, rot = getattr(self, name)
            object.__setattr__(self, name, (float(trans), float(rot)))

    @classmethod
    def from_config(cls, cfg: RobotConfig, joint_speed_ratio: float = 0.0,
                    cart_speed_ratio: float = 0.0) -> MotionSettings:
        """The settings of a freshly started robot (ratios 0 % as the spec says; tests and
        benchmarks pass others, fractions)."""
        min_acc = cfg.min_accel_time
        return cls(
            joint_max_speed=cfg.max_speeds,
            joint_speed_ratio=float(joint_speed_ratio),
            joint_accel_time=min_acc,
            joint_min_accel_time=min_acc,
            joint_max_jerk=cfg.max_jerks,
            cart_max_speed=cfg.max_speed_cartesian,
            cart_speed_ratio=float(cart_speed_ratio),
            cart_accel_time=float(cfg.min_accel_time_cartesian),
            cart_min_accel_time=float(cfg.min_accel_time_cartesian),
            cart_max_jerk=cfg.max_jerk_cartesian,
            joint_soft_limits=cfg.joint_soft_limits,
            cart_soft_limits=cfg.cart_soft_limits,
            home=cfg.home,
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

    def check_speed_ratio(self, field_name: str) -> float:
        """The speed ratio ``field_name`` (``joint_speed_ratio`` or ``cart_speed_ratio``),
        checked as a plan checks it (StatusError at 0 %): the core asks before it plans."""
        what, op = SPEED_RATIOS[field_name]
        return _check_ratio(getattr(self, field_name), what, op)

    def joint_limits(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each joint's own limits (velocity, acceleration, jerk), independent of the ratio."""
        v = np.asarray(self.joint_max_speed, dtype=float)
        return v, v / self.joint_min_accel_time, np.asarray(self.joint_max_jerk, dtype=float)

    def ptp_limits(self, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per-joint (velocity, acceleration, jerk) of a PTP motion: checked, ratio applied."""
        ratio = self.check_speed_ratio('joint_speed_ratio')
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
        ratio = self.check_speed_ratio('cart_speed_ratio')
        tau = _check_accel_time(self.cart_accel_time, self.cart_min_accel_time,
                                'Cartesian', 'setAccelTimeCartesian')
        vt, vr = (float(x) for x in self.cart_max_speed)
        jt, jr = (float(x) for x in self.cart_max_jerk)
        for name, x in (('translation speed', vt), ('rotation speed', vr),
                        ('translation jerk', jt), ('rotation jerk', jr)):
            if not math.isfinite(x) or x <= 0.0:
                raise ActValueError(f'Cartesian max {name} must be > 0 (got {x})')
        return vt * ratio, vr * ratio, tau, jt, jr
