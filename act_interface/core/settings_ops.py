"""The ACT settings operations of :class:`act_interface.core.actcore.ActCore` (a mixin).

Joint and Cartesian soft limits, maximum speeds, accel times, speed ratios, the base and
control point offsets and home.  Every setter validates with the pure functions of
:mod:`act_interface.core.validation` and changes the state under the core's lock.
"""

from __future__ import annotations

import numpy as np

from act_interface.core.types import ACCEL_TIME_MAX_S, Answer, CartSpeed, Limit
from act_interface.core.validation import (
    hg_matrix_reasons,
    joint_vector_reasons,
    limit_reasons,
    positive_reasons,
    ratio_reasons,
)
from act_interface.errors import ActValueError, StatusError


class SettingsOps:
    """The set*/get* operations of settings; mixed into ActCore, which owns the state."""

    def op_setSoftLimitJoint(self, soft_limit) -> Answer:
        if len(soft_limit) != self.n:
            raise ActValueError(f'soft_limit has {len(soft_limit)} entries; this robot has '
                                f'{self.n} axes ({", ".join(self._jnames)}), one LimitValue each')
        reasons = []
        new = np.zeros((self.n, 2))
        for i, (lim, j) in enumerate(zip(soft_limit, self.cfg.joints)):
            s = self._jscale[i]
            reasons += limit_reasons(f'soft_limit[{i}] ({self._jnames[i]})', lim.lower, lim.upper,
                                     j.hard_lower * s, j.hard_upper * s, self._junits[i])
            new[i] = (lim.lower / s, lim.upper / s)
        q = self.snapshot().q
        for i, (qi, (lo, hi)) in enumerate(zip(q, new)):
            if not lo <= qi <= hi and not reasons:
                s_ = self._jscale[i]
                reasons.append(f'joint {self._jnames[i]} is at {qi * s_:.6g} {self._junits[i]} now, '
                               f'outside the new soft limit {lo * s_:.6g} .. {hi * s_:.6g}; move '
                               f'it inside first')
        if reasons:
            raise ActValueError('; '.join(reasons))
        with self._lock:
            self.soft_limit_joint = new
        return Answer('joint soft limits set')

    # ------------------------------------------------------------------ settings (middle) ----

    def op_getBaseOffset(self) -> Answer:
        with self._lock:
            return Answer(values={'offset': self.units.hg_from_si(self.robot_in_base)})

    def op_setBaseOffset(self, offset) -> Answer:
        return self._set_offset('robot_in_base', offset, 'base offset')

    def op_setControlPointOffset(self, offset) -> Answer:
        return self._set_offset('tcp_in_flange', offset, 'control point offset')

    def _set_offset(self, attr: str, offset, what: str) -> Answer:
        reasons = hg_matrix_reasons('offset', offset)
        if reasons:
            raise ActValueError('; '.join(reasons))
        T = self.units.hg_to_si(offset)
        with self._lock:
            if self.executor.moving or self.executor.queue_length:
                raise StatusError(f'the {what} cannot change while motions are running or queued '
                                  f'(wait until getState shows no MOVING bit, or stop)')
            setattr(self, attr, T)
        return Answer(f'{what} set')

    def op_getMaxSpeedCartesian(self) -> Answer:
        v, w = self.max_speed_cart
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
        with self._lock:
            self.max_speed_cart = (speed.translation / L, speed.rotation / A)
        return Answer('maximum Cartesian speed set')

    def op_getMaxSpeedJoint(self) -> Answer:
        return Answer(values={'speed': self.joints_from_si(self.max_speed_joint)})

    def op_setMaxSpeedJoint(self, speed) -> Answer:
        if len(speed) != self.n:
            raise ActValueError(f'speed has {len(speed)} values; this robot has {self.n} axes')
        reasons = []
        model = [j.max_speed * s for j, s in zip(self.cfg.joints, self._jscale)]
        for i, v in enumerate(speed):
            reasons += positive_reasons(f'speed[{i}] ({self._jnames[i]})', v,
                                        f'{self._junits[i]}/s', upper=model[i])
        if reasons:
            raise ActValueError('; '.join(reasons) + ' (the upper bounds are the model values)')
        with self._lock:
            self.max_speed_joint = self.joints_to_si(speed)
        return Answer('maximum joint speeds set')

    def op_getMinAccelTimeCartesian(self) -> Answer:
        return Answer(values={'acl_time': self.min_accel_time_cart})

    def op_getMinAccelTimeJoint(self) -> Answer:
        return Answer(values={'acl_time': self.min_accel_time_joint})

    def op_setMinAccelTimeCartesian(self, acl_time) -> Answer:
        return self._set_min_accel('cart', acl_time, self.cfg.min_accel_time_cartesian)

    def op_setMinAccelTimeJoint(self, acl_time) -> Answer:
        return self._set_min_accel('joint', acl_time,
                                   max(j.min_accel_time for j in self.cfg.joints))

    def _set_min_accel(self, which: str, acl_time, model_min: float) -> Answer:
        reasons = positive_reasons('acl_time', acl_time, 's', lower=model_min,
                                   upper=ACCEL_TIME_MAX_S)
        if reasons:
            raise ActValueError('; '.join(reasons) + f' (the model minimum is {model_min:g} s)')
        comment = f'minimum {which} accel time set'
        with self._lock:
            setattr(self, f'min_accel_time_{which}', float(acl_time))
            if getattr(self, f'accel_time_{which}') < acl_time:
                setattr(self, f'accel_time_{which}', float(acl_time))
                comment += f'; the accel time was raised to {acl_time:g} s'
        return Answer(comment)

    def op_setAccelTimeCartesian(self, acl_time) -> Answer:
        return self._set_accel('cart', acl_time, 'setMinAccelTimeCartesian')

    def op_setAccelTimeJoint(self, acl_time) -> Answer:
        return self._set_accel('joint', acl_time, 'setMinAccelTimeJoint')

    def _set_accel(self, which: str, acl_time, min_op: str) -> Answer:
        lo = getattr(self, f'min_accel_time_{which}')
        reasons = positive_reasons('acl_time', acl_time, 's', lower=lo, upper=ACCEL_TIME_MAX_S)
        if reasons:
            raise ActValueError('; '.join(reasons) + f' (the minimum is set by {min_op})')
        with self._lock:
            setattr(self, f'accel_time_{which}', float(acl_time))
        return Answer(f'{which} accel time set')

    def op_getSoftLimitCartesian(self) -> Answer:
        L = self.units.length
        with self._lock:
            lim = self.soft_limit_cart.copy()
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
        if not reasons and self.kin_supports_cartesian():
            p = self.carpos_of(self.snapshot()).hg
            for k, axis in enumerate('xyz'):
                v = p[4 * k + 3]
                if not new[k, 0] * L <= v <= new[k, 1] * L:
                    reasons.append(f'the control point is at {axis} = {v:.6g} '
                                   f'{self.units.length_name} now, outside the new limit; move '
                                   f'it inside first')
        if reasons:
            raise ActValueError('; '.join(reasons))
        with self._lock:
            self.soft_limit_cart = new
        return Answer('Cartesian soft limits set')

    def op_setSpeedCartesian(self, spd_ratio) -> Answer:
        reasons = ratio_reasons('spd_ratio', spd_ratio)
        if reasons:
            raise ActValueError(reasons[0])
        with self._lock:
            self.speed_ratio_cart = int(spd_ratio)
        return Answer(f'Cartesian speed ratio {spd_ratio} %')

    def op_setSpeedJoint(self, spd_ratio) -> Answer:
        reasons = ratio_reasons('spd_ratio', spd_ratio)
        if reasons:
            raise ActValueError(reasons[0])
        with self._lock:
            self.speed_ratio_joint = int(spd_ratio)
        return Answer(f'joint speed ratio {spd_ratio} %')

    def op_setHome(self, joint_point) -> Answer:
        lim = self.soft_limit_joint * self._jscale[:, None]
        reasons = joint_vector_reasons('joint_point', joint_point, self._jnames, self._junits,
                                       limits=lim)
        if reasons:
            raise ActValueError('; '.join(reasons))
        with self._lock:
            self.home = self.joints_to_si(joint_point)
        return Answer('home set')

    def op_getHome(self) -> Answer:
        return Answer(values={'joint_point': self.joints_from_si(self.home)})
