"""The conformance kit's basic checks: presence and types, getters and topics, the state
refusals, bad input of every kind, and the moves of each kind, measured.

Run by :class:`~act_interface.tools.conformance.Conformance` (``kit``) through its client
and helpers; values in mm and deg.
"""

from __future__ import annotations

import math
import time

import numpy as np

from act_interface.codes import SERVO_ON
from act_interface.errors import NG, NOT_SV_ON_ERR, OK, STATUS_ERR, VALUE_ERR
from act_interface.ros.operations import OPERATIONS
from act_interface.tools.conformance_check import CheckFailed, angle_deg
from act_interface.tools.conformance_observe import joint_scales

__all__ = ['BasicChecks']

#: a measured joint within this of its target (deg | mm): arrived
JOINT_TOL = 0.05
#: a measured control point within this of its target (mm)
POS_TOL = 0.05


class BasicChecks:
    """The basic checks on a :class:`Conformance` (``kit``) that knows the robot."""

    def __init__(self, kit):
        self.k = kit

    def run_servo_off(self) -> None:
        """The checks made while the servos are off (the node's starting state)."""
        k = self.k
        k.check('services', 'services present with their types', self._services)
        k.check('actions', 'actions present with their types', self._actions)
        k.check('getters', 'getters answer OK with the right sizes', self._getters)
        k.check('servo_off', 'servo off refuses every motion (NOT_SV_ON_ERR)', self._servo_off)
        k.check('servo_on', 'servoON sets state bit 0x01', self._servo_on)

    def run(self) -> None:
        k = self.k
        k.check('topics', 'joint_states and status report the measured state', self._topics)
        k.check('ratio_zero', 'speed ratio 0 refuses motion (STATUS_ERR)', self._ratio_zero)
        k.check('bad_input', 'bad input of every kind (VALUE_ERR), nothing moves', self._bad_input)
        k.check('ptp_joint', 'movePTPJointRel / Abs move by / to the values', self._ptp_joint)
        k.check('cartesian', 'linear / PTP Cartesian moves per kind, measured', self._cartesian)
        k.check('circular', 'circular moves Abs / Rel per kind, measured', self._circular)
        k.check('cartesian_path_shape', 'a line is straight, a circle passes its via point',
                self._path_shape)

    # ------------------------------------------------------------------ presence
    def _graph(self, getter, expected: int, timeout: float = 10.0) -> dict:
        """Graph names and types, waiting for discovery to see ``expected`` of ours."""
        prefix = (self.k.c.namespace or '') + '/'
        t_end = time.monotonic() + timeout
        while True:
            names = dict(getter())
            ours = [n for n in names if n.startswith(prefix) and '/_action/' not in n]
            if len(ours) >= expected or time.monotonic() > t_end:
                return names
            time.sleep(0.1)

    def _full(self, op) -> str:
        full = self.k.c.full_name(op)
        return full if full.startswith('/') else '/' + full

    def _services(self):
        names = self._graph(self.k.c.node.get_service_names_and_types, len(OPERATIONS))
        missing = [op.service for op in OPERATIONS if self._full(op) not in names]
        wrong = [f'{op.service}: {names[self._full(op)]}' for op in OPERATIONS
                 if self._full(op) in names and names[self._full(op)] != [op.srv_type]]
        if missing or wrong:
            raise CheckFailed(f'missing {missing} wrong types {wrong}')
        return f'{len(OPERATIONS)} services'

    def _actions(self):
        from rclpy.action import get_action_names_and_types
        motions = [op for op in OPERATIONS if op.motion]
        names = self._graph(lambda: get_action_names_and_types(self.k.c.node), len(motions))
        bad = [f'{op.service}: {names.get(self._full(op))}' for op in motions
               if names.get(self._full(op)) != [op.action_type]]
        if bad:
            raise CheckFailed('; '.join(bad))
        return f'{len(motions)} actions'

    # ------------------------------------------------------------------ getters and topics
    def _getters(self):
        k, n = self.k, self.k.n
        sizes = {'getFeedbackPosJoint': ('pos', n + (1 if k.gripper else 0)),
                 'getSoftLimitJoint': ('soft_limit', n), 'getMaxSpeedJoint': ('speed', n),
                 'getHome': ('joint_point', n)}
        for op in OPERATIONS:
            if not op.idl.startswith('get'):
                continue
            res = k.expect(OK, op.idl)
            if op.idl in sizes:
                field, size = sizes[op.idl]
                if len(getattr(res, field)) != size:
                    raise CheckFailed(f'{op.idl}.{field} has {len(getattr(res, field))} values, '
                                      f'expected {size}')
        for name in ('getMinAccelTimeJoint', 'getMinAccelTimeCartesian'):
            if not k.call(name).acl_time > 0:
                raise CheckFailed(f'{name} is not positive')
        if any(not v > 0 for v in k.call('getMaxSpeedJoint').speed):
            raise CheckFailed('getMaxSpeedJoint has a speed that is not positive')
        lim, q = k.soft_limits(), k.joints()
        if np.any(lim[:, 0] >= lim[:, 1]) or np.any(q < lim[:, 0] - 0.5) or \
                np.any(q > lim[:, 1] + 0.5):
            raise CheckFailed(f'the arm ({q.round(3).tolist()}) is outside getSoftLimitJoint '
                              f'{lim.tolist()}, or a lower limit is not below its upper')
        if k.call('getActiveAlarm').alarms:
            raise CheckFailed('alarms are active at the start: clear them first')
        k.effect('getManipInfo')     # its axis count and gripper gave every size above
        return f'{n} axes, gripper {k.gripper}'

    def _topics(self):
        """joint_states (SI) and status (ACT units) agree with the getters at rest."""
        k = self.k
        k.at_rest()
        for rec in (k.js, k.status):
            rec.start()
        k.until(lambda: k.js.count() >= 2 and k.status.count() >= 2,
                'joint_states and status messages arrive')
        js, st = k.js.stop(), k.status.stop()
        q = k.joints()
        p, _, _ = k.pose()
        if np.max(np.abs(js.q[-1] - q)) > 1e-3:
            raise CheckFailed(f'joint_states {js.q[-1].round(4).tolist()} (converted from SI) '
                              f'differs from getFeedbackPosJoint {q.round(4).tolist()}')
        if np.max(np.abs(st.q[-1] - q)) > 1e-3 or np.max(np.abs(st.p[-1] - p)) > 1e-3:
            raise CheckFailed('status joint_pos / car_pos differ from the getters')
        k.effect('getFeedbackPosJoint', 'getFeedbackPosCartesian')
        return f'joint_states in {["mm" if s > 100 else "deg" for s in joint_scales(k.n)]}'

    # ------------------------------------------------------------------ state refusals
    def _servo_off(self):
        k = self.k
        if k.state() & SERVO_ON:
            raise CheckFailed('state bit 0x01 set after servoOFF')
        asked = k.refuse_every_motion(NOT_SV_ON_ERR, 'servo off')
        k.expect(OK, 'servoOFF')          # ignored: already off
        k.effect('servoOFF', 'getState')
        return f'{asked} motion operations refused'

    def _servo_on(self):
        k = self.k
        k.expect(OK, 'servoON')
        k.until(lambda: k.state() & SERVO_ON, 'state bit 0x01 after servoON')
        k.expect(OK, 'servoON')           # ignored: already on
        k.effect('servoON')

    def _ratio_zero(self):
        """The joint ratio gates PTP (joint and Cartesian targets, goHome), the Cartesian
        ratio lines and circles (spec sec. 5); the gripper has no ratio."""
        k = self.k
        by_ratio = {'joint': [i for i, f in k.FAMILY.items() if f in ('joint', 'ptp_cartesian')],
                    'cart': [i for i, f in k.FAMILY.items() if f in ('line', 'circle')]}
        grippers = [i for i, f in k.FAMILY.items() if f == 'gripper']
        for zero, other in (('joint', 'cart'), ('cart', 'joint')):
            k.expect(OK, 'setSpeedJoint', spd_ratio=0 if zero == 'joint' else 50)
            k.expect(OK, 'setSpeedCartesian', spd_ratio=0 if zero == 'cart' else 50)
            k.refuse_every_motion(STATUS_ERR, f'{zero} ratio 0', skip=by_ratio[other] + grippers)
            for idl in by_ratio[other]:     # the other ratio does not gate them
                if k.supported(idl):
                    req = k.motion_requests()[idl]
                    k.expect(OK, idl, **req)
                    k.idle()
                    k.at_rest()
        k.expect(OK, 'setSpeedJoint', spd_ratio=50)
        k.expect(OK, 'setSpeedCartesian', spd_ratio=50)
        # (the 1-axis robot has no motion the Cartesian ratio gates: NG either way)
        k.effect('setSpeedJoint', *(['setSpeedCartesian'] if k.has_cartesian else []))

    # ------------------------------------------------------------------ bad input
    def _bad_input(self):
        from act_interface_msgs.msg import CartesianSpeed
        k, n = self.k, self.k.n
        k.at_rest()
        q0 = k.joints()
        lim = k.soft_limits()
        bad = [('setSpeedJoint', {'spd_ratio': 101}), ('setSpeedCartesian', {'spd_ratio': 1000}),
               ('setMinAccelTimeJoint', {'acl_time': -1.0}),
               ('setMinAccelTimeCartesian', {'acl_time': math.nan}),
               ('setMaxSpeedJoint', {'speed': [-1.0] * n}),
               ('setMaxSpeedJoint', {'speed': [1.0] * (n + 1)}),
               ('setMaxSpeedCartesian', {'speed': CartesianSpeed(translation=math.inf,
                                                                 rotation=10.0)}),
               ('setMaxSpeedCartesian', {'speed': CartesianSpeed(translation=10.0,
                                                                 rotation=-1.0)}),
               ('movePTPJointAbs', {'joint_points': [0.0] * (n + 1)}),
               ('movePTPJointAbs', {'joint_points': [math.nan] * n}),
               ('movePTPJointAbs', {'joint_points': [float(v) + 10.0 for v in lim[:, 1]]}),
               ('movePTPJointRel', {'joint_points': [float(v) for v in (lim[:, 1] - lim[:, 0])
                                                     * 1.5]}),
               ('setSoftLimitJoint', {'soft_limit': k.limits([(1.0, -1.0)] * n)}),
               ('setSoftLimitJoint', {'soft_limit': k.limits([(-1.0, 1.0)] * (n + 2))}),
               ('setSoftLimitJoint', {'soft_limit': k.limits([(v + 1.0, v + 2.0)
                                                              for v in q0])}),
               ('setSoftLimitCartesian', dict(zip(('x_limit', 'y_limit', 'z_limit'),
                                                  k.limits([(5.0, -5.0)] * 3)))),
               ('setSoftLimitCartesian', dict(zip(('x_limit', 'y_limit', 'z_limit'),
                                                  k.limits([(math.nan, 5.0)] * 3)))),
               ('setHome', {'joint_point': [0.0] * (n + 1)}),
               ('setHome', {'joint_point': [math.nan] * n}),
               ('setHome', {'joint_point': [float(v) + 10.0 for v in lim[:, 1]]})]
        for which, t_name in (('Joint', 'getMinAccelTimeJoint'),
                              ('Cartesian', 'getMinAccelTimeCartesian')):
            t = k.call(t_name).acl_time
            bad += [(f'setAccelTime{which}', {'acl_time': t / 2}),
                    (f'setAccelTime{which}', {'acl_time': math.nan})]
        skew = k.hg([0.0, 0.0, 0.0])
        skew.data[0] = 3.0
        nan = k.hg([0.0, 0.0, 0.0])
        nan.data[7] = math.nan
        bad += [('setBaseOffset', {'offset': skew}), ('setControlPointOffset', {'offset': nan}),
                ('setControlPointOffset', {'offset': skew}), ('setBaseOffset', {'offset': nan})]
        for name, kw in bad:
            k.expect(VALUE_ERR, name, **kw)
        if k.gripper:
            k.expect(VALUE_ERR, 'moveGripper', angle_ratio=101)
        else:
            k.expect(NG, 'moveGripper', angle_ratio=101)
        count = len(bad) + 1 + self._bad_cartesian()
        if np.max(np.abs(k.joints() - q0)) > 1e-3 or k.call('getActiveAlarm').alarms:
            raise CheckFailed('a refused request moved the arm or raised an alarm')
        return f'{count} bad requests refused'

    def _bad_cartesian(self) -> int:
        """Bad Cartesian requests: NaN or a far position everywhere a position is used,
        a skewed rotation where rotation is used, collinear circles."""
        k = self.k
        reqs = k.motion_requests()
        count = 0
        for idl in ('moveLinearCartesianAbs', 'moveLinearCartesianRel', 'movePTPCartesianAbs',
                    'movePTPCartesianRel', 'moveCircularCartesianAbs', 'moveCircularCartesianRel'):
            if not k.supported(idl):
                continue
            field = 'car_point_t' if 'Circular' in idl else 'car_point'
            for index, value in ((3, math.nan), (7, math.inf), (3, 1e7)):
                req = {f: self._copy(v) for f, v in reqs[idl].items()}
                req[field].car_pos.data[index] = value
                k.expect(VALUE_ERR, idl, **req)
                count += 1
            if k.arm:                 # the rotation is used: a skewed one is refused
                req = {f: self._copy(v) for f, v in reqs[idl].items()}
                req[field].car_pos.data[0] = 3.0
                k.expect(VALUE_ERR, idl, **req)
                count += 1
        if k.n >= 2:
            step = 2.0 * k.inward()[1]
            k.expect(VALUE_ERR, 'moveCircularCartesianRel', car_point_r=k.rel((0, step, 0)),
                     car_point_t=k.rel((0, 2 * step, 0)))           # collinear
            k.expect(VALUE_ERR, 'moveCircularCartesianRel', car_point_r=k.rel((0, 0, 0)),
                     car_point_t=k.rel((0, 0, 0)))                  # coincident
            count += 2
        return count

    @staticmethod
    def _copy(cp):
        from act_interface_msgs.msg import CarPosWithElbow, HgMatrix
        return CarPosWithElbow(car_pos=HgMatrix(data=list(cp.car_pos.data)), elbow=cp.elbow,
                               struct_flag=cp.struct_flag)

    # ------------------------------------------------------------------ joint moves
    def _ptp_joint(self):
        k = self.k
        q0 = k.joints()
        step = np.array(k.small_step())
        k.expect(OK, 'movePTPJointRel', joint_points=step.tolist())
        k.idle()
        k.at_rest()
        d = k.joints() - q0
        if np.max(np.abs(d - step)) > JOINT_TOL:
            raise CheckFailed(f'movePTPJointRel moved by {d.round(3).tolist()}, expected '
                              f'{step.round(3).tolist()}')
        # two relative moves queued at once add up (the second from the end of the first)
        k.expect(OK, 'movePTPJointRel', joint_points=(step / 2).tolist())
        k.move_ok('movePTPJointRel', joint_points=(step / 2).tolist())
        k.at_rest()
        if np.max(np.abs(k.joints() - (q0 + 2 * step))) > JOINT_TOL:
            raise CheckFailed('two queued relative moves did not add up')
        k.move_ok('movePTPJointAbs', joint_points=q0.tolist())        # the action
        k.at_rest()
        if np.max(np.abs(k.joints() - q0)) > JOINT_TOL:
            raise CheckFailed(f'movePTPJointAbs ended at {k.joints().round(3).tolist()}, '
                              f'not {q0.round(3).tolist()}')
        k.move_ok('movePTPJointRel', joint_points=step.tolist())
        k.expect(OK, 'movePTPJointAbs', joint_points=q0.tolist())
        k.idle()
        k.effect('movePTPJointRel', 'movePTPJointAbs', 'getFeedbackPosJoint')
        return f'step {step.round(2).tolist()}'

    # ------------------------------------------------------------------ Cartesian moves
    def _kept_rotation_error(self, R0, R) -> float:
        """How far the kept rotation moved (deg): SCARA the yaw, 5-axis the tool X, 6/7 all;
        0 on Cartesian robots (they only slide)."""
        k = self.k
        if k.n < 4:
            return 0.0
        if k.n == 4:
            yaw = lambda M: math.degrees(math.atan2(M[1, 0], M[0, 0]))  # noqa: E731
            return abs(math.remainder(yaw(R) - yaw(R0), 360.0))
        if k.n == 5:
            return math.degrees(math.acos(max(-1.0, min(1.0, float(R[:, 0] @ R0[:, 0])))))
        return angle_deg(R0, R)

    def _arrived(self, p_want, R_want, what: str):
        k = self.k
        k.idle()
        k.at_rest()
        p, R, _ = k.pose()
        if np.max(np.abs(p - p_want)) > POS_TOL:
            raise CheckFailed(f'{what} ended at {p.round(3).tolist()} mm, expected '
                              f'{np.round(p_want, 3).tolist()}')
        if R_want is not None and self._kept_rotation_error(R_want, R) > 0.01:
            raise CheckFailed(f'{what}: the orientation moved by '
                              f'{self._kept_rotation_error(R_want, R):.3g} deg')

    def _cartesian(self):
        """Each of the four moves as a service and as an action goal, measured: a line down
        and back up (Rel), sideways and back (Abs)."""
        k = self.k
        reqs = k.motion_requests(d=5.0)
        if not k.arm:
            for idl in ('moveLinearCartesianAbs', 'moveLinearCartesianRel',
                        'movePTPCartesianAbs', 'movePTPCartesianRel'):
                k.expect(NG, idl, **reqs[idl])
            return 'NG on a Cartesian robot'
        p0, R0, cp0 = k.pose()
        dz = reqs['moveLinearCartesianRel']['car_point'].car_pos.data[11]
        sy = 5.0 * k.inward()[1]
        elbow = cp0.elbow if k.n == 7 else 0.0
        for family in ('moveLinearCartesian', 'movePTPCartesian'):
            for how in ('service', 'action'):
                run = ((lambda name, **req: k.expect(OK, name, **req)) if how == 'service'
                       else k.move_ok)
                run(f'{family}Rel', car_point=k.rel((0.0, 0.0, dz)))
                self._arrived(p0 + [0, 0, dz], R0, f'{family}Rel ({how})')
                run(f'{family}Rel', car_point=k.rel((0.0, 0.0, -dz)))
                self._arrived(p0, R0, f'{family}Rel ({how}, back)')
                run(f'{family}Abs', car_point=k.carpos(p0 + [0, sy, 0], R0, elbow))
                self._arrived(p0 + [0, sy, 0], R0, f'{family}Abs ({how})')
                run(f'{family}Abs', car_point=k.carpos(p0, R0, elbow))
                self._arrived(p0, R0, f'{family}Abs ({how}, back)')
        k.effect('moveLinearCartesianRel', 'movePTPCartesianRel', 'moveLinearCartesianAbs',
                 'movePTPCartesianAbs', 'getFeedbackPosCartesian')
        return f'+-{abs(dz):g} mm z (Rel), {abs(sy):g} mm y (Abs), services and actions'

    def _circular(self):
        k = self.k
        reqs = k.motion_requests(d=5.0)
        if k.n == 1:
            for idl in ('moveCircularCartesianAbs', 'moveCircularCartesianRel'):
                k.expect(NG, idl, **reqs[idl])
            return 'NG on the 1-axis robot'
        p0, R0, cp0 = k.pose()
        q0 = k.joints()
        via = np.array(reqs['moveCircularCartesianRel']['car_point_r'].car_pos.data)[[3, 7, 11]]
        tgt = np.array(reqs['moveCircularCartesianRel']['car_point_t'].car_pos.data)[[3, 7, 11]]
        k.expect(OK, 'moveCircularCartesianRel', **reqs['moveCircularCartesianRel'])
        self._arrived(p0 + tgt, R0, 'moveCircularCartesianRel')
        if k.n <= 3:         # J1 = X, J2 = Y (J3 = Z) on Cartesian robots
            d = k.joints() - q0
            if abs(d[0]) > JOINT_TOL or abs(d[1] - tgt[1]) > JOINT_TOL:
                raise CheckFailed(f'the arc moved J1, J2 by {d[:2].round(3).tolist()}')
        elbow = cp0.elbow if k.n == 7 else 0.0
        # back through the mirrored via point, as an action goal, absolute
        back_r = k.carpos(p0 + [-via[0], via[1], 0.0], R0, elbow)
        k.move_ok('moveCircularCartesianAbs', car_point_r=back_r,
                  car_point_t=k.carpos(p0, R0, elbow))
        self._arrived(p0, R0, 'moveCircularCartesianAbs')
        # and again with the other entry points: Rel as a goal, Abs as a service
        k.move_ok('moveCircularCartesianRel', **reqs['moveCircularCartesianRel'])
        self._arrived(p0 + tgt, R0, 'moveCircularCartesianRel (action)')
        k.expect(OK, 'moveCircularCartesianAbs', car_point_r=back_r,
                 car_point_t=k.carpos(p0, R0, elbow))
        self._arrived(p0, R0, 'moveCircularCartesianAbs (service)')
        k.effect('moveCircularCartesianRel', 'moveCircularCartesianAbs')
        return f'via {via[:2].round(1).tolist()} -> {tgt[:2].round(1).tolist()} mm and back'

    def _path_shape(self):
        """Sampled while it moves slowly (getFeedbackPosCartesian polled: geometry, no
        clock): a line stays on its line, a circle passes through its via point."""
        k = self.k
        k.expect(OK, 'setSpeedCartesian', spd_ratio=2)
        try:
            details = []
            p0, _, _ = k.pose()
            s = k.inward()
            if k.arm:
                tgt = np.array([8.0 * s[0], 0.0, 8.0 * s[2]])
                pts = self._sampled('moveLinearCartesianRel', car_point=k.rel(tgt))
                dev = _distance_to_segment(pts, p0, p0 + tgt).max()
                if dev > 0.1:
                    raise CheckFailed(f'the line left its straight line by {dev:.3f} mm')
                details.append(f'line within {dev:.1e} mm')
                p0 = p0 + tgt
            via, tgt = np.array([5.0 * s[0], 5.0 * s[1], 0.0]), np.array([0.0, 10.0 * s[1], 0.0])
            pts = self._sampled('moveCircularCartesianRel', car_point_r=k.rel(via),
                                car_point_t=k.rel(tgt))
            gaps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
            radius = 5.0      # the circle through 0, (5, 5) and (0, 10)
            # a chord of the sampled polyline lies at most its sagitta from the arc (exact:
            # g^2 / 8R underestimates it for a chord near the diameter, when the polling
            # stalled under load and two samples lie far apart)
            half = min(float(gaps.max()) / 2.0, radius) if len(gaps) else radius
            allowed = 0.1 + radius - math.sqrt(radius ** 2 - half ** 2) if len(gaps) \
                else math.inf
            miss = _distance_to_polyline(p0 + via, pts)
            if miss > allowed:
                raise CheckFailed(f'the circle passed {miss:.3f} mm from its via point (allowed '
                                  f'{allowed:.3f} mm with {len(pts)} samples)')
            details.append(f'circle through its via within {miss:.3f} mm ({len(pts)} samples)')
            k.effect('moveCircularCartesianRel', *(['moveLinearCartesianRel'] if k.arm else []))
            return ', '.join(details)
        finally:
            k.call('setSpeedCartesian', spd_ratio=50)

    def _sampled(self, name, **req) -> np.ndarray:
        k = self.k
        pts = [k.pose()[0]]
        k.expect(OK, name, **req)
        # the arm may not have started when the first polls come: sample until it is idle
        t_end = time.monotonic() + k.timeout
        while time.monotonic() < t_end:
            pts.append(k.pose()[0])
            if not k.state() & 2:
                break
        k.at_rest()
        pts.append(k.pose()[0])
        return np.array(pts)


def _distance_to_segment(pts, a, b) -> np.ndarray:
    ab = b - a
    u = np.clip(((pts - a) @ ab) / float(ab @ ab), 0.0, 1.0)
    return np.linalg.norm(pts - (a + u[:, None] * ab), axis=1)


def _distance_to_polyline(point, pts) -> float:
    best = math.inf
    for a, b in zip(pts[:-1], pts[1:]):
        if np.allclose(a, b):
            best = min(best, float(np.linalg.norm(point - a)))
            continue
        best = min(best, float(_distance_to_segment(point[None, :], a, b)[0]))
    return best
