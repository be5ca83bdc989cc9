"""The settings of the ACT core: one frozen value, and the set*/get* operations on it.

:class:`CoreSettings` holds everything the ACT set* operations configure (SI; speed ratios in
integer percent as the ACT gives them).  It is never changed in place: a setter validates (with
the pure functions of :mod:`act_interface.core.validation`), builds the new value with
``dataclasses.replace`` and swaps it in under the core's lock, so whoever reads
:attr:`SettingsOps.current` once holds a consistent set.  :meth:`CoreSettings.for_planner`
is the planner's view of it (:class:`~act_interface.motion.MotionSettings`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from act_interface.core.robot_units import RobotUnits
from act_interface.core.types import ACCEL_TIME_MAX_S, Answer, CartSpeed, Limit
from act_interface.core.validation import (
    hg_matrix_reasons,
    joint_vector_reasons,
    limit_reasons,
    positive_reasons,
    ratio_reasons,
)
from act_interface.errors import ActValueError, StatusError
from act_interface.motion import CartesianBox, JointLimits, MotionSettings

__all__ = ['CoreSettings', 'SettingsOps']


def _frozen_array(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class CoreSettings:
    """What the ACT set* operations configure (SI, ratios in %); replaced, never mutated."""

    max_speed_joint: np.ndarray        # (n,) rad/s | m/s
    min_accel_time_joint: float        # s
    accel_time_joint: float            # s
    speed_ratio_joint: int             # %
    max_speed_cart: tuple[float, float]  # m/s, rad/s
    min_accel_time_cart: float
    accel_time_cart: float
    speed_ratio_cart: int
    soft_limit_joint: np.ndarray       # (n, 2) lower, upper
    soft_limit_cart: np.ndarray        # (3, 2) x, y, z lower, upper (robot frame)
    robot_in_base: np.ndarray          # 4x4: the base offset
    tcp_in_flange: np.ndarray          # 4x4: the control point offset
    home: np.ndarray                   # (n,)

    def __post_init__(self):
        for name in ('max_speed_joint', 'soft_limit_joint', 'soft_limit_cart', 'robot_in_base',
                     'tcp_in_flange', 'home'):
            object.__setattr__(self, name, _frozen_array(getattr(self, name)))

    @classmethod
    def from_config(cls, cfg) -> CoreSettings:
        """The settings of a freshly started robot (ratios 0 % as the spec says)."""
        min_acc_joint = float(max(j.min_accel_time for j in cfg.joints))
        return cls(
            max_speed_joint=[j.max_speed for j in cfg.joints],
            min_accel_time_joint=min_acc_joint, accel_time_joint=min_acc_joint,
            speed_ratio_joint=0,
            max_speed_cart=tuple(float(v) for v in cfg.max_speed_cartesian),
            min_accel_time_cart=float(cfg.min_accel_time_cartesian),
            accel_time_cart=float(cfg.min_accel_time_cartesian), speed_ratio_cart=0,
            soft_limit_joint=[[j.soft_lower, j.soft_upper] for j in cfg.joints],
            soft_limit_cart=cfg.cartesian_soft_limits, robot_in_base=np.eye(4),
            tcp_in_flange=np.eye(4), home=cfg.home)

    def for_planner(self, cfg) -> MotionSettings:
        """The planner's settings (ratios as fractions, the config's jerks)."""
        return MotionSettings(
            joint_max_speed=self.max_speed_joint,
            joint_speed_ratio=self.speed_ratio_joint / 100.0,
            joint_accel_time=self.accel_time_joint,
            joint_min_accel_time=self.min_accel_time_joint,
            joint_max_jerk=np.array([j.max_jerk for j in cfg.joints]),
            cart_max_speed=self.max_speed_cart,
            cart_speed_ratio=self.speed_ratio_cart / 100.0,
            cart_accel_time=self.accel_time_cart,
            cart_min_accel_time=self.min_accel_time_cart,
            cart_max_jerk=tuple(cfg.max_jerk_cartesian),
            joint_soft_limits=self.soft_limit_joint,
            cart_soft_limits=self.soft_limit_cart,
            robot_in_base=self.robot_in_base,
            tcp_in_flange=self.tcp_in_flange)


class SettingsOps:
    """The settings operations of one robot (a component of the core).

    :param lock: the core's state lock (a setter swaps the value under it).
    :param measured_q: ``() -> q``: the measured joints (SI).
    :param measured_tcp: ``() -> 4x4``: the measured control point, offsets in force (SI).
    :param motions_pending: ``() -> bool``: a motion runs or is queued (call under the lock).
    :param fk: ``(q, robot_in_base, tcp_in_flange) -> 4x4``: the control point with given
        offsets (robot frame, SI), for the offsets' box check.
    """

    def __init__(self, cfg, ru: RobotUnits, spec, lock, measured_q, measured_tcp,
                 motions_pending, fk=None):
        self.cfg = cfg
        self.ru = ru
        self.spec = spec
        self.units = ru.units
        self.n = cfg.axis_num
        self._lock = lock
        self._measured_q = measured_q
        self._measured_tcp = measured_tcp
        self._motions_pending = motions_pending
        self._fk = fk
        self._current = CoreSettings.from_config(cfg)

    @property
    def current(self) -> CoreSettings:
        return self._current

    def _replace(self, **changes) -> None:
        with self._lock:
            self._current = dataclasses.replace(self._current, **changes)

    # ------------------------------------------------------------------ soft limits
    def op_getSoftLimitJoint(self) -> Answer:
        lim = self._current.soft_limit_joint
        return Answer(values={'soft_limit': [Limit(float(hi * s), float(lo * s))
                                             for (lo, hi), s in zip(lim, self.ru.scales)]})

    def op_setSoftLimitJoint(self, soft_limit) -> Answer:
        ru = self.ru
        if len(soft_limit) != self.n:
            raise ActValueError(f'soft_limit has {len(soft_limit)} entries; this robot has '
                                f'{self.n} axes ({", ".join(ru.names)}), one LimitValue each')
        reasons = []
        new = np.zeros((self.n, 2))
        for i, (lim, j) in enumerate(zip(soft_limit, self.cfg.joints)):
            s = ru.scales[i]
            reasons += limit_reasons(f'soft_limit[{i}] ({ru.names[i]})', lim.lower, lim.upper,
                                     j.hard_lower * s, j.hard_upper * s, ru.unit_names[i])
            new[i] = (lim.lower / s, lim.upper / s)
        q = self._measured_q()
        i = JointLimits(new).first_outside(q)
        if i is not None and not reasons:
            s_, (lo, hi) = ru.scales[i], new[i]
            reasons.append(f'joint {ru.names[i]} is at {q[i] * s_:.6g} {ru.unit_names[i]} now, '
                           f'outside the new soft limit {lo * s_:.6g} .. {hi * s_:.6g}; move '
                           f'it inside first')
        if reasons:
            raise ActValueError('; '.join(reasons))
        self._replace(soft_limit_joint=new)
        return Answer('joint soft limits set')

    def op_getSoftLimitCartesian(self) -> Answer:
        L = self.units.length
        lim = self._current.soft_limit_cart
        return Answer(values={f'{a}_limit': Limit(float(hi * L), float(lo * L))
                              for a, (lo, hi) in zip('xyz', lim)})

    def op_setSoftLimitCartesian(self, x_limit, y_limit, z_limit) -> Answer:
        L = self.units.length
        reasons = []
        new = np.zeros((3, 2))
        for k, (axis, lim) in enumerate(zip('xyz', (x_limit, y_limit, z_limit))):
            reasons += limit_reasons(f'{axis}_limit', lim.lower, lim.upper,
                                     unit=self.units.length_name)
            new[k] = (lim.lower / L, lim.upper / L)
        if not reasons and self.spec.has_cartesian:
            reasons = self._outside_box(self._measured_tcp(), new, 'now, outside the new limit')
        if reasons:
            raise ActValueError('; '.join(reasons))
        self._replace(soft_limit_cart=new)
        return Answer('Cartesian soft limits set')

    # ------------------------------------------------------------------ offsets
    def op_getBaseOffset(self) -> Answer:
        return Answer(values={'offset': self.units.hg_from_si(self._current.robot_in_base)})

    def op_setBaseOffset(self, offset) -> Answer:
        return self._set_offset('robot_in_base', offset, 'base offset')

    def op_setControlPointOffset(self, offset) -> Answer:
        return self._set_offset('tcp_in_flange', offset, 'control point offset')

    def _set_offset(self, field: str, offset, what: str) -> Answer:
        reasons = hg_matrix_reasons('offset', offset)
        if reasons:
            raise ActValueError('; '.join(reasons))
        T = self.units.hg_to_si(offset)
        with self._lock:
            if self._motions_pending():
                raise StatusError(f'the {what} cannot change while motions are running or queued '
                                  f'(wait until getState shows no MOVING bit, or stop)')
            cur = self._current
            if self.spec.has_cartesian and self._fk is not None:
                # spec sec. 8: refused when the standing arm would be outside the box
                frames = {'robot_in_base': cur.robot_in_base, 'tcp_in_flange': cur.tcp_in_flange,
                          field: T}
                tcp = self._fk(self._measured_q(), frames['robot_in_base'],
                               frames['tcp_in_flange'])
                reasons = self._outside_box(tcp, cur.soft_limit_cart,
                                            f'with this {what}, outside the Cartesian soft limit')
                if reasons:
                    raise ActValueError('; '.join(reasons) + ' (see setSoftLimitCartesian)')
            self._replace(**{field: T})
        return Answer(f'{what} set')

    def _outside_box(self, tcp, box_si, how: str) -> list[str]:
        """A reason per axis on which the control point ``tcp`` (4x4, SI) is outside the box
        (the one message form of setSoftLimitCartesian, setBaseOffset and
        setControlPointOffset)."""
        L, unit = self.units.length, self.units.length_name
        p = np.asarray(tcp, dtype=float)[:3, 3] * L
        box = CartesianBox(np.asarray(box_si) * L)
        return [f'the control point is at {"xyz"[k]} = {p[k]:.6g} {unit} {how} '
                f'{box.lower[k]:.6g} .. {box.upper[k]:.6g} {unit}; move it inside first'
                for k in box.outside(p)]

    # ------------------------------------------------------------------ speeds
    def op_getMaxSpeedCartesian(self) -> Answer:
        v, w = self._current.max_speed_cart
        return Answer(values={'speed': CartSpeed(v * self.units.length, w * self.units.angle)})

    def op_setMaxSpeedCartesian(self, speed) -> Answer:
        L, A = self.units.length, self.units.angle
        vmax, wmax = self.cfg.max_speed_cartesian
        reasons = positive_reasons('speed.translation', speed.translation,
                                   f'{self.units.length_name}/s', upper=vmax * L)
        reasons += positive_reasons('speed.rotation', speed.rotation,
                                    f'{self.units.angle_name}/s', upper=wmax * A)
        if reasons:
            raise ActValueError('; '.join(reasons) + ' (the upper bounds are the model values)')
        self._replace(max_speed_cart=(speed.translation / L, speed.rotation / A))
        return Answer('maximum Cartesian speed set')

    def op_getMaxSpeedJoint(self) -> Answer:
        return Answer(values={'speed': self.ru.joints_from_si(self._current.max_speed_joint)})

    def op_setMaxSpeedJoint(self, speed) -> Answer:
        ru = self.ru
        if len(speed) != self.n:
            raise ActValueError(f'speed has {len(speed)} values; this robot has {self.n} axes')
        reasons = []
        model = [j.max_speed * s for j, s in zip(self.cfg.joints, ru.scales)]
        for i, v in enumerate(speed):
            reasons += positive_reasons(f'speed[{i}] ({ru.names[i]})', v,
                                        f'{ru.unit_names[i]}/s', upper=model[i])
        if reasons:
            raise ActValueError('; '.join(reasons) + ' (the upper bounds are the model values)')
        self._replace(max_speed_joint=ru.joints_to_si(speed))
        return Answer('maximum joint speeds set')

    def op_setSpeedCartesian(self, spd_ratio) -> Answer:
        return self._set_ratio('speed_ratio_cart', spd_ratio, 'Cartesian')

    def op_setSpeedJoint(self, spd_ratio) -> Answer:
        return self._set_ratio('speed_ratio_joint', spd_ratio, 'joint')

    def _set_ratio(self, field: str, spd_ratio, what: str) -> Answer:
        reasons = ratio_reasons('spd_ratio', spd_ratio)
        if reasons:
            raise ActValueError(reasons[0])
        self._replace(**{field: int(spd_ratio)})
        return Answer(f'{what} speed ratio {spd_ratio} %')

    # ------------------------------------------------------------------ accel times
    def op_getMinAccelTimeCartesian(self) -> Answer:
        return Answer(values={'acl_time': self._current.min_accel_time_cart})

    def op_getMinAccelTimeJoint(self) -> Answer:
        return Answer(values={'acl_time': self._current.min_accel_time_joint})

    def op_setMinAccelTimeCartesian(self, acl_time) -> Answer:
        return self._set_min_accel('cart', acl_time, self.cfg.min_accel_time_cartesian)

    def op_setMinAccelTimeJoint(self, acl_time) -> Answer:
        return self._set_min_accel('joint', acl_time, self.cfg.min_accel_time)

    def _set_min_accel(self, which: str, acl_time, model_min: float) -> Answer:
        reasons = positive_reasons('acl_time', acl_time, 's', lower=model_min,
                                   upper=ACCEL_TIME_MAX_S)
        if reasons:
            raise ActValueError('; '.join(reasons) + f' (the model minimum is {model_min:g} s)')
        comment = f'minimum {which} accel time set'
        with self._lock:
            changes = {f'min_accel_time_{which}': float(acl_time)}
            if getattr(self._current, f'accel_time_{which}') < acl_time:
                changes[f'accel_time_{which}'] = float(acl_time)
                comment += f'; the accel time was raised to {acl_time:g} s'
            self._replace(**changes)
        return Answer(comment)

    def op_setAccelTimeCartesian(self, acl_time) -> Answer:
        return self._set_accel('cart', acl_time, 'setMinAccelTimeCartesian')

    def op_setAccelTimeJoint(self, acl_time) -> Answer:
        return self._set_accel('joint', acl_time, 'setMinAccelTimeJoint')

    def _set_accel(self, which: str, acl_time, min_op: str) -> Answer:
        lo = getattr(self._current, f'min_accel_time_{which}')
        reasons = positive_reasons('acl_time', acl_time, 's', lower=lo, upper=ACCEL_TIME_MAX_S)
        if reasons:
            raise ActValueError('; '.join(reasons) + f' (the minimum is set by {min_op})')
        self._replace(**{f'accel_time_{which}': float(acl_time)})
        return Answer(f'{which} accel time set')

    # ------------------------------------------------------------------ home
    def op_setHome(self, joint_point) -> Answer:
        ru = self.ru
        lim = ru.limits_to_act(self._current.soft_limit_joint)
        reasons = joint_vector_reasons('joint_point', joint_point, ru.names, ru.unit_names,
                                       limits=lim)
        if reasons:
            raise ActValueError('; '.join(reasons))
        self._replace(home=ru.joints_to_si(joint_point))
        return Answer('home set')

    def op_getHome(self) -> Answer:
        return Answer(values={'joint_point': self.ru.joints_from_si(self._current.home)})
