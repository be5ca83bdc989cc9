"""The set* and get* operations of the ACT core on the one settings value.

The settings in force are one frozen :class:`~act_interface.motion.MotionSettings` (SI, speed
ratios as fractions), handed to the planner as they are.  It is never changed in place: a
setter validates (with the pure functions of :mod:`act_interface.core.validation`), builds the
new value with ``dataclasses.replace`` and swaps it in under the core's lock, so whoever reads
:attr:`SettingsOps.current` once holds a consistent set.  Percent exists only here, in the
operations' arguments and answers (and :meth:`SettingsOps.speed_ratio_pct` for the status).

Getters return exactly the ACT values their setters were given (spec sec. 9: getHome after
setHome([30, ...]) reads 30.0, not the 29.999999999999996 of a round trip through radians):
each setter keeps the values as given beside the settings, in :class:`SettingsOps` (ACT
units are this layer's business, not the planner's); until a setter runs, a getter converts
the SI value (in mm and deg rounded to 12 significant digits, which gives back the figures of
the YAML).
"""

from __future__ import annotations

import dataclasses
import threading
from collections.abc import Callable, Mapping, Sequence
from typing import Any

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
from act_interface.geometry import FloatArray
from act_interface.motion import CartesianBox, JointLimits, MotionSettings
from act_interface.robot import KindSpec, RobotConfig

__all__ = ['SettingsOps']

#: percent per unit of ratio: the ACT's spd_ratio is in %, the settings hold fractions
_PERCENT = 100.0


class SettingsOps:
    """The settings operations of one robot (a component of the core).

    :param lock: the core's state lock (a setter swaps the value under it).
    :param measured_q: ``() -> q``: the measured joints (SI).
    :param measured_tcp: ``() -> 4x4``: the measured control point, offsets in force (SI).
    :param motions_pending: ``() -> bool``: a motion runs or is queued (call under the lock).
    :param fk: ``(q, robot_in_base, tcp_in_flange) -> 4x4``: the control point with given
        offsets (robot frame, SI), for the offsets' box check.
    """

    def __init__(self, cfg: RobotConfig, robot_units: RobotUnits, spec: KindSpec,
                 lock: threading.RLock,
                 measured_q: Callable[[], FloatArray], measured_tcp: Callable[[], FloatArray],
                 motions_pending: Callable[[], int],
                 fk: Callable[[FloatArray, FloatArray, FloatArray], FloatArray] | None = None
                 ) -> None:
        self.cfg = cfg
        self.robot_units = robot_units
        self.spec = spec
        self.units = robot_units.units
        self.n = cfg.axis_num
        self._lock = lock
        self._measured_q = measured_q
        self._measured_tcp = measured_tcp
        self._motions_pending = motions_pending
        self._fk = fk
        self._current = MotionSettings.from_config(cfg)
        #: the ACT values the setters were given, by getter: ``'home'``, ``'soft_limit'``,
        #: ``'cart_limit'``, ``'offset'``, ``'max_speed_joint'``, ``'max_speed_cart'``
        #: (plain floats and tuples; a new dict per change, swapped with the settings)
        self._given_values: Mapping[str, Any] = {}

    @property
    def current(self) -> MotionSettings:
        """The settings in force (a frozen value: read it once for a consistent set)."""
        return self._current

    def speed_ratio_pct(self, which: str) -> int:
        """The ``'joint'`` or ``'cart'`` speed ratio in force, in % as setSpeed* took it."""
        return int(round(getattr(self._current, f'{which}_speed_ratio') * _PERCENT))

    def _replace(self, given: dict | None = None, **changes: Any) -> None:
        """Swap in the settings with ``changes`` (SI) and ``given`` (the ACT values as the
        setter got them, by getter)."""
        with self._lock:
            if given:
                self._given_values = {**self._given_values, **given}
            self._current = dataclasses.replace(self._current, **changes)

    def _from_config(self, value: float) -> float:
        """An ACT value converted from the config's SI value: in mm and deg as the YAML wrote
        it (12 significant digits: the conversion's rounding goes, the figure stays); in SI
        as it is."""
        return float(f'{float(value):.12g}') if self.units.mode == 'mm_deg' else float(value)

    def _given(self, key: str):
        """The ACT values a setter was given for getter ``key`` (``None``: never set)."""
        return self._given_values.get(key)

    # ------------------------------------------------------------------ soft limits
    def op_getSoftLimitJoint(self) -> Answer:
        pairs = self._given('soft_limit')
        if pairs is None:
            pairs = [(self._from_config(hi * s), self._from_config(lo * s))
                     for (lo, hi), s in zip(self._current.joint_soft_limits,
                                            self.robot_units.scales)]
        return Answer(values={'soft_limit': [Limit(hi, lo) for hi, lo in pairs]})

    def op_setSoftLimitJoint(self, soft_limit: Sequence[Limit]) -> Answer:
        axes = self.robot_units
        if len(soft_limit) != self.n:
            raise ActValueError(f'soft_limit has {len(soft_limit)} entries; this robot has '
                                f'{self.n} axes ({", ".join(axes.names)}), one LimitValue each')
        reasons = []
        new = np.zeros((self.n, 2))
        for i, (lim, j) in enumerate(zip(soft_limit, self.cfg.joints)):
            s = axes.scales[i]
            reasons += limit_reasons(f'soft_limit[{i}] ({axes.names[i]})', lim.lower, lim.upper,
                                     j.hard_lower * s, j.hard_upper * s, axes.unit_names[i])
            new[i] = (lim.lower / s, lim.upper / s)
        q = self._measured_q()
        outside = JointLimits(new).first_outside(q)
        if outside is not None and not reasons:
            i = outside
            s_, (lo, hi) = axes.scales[i], new[i]
            reasons.append(f'joint {axes.names[i]} is at {q[i] * s_:.6g} {axes.unit_names[i]} now, '
                           f'outside the new soft limit {lo * s_:.6g} .. {hi * s_:.6g}; move '
                           f'it inside first')
        if reasons:
            raise ActValueError('; '.join(reasons))
        self._replace(joint_soft_limits=new,
                      given={'soft_limit': [(float(lim.upper), float(lim.lower))
                                            for lim in soft_limit]})
        return Answer('joint soft limits set')

    def op_getSoftLimitCartesian(self) -> Answer:
        pairs = self._given('cart_limit')
        if pairs is None:
            L = self.units.length
            pairs = [(self._from_config(hi * L), self._from_config(lo * L))
                     for lo, hi in self._current.cart_soft_limits]
        return Answer(values={f'{a}_limit': Limit(hi, lo) for a, (hi, lo) in zip('xyz', pairs)})

    def op_setSoftLimitCartesian(self, x_limit: Limit, y_limit: Limit, z_limit: Limit) -> Answer:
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
        self._replace(cart_soft_limits=new,
                      given={'cart_limit': [(float(lim.upper), float(lim.lower))
                                            for lim in (x_limit, y_limit, z_limit)]})
        return Answer('Cartesian soft limits set')

    # ------------------------------------------------------------------ offsets
    def op_getBaseOffset(self) -> Answer:
        given = self._given('offset')
        return Answer(values={'offset': list(given) if given is not None else
                              self.units.hg_from_si(self._current.robot_in_base)})

    def op_setBaseOffset(self, offset: Sequence[float]) -> Answer:
        return self._set_offset('robot_in_base', offset, 'base offset')

    def op_setControlPointOffset(self, offset: Sequence[float]) -> Answer:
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
                reasons = self._outside_box(tcp, cur.cart_soft_limits,
                                            f'with this {what}, outside the Cartesian soft limit')
                if reasons:
                    raise ActValueError('; '.join(reasons) + ' (see setSoftLimitCartesian)')
            given = {'offset': [float(v) for v in offset]} if field == 'robot_in_base' else None
            self._replace(given, **{field: T})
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
        given = self._given('max_speed_cart')
        if given is None:
            v, w = self._current.cart_max_speed
            given = (self._from_config(v * self.units.length),
                     self._from_config(w * self.units.angle))
        return Answer(values={'speed': CartSpeed(*given)})

    def op_setMaxSpeedCartesian(self, speed: CartSpeed) -> Answer:
        L, A = self.units.length, self.units.angle
        vmax, wmax = self.cfg.max_speed_cartesian
        reasons = positive_reasons('speed.translation', speed.translation,
                                   f'{self.units.length_name}/s', upper=vmax * L)
        reasons += positive_reasons('speed.rotation', speed.rotation,
                                    f'{self.units.angle_name}/s', upper=wmax * A)
        if reasons:
            raise ActValueError('; '.join(reasons) + ' (the upper bounds are the model values)')
        self._replace(cart_max_speed=(speed.translation / L, speed.rotation / A),
                      given={'max_speed_cart': (float(speed.translation),
                                                float(speed.rotation))})
        return Answer('maximum Cartesian speed set')

    def op_getMaxSpeedJoint(self) -> Answer:
        given = self._given('max_speed_joint')
        return Answer(values={'speed': list(given) if given is not None else [
            self._from_config(v)
            for v in self.robot_units.joints_from_si(self._current.joint_max_speed)]})

    def op_setMaxSpeedJoint(self, speed: Sequence[float]) -> Answer:
        axes = self.robot_units
        if len(speed) != self.n:
            raise ActValueError(f'speed has {len(speed)} values; this robot has {self.n} axes')
        reasons = []
        model = [j.max_speed * s for j, s in zip(self.cfg.joints, axes.scales)]
        for i, v in enumerate(speed):
            reasons += positive_reasons(f'speed[{i}] ({axes.names[i]})', v,
                                        f'{axes.unit_names[i]}/s', upper=model[i])
        if reasons:
            raise ActValueError('; '.join(reasons) + ' (the upper bounds are the model values)')
        self._replace(joint_max_speed=axes.joints_to_si(speed),
                      given={'max_speed_joint': [float(v) for v in speed]})
        return Answer('maximum joint speeds set')

    def op_setSpeedCartesian(self, spd_ratio: int) -> Answer:
        return self._set_ratio('cart_speed_ratio', spd_ratio, 'Cartesian')

    def op_setSpeedJoint(self, spd_ratio: int) -> Answer:
        return self._set_ratio('joint_speed_ratio', spd_ratio, 'joint')

    def _set_ratio(self, field: str, spd_ratio, what: str) -> Answer:
        reasons = ratio_reasons('spd_ratio', spd_ratio)
        if reasons:
            raise ActValueError(reasons[0])
        change: dict[str, Any] = {field: int(spd_ratio) / _PERCENT}
        self._replace(**change)
        return Answer(f'{what} speed ratio {spd_ratio} %')

    # ------------------------------------------------------------------ accel times
    def op_getMinAccelTimeCartesian(self) -> Answer:
        return Answer(values={'acl_time': self._current.cart_min_accel_time})

    def op_getMinAccelTimeJoint(self) -> Answer:
        return Answer(values={'acl_time': self._current.joint_min_accel_time})

    def op_setMinAccelTimeCartesian(self, acl_time: float) -> Answer:
        return self._set_min_accel('cart', acl_time, self.cfg.min_accel_time_cartesian)

    def op_setMinAccelTimeJoint(self, acl_time: float) -> Answer:
        return self._set_min_accel('joint', acl_time, self.cfg.min_accel_time)

    def _set_min_accel(self, which: str, acl_time, model_min: float) -> Answer:
        reasons = positive_reasons('acl_time', acl_time, 's', lower=model_min,
                                   upper=ACCEL_TIME_MAX_S)
        if reasons:
            raise ActValueError('; '.join(reasons) + f' (the model minimum is {model_min:g} s)')
        comment = f'minimum {which} accel time set'
        with self._lock:
            changes: dict[str, Any] = {f'{which}_min_accel_time': float(acl_time)}
            if getattr(self._current, f'{which}_accel_time') < acl_time:
                changes[f'{which}_accel_time'] = float(acl_time)
                comment += f'; the accel time was raised to {acl_time:g} s'
            self._replace(**changes)
        return Answer(comment)

    def op_setAccelTimeCartesian(self, acl_time: float) -> Answer:
        return self._set_accel('cart', acl_time, 'setMinAccelTimeCartesian')

    def op_setAccelTimeJoint(self, acl_time: float) -> Answer:
        return self._set_accel('joint', acl_time, 'setMinAccelTimeJoint')

    def _set_accel(self, which: str, acl_time, min_op: str) -> Answer:
        lo = getattr(self._current, f'{which}_min_accel_time')
        reasons = positive_reasons('acl_time', acl_time, 's', lower=lo, upper=ACCEL_TIME_MAX_S)
        if reasons:
            raise ActValueError('; '.join(reasons) + f' (the minimum is set by {min_op})')
        change: dict[str, Any] = {f'{which}_accel_time': float(acl_time)}
        self._replace(**change)
        return Answer(f'{which} accel time set')

    # ------------------------------------------------------------------ home
    def op_setHome(self, joint_point: Sequence[float]) -> Answer:
        axes = self.robot_units
        lim = axes.limits_to_act(self._current.joint_soft_limits)
        reasons = joint_vector_reasons('joint_point', joint_point, axes.names, axes.unit_names,
                                       limits=lim)
        if reasons:
            raise ActValueError('; '.join(reasons))
        self._replace(home=axes.joints_to_si(joint_point),
                      given={'home': [float(v) for v in joint_point]})
        return Answer('home set')

    def op_getHome(self) -> Answer:
        given = self._given('home')
        return Answer(values={'joint_point': list(given) if given is not None else [
            self._from_config(v) for v in self.robot_units.joints_from_si(self._current.home)]})
