"""Conformance checks of the contract's edge cases (spec sections 8 and 9), for any ACT node.

Run by :class:`~act_interface.tools.conformance.Conformance` after its other checks, through
the same client and helpers.  Every check sends its requests on every kind and measures the
outcome: ignored fields (NaN, inf, any struct_flag) are ignored whatever they hold and the
motion happens, used ones are refused; a relative rotation about an ignored axis changes
nothing and one about a kept axis is applied exactly (on robots that only slide, the position
is what is compared); offsets that would put the standing arm outside the box are refused;
a circle whose path (not its points) leaves the box is refused before anything moves; a line
of no length is answered like one with length (another posture) and a 7-axis elbow-only line
never answers OK without turning the elbow.  Values in mm and deg.
"""

from __future__ import annotations

import math

import numpy as np

from act_interface.errors import NG, OK, VALUE_ERR
from act_interface.geometry import exp_so3, rot_x, rot_y, rot_z
from act_interface.tools.conformance_check import CheckFailed, angle_deg

__all__ = ['EdgeChecks']

#: indices of the rotation entries and of z in an HgMatrix (row-major r r r x / r r r y / ...)
_ROT = (0, 1, 2, 4, 5, 6, 8, 9, 10)
_Z = 11
_BAD = (math.nan, math.inf, -math.inf)
_ODD_FLAGS = (0xFFFFFFFF, 0x80, 0x03)
POS_TOL = 0.05


def _carpos(values, elbow=0.0, flag=0):
    from act_interface_msgs.msg import CarPosWithElbow, HgMatrix
    return CarPosWithElbow(car_pos=HgMatrix(data=[float(v) for v in values]),
                           elbow=float(elbow), struct_flag=int(flag))


class EdgeChecks:
    """The edge-case checks, run on a :class:`Conformance` (``kit``) that knows the robot."""

    def __init__(self, kit):
        self.k = kit

    def run(self) -> None:
        k = self.k
        k.check('ignored_fields', 'ignored fields hold NaN / inf / odd struct_flag: ignored; '
                'used ones refused', self._ignored_fields)
        k.check('relative_rotation', 'relative rotations: ignored components change nothing, '
                'kept ones applied exactly', self._relative)
        k.check('offsets_box', 'offsets that put the standing arm outside the box are refused',
                self._offsets)
        k.check('path_box', 'a circle whose path leaves the box is refused before anything '
                'moves', self._path_box)
        k.check('still_line', 'a motion of no length answers as one with length',
                self._still)

    # -------------------------------------------------------------------- helpers
    def _circle(self, bad=None, flag=0, via_only=False):
        """A relative circle (via (5, 5) -> target (0, 10) mm, signs towards the middle),
        with ``bad`` in the fields the kind ignores (all of the via point's but its position
        with ``via_only``)."""
        k = self.k
        s = k.inward()
        via = list(k.rel((5.0 * s[0], 5.0 * s[1], 0.0)).car_pos.data)
        tgt = list(k.rel((0.0, 10.0 * s[1], 0.0)).car_pos.data)
        v_el = t_el = 0.0
        v_flag, t_flag = flag, (0 if via_only else flag)
        if bad is not None:
            ignored_t = () if (via_only or k.arm) else (_ROT + ((_Z,) if k.n == 2 else ()))
            for i in _ROT + ((_Z,) if k.n == 2 else ()):
                via[i] = bad
            for i in ignored_t:
                tgt[i] = bad
            v_el = bad
            t_el = 0.0 if (via_only or k.n == 7) else bad
        return (_carpos(via, v_el, v_flag), _carpos(tgt, t_el, t_flag),
                np.array([0.0, 10.0 * s[1], 0.0]))

    def _run_and_measure(self, name, want_delta, **req) -> None:
        k = self.k
        p0, R0, _ = k.pose()
        k.expect(OK, name, **req)
        k.idle()
        k.at_rest()
        p, R, _ = k.pose()
        if np.max(np.abs((p - p0) - want_delta)) > POS_TOL:
            raise CheckFailed(f'{name} moved the control point by {(p - p0).round(3).tolist()}, '
                              f'expected {np.round(want_delta, 3).tolist()}')

    def _back(self, q0) -> None:
        k = self.k
        k.expect(OK, 'movePTPJointAbs', joint_points=[float(v) for v in q0])
        k.idle()
        k.at_rest()

    # -------------------------------------------------------------------- ignored fields
    def _ignored_fields(self):
        k = self.k
        q0 = k.joints()
        tried = 0
        if k.n == 1:
            for bad in _BAD:        # no Cartesian motion: NG, whatever the request holds
                for idl in ('moveCircularCartesianRel', 'moveLinearCartesianRel'):
                    req = self._bad_request(idl, bad)
                    k.expect(NG, idl, **req)
                    tried += 1
            return f'{tried} requests with NaN / inf: NG'
        for bad in _BAD:
            # the via point's rotation, elbow and struct_flag, on every kind with circles
            via, tgt, delta = self._circle(bad, 0xFFFFFFFF, via_only=True)
            self._run_and_measure('moveCircularCartesianRel', delta, car_point_r=via,
                                  car_point_t=tgt)
            self._back(q0)
            tried += 1
            if not k.arm:
                # rotations (and z on the 2-axis robot), elbow, struct_flag of both points
                for flag in _ODD_FLAGS:
                    via, tgt, delta = self._circle(bad, flag)
                    self._run_and_measure('moveCircularCartesianRel', delta, car_point_r=via,
                                          car_point_t=tgt)
                    self._back(q0)
                    tried += 1
                continue
            s = k.inward()
            d = np.array([0.0, 0.0, 5.0 * s[2]])
            if k.n < 7:           # the elbow of 1-6 axes
                self._run_and_measure('moveLinearCartesianRel', d, car_point=k.rel(d, elbow=bad))
            else:                 # the 7-axis elbow with bit 0x40 (free)
                self._run_and_measure('moveLinearCartesianRel', d,
                                      car_point=k.rel(d, elbow=bad, flag=0x40))
                k.expect(VALUE_ERR, 'moveLinearCartesianRel', car_point=k.rel(d, elbow=bad))
            self._back(q0)
            # a rotation the kind uses holding NaN / inf: refused
            used = list(k.rel(d).car_pos.data)
            used[0] = bad
            k.expect(VALUE_ERR, 'moveLinearCartesianRel', car_point=_carpos(used))
            tried += 3
        kinds = {True: 'the via point\'s rotation, elbow, struct_flag; the elbow below 7 axes',
                 False: 'rotations' + (', z' if k.n == 2 else '') + ', elbow, struct_flag '
                        f'{", ".join(hex(f) for f in _ODD_FLAGS)}'}
        return f'{tried} motions with NaN / inf in {kinds[k.arm]}: ignored, measured'

    def _bad_request(self, idl, bad):
        k = self.k
        data = list(k.rel((0.0, 0.0, 0.0)).car_pos.data)
        for i in _ROT:
            data[i] = bad
        cp = _carpos(data, bad, 0xFFFFFFFF)
        return ({'car_point_r': cp, 'car_point_t': cp} if 'Circular' in idl
                else {'car_point': cp})

    # -------------------------------------------------------------------- relative rotations
    def _relative(self):
        k = self.k
        k.at_rest()
        q0 = k.joints()
        if k.n == 1:
            k.expect(NG, 'moveLinearCartesianRel', car_point=k.rel((0, 0, 0), (20, 0, 0)))
            k.expect(NG, 'movePTPCartesianRel', car_point=k.rel((0, 0, 0), (0, 120, 0)))
            return 'NG'
        if not k.arm:
            s = k.inward()
            for rpy in ((30, 20, 10), (0, 180, 0), (120, 0, 45)):
                via, tgt = k.rel((5.0 * s[0], 5.0 * s[1], 0), rpy), k.rel((0, 10.0 * s[1], 0), rpy)
                self._run_and_measure('moveCircularCartesianRel', [0, 10.0 * s[1], 0],
                                      car_point_r=via, car_point_t=tgt)
                self._back(q0)
            return 'the circles slide by their translation alone (rotations ignored)'
        p0, R0, _ = k.pose()
        detail = []
        for idl in ('moveLinearCartesianRel', 'movePTPCartesianRel'):
            for R_rel, what in self._ignored_rotations(R0):
                k.expect(OK, idl, car_point=k.carpos((0.0, 0.0, 0.0), R_rel))
                k.idle()
                k.at_rest()
                if np.max(np.abs(k.joints() - q0)) > 0.01:
                    raise CheckFailed(f'{idl} with a relative {what} (ignored on this kind) '
                                      f'moved the joints by '
                                      f'{(k.joints() - q0).round(4).tolist()}')
            detail.append(f'{idl}: {len(self._ignored_rotations(R0))} ignored rotations')
        # a kept rotation is applied exactly: R_new = R_rel' R_ref about the control point
        R_rel, check = self._kept_rotation(R0)
        k.expect(OK, 'moveLinearCartesianRel', car_point=k.carpos((0.0, 0.0, 0.0), R_rel))
        k.idle()
        k.at_rest()
        p, R, _ = k.pose()
        err = check(R)
        if err > 0.01 or np.max(np.abs(p - p0)) > POS_TOL:
            raise CheckFailed(f'a relative rotation about a kept axis: off by {err:.3g} deg, '
                              f'the control point moved {np.abs(p - p0).max():.3g} mm')
        self._back(q0)
        if k.n == 4:
            detail.append(self._scara_pitch_90(q0))
        return '; '.join(detail) + f'; a kept rotation applied within {err:.1e} deg'

    def _scara_pitch_90(self, q0) -> str:
        """An absolute SCARA target at pitch exactly 90 deg keeps the yaw its matrix has
        (Rz(c) Ry(90) Rx(a) = Rz(c - a) Ry(90): the twist about Z), not one from rounding: the
        matrix from rpy and the one written with exact zeros reach the same joints."""
        k = self.k
        p0, _, _ = k.pose()
        rounded = rot_z(math.radians(40.0)) @ rot_y(math.pi / 2) @ rot_x(math.radians(10.0))
        exact = np.where(np.abs(rounded) < 1e-12, 0.0, rounded)
        ends = []
        for R in (rounded, exact):
            k.expect(OK, 'movePTPCartesianAbs', car_point=k.carpos(p0, R))
            k.idle()
            k.at_rest()
            ends.append(k.joints())
            self._back(q0)
        if np.max(np.abs(ends[0] - ends[1])) > 0.01:
            raise CheckFailed(f'a pitch-90 target reached {ends[0].round(3).tolist()} as built '
                              f'from rpy and {ends[1].round(3).tolist()} with exact zeros')
        return 'a pitch-90 target reaches the same joints however rounded'

    def _ignored_rotations(self, R0):
        """Relative rotations this kind ignores entirely (spec sec. 9, swing-twist)."""
        k = self.k
        if k.n == 4:       # SCARA: any Rx, any Ry (about the robot axes)
            return [(rot_x(math.radians(a)), f'Rx({a})') for a in (20, 120, 180)] + \
                [(rot_y(math.radians(b)), f'Ry({b})') for b in (30, 120, 180)]
        if k.n == 5:       # 5-axis: a roll about its own tool X
            return [(exp_so3(R0[:, 0] * math.radians(a)), f'roll {a} about the tool X')
                    for a in (25, 120)]
        return []          # 6- and 7-axis arms keep every component

    def _kept_rotation(self, R0):
        """A relative rotation the kind keeps, and how far the result is from it (deg)."""
        k = self.k
        if k.n == 4:
            R_rel = rot_z(math.radians(15.0))
            yaw = lambda M: math.degrees(math.atan2(M[1, 0], M[0, 0]))  # noqa: E731
            return R_rel, lambda R: abs(math.remainder(yaw(R) - yaw(R0) - 15.0, 360.0))
        R_rel = rot_z(math.radians(10.0)) @ rot_y(math.radians(8.0))
        if k.n == 5:
            want = R_rel @ R0[:, 0]
            return R_rel, lambda R: math.degrees(math.acos(max(-1.0, min(1.0, float(
                R[:, 0] @ want)))))
        R_rel = R_rel @ rot_x(math.radians(6.0))
        return R_rel, lambda R: angle_deg(R_rel @ R0, R)

    # -------------------------------------------------------------------- offsets and the box
    def _offsets(self):
        k = self.k
        before = list(k.call('getBaseOffset').offset.data)
        box = k.box()
        far = float(np.max(box[:, 1] - box[:, 0])) + 1000.0
        k.expect(VALUE_ERR, 'setBaseOffset', offset=k.hg([far, 0.0, 0.0]))
        k.expect(VALUE_ERR, 'setControlPointOffset', offset=k.hg([0.0, 0.0, far]))
        k.expect(VALUE_ERR, 'setControlPointOffset', offset=k.hg([far, far, 0.0]))
        if list(k.call('getBaseOffset').offset.data) != before:
            raise CheckFailed('a refused setBaseOffset changed the base offset')
        p, _, _ = k.pose()
        if k.call('getActiveAlarm').alarms or not np.all((box[:, 0] <= p) & (p <= box[:, 1])):
            raise CheckFailed('a refused offset raised an alarm or moved the control point')
        return f'base / control point offsets of {far:.0f} mm refused, nothing changed'

    def _path_box(self):
        k = self.k
        k.at_rest()
        box = k.box()
        q0 = k.joints()
        s = k.inward()
        p, _, _ = k.pose()
        tight = box.copy()
        side = 1 if s[0] > 0 else 0
        tight[0, side] = p[0] + s[0] * 3.0
        # via (2.5, 2) and target (0, 10) lie inside; the circle through them reaches 3.42 mm
        via, tgt = k.rel((2.5 * s[0], 2.0 * s[1], 0)), k.rel((0.0, 10.0 * s[1], 0))
        xl, yl, zl = k.limits(tight)
        k.expect(OK, 'setSoftLimitCartesian', x_limit=xl, y_limit=yl, z_limit=zl)
        try:
            k.expect(VALUE_ERR, 'moveCircularCartesianRel', car_point_r=via, car_point_t=tgt)
            if k.state() & 0x06 or k.call('getActiveAlarm').alarms:
                raise CheckFailed('the refused motion moved the arm or raised an alarm')
            if np.max(np.abs(k.joints() - q0)) > 1e-3:
                raise CheckFailed('the arm moved after the refusal')
            # its points alone are inside: a line to the target is accepted (where lines exist)
            if k.arm:
                k.expect(OK, 'moveLinearCartesianRel', car_point=tgt)
                k.idle()
                self._back(q0)
        finally:
            xl, yl, zl = k.limits(box)
            k.call('setSoftLimitCartesian', x_limit=xl, y_limit=yl, z_limit=zl)
        # with the box as it was, the same circle runs
        k.expect(OK, 'moveCircularCartesianRel', car_point_r=via, car_point_t=tgt)
        k.idle()
        self._back(q0)
        return 'refused for the arc between its points; accepted in the full box'

    # -------------------------------------------------------------------- no length
    def _still(self):
        k = self.k
        if k.n == 1:
            k.expect(NG, 'moveLinearCartesianRel', car_point=k.rel((0, 0, 0)))
            return 'NG'
        if not k.arm:        # a circle of no length: its points coincide
            k.expect(VALUE_ERR, 'moveCircularCartesianRel', car_point_r=k.rel((0, 0, 0)),
                     car_point_t=k.rel((0, 0, 0)))
            return 'a circle of coincident points: VALUE_ERR'
        q0 = k.joints()
        p0, R0, cp0 = k.pose()
        detail = []
        # another posture, with length and without: the same answer (and no motion if refused)
        for a, b in ((0x01, 0x02), (0x04, 0x08), (0x10, 0x20)):
            have = cp0.struct_flag & (a | b)
            if not have or (k.n == 4 and a != 0x01):
                continue
            other = (cp0.struct_flag & ~(a | b)) | ((a | b) ^ have)
            s = k.inward()
            long = k.code('moveLinearCartesianRel',
                          car_point=k.rel((0, 0, 10.0 * s[2]), flag=other))
            k.idle()
            self._back(q0)
            still = k.code('moveLinearCartesianRel', car_point=k.rel((0, 0, 0), flag=other))
            k.idle()
            k.at_rest()
            if still != long:
                raise CheckFailed(f'another posture (0x{other:x}): {long} with length, {still} '
                                  f'without')
            if still == OK and k.call('getFeedbackPosCartesian').pos.struct_flag & (a | b) \
                    != other & (a | b):
                raise CheckFailed(f'a line of no length asking for posture 0x{other:x} was '
                                  f'accepted and did not change it')
            self._back(q0)
            detail.append(f'0x{other:x}: {long}')
        if k.n == 7:
            code = k.code('moveLinearCartesianRel', car_point=k.rel((0, 0, 0), elbow=30.0))
            k.idle()
            k.at_rest()
            turned = math.remainder(k.pose()[2].elbow - cp0.elbow, 360.0)
            if code == OK and abs(turned - 30.0) > 0.1:
                raise CheckFailed(f'an elbow-only line answered OK and turned the elbow by '
                                  f'{turned:.3f} deg, not 30')
            if code != OK and (code != VALUE_ERR or np.max(np.abs(k.joints() - q0)) > 1e-3):
                raise CheckFailed(f'an elbow-only line answered {code} or moved the refused arm')
            self._back(q0)
            detail.append(f'elbow-only line: {"turned" if code == OK else "VALUE_ERR"}')
        return '; '.join(detail) or 'no other posture bits reported'
