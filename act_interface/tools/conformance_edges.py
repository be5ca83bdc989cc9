"""Conformance checks of the contract's edge cases (spec section 8), for any ACT node.

Run by :class:`~act_interface.tools.conformance.Conformance` after its own checks, through the
same client and helpers: ignored fields are ignored whatever they hold, a relative rotation
about an ignored axis changes nothing, offsets that would put the standing arm outside the
Cartesian box are refused, and a path that leaves the box is refused before anything moves
(the 2-axis robot's circle with a base offset included).  Values in mm and deg (the kit's
units, as the node's default); each check puts back what it changed.
"""

from __future__ import annotations

import math

import numpy as np

from act_interface.errors import OK, VALUE_ERR
from act_interface.tools.conformance import CheckFailed, CheckSkipped

__all__ = ['EdgeChecks']


def _carpos(values, elbow=0.0, flag=0):
    from act_interface_msgs.msg import CarPosWithElbow, HgMatrix
    return CarPosWithElbow(car_pos=HgMatrix(data=[float(v) for v in values]),
                           elbow=float(elbow), struct_flag=int(flag))


def _rel(xyz, rpy=(0.0, 0.0, 0.0)):
    from act_interface.ros.client import carpos
    return carpos(xyz, rpy)


#: indices of the rotation entries and of z in an HgMatrix (row-major r r r x / r r r y / ...)
_ROT = (0, 1, 2, 4, 5, 6, 8, 9, 10)
_Z = 11


class EdgeChecks:
    """The edge-case checks, run on a :class:`Conformance` (``kit``) that knows the robot."""

    def __init__(self, kit):
        self.k = kit

    def run(self) -> None:
        k = self.k
        if k.n == 1:
            k.check('edge cases (spec sec. 8)', self._no_cartesian)
            return
        k.check('ignored fields hold NaN / inf (elbow, rotations, z, struct_flag)',
                self._ignored_fields)
        k.check('relative rotation about an ignored axis changes nothing', self._relative)
        k.check('offsets that put the standing arm outside the box are refused',
                self._offsets)
        k.check('a path leaving the Cartesian box is refused before anything moves',
                self._path_box)

    @staticmethod
    def _no_cartesian():
        raise CheckSkipped('a 1-axis robot has no Cartesian motion, no box')

    # -------------------------------------------------------------------- helpers
    def _pose(self):
        from act_interface.ros.client import pose_of
        return pose_of(self.k.call('getFeedbackPosCartesian').pos)

    def _box(self):
        r = self.k.call('getSoftLimitCartesian')
        return [(lv.lower, lv.upper) for lv in (r.x_limit, r.y_limit, r.z_limit)]

    def _set_box(self, box, code=OK):
        from act_interface.ros.client import limits
        xl, yl, zl = limits(box)
        return self.k.expect(code, 'setSoftLimitCartesian', x_limit=xl, y_limit=yl, z_limit=zl)

    def _small_circle(self, bad=None):
        """A relative circle (+5, +5) -> (0, +10) mm, with ``bad`` in its ignored entries."""
        k = self.k
        via, tgt = list(_rel((5.0, 5.0, 0.0)).car_pos.data), list(_rel((0, 10.0, 0)).car_pos.data)
        elbow, flag = 0.0, 0
        if bad is not None:
            for i in _ROT + ((_Z,) if k.n == 2 else ()):
                via[i] = tgt[i] = bad
            elbow, flag = bad, 0xFFFFFFFF
        return _carpos(via, elbow, flag), _carpos(tgt, elbow, flag)

    # -------------------------------------------------------------------- the checks
    def _ignored_fields(self):
        k = self.k
        from act_interface.ros.client import carpos
        for bad in (math.nan, math.inf):
            if k.kind == 'cartesian':
                q0 = k.joints()
                via, tgt = self._small_circle(bad)
                k.expect(OK, 'moveCircularCartesianRel', car_point_r=via, car_point_t=tgt)
                k.idle()
                d = k.joints() - q0
                if abs(d[0]) > 0.05 or abs(d[1] - 10.0) > 0.05:
                    raise CheckFailed(f'the circle with {bad} in its ignored fields ended at '
                                        f'J1, J2 delta {np.round(d[:2], 3).tolist()}')
                k.expect(OK, 'moveCircularCartesianRel', car_point_r=_rel((-5.0, -5.0, 0)),
                         car_point_t=_rel((0, -10.0, 0)))
                k.idle()
            elif k.n < 7:
                for dz in (-5.0, 5.0):
                    cp = carpos((0.0, 0.0, dz))
                    cp.elbow = bad
                    k.expect(OK, 'moveLinearCartesianRel', car_point=cp)
                    k.idle()
        if k.kind == 'cartesian':
            return 'NaN / inf in rotations' + (' and z' if k.n == 2 else '') + \
                ', struct_flag 0xffffffff: ignored'
        return 'elbow NaN / inf ignored' if k.n < 7 else 'elbow used on a 7-axis arm: skipped'

    def _relative(self):
        k = self.k
        if k.n in (6, 7):
            raise CheckSkipped(f'a {k.n}-axis arm keeps every rotation component')
        _, R0 = self._pose()
        if k.kind == 'cartesian':
            k.expect(OK, 'moveCircularCartesianRel', car_point_r=_rel((5.0, 5.0, 0), (20, 10, 0)),
                     car_point_t=_rel((0, 10.0, 0), (20, 10, 0)))
            k.idle()
            _, R = self._pose()
            k.expect(OK, 'moveCircularCartesianRel', car_point_r=_rel((-5.0, -5.0, 0)),
                     car_point_t=_rel((0, -10.0, 0)))
            k.idle()
            if np.max(np.abs(R - R0)) > 1e-6:
                raise CheckFailed('a relative rotation changed the orientation of a Cartesian '
                                    'robot')
            return 'orientation unchanged'
        rpy = (20.0, 0.0, 0.0) if k.n == 5 else (20.0, 15.0, 0.0)
        k.expect(OK, 'moveLinearCartesianRel', car_point=_rel((0, 0, 0), rpy))
        k.idle()
        _, R = self._pose()
        if k.n == 5:        # the tool X direction is what the 5-axis arm keeps
            err = math.degrees(math.acos(max(-1.0, min(1.0, float(R[:, 0] @ R0[:, 0])))))
            what = 'tool X direction'
        else:               # the yaw is what a SCARA keeps
            yaw = lambda M: math.degrees(math.atan2(M[1, 0], M[0, 0]))
            err = abs(math.remainder(yaw(R) - yaw(R0), 360.0))
            what = 'yaw'
        if err > 1e-3:
            raise CheckFailed(f'a relative rotation of rpy {rpy} deg turned the {what} by '
                                f'{err:.4g} deg (spec sec. 8: it must change nothing)')
        return f'{what} unchanged within {err:.1e} deg'

    def _offsets(self):
        k = self.k
        from act_interface.ros.client import hg
        before = list(k.call('getBaseOffset').offset.data)
        box = self._box()
        far = box[0][1] - box[0][0] + 1000.0
        k.expect(VALUE_ERR, 'setBaseOffset', offset=hg([far, 0.0, 0.0]))
        k.expect(VALUE_ERR, 'setControlPointOffset', offset=hg([0.0, 0.0, far]) if k.n > 2
                 else hg([far, 0.0, 0.0]))
        if list(k.call('getBaseOffset').offset.data) != before:
            raise CheckFailed('a refused setBaseOffset changed the base offset')
        if k.call('getActiveAlarm').alarms:
            raise CheckFailed('a refused offset raised an alarm')
        return f'base / control point offset of {far:.0f} mm refused'

    def _path_box(self):
        k = self.k
        from act_interface.ros.client import hg
        box = self._box()
        offset = list(k.call('getBaseOffset').offset.data)
        q0 = k.joints()
        try:
            if k.kind == 'cartesian' and k.n == 2:   # its circle is in the arm frame
                k.expect(OK, 'setBaseOffset', offset=hg([-100.0, 0.0, 0.0]))
            p, _ = self._pose()
            tight = [list(b) for b in box]
            tight[0][1] = p[0] + 3.0
            self._set_box(tight)
            # via (+2.5, +2) and target (0, +10) are inside; the circle through them reaches
            # x + 3.42 mm between them
            res = k.expect(VALUE_ERR, 'moveCircularCartesianRel', car_point_r=_rel((2.5, 2.0, 0)),
                           car_point_t=_rel((0, 10.0, 0)))
            if 'path at' not in res.return_id.comment:
                raise CheckFailed(f'refused, but not for the path: {res.return_id.comment!r}')
            if k.call('getState').state & 0x06 or k.call('getActiveAlarm').alarms:
                raise CheckFailed('the refused motion moved the arm or raised an alarm')
            if np.max(np.abs(k.joints() - q0)) > 0.01:
                raise CheckFailed('the arm moved after the refusal')
        finally:
            self._set_box(box)
            from act_interface_msgs.msg import HgMatrix
            k.call('setBaseOffset', offset=HgMatrix(data=offset))
        return res.return_id.comment[:70]
