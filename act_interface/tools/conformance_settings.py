"""The conformance kit's checks of the settings, by their effects on motion and feedback.

Speeds and accel times are measured on ``joint_states`` (the node's stamps, so simulated time
where the node runs faster than real time; measured velocities): a joint's cruise speed is
max speed x ratio, its ramp lasts the accel time; a Cartesian path's duration is
``length / (max speed x ratio) + ramp``, so two ratios give the speed and two accel times
their difference.  Soft limits must refuse what crosses them; the base and control point
offsets must move the reported pose exactly as the contract composes them.  Every getter of
a setter must read exactly the value given (spec sec. 9).
"""

from __future__ import annotations

import math

import numpy as np

from act_interface.errors import OK, STATUS_ERR, VALUE_ERR
from act_interface.geometry import inv_transform, rot_x, rot_z, transform
from act_interface.tools.conformance_check import CheckFailed
from act_interface.tools.conformance_observe import motion_window

__all__ = ['SettingsChecks']

JOINT_TOL = 0.05
#: measured cruise speed / expected: accepted band (the simulation tracks within 1e-3)
SPEED_BAND = (0.85, 1.05)
#: a set of path durations that fails its check is measured again, up to this many times in
#: all, each duration the shortest seen: a stall (of a loaded machine, of the arm's loop, of
#: this process) only ever lengthens a measured motion, never shortens it; a node that does
#: not honour the setting fails every attempt
DURATION_ATTEMPTS = 3


class SettingsChecks:
    """Speeds, accel times, soft limits, offsets and exact getters."""

    def __init__(self, kit):
        self.k = kit

    def run(self) -> None:
        k = self.k
        k.check('speed_joint', 'setSpeedJoint: the cruise speed is max speed x ratio',
                self._speed_joint)
        k.check('max_speed_joint', 'setMaxSpeedJoint: read exactly, the cruise speed follows',
                self._max_speed_joint)
        k.check('accel_joint', 'setAccelTimeJoint / setMinAccelTimeJoint: ramps measured, '
                'below the minimum refused', self._accel_joint)
        k.check('speed_cartesian', 'setSpeedCartesian: path durations give the max speed',
                self._speed_cartesian)
        k.check('max_speed_cartesian', 'setMaxSpeedCartesian: read exactly, durations follow',
                self._max_speed_cartesian)
        k.check('accel_cartesian', 'setAccelTimeCartesian / setMinAccelTimeCartesian: '
                'durations follow, below the minimum refused', self._accel_cartesian)
        k.check('soft_limit_joint', 'setSoftLimitJoint: read exactly, moves across refused',
                self._soft_limit_joint)
        k.check('soft_limit_cartesian', 'setSoftLimitCartesian: read exactly, paths across '
                'refused (PTP joint lines too)', self._soft_limit_cartesian)
        k.check('base_offset', 'setBaseOffset: read exactly, the reported pose and commands '
                'move to the new frame', self._base_offset)
        k.check('control_point_offset', 'setControlPointOffset: the reported pose is the new '
                'control point', self._control_point_offset)

    # ------------------------------------------------------------------ joint speeds
    def _joint_plan(self, ratio_max: float, accel_s: float):
        """The joint J1 move for a speed measurement: its distance (towards the middle of
        its range) and the ratio that reaches cruise within it."""
        k = self.k
        lim, q = k.soft_limits()[0], k.joints()[0]
        vmax = k.call('getMaxSpeedJoint').speed[0]
        room = 0.8 * (lim[1] - q if q < lim.mean() else q - lim[0])
        dist = min(room, 0.35 * (lim[1] - lim[0]))
        # ramps (accel + decel) take v * accel_s, and 0.3 s of cruise
        ratio = min(ratio_max, 100.0 * dist / (vmax * (1.3 * accel_s + 0.3)))
        if ratio < 1.0:
            raise CheckFailed(f'J1 has no room for a speed measurement ({dist:.3g} at '
                              f'{vmax:.3g} per s)')
        return (dist if q < lim.mean() else -dist), int(ratio), vmax

    def _record_from_rest(self) -> None:
        """Record joint_states from a few messages before a motion starts (the motion's
        start is the last of them still at rest)."""
        k = self.k
        k.js.start()
        k.until(lambda: k.js.count() >= 5, 'joint_states messages arrive')

    def _measure_j1(self, dist: float, ratio: int) -> tuple[float, float]:
        """Move J1 by ``dist`` at ``ratio`` %; ``(peak speed, ramp time s)`` measured."""
        k = self.k
        q0 = k.joints()
        step = np.zeros(k.n)
        step[0] = dist
        k.expect(OK, 'setSpeedJoint', spd_ratio=ratio)
        self._record_from_rest()
        try:
            k.expect(OK, 'movePTPJointRel', joint_points=step.tolist())
            k.idle()
            k.at_rest()
        finally:
            s = k.js.stop()
            k.call('setSpeedJoint', spd_ratio=50)
        win = motion_window(s, q0, q0 + step)
        if win is None:
            raise CheckFailed(f'joint_states did not show the J1 move ({len(s)} messages)')
        v = np.abs(s.v[:, 0]) if np.all(np.isfinite(s.v[:, 0])) else \
            np.abs(np.gradient(s.q[:, 0], s.t))
        peak = float(v.max())
        reach = s.t[np.flatnonzero(v >= 0.95 * peak)[0]]
        k.expect(OK, 'movePTPJointAbs', joint_points=q0.tolist())
        k.idle()
        k.at_rest()
        return peak, float(reach - win[0])

    def _speed_in_band(self, got: float, want: float, what: str) -> str:
        lo, hi = SPEED_BAND
        if not lo * want <= got <= hi * want:
            raise CheckFailed(f'{what}: J1 cruised at {got:.4g} per s, expected {want:.4g} '
                              f'({got / want:.2f}x)')
        return f'{got / want:.3f}x'

    def _speed_joint(self):
        k = self.k
        accel = k.call('getMinAccelTimeJoint').acl_time
        dist, ratio, vmax = self._joint_plan(40.0, accel)
        out = []
        for r in (ratio, max(1, ratio // 3)):
            peak, _ = self._measure_j1(dist, r)
            out.append(f'{r} %: ' + self._speed_in_band(peak, vmax * r / 100.0,
                                                        f'speed ratio {r} %'))
        k.effect('setSpeedJoint')
        return ', '.join(out)

    def _max_speed_joint(self):
        k = self.k
        model = list(k.call('getMaxSpeedJoint').speed)
        half = [v * 0.5 + 0.0123 for v in model]
        k.expect(OK, 'setMaxSpeedJoint', speed=half)
        try:
            got = list(k.call('getMaxSpeedJoint').speed)
            if got != half:
                raise CheckFailed(f'getMaxSpeedJoint reads {got}, was given {half}')
            accel = k.call('getMinAccelTimeJoint').acl_time
            dist, ratio, _ = self._joint_plan(60.0, accel)
            ratio = int(ratio)
            peak, _ = self._measure_j1(dist, ratio)
            detail = self._speed_in_band(peak, half[0] * ratio / 100.0,
                                         f'max speed {half[0]:.4g} at {ratio} %')
        finally:
            k.call('setMaxSpeedJoint', speed=model)
        k.effect('setMaxSpeedJoint', 'getMaxSpeedJoint')
        return f'half speed: {detail}'

    def _accel_joint(self):
        k = self.k
        t_min = k.call('getMinAccelTimeJoint').acl_time
        slow = min(60.0, 3.0 * t_min)
        dist, ratio, _ = self._joint_plan(30.0, slow)
        _, ramp_fast = self._measure_j1(dist, ratio)
        k.expect(OK, 'setAccelTimeJoint', acl_time=slow)
        try:
            _, ramp_slow = self._measure_j1(dist, ratio)
            if not 0.8 * slow <= ramp_slow <= 1.5 * slow + 0.05 or \
                    not ramp_slow > 2.0 * ramp_fast:
                raise CheckFailed(f'accel time {slow:.3g} s: the ramp took {ramp_slow:.3g} s '
                                  f'({ramp_fast:.3g} s at {t_min:.3g} s)')
            # a higher minimum: read exactly, an accel time below it refused, then in force
            new_min = min(60.0, 2.0 * t_min + 0.0123)
            k.expect(OK, 'setMinAccelTimeJoint', acl_time=new_min)
            if k.call('getMinAccelTimeJoint').acl_time != new_min:
                raise CheckFailed('getMinAccelTimeJoint does not read the value given')
            k.expect(VALUE_ERR, 'setAccelTimeJoint', acl_time=0.9 * new_min)
            k.expect(OK, 'setAccelTimeJoint', acl_time=new_min)
            _, ramp_min = self._measure_j1(dist, ratio)
            if not 0.8 * new_min <= ramp_min <= 1.5 * new_min + 0.05:
                raise CheckFailed(f'accel time {new_min:.3g} s: the ramp took {ramp_min:.3g} s')
        finally:
            k.call('setMinAccelTimeJoint', acl_time=t_min)
            k.call('setAccelTimeJoint', acl_time=t_min)
        k.effect('setAccelTimeJoint', 'setMinAccelTimeJoint', 'getMinAccelTimeJoint')
        return f'ramps {ramp_fast:.3f} / {ramp_slow:.3f} / {ramp_min:.3f} s for ' \
               f'{t_min:.3g} / {slow:.3g} / {new_min:.3g} s'

    # ------------------------------------------------------------------ Cartesian speeds
    def _cart_path(self):
        """``(name, request out, request back, length mm)`` of a Cartesian path near here:
        a 60 mm line on arms, a semicircle of radius 20 mm on Cartesian robots."""
        k = self.k
        s = k.inward()
        if k.arm:
            d = np.array([0.0, 60.0 * s[1], 0.0])
            return ('moveLinearCartesianRel', {'car_point': k.rel(d)},
                    {'car_point': k.rel(-d)}, 60.0)
        a = 20.0
        out = {'car_point_r': k.rel((a * s[0], a * s[1], 0)),
               'car_point_t': k.rel((0, 2 * a * s[1], 0))}
        back = {'car_point_r': k.rel((a * s[0], -a * s[1], 0)),
                'car_point_t': k.rel((0, -2 * a * s[1], 0))}
        return 'moveCircularCartesianRel', out, back, math.pi * a

    def _duration(self, ratio: int) -> float:
        """Run the Cartesian path out at ``ratio`` % and back; its duration (the node's
        stamps of joint_states)."""
        k = self.k
        name, out, back, _ = self._cart_path()
        q0 = k.joints()
        k.expect(OK, 'setSpeedCartesian', spd_ratio=ratio)
        self._record_from_rest()
        try:
            k.expect(OK, name, **out)
            k.idle()
            k.at_rest()
        finally:
            s = k.js.stop()
            k.call('setSpeedCartesian', spd_ratio=50)
        q1 = k.joints()
        k.expect(OK, name, **back)
        k.idle()
        k.at_rest()
        win = motion_window(s, q0, q1)
        if win is None:
            raise CheckFailed(f'joint_states did not show the {name} ({len(s)} messages)')
        return win[1] - win[0]

    @staticmethod
    def _shortest(measure, fits) -> list[float]:
        """``measure()`` (a list of durations, s) again while ``fits(durations)`` is false, at
        most :data:`DURATION_ATTEMPTS` times in all; each duration the shortest seen."""
        best = measure()
        for _ in range(DURATION_ATTEMPTS - 1):
            if fits(best):
                break
            best = [min(old, new) for old, new in zip(best, measure())]
        return best

    def _ratios(self, speed: float) -> tuple[int, int]:
        _, _, _, length = self._cart_path()
        r1 = int(max(1, min(20, round(100.0 * length / speed))))     # about 1 s of cruise
        return r1, 2 * r1

    def _speed_from(self, length, r1, r2, t1, t2) -> float:
        if t1 - t2 <= 1e-6:
            return math.inf
        return 100.0 * length * (1.0 / r1 - 1.0 / r2) / (t1 - t2)

    def _speed_cartesian(self):
        k = self.k
        v = k.call('getMaxSpeedCartesian').speed.translation
        r1, r2 = self._ratios(v)
        length = self._cart_path()[3]

        def fits(t):
            return abs(self._speed_from(length, r1, r2, *t) / v - 1.0) < 0.15
        t1, t2 = self._shortest(lambda: [self._duration(r1), self._duration(r2)], fits)
        got = self._speed_from(length, r1, r2, t1, t2)
        if not fits((t1, t2)):
            raise CheckFailed(f'at {r1} / {r2} % the path took {t1:.3f} / {t2:.3f} s: a max '
                              f'speed of {got:.4g} mm/s, not {v:.4g}')
        k.effect('setSpeedCartesian')
        return f'{t1:.3f} / {t2:.3f} s at {r1} / {r2} %: {got:.4g} mm/s of {v:.4g}'

    def _max_speed_cartesian(self):
        from act_interface_msgs.msg import CartesianSpeed
        k = self.k
        model = k.call('getMaxSpeedCartesian').speed
        half = CartesianSpeed(translation=model.translation * 0.5 + 0.0123,
                              rotation=model.rotation * 0.5 + 0.0456)
        r1, r2 = self._ratios(model.translation)
        length = self._cart_path()[3]

        def measure():
            t_model = self._duration(r1)
            k.expect(OK, 'setMaxSpeedCartesian', speed=half)
            try:
                got = k.call('getMaxSpeedCartesian').speed
                if (got.translation, got.rotation) != (half.translation, half.rotation):
                    raise CheckFailed(f'getMaxSpeedCartesian reads {got.translation}, '
                                      f'{got.rotation}, was given {half.translation}, '
                                      f'{half.rotation}')
                return [t_model, self._duration(r1), self._duration(r2)]
            finally:
                k.call('setMaxSpeedCartesian', speed=model)

        def fits(t):
            est = self._speed_from(length, r1, r2, t[1], t[2])
            return abs(est / half.translation - 1.0) < 0.15 and t[1] > 1.4 * t[0]
        t_full, t1, t2 = self._shortest(measure, fits)
        est = self._speed_from(length, r1, r2, t1, t2)
        if not fits((t_full, t1, t2)):
            raise CheckFailed(f'max speed {half.translation:.4g} mm/s: measured {est:.4g} '
                              f'(durations {t_full:.3f} s before, {t1:.3f} s after)')
        k.effect('setMaxSpeedCartesian', 'getMaxSpeedCartesian')
        return f'{est:.4g} mm/s measured of {half.translation:.4g}'

    def _accel_cartesian(self):
        k = self.k
        t_min = k.call('getMinAccelTimeCartesian').acl_time
        r1, _ = self._ratios(k.call('getMaxSpeedCartesian').speed.translation)
        slow = t_min + 0.5

        def measure():
            k.expect(OK, 'setAccelTimeCartesian', acl_time=t_min)
            t_min_accel = self._duration(r1)
            k.expect(OK, 'setAccelTimeCartesian', acl_time=slow)
            return [t_min_accel, self._duration(r1)]
        try:
            t_fast, t_slow = self._shortest(measure, lambda t: 0.35 <= t[1] - t[0] <= 0.7)
            if not 0.35 <= t_slow - t_fast <= 0.7:
                raise CheckFailed(f'accel time {t_min:.3g} -> {slow:.3g} s: the path took '
                                  f'{t_fast:.3f} -> {t_slow:.3f} s (expected 0.5 s longer)')
            new_min = t_min + 0.2345
            k.expect(OK, 'setMinAccelTimeCartesian', acl_time=new_min)
            if k.call('getMinAccelTimeCartesian').acl_time != new_min:
                raise CheckFailed('getMinAccelTimeCartesian does not read the value given')
            k.expect(VALUE_ERR, 'setAccelTimeCartesian', acl_time=0.9 * new_min)
            k.expect(OK, 'setAccelTimeCartesian', acl_time=new_min)
        finally:
            k.call('setMinAccelTimeCartesian', acl_time=t_min)
            k.call('setAccelTimeCartesian', acl_time=t_min)
        k.effect('setAccelTimeCartesian', 'setMinAccelTimeCartesian',
                 'getMinAccelTimeCartesian')
        return f'{t_fast:.3f} -> {t_slow:.3f} s for +0.5 s of accel time'

    # ------------------------------------------------------------------ soft limits
    def _soft_limit_joint(self):
        k = self.k
        k.at_rest()
        lim0, q0 = k.soft_limits(), k.joints()
        span = lim0[0, 1] - lim0[0, 0]
        tight = lim0.copy()
        tight[0] = (max(lim0[0, 0], q0[0] - 0.0312 * span), min(lim0[0, 1], q0[0] + 0.0321 * span))
        given = k.limits(tight)
        k.expect(OK, 'setSoftLimitJoint', soft_limit=given)
        try:
            got = [(lv.lower, lv.upper) for lv in k.call('getSoftLimitJoint').soft_limit]
            if got != [(lv.lower, lv.upper) for lv in given]:
                raise CheckFailed(f'getSoftLimitJoint reads {got}, was given {tight.tolist()}')
            for side in (1, 0):
                beyond = q0.copy()
                beyond[0] = tight[0, side] + (0.01 * span if side else -0.01 * span)
                k.expect(VALUE_ERR, 'movePTPJointAbs', joint_points=beyond.tolist())
                rel = np.zeros(k.n)
                rel[0] = beyond[0] - q0[0]
                k.expect(VALUE_ERR, 'movePTPJointRel', joint_points=rel.tolist())
            if np.max(np.abs(k.joints() - q0)) > 1e-3:
                raise CheckFailed('a refused move moved the arm')
            inside = q0.copy()
            inside[0] = tight[0, 1] - 0.005 * span
            k.expect(OK, 'movePTPJointAbs', joint_points=inside.tolist())
            k.idle()
            k.at_rest()
            if abs(k.joints()[0] - inside[0]) > JOINT_TOL:
                raise CheckFailed('the move inside the new limit did not arrive')
        finally:
            k.call('setSoftLimitJoint', soft_limit=k.limits(lim0))
        k.expect(OK, 'movePTPJointAbs', joint_points=q0.tolist())
        k.idle()
        k.at_rest()
        k.effect('setSoftLimitJoint', 'getSoftLimitJoint')
        return f'J1 limited to {tight[0].round(3).tolist()}: both sides refused'

    def _soft_limit_cartesian(self):
        k = self.k
        k.at_rest()
        box0, q0 = k.box(), k.joints()
        p0, R0, _ = k.pose()
        s = k.inward()
        tight = box0.copy()
        tight[:, 0] = np.maximum(box0[:, 0], p0 - [10.25, 10.5, 10.75])
        tight[:, 1] = np.minimum(box0[:, 1], p0 + [10.125, 10.375, 10.625])
        xl, yl, zl = k.limits(tight)
        k.expect(OK, 'setSoftLimitCartesian', x_limit=xl, y_limit=yl, z_limit=zl)
        try:
            r = k.call('getSoftLimitCartesian')
            got = [(lv.lower, lv.upper) for lv in (r.x_limit, r.y_limit, r.z_limit)]
            if got != [(lv.lower, lv.upper) for lv in (xl, yl, zl)]:
                raise CheckFailed(f'getSoftLimitCartesian reads {got}, was given '
                                  f'{tight.tolist()}')
            refused = 0
            if k.arm:
                for idl in ('moveLinearCartesianRel', 'movePTPCartesianRel'):
                    k.expect(VALUE_ERR, idl, car_point=k.rel((0.0, 15.0 * s[1], 0.0)))
                    refused += 1
                # J1 turns about the base: the control point leaves the box sideways
                radius = float(np.hypot(p0[0], p0[1]))
                turn = math.degrees(math.asin(min(1.0, 25.0 / max(radius, 25.0))))
                step = np.zeros(k.n)
                step[0] = turn if q0[0] < k.soft_limits()[0].mean() else -turn
                k.expect(VALUE_ERR, 'movePTPJointRel', joint_points=step.tolist())
                refused += 1
            else:
                k.expect(VALUE_ERR, 'moveCircularCartesianRel',
                         car_point_r=k.rel((12.0 * s[0], 12.0 * s[1], 0)),
                         car_point_t=k.rel((0.0, 8.0 * s[1], 0)))
                step = np.zeros(k.n)
                step[0] = 15.0 * s[0]               # J1 = X: the joint line leaves the box
                k.expect(VALUE_ERR, 'movePTPJointRel', joint_points=step.tolist())
                refused += 2
            if np.max(np.abs(k.joints() - q0)) > 1e-3:
                raise CheckFailed('a refused motion moved the arm')
            name = 'moveLinearCartesianRel' if k.arm else 'moveCircularCartesianRel'
            req = ({'car_point': k.rel((0.0, 5.0 * s[1], 0.0))} if k.arm else
                   {'car_point_r': k.rel((3.0 * s[0], 3.0 * s[1], 0)),
                    'car_point_t': k.rel((0.0, 6.0 * s[1], 0))})
            k.expect(OK, name, **req)
            k.idle()
        finally:
            xl, yl, zl = k.limits(box0)
            k.call('setSoftLimitCartesian', x_limit=xl, y_limit=yl, z_limit=zl)
        k.expect(OK, 'movePTPJointAbs', joint_points=q0.tolist())
        k.idle()
        k.at_rest()
        k.effect('setSoftLimitCartesian', 'getSoftLimitCartesian')
        return f'a box of 20 mm: {refused} crossing motions refused, one inside accepted'

    # ------------------------------------------------------------------ offsets
    def _hg4(self, data) -> np.ndarray:
        T = np.eye(4)
        T[:3, :4] = np.asarray(data, dtype=float).reshape(3, 4)
        return T

    def _offset_while_moving(self) -> None:
        """Offsets cannot change while a motion runs (STATUS_ERR)."""
        k = self.k
        q0 = k.joints()
        k.expect(OK, 'setSpeedJoint', spd_ratio=2)
        try:
            k.expect(OK, 'movePTPJointRel', joint_points=k.small_step(0.03))
            for name in ('setBaseOffset', 'setControlPointOffset'):
                k.expect(STATUS_ERR, name, offset=k.hg([1.0, 0.0, 0.0]))
        finally:
            k.call('stop')
            k.idle()
            k.call('setSpeedJoint', spd_ratio=50)
        k.expect(OK, 'movePTPJointAbs', joint_points=q0.tolist())
        k.idle()
        k.at_rest()

    def _base_offset(self):
        k = self.k
        self._offset_while_moving()
        p0, R0, _ = k.pose()
        T_old = self._hg4(k.call('getBaseOffset').offset.data)
        offset = k.hg([7.25, -4.5, 3.125], rot_z(math.radians(3.0)))
        k.expect(OK, 'setBaseOffset', offset=offset)
        try:
            got = list(k.call('getBaseOffset').offset.data)
            if got != list(offset.data):
                raise CheckFailed(f'getBaseOffset reads {got}, was given {list(offset.data)}')
            T_new = self._hg4(offset.data)
            want = inv_transform(T_new) @ T_old @ transform(R0, p0)
            p1, R1, _ = k.pose()
            if np.max(np.abs(p1 - want[:3, 3])) > 1e-3 or np.max(np.abs(R1 - want[:3, :3])) \
                    > 1e-6:
                raise CheckFailed(f'with the base offset the pose reads {p1.round(4).tolist()}, '
                                  f'expected {want[:3, 3].round(4).tolist()}')
            moved = self._move_in_frame(p1, R1)
        finally:
            k.call('setBaseOffset', offset=k.hg([0.0, 0.0, 0.0]))
        k.effect('setBaseOffset', 'getBaseOffset')
        return f'pose moved to the new frame within 1e-3 mm; {moved}'

    def _move_in_frame(self, p1, R1) -> str:
        """A command in the robot frame after setBaseOffset lands there (arms: a line, the
        3-axis robot: an absolute circle; the 2-axis robot's circles are in its arm frame)."""
        k = self.k
        if k.n <= 2:
            return 'feedback only (no robot-frame commands on this kind)'
        s = k.inward()
        if k.arm:
            target = p1 + [0.0, 0.0, 4.0 * s[2]]
            k.expect(OK, 'moveLinearCartesianAbs', car_point=k.carpos(
                target, R1, k.pose()[2].elbow if k.n == 7 else 0.0))
        else:
            target = p1 + [0.0, 8.0 * s[1], 0.0]
            k.expect(OK, 'moveCircularCartesianAbs',
                     car_point_r=k.carpos(p1 + [4.0 * s[0], 4.0 * s[1], 0.0]),
                     car_point_t=k.carpos(target))
        k.idle()
        k.at_rest()
        p, _, _ = k.pose()
        if np.max(np.abs(p - target)) > 0.05:
            raise CheckFailed(f'a command in the offset frame ended at {p.round(3).tolist()}, '
                              f'not {target.round(3).tolist()}')
        return 'a command in the new frame landed there'

    def _control_point_offset(self):
        k = self.k
        p0, R0, _ = k.pose()
        tool = np.array([1.5, -2.25, 25.5])
        Rt = rot_x(math.radians(2.0))
        k.expect(OK, 'setControlPointOffset', offset=k.hg(tool, Rt))
        try:
            p1, R1, _ = k.pose()
            if np.max(np.abs(p1 - (p0 + R0 @ tool))) > 1e-3 or \
                    np.max(np.abs(R1 - R0 @ Rt)) > 1e-6:
                raise CheckFailed(f'with the control point offset the pose reads '
                                  f'{p1.round(4).tolist()}, expected '
                                  f'{(p0 + R0 @ tool).round(4).tolist()}')
        finally:
            k.call('setControlPointOffset', offset=k.hg([0.0, 0.0, 0.0]))
        p2, _, _ = k.pose()
        if np.max(np.abs(p2 - p0)) > 1e-3:
            raise CheckFailed('the identity control point offset did not give the pose back')
        k.effect('setControlPointOffset')
        return 'the pose moved by R @ offset, and back'
