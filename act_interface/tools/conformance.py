"""A black-box conformance kit for any node that offers the ACT interface over ROS 2.

It talks to the node only through its services, actions and topics (``ActClient``,
``joint_states``, ``status``), works out the robot kind from getManipInfo (the revision's
scope: 1-3 axes Cartesian, 4 SCARA, 5-7 articulated) and checks every operation for its
*effect*, not only its answer: a joint step measured, the second queued motion never running
after stop, home reached after setting it elsewhere, gripper positions measured, speeds and
accel times measured on ``joint_states``, limits refusing, offsets moving the reported pose,
alarms halting the arm.  A check is skipped only where the kind has no such feature
(:data:`SKIP_ALLOWED`, per axis count) or the feature lies outside the contract
(:data:`OPTIONAL`); any other skip fails.  Nothing depends on the wording of the node's
comments (a correct third-party node passes).  ``actctl conformance`` prints the table and
exits non-zero when a check fails.

The kit moves the robot (small motions around where it stands) and changes its settings
(restored at the end; the control point offset, which has no getter, is left at identity):
run it on a simulated arm or a cleared cell only.  Values in mm and deg (the node's default
units).  The checks live in :mod:`conformance_basic` (presence, getters, refusals, bad input,
moves per kind), :mod:`conformance_motion` (gripper, home, pause, stop, queue, servo off,
alarms), :mod:`conformance_settings` (speeds, accel times, limits, offsets) and
:mod:`conformance_edges` (the contract's edge cases, spec sections 8 and 9).
"""

from __future__ import annotations

import time
from collections import defaultdict

import numpy as np

from act_interface.codes import ALARMED, MOVING, SERVO_ON
from act_interface.errors import CODE_NAMES as NAMES
from act_interface.errors import NG, OK
from act_interface.robot import kind_with_axes
from act_interface.ros.operations import BY_IDL
from act_interface.tools.conformance_check import (
    Check,
    CheckFailed,
    CheckSkipped,
    angle_deg,
)

__all__ = ['Check', 'CheckFailed', 'CheckSkipped', 'Conformance', 'OPTIONAL', 'SKIP_ALLOWED',
           'angle_deg', 'format_table']

_NO_CARTESIAN = 'a 1-axis robot has no Cartesian motion (spec sec. 6: NG)'
_NO_BOX = 'a 1-axis robot has no Cartesian motion, so no Cartesian soft-limit box'
#: check id -> {axis count: why the kind has no such feature}; the only skips that pass
SKIP_ALLOWED: dict[str, dict[int, str]] = {
    'speed_cartesian': {1: _NO_CARTESIAN},
    'max_speed_cartesian': {1: _NO_CARTESIAN},
    'accel_cartesian': {1: _NO_CARTESIAN},
    'soft_limit_cartesian': {1: _NO_BOX},
    'limit_alarm_cartesian': {1: _NO_BOX},
    'path_box': {1: _NO_BOX},
    'offsets_box': {1: _NO_BOX},
    'cartesian_path_shape': {1: _NO_CARTESIAN},
}
#: check id -> the feature outside the contract a node may lack (skipped, not failed, when the
#: node shows it has none)
OPTIONAL: dict[str, str] = {
    'estop': 'an emergency_stop input topic (std_msgs/Bool)',
    'limit_alarm_joint': 'accepting setSoftLimitJoint while a motion runs',
    'limit_alarm_cartesian': 'accepting setSoftLimitCartesian while a motion runs',
}


class Conformance:
    """Run the checks against the node in ``namespace`` through ``client`` (an ActClient).

    :param settle_timeout: the upper bound of every wait for a condition (s); a passing node
        meets each condition long before it (waits poll, they never sleep a fixed time).
    """

    def __init__(self, client, settle_timeout: float = 120.0):
        self.c = client
        self.results: list[Check] = []
        self.timeout = settle_timeout
        #: ReturnId codes seen per operation: services, and results of action goals
        self.codes: dict[str, set[int]] = defaultdict(set)
        self.goal_codes: dict[str, set[int]] = defaultdict(set)
        #: operations whose effect a passing check observed
        self.effects: set[str] = set()
        self._effects_pending: set[str] = set()
        self.n = 0
        self.kind = 'unknown'
        self.gripper = False
        self.js = self.status = None

    # ------------------------------------------------------------------ running checks
    def check(self, check_id: str, name: str, fn) -> bool:
        """Run one check; its effects count only if it passes."""
        allowed = SKIP_ALLOWED.get(check_id, {}).get(self.n)
        if allowed:
            self.results.append(Check(name, None, f'skipped: {allowed}', check_id))
            return True
        self._effects_pending = set()
        try:
            detail = fn() or ''
            self.results.append(Check(name, True, detail, check_id))
            self.effects |= self._effects_pending
            return True
        except CheckFailed as exc:
            self.results.append(Check(name, False, str(exc), check_id))
        except CheckSkipped as exc:
            if check_id in OPTIONAL:
                self.results.append(Check(name, None, f'skipped (optional: '
                                          f'{OPTIONAL[check_id]}): {exc}', check_id))
                return True
            self.results.append(Check(name, False, f'skipped without an allowed reason: {exc}',
                                      check_id))
        except Exception as exc:  # noqa: BLE001 - a crash of a check is a failure, not the end
            self.results.append(Check(name, False, f'{type(exc).__name__}: {exc}', check_id))
        self.recover()
        return False

    def effect(self, *idls: str) -> None:
        """The running check observed the effect of these operations."""
        self._effects_pending.update(idls)

    def coverage(self) -> dict:
        """What this run exercised: codes per operation (services, goals) and effects seen."""
        return {'axis_num': self.n,
                'codes': {k: sorted(v) for k, v in sorted(self.codes.items())},
                'goal_codes': {k: sorted(v) for k, v in sorted(self.goal_codes.items())},
                'effects': sorted(self.effects)}

    # ------------------------------------------------------------------ calls
    def call(self, name, **kw):
        res = self.c.call(name, timeout=max(10.0, self.timeout / 4), **kw)
        self.codes[BY_IDL[name].idl if name in BY_IDL else name].add(res.return_id.id)
        return res

    def code(self, name, **kw) -> int:
        return self.call(name, **kw).return_id.id

    def expect(self, code: int, name: str, **kw):
        res = self.call(name, **kw)
        got = res.return_id.id
        if got != code:
            raise CheckFailed(f'{name} answered {NAMES.get(got, got)} ({res.return_id.comment!r}), '
                              f'expected {NAMES[code]}')
        if got != OK and not res.return_id.comment.strip():
            raise CheckFailed(f'{name} answered {NAMES[got]} without a comment')
        return res

    def expect_any(self, codes, name: str, **kw) -> int:
        """The answer must be one of ``codes`` (an operation the kind may lack: NG)."""
        res = self.call(name, **kw)
        if res.return_id.id not in codes:
            raise CheckFailed(f'{name} answered {NAMES.get(res.return_id.id)} '
                              f'({res.return_id.comment!r}), expected one of '
                              f'{[NAMES[c] for c in codes]}')
        return res.return_id.id

    def goal(self, name, **fields):
        """Send a motion as an action goal; the goal handle (accepted or not)."""
        return self.c.send_motion(name, timeout=max(60.0, self.timeout / 2), **fields)

    def result(self, handle, name: str) -> int:
        """The ReturnId code of a goal's result (recorded)."""
        if not handle.accepted:
            raise CheckFailed(f'the {name} goal was not accepted')
        code = self.c.result(handle, self.timeout, name).result.return_id.id
        self.goal_codes[name].add(code)
        return code

    def move(self, name, **fields) -> int:
        """A motion through its action, to its result; the result's code."""
        return self.result(self.goal(name, **fields), name)

    def move_ok(self, name, **fields) -> None:
        code = self.move(name, **fields)
        if code != OK:
            raise CheckFailed(f'the {name} goal ended {NAMES.get(code, code)}, expected OK')

    # ------------------------------------------------------------------ waits
    def until(self, predicate, what: str, poll: float = 0.02, timeout: float | None = None):
        """Poll ``predicate()`` until true (the node's answers and topics are asynchronous:
        wait for the condition, not a fixed time); CheckFailed after the settle timeout."""
        t_end = time.monotonic() + (self.timeout if timeout is None else timeout)
        while True:
            value = predicate()
            if value:
                return value
            if time.monotonic() > t_end:
                raise CheckFailed(f'{what}: not within {self.timeout:g} s')
            time.sleep(poll)

    def state(self) -> int:
        return self.call('getState').state

    def idle(self):
        self.until(lambda: not self.state() & MOVING, 'the robot comes to rest (MOVING clear)')

    def at_rest(self, what: str = 'the arm stands still', gripper: bool = False) -> None:
        """Wait until the node's status reports the arm (or the gripper) unmoved over 4
        consecutive messages: the node's own pace decides, not the wall clock."""
        rec = self.status
        rec.start()
        try:
            def still():
                if rec.count() < 4:
                    return False
                s = rec.latest(4)
                spread = np.ptp(s.g) if gripper else float(np.max(np.ptp(s.q, axis=0)))
                return spread <= (1e-2 if gripper else 1e-3)
            self.until(still, what, poll=0.01)
        finally:
            rec.stop()

    def node_time_passes(self, messages: int = 5) -> None:
        """Let the node run on for ``messages`` status messages (what it does meanwhile is
        what a check then looks at; its own pace, not the wall clock)."""
        rec = self.status
        rec.start()
        try:
            self.until(lambda: rec.count() >= messages, f'{messages} status messages')
        finally:
            rec.stop()

    def moving_away(self, q0, tol: float = 0.01):
        """Wait until the joints have left ``q0`` (a queued motion is under way)."""
        self.until(lambda: np.max(np.abs(self.joints() - q0)) > tol, 'the motion starts',
                   poll=0.005)

    # ------------------------------------------------------------------ readings
    def joints(self) -> np.ndarray:
        return np.array(self.call('getFeedbackPosJoint').pos[:self.n])

    def gripper_pos(self) -> float:
        return float(self.call('getFeedbackPosJoint').pos[self.n])

    def pose(self):
        """``(position mm, rotation 3x3, CarPosWithElbow)`` measured."""
        cp = self.call('getFeedbackPosCartesian').pos
        m = np.asarray(cp.car_pos.data, dtype=float).reshape(3, 4)
        return m[:, 3].copy(), m[:, :3].copy(), cp

    def soft_limits(self) -> np.ndarray:
        return np.array([(lv.lower, lv.upper) for lv in self.call('getSoftLimitJoint').soft_limit])

    def box(self) -> np.ndarray:
        r = self.call('getSoftLimitCartesian')
        return np.array([(lv.lower, lv.upper) for lv in (r.x_limit, r.y_limit, r.z_limit)])

    def small_step(self, fraction: float = 0.02) -> list[float]:
        """A joint step of ``fraction`` of each axis' soft range, towards its middle."""
        lim, q = self.soft_limits(), self.joints()
        return [float(s) for s in np.where(q < lim.mean(axis=1), 1.0, -1.0)
                * (lim[:, 1] - lim[:, 0]) * fraction]

    def inward(self) -> np.ndarray:
        """Per Cartesian axis, +1 or -1: towards the middle of the box from where it stands
        (on Cartesian robots, whose J1, J2, J3 are X, Y, Z: towards the middle of the joint
        ranges)."""
        if self.n <= 3:
            lim, q = self.soft_limits(), self.joints()
            out = np.ones(3)
            out[:self.n] = np.where(q < lim.mean(axis=1), 1.0, -1.0)
            return out
        p, _, _ = self.pose()
        return np.where(p < self.box().mean(axis=1), 1.0, -1.0)

    # ------------------------------------------------------------------ messages
    @staticmethod
    def carpos(xyz, R=None, elbow: float = 0.0, flag: int = 0):
        from act_interface_msgs.msg import CarPosWithElbow, HgMatrix
        R = np.eye(3) if R is None else np.asarray(R, dtype=float)
        m = np.hstack([R, np.asarray(xyz, dtype=float).reshape(3, 1)])
        return CarPosWithElbow(car_pos=HgMatrix(data=[float(v) for v in m.reshape(12)]),
                               elbow=float(elbow), struct_flag=int(flag))

    def rel(self, xyz, rpy_deg=(0.0, 0.0, 0.0), elbow: float = 0.0, flag: int = 0):
        from act_interface.geometry import rpy_to_matrix
        return self.carpos(xyz, rpy_to_matrix(*np.radians(rpy_deg)), elbow, flag)

    @staticmethod
    def hg(xyz, R=None):
        from act_interface_msgs.msg import HgMatrix
        R = np.eye(3) if R is None else np.asarray(R, dtype=float)
        m = np.hstack([R, np.asarray(xyz, dtype=float).reshape(3, 1)])
        return HgMatrix(data=[float(v) for v in m.reshape(12)])

    @staticmethod
    def limits(pairs):
        from act_interface_msgs.msg import LimitValue
        return [LimitValue(lower=float(lo), upper=float(hi)) for lo, hi in pairs]

    # ------------------------------------------------------------------ motion requests
    #: the motion operations and their families: the speed ratio of PTP (joint and Cartesian
    #: targets, goHome) is the joint one, of lines and circles the Cartesian one (spec sec. 5)
    FAMILY = {'moveLinearCartesianAbs': 'line', 'moveLinearCartesianRel': 'line',
              'movePTPCartesianAbs': 'ptp_cartesian', 'movePTPCartesianRel': 'ptp_cartesian',
              'moveCircularCartesianAbs': 'circle', 'moveCircularCartesianRel': 'circle',
              'movePTPJointAbs': 'joint', 'movePTPJointRel': 'joint', 'goHome': 'joint',
              'moveGripper': 'gripper', 'openGripper': 'gripper', 'closeGripper': 'gripper'}

    def supported(self, idl: str) -> bool:
        """Whether the kind has the motion operation (spec sec. 6; else it answers NG)."""
        fam = self.FAMILY[idl]
        if fam in ('line', 'ptp_cartesian'):
            return self.arm
        if fam == 'circle':
            return self.n >= 2
        if fam == 'gripper':
            return self.gripper
        return True

    def motion_requests(self, d: float = 2.0) -> dict[str, dict]:
        """A small valid request of every motion operation from where the arm stands (the
        request fields; ``d`` mm of Cartesian travel towards the middle of the box)."""
        q, step = self.joints(), self.small_step(0.01)
        p, R, cp = self.pose()
        s = self.inward() if self.has_cartesian else np.ones(3)
        via, tgt = np.array([d * s[0], d * s[1], 0.0]), np.array([0.0, 2 * d * s[1], 0.0])
        down = np.array([0.0, 0.0, d * s[2]])
        elbow = cp.elbow if self.n == 7 else 0.0
        line_abs = {'car_point': self.carpos(p + down, R, elbow)}
        line_rel = {'car_point': self.rel(down)}
        return {
            'movePTPJointAbs': {'joint_points': [float(v) for v in q + step]},
            'movePTPJointRel': {'joint_points': step},
            'goHome': {},
            'moveLinearCartesianAbs': line_abs, 'movePTPCartesianAbs': line_abs,
            'moveLinearCartesianRel': line_rel, 'movePTPCartesianRel': line_rel,
            'moveCircularCartesianAbs': {'car_point_r': self.carpos(p + via, R, elbow),
                                         'car_point_t': self.carpos(p + tgt, R, elbow)},
            'moveCircularCartesianRel': {'car_point_r': self.rel(via),
                                         'car_point_t': self.rel(tgt)},
            'moveGripper': {'angle_ratio': 50}, 'openGripper': {}, 'closeGripper': {},
        }

    def refuse_every_motion(self, code: int, what: str, skip=(), still: bool = True) -> int:
        """Every motion operation (a valid request) answers ``code``, or NG where the kind
        lacks it; the arm does not move (``still``).  Returns how many were asked."""
        if still:
            self.at_rest()
        q0 = self.joints()
        asked = 0
        for idl, req in self.motion_requests().items():
            if idl in skip:
                continue
            self.expect(code if self.supported(idl) else NG, idl, **req)
            asked += 1
        if still and np.max(np.abs(self.joints() - q0)) > 1e-3:
            raise CheckFailed(f'the arm moved while every motion was refused ({what})')
        return asked

    # ------------------------------------------------------------------ state of the kit
    @property
    def has_cartesian(self) -> bool:
        return self.n >= 2

    @property
    def arm(self) -> bool:
        """SCARA or articulated: linear and PTP Cartesian moves exist."""
        return self.n >= 4

    def baseline(self) -> None:
        """Read the settings the kit restores after each check (and at the end)."""
        self.base = {
            'soft_limit': self.soft_limits(), 'box': self.box(),
            'max_speed_joint': list(self.call('getMaxSpeedJoint').speed),
            'max_speed_cart': self.call('getMaxSpeedCartesian').speed,
            'min_accel_joint': self.call('getMinAccelTimeJoint').acl_time,
            'min_accel_cart': self.call('getMinAccelTimeCartesian').acl_time,
            'home': list(self.call('getHome').joint_point),
            'base_offset': list(self.call('getBaseOffset').offset.data),
        }

    def restore(self, ratio: int = 50) -> None:
        """The kit's working settings: the baseline values, ratios ``ratio`` %, identity
        offsets (answers ignored: a check reports its own failures)."""
        b = self.base
        wide = self.limits([(-1e6, 1e6)] * 3)
        self.call('setSoftLimitCartesian', x_limit=wide[0], y_limit=wide[1], z_limit=wide[2])
        self.call('setSoftLimitJoint', soft_limit=self.limits(b['soft_limit']))
        self.call('setMaxSpeedJoint', speed=b['max_speed_joint'])
        self.call('setMaxSpeedCartesian', speed=b['max_speed_cart'])
        for which in ('Joint', 'Cartesian'):
            t = b['min_accel_joint' if which == 'Joint' else 'min_accel_cart']
            self.call(f'setMinAccelTime{which}', acl_time=t)
            self.call(f'setAccelTime{which}', acl_time=t)
        self.call('setHome', joint_point=b['home'])
        self.call('setControlPointOffset', offset=self.hg([0.0, 0.0, 0.0]))
        self.call('setBaseOffset', offset=self.hg([0.0, 0.0, 0.0]))
        box = b['box']
        xl, yl, zl = self.limits(box)
        self.call('setSoftLimitCartesian', x_limit=xl, y_limit=yl, z_limit=zl)
        self.call('setSpeedJoint', spd_ratio=ratio)
        self.call('setSpeedCartesian', spd_ratio=ratio)

    def recover(self) -> None:
        """After a failed check: no motion, no alarm, servo on, the working settings."""
        try:
            from std_msgs.msg import Bool
            if self._estop is not None:
                self._estop.publish(Bool(data=False))
            self.call('stop')
            t_end = time.monotonic() + self.timeout
            while self.state() & ALARMED and time.monotonic() < t_end:
                self.call('clearAlarms')
                time.sleep(0.05)
            while not self.state() & SERVO_ON and time.monotonic() < t_end:
                self.call('servoON')
                time.sleep(0.05)
            self.idle()
            self.restore()
        except Exception:  # noqa: BLE001 - the next checks report what is still wrong
            pass

    # ------------------------------------------------------------------ the suite
    def run(self) -> list[Check]:
        from act_interface.tools.conformance_basic import BasicChecks
        from act_interface.tools.conformance_edges import EdgeChecks
        from act_interface.tools.conformance_motion import AlarmChecks, MotionChecks
        from act_interface.tools.conformance_observe import TopicRecorder
        from act_interface.tools.conformance_settings import SettingsChecks

        self._estop = None
        if not self.c.wait_for_node(timeout=30.0):
            self.results.append(Check('node answers getState', False, 'no answer within 30 s'))
            return self.results
        info = self.call('getManipInfo').m_info
        self.n = int(info.axis_num)
        self.kind = kind_with_axes(self.n) or 'unknown'
        self.gripper = bool(info.is_gripper)
        self.results.append(Check('getManipInfo', self.kind != 'unknown',
                                  f'{info.manufactur} / {info.type}: {self.n} axes -> '
                                  f'{self.kind}, cycle {info.cmd_cycle} ms, gripper '
                                  f'{self.gripper}', 'manip_info'))
        if self.kind == 'unknown':
            return self.results
        ns = self.c.namespace or ''
        self.js = TopicRecorder(self.c.node, 'joint_states', f'{ns}/joint_states', self.n)
        self.status = TopicRecorder(self.c.node, 'status', f'{ns}/status', self.n)
        try:
            self.call('stop')
            self.call('servoOFF')
            self.baseline()
            self.restore()
            self.call('setSpeedJoint', spd_ratio=0)       # as the node starts (spec sec. 5)
            self.call('setSpeedCartesian', spd_ratio=0)
            basic = BasicChecks(self)
            basic.run_servo_off()
            basic.run()
            MotionChecks(self).run()
            SettingsChecks(self).run()
            EdgeChecks(self).run()
            AlarmChecks(self).run()
        finally:
            self.recover()
            self.call('setBaseOffset', offset=self._hg_data(self.base['base_offset']))
            self.call('servoOFF')
            self.js.close()
            self.status.close()
        return self.results

    @staticmethod
    def _hg_data(data):
        from act_interface_msgs.msg import HgMatrix
        return HgMatrix(data=[float(v) for v in data])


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
