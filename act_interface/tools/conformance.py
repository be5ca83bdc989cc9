"""A black-box conformance kit for any node that offers the ACT interface over ROS 2.

It talks to the node only through its services, actions and topics (``ActClient``), works out
the robot kind from getManipInfo (the revision's scope: 1-3 axes Cartesian, 4 SCARA, 5-7
articulated), and checks presence and types, every operation's answers to good and bad input,
the per-kind rules of the contract and the state machine.  ``actctl conformance`` prints the
table and exits non-zero when a check fails.

The kit moves the robot (small motions around where it stands): run it on a simulated arm or a
cleared cell only.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from act_interface.codes import (
    ALARM_EMERGENCY_STOP,
    ALARMED,
    BUFFER_FULL,
    MOVING,
    PAUSED,
    SERVO_ON,
)
from act_interface.errors import CODE_NAMES as NAMES
from act_interface.errors import FULL_MOTION_QUEUE_ERR as FULL
from act_interface.errors import NG, NOT_SV_ON_ERR, OK, STATUS_ERR, VALUE_ERR
from act_interface.ros.operations import OPERATIONS

__all__ = ['Check', 'CheckFailed', 'CheckSkipped', 'Conformance', 'format_table', 'kind_of']


@dataclass
class Check:
    name: str
    passed: bool | None   # None = skipped
    detail: str = ''


class CheckFailed(Exception):
    pass


class CheckSkipped(Exception):
    pass


def kind_of(axis_num: int) -> str:
    if 1 <= axis_num <= 3:
        return 'cartesian'
    if axis_num == 4:
        return 'scara'
    if 5 <= axis_num <= 7:
        return 'articulated'
    return 'unknown'


class Conformance:
    """Run the checks against the node in ``namespace`` through ``client`` (an ActClient)."""

    def __init__(self, client, settle_timeout: float = 120.0):
        self.c = client
        self.results: list[Check] = []
        self.timeout = settle_timeout

    # -- helpers --------------------------------------------------------------------------

    def check(self, name: str, fn) -> bool:
        try:
            detail = fn() or ''
            self.results.append(Check(name, True, detail))
            return True
        except CheckFailed as exc:
            self.results.append(Check(name, False, str(exc)))
        except CheckSkipped as exc:
            self.results.append(Check(name, None, str(exc)))
        except Exception as exc:  # noqa: BLE001 - a crash of a check is a failure, not the end
            self.results.append(Check(name, False, f'{type(exc).__name__}: {exc}'))
        return False

    def call(self, name, **kw):
        return self.c.call(name, timeout=10.0, **kw)

    def expect(self, code: int, name: str, **kw):
        res = self.call(name, **kw)
        got = res.return_id.id
        if got != code:
            raise CheckFailed(f'{name} answered {NAMES.get(got, got)} ({res.return_id.comment!r}), '
                              f'expected {NAMES[code]}')
        if got != OK and not res.return_id.comment.strip():
            raise CheckFailed(f'{name} answered {NAMES[got]} without a comment')
        return res

    def idle(self):
        t_end = time.monotonic() + self.timeout
        while self.call('getState').state & MOVING:
            if time.monotonic() > t_end:
                raise CheckFailed('the robot did not come to rest')
            time.sleep(0.02)

    def until(self, predicate, what: str, poll: float = 0.02):
        """Poll ``predicate()`` until true (the node's answers and topics are asynchronous:
        wait for the condition, not a fixed time); CheckFailed after the settle timeout."""
        t_end = time.monotonic() + self.timeout
        while not predicate():
            if time.monotonic() > t_end:
                raise CheckFailed(f'{what}: not within {self.timeout:g} s')
            time.sleep(poll)

    def at_rest(self, what: str):
        """Wait until two joint readings 0.1 s apart agree within 0.01 (braking is over)."""
        last = [self.joints()]

        def still():
            time.sleep(0.1)
            q = self.joints()
            done = np.max(np.abs(q - last[0])) <= 0.01
            last[0] = q
            return done
        self.until(still, what, poll=0.0)

    def joints(self):
        return np.array(self.call('getFeedbackPosJoint').pos[:self.n])

    def rel(self, xyz):
        from act_interface.ros.client import carpos
        return carpos(xyz)

    def small_step(self):
        """A joint step of 2 % of each axis' soft range, towards its middle."""
        lim = self.call('getSoftLimitJoint').soft_limit
        q = self.joints()
        step = []
        for qi, lv in zip(q, lim):
            span = (lv.upper - lv.lower) * 0.02
            step.append(span if qi < (lv.upper + lv.lower) / 2 else -span)
        return step

    # -- the suite ----------------------------------------------------------------------------

    def run(self) -> list[Check]:
        c = self.c
        if not c.wait_for_node(timeout=30.0):
            self.results.append(Check('node answers getState', False, 'no answer within 30 s'))
            return self.results
        self.check('services present with their types', self._services)
        self.check('actions present with their types', self._actions)
        info = self.call('getManipInfo').m_info
        self.n = int(info.axis_num)
        self.kind = kind_of(self.n)
        self.gripper = bool(info.is_gripper)
        self.results.append(Check('getManipInfo', self.kind != 'unknown',
                                  f'{info.manufactur} / {info.type}: {self.n} axes -> '
                                  f'{self.kind}, cycle {info.cmd_cycle} ms, gripper '
                                  f'{self.gripper}'))
        self.check('getters answer OK with the right sizes', self._getters)
        self.call('stop')
        self.call('servoOFF')
        self.check('servo off refuses motion (NOT_SV_ON_ERR)', self._servo_off_refuses)
        self.check('servoON sets state bit 0x01', self._servo_on)
        self.check('speed ratio 0 refuses motion (STATUS_ERR)', self._ratio_zero)
        self.check('bad ratios and times (VALUE_ERR)', self._bad_settings)
        self.check('bad joint vectors (VALUE_ERR)', self._bad_joints)
        self.check('bad HgMatrix (VALUE_ERR)', self._bad_hg)
        self.check('movePTPJointRel moves by the step, PTP Abs returns', self._ptp_joint)
        self.check('per-kind: linear / PTP Cartesian', self._per_kind_cartesian)
        self.check('per-kind: circular', self._per_kind_circular)
        self.check('gripper', self._gripper)
        self.check('home: setHome / getHome / goHome', self._home)
        self.check('pause / resume (ignored when idle, PAUSED bit, same target)', self._pause)
        self.check('stop discards the queue', self._stop)
        self.check('queue full (FULL_MOTION_QUEUE_ERR, bit 0x08)', self._queue_full)
        from act_interface.tools.conformance_edges import EdgeChecks  # it imports this module
        EdgeChecks(self).run()
        self.check('servoOFF during motion stops at once', self._servo_off_motion)
        self.check('alarms (emergency_stop topic)', self._alarms)
        self.call('servoOFF')
        return self.results

    def _graph(self, getter, expected: int, timeout: float = 10.0) -> dict:
        """Graph names and types, waiting for discovery to see ``expected`` of ours."""
        prefix = (self.c.namespace or '') + '/'
        t_end = time.monotonic() + timeout
        while True:
            names = dict(getter())
            ours = [k for k in names if k.startswith(prefix) and '/_action/' not in k]
            if len(ours) >= expected or time.monotonic() > t_end:
                return names
            time.sleep(0.1)

    def _services(self):
        names = self._graph(self.c.node.get_service_names_and_types, len(OPERATIONS))
        missing, wrong = [], []
        for op in OPERATIONS:
            full = self.c.full_name(op)
            full = full if full.startswith('/') else '/' + full
            if full not in names:
                missing.append(op.service)
            elif names[full] != [op.srv_type]:
                wrong.append(f'{op.service}: {names[full]}')
        if missing or wrong:
            raise CheckFailed(f'missing {missing} wrong types {wrong}')
        return '44 services'

    def _actions(self):
        from rclpy.action import get_action_names_and_types
        names = self._graph(lambda: get_action_names_and_types(self.c.node),
                            sum(op.motion for op in OPERATIONS))
        bad = []
        for op in OPERATIONS:
            if not op.motion:
                continue
            full = self.c.full_name(op)
            full = full if full.startswith('/') else '/' + full
            if names.get(full) != [op.action_type]:
                bad.append(f'{op.service}: {names.get(full)}')
        if bad:
            raise CheckFailed('; '.join(bad))
        return '12 actions'

    def _getters(self):
        n = self.n
        sizes = {'getFeedbackPosJoint': ('pos', n + (1 if self.gripper else 0)),
                 'getSoftLimitJoint': ('soft_limit', n), 'getMaxSpeedJoint': ('speed', n),
                 'getHome': ('joint_point', n)}
        for op in OPERATIONS:
            if not op.idl.startswith('get'):
                continue
            res = self.expect(OK, op.idl)
            if op.idl in sizes:
                field, size = sizes[op.idl]
                if len(getattr(res, field)) != size:
                    raise CheckFailed(f'{op.idl}.{field} has {len(getattr(res, field))} values, '
                                      f'expected {size}')
        if self.call('getMinAccelTimeJoint').acl_time <= 0:
            raise CheckFailed('getMinAccelTimeJoint is not positive')

    def _servo_off_refuses(self):
        self.expect(NOT_SV_ON_ERR, 'movePTPJointRel', joint_points=[0.0] * self.n)
        self.expect(NOT_SV_ON_ERR, 'goHome')
        if self.call('getState').state & SERVO_ON:
            raise CheckFailed('state bit 0x01 set after servoOFF')

    def _servo_on(self):
        self.expect(OK, 'servoON')
        if not self.call('getState').state & SERVO_ON:
            raise CheckFailed('state bit 0x01 not set')

    def _ratio_zero(self):
        self.expect(OK, 'setSpeedJoint', spd_ratio=0)
        self.expect(STATUS_ERR, 'movePTPJointRel', joint_points=self.small_step())
        self.expect(OK, 'setSpeedCartesian', spd_ratio=0)
        if self.kind != 'cartesian' or self.n > 1:
            self.expect(STATUS_ERR, 'moveCircularCartesianRel', car_point_r=self.rel((5, 5, 0)),
                        car_point_t=self.rel((0, 10, 0)))
        self.expect(OK, 'setSpeedJoint', spd_ratio=50)
        self.expect(OK, 'setSpeedCartesian', spd_ratio=50)

    def _bad_settings(self):
        from act_interface_msgs.msg import CartesianSpeed
        self.expect(VALUE_ERR, 'setSpeedJoint', spd_ratio=101)
        self.expect(VALUE_ERR, 'setSpeedCartesian', spd_ratio=1000)
        t = self.call('getMinAccelTimeJoint').acl_time
        self.expect(VALUE_ERR, 'setAccelTimeJoint', acl_time=t / 2)
        self.expect(VALUE_ERR, 'setAccelTimeJoint', acl_time=math.nan)
        tc = self.call('getMinAccelTimeCartesian').acl_time
        self.expect(VALUE_ERR, 'setAccelTimeCartesian', acl_time=tc / 2)
        self.expect(VALUE_ERR, 'setMinAccelTimeJoint', acl_time=-1.0)
        self.expect(VALUE_ERR, 'setMaxSpeedJoint', speed=[-1.0] * self.n)
        self.expect(VALUE_ERR, 'setMaxSpeedJoint', speed=[1.0] * (self.n + 1))
        self.expect(VALUE_ERR, 'setMaxSpeedCartesian',
                    speed=CartesianSpeed(translation=math.inf, rotation=10.0))
        # without a gripper every gripper operation answers NG first (spec section 5)
        self.expect(VALUE_ERR if self.gripper else NG, 'moveGripper', angle_ratio=101)

    def _bad_joints(self):
        from act_interface.ros.client import limits
        self.expect(VALUE_ERR, 'movePTPJointAbs', joint_points=[0.0] * (self.n + 1))
        self.expect(VALUE_ERR, 'movePTPJointAbs', joint_points=[math.nan] * self.n)
        lim = self.call('getSoftLimitJoint').soft_limit
        far = [lv.upper + 10.0 for lv in lim]
        self.expect(VALUE_ERR, 'movePTPJointAbs', joint_points=far)
        self.expect(VALUE_ERR, 'setSoftLimitJoint', soft_limit=limits([(1.0, -1.0)] * self.n))
        self.expect(VALUE_ERR, 'setSoftLimitJoint', soft_limit=limits([(-1.0, 1.0)]
                                                                      * (self.n + 2)))
        self.expect(VALUE_ERR, 'setHome', joint_point=[0.0] * (self.n + 1))

    def _bad_hg(self):
        from act_interface.ros.client import hg
        bad = hg([0, 0, 0])
        bad.data[0] = 3.0
        self.expect(VALUE_ERR, 'setBaseOffset', offset=bad)
        nan = hg([0, 0, 0])
        nan.data[7] = math.nan
        self.expect(VALUE_ERR, 'setControlPointOffset', offset=nan)

    def _ptp_joint(self):
        q0 = self.joints()
        step = self.small_step()
        self.expect(OK, 'movePTPJointRel', joint_points=step)
        self.idle()
        q1 = self.joints()
        if np.max(np.abs((q1 - q0) - step)) > 0.05:
            raise CheckFailed(f'moved by {np.round(q1 - q0, 3).tolist()}, expected {step}')
        self.expect(OK, 'movePTPJointAbs', joint_points=q0.tolist())
        self.idle()
        if np.max(np.abs(self.joints() - q0)) > 0.05:
            raise CheckFailed('movePTPJointAbs did not return to the start')
        return f'step {np.round(step, 2).tolist()}'

    def _per_kind_cartesian(self):
        pos = self.call('getFeedbackPosCartesian').pos
        for name in ('moveLinearCartesianRel', 'movePTPCartesianRel'):
            if self.kind == 'cartesian':
                self.expect(NG, name, car_point=self.rel((0, 0, 0)))
            else:
                self.expect(OK, name, car_point=self.rel((0, 0, -5.0)))
                self.idle()
                self.expect(OK, name, car_point=self.rel((0, 0, 5.0)))
                self.idle()
        for name in ('moveLinearCartesianAbs', 'movePTPCartesianAbs'):
            self.expect(NG if self.kind == 'cartesian' else OK, name, car_point=pos)
            self.idle()
        return {'cartesian': 'NG on a Cartesian robot'}.get(self.kind, 'OK on an arm')

    def _per_kind_circular(self):
        if self.kind == 'cartesian' and self.n == 1:
            self.expect(NG, 'moveCircularCartesianRel', car_point_r=self.rel((5, 5, 0)),
                        car_point_t=self.rel((0, 10, 0)))
            return 'NG on the 1-axis robot'
        self.expect(VALUE_ERR, 'moveCircularCartesianRel', car_point_r=self.rel((0, 5, 0)),
                    car_point_t=self.rel((0, 10, 0)))  # collinear
        if self.kind == 'cartesian':
            lim = self.call('getSoftLimitJoint').soft_limit
            q = self.joints()
            sx = 5.0 if q[0] < (lim[0].upper + lim[0].lower) / 2 else -5.0
            sy = 5.0 if q[1] < (lim[1].upper + lim[1].lower) / 2 else -5.0
            self.expect(OK, 'moveCircularCartesianRel', car_point_r=self.rel((sx, sy, 0)),
                        car_point_t=self.rel((0, 2 * sy, 0)))
            self.idle()
            d = self.joints() - q
            if abs(d[0]) > 0.05 or abs(d[1] - 2 * sy) > 0.05:
                raise CheckFailed(f'2-/3-axis arc ended at J1,J2 delta {d[:2].round(3).tolist()}')
            return 'arc in the J1 = X, J2 = Y frame'
        self.expect(OK, 'moveCircularCartesianRel', car_point_r=self.rel((5, 5, 0)),
                    car_point_t=self.rel((0, 10, 0)))
        self.idle()
        self.expect(OK, 'moveCircularCartesianRel', car_point_r=self.rel((-5, -5, 0)),
                    car_point_t=self.rel((0, -10, 0)))
        self.idle()

    def _gripper(self):
        if not self.gripper:
            self.expect(NG, 'closeGripper')
            return 'no gripper: NG'
        for name, kw in (('closeGripper', {}), ('moveGripper', {'angle_ratio': 50}),
                         ('openGripper', {})):
            self.expect(OK, name, **kw)
            self.idle()

    def _home(self):
        home = list(self.call('getHome').joint_point)
        self.expect(OK, 'setHome', joint_point=home)
        self.expect(OK, 'goHome')
        self.idle()
        if np.max(np.abs(self.joints() - home)) > 0.05:
            raise CheckFailed('goHome did not reach getHome')

    def _pause(self):
        r = self.expect(OK, 'pause')
        if 'ignor' not in r.return_id.comment.lower():
            raise CheckFailed('pause while idle should say it was ignored')
        self.expect(OK, 'resume')
        self.expect(OK, 'setSpeedJoint', spd_ratio=1)
        q0 = self.joints()
        step = np.array(self.small_step()) * 2.5
        self.expect(OK, 'movePTPJointRel', joint_points=step.tolist())
        time.sleep(0.05)
        r = self.expect(OK, 'pause')
        if 'ignor' in r.return_id.comment.lower():
            raise CheckFailed(f'pause during a motion was ignored: {r.return_id.comment!r}')
        self.until(lambda: self.call('getState').state & PAUSED, 'PAUSED bit set')
        self.at_rest('the arm braked to rest after pause')
        qa = self.joints()
        time.sleep(0.3)
        if np.max(np.abs(self.joints() - qa)) > 0.01:
            raise CheckFailed('moving while paused')
        self.expect(OK, 'resume')
        self.idle()
        if np.max(np.abs(self.joints() - (q0 + step))) > 0.05:
            raise CheckFailed('after resume the motion did not end at its target')
        self.expect(OK, 'setSpeedJoint', spd_ratio=50)
        self.expect(OK, 'movePTPJointAbs', joint_points=q0.tolist())
        self.idle()

    def _stop(self):
        self.expect(OK, 'setSpeedJoint', spd_ratio=1)
        q0 = self.joints()
        step = np.array(self.small_step()) * 2.5
        self.expect(OK, 'movePTPJointRel', joint_points=step.tolist())
        self.expect(OK, 'movePTPJointRel', joint_points=(-step).tolist())
        time.sleep(0.05)
        self.expect(OK, 'stop')
        self.idle()
        st = self.call('getState').state
        if st & (MOVING | BUFFER_FULL):
            raise CheckFailed(f'state 0x{st:x} after stop')
        self.expect(OK, 'setSpeedJoint', spd_ratio=50)
        self.expect(OK, 'movePTPJointAbs', joint_points=q0.tolist())
        self.idle()

    def _queue_full(self):
        self.expect(OK, 'setSpeedJoint', spd_ratio=1)
        step = np.array(self.small_step()) * 0.5  # long enough not to drain
        codes = []
        for k in range(1000):
            # back and forth: the queued steps never add up to more than one (an arm with
            # wide ranges would otherwise run into the floor or itself before the queue fills)
            sign = 1.0 if k % 2 == 0 else -1.0
            code = self.call('movePTPJointRel', joint_points=(sign * step).tolist()
                             ).return_id.id
            codes.append(code)
            if code != OK:
                break
        st = self.call('getState').state
        self.expect(OK, 'stop')
        self.expect(OK, 'setSpeedJoint', spd_ratio=50)
        self.idle()
        if codes[-1] != FULL:
            raise CheckFailed(f'after {len(codes)} motions the answer was {codes[-1]}')
        if not st & BUFFER_FULL:
            raise CheckFailed('queue full but state bit 0x08 not set')
        return f'full after {len(codes) - 1} motions'

    def _servo_off_motion(self):
        self.expect(OK, 'setSpeedJoint', spd_ratio=1)
        q0 = self.joints()
        step = np.array(self.small_step()) * 2.5
        self.expect(OK, 'movePTPJointRel', joint_points=step.tolist())
        time.sleep(0.1)
        self.expect(OK, 'servoOFF')
        time.sleep(0.2)
        st = self.call('getState').state
        qa = self.joints()
        time.sleep(0.3)
        if np.max(np.abs(self.joints() - qa)) > 0.01:
            raise CheckFailed('still moving after servoOFF')
        if st & (SERVO_ON | MOVING):
            raise CheckFailed(f'state 0x{st:x} after servoOFF')
        self.expect(OK, 'servoON')
        self.expect(OK, 'setSpeedJoint', spd_ratio=50)
        self.expect(OK, 'movePTPJointAbs', joint_points=q0.tolist())
        self.idle()

    def _alarms(self):
        from std_msgs.msg import Bool
        topic = f'{self.c.namespace}/emergency_stop' if self.c.namespace else '/emergency_stop'
        if not self.c.node.count_subscribers(topic):
            raise CheckSkipped(f'no subscriber on {topic}: the node offers no e-stop input')
        pub = self.c.node.create_publisher(Bool, topic, 10)
        try:
            # A message published before the node's subscription matched would be lost.
            self.until(lambda: pub.get_subscription_count() >= 1,
                       f'the node subscribed to {topic}')
            pub.publish(Bool(data=True))
            self.until(lambda: self.call('getState').state & ALARMED,
                       'ALARM bit after emergency stop')
            alarms = self.call('getActiveAlarm').alarms
            if not any(a.code == ALARM_EMERGENCY_STOP for a in alarms):
                raise CheckFailed(f'alarm 0x1 not listed: {[a.code for a in alarms]}')
            self.expect(STATUS_ERR, 'servoON')
            self.expect(STATUS_ERR, 'clearAlarms')
            pub.publish(Bool(data=False))
            # The release arrives on a topic: clearAlarms succeeds once the node has it.
            self.until(lambda: self.call('clearAlarms').return_id.id == OK,
                       'clearAlarms OK after the e-stop release')
            if list(self.call('getActiveAlarm').alarms):
                raise CheckFailed('alarms remain after clearAlarms')
            self.expect(OK, 'servoON')
        finally:
            self.c.node.destroy_publisher(pub)


def format_table(results: list[Check]) -> str:
    w = max(len(r.name) for r in results) if results else 10
    lines = [f'{"check":<{w}}  result  detail', '-' * (w + 30)]
    for r in results:
        res = 'SKIP' if r.passed is None else ('PASS' if r.passed else 'FAIL')
        lines.append(f'{r.name:<{w}}  {res:<6}  {r.detail}')
    n_pass = sum(1 for r in results if r.passed)
    n_fail = sum(1 for r in results if r.passed is False)
    n_skip = sum(1 for r in results if r.passed is None)
    lines.append(f'{n_pass} passed, {n_fail} failed' + (f', {n_skip} skipped' if n_skip else ''))
    return '\n'.join(lines)
