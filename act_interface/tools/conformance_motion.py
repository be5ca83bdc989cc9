"""The conformance kit's checks of the motion queue and the state machine, by their effects.

Gripper positions measured and the queue's order (move, close, move); home set elsewhere than
where the arm stands and reached; pause holding on the path and resume finishing it; stop and
servoOFF discarding the queue (the second queued motion never runs); a full queue; and the
alarms: the emergency stop, and soft limits crossed during motion (a limit tightened ahead of
a running motion: halt, the queue aborted, every motion refused, then only a way back in).
Motions run slowly (speed ratio 1-2 %) wherever the check must act while they run, and every
check that depends on that retries with a longer motion before it fails.
"""

from __future__ import annotations

import time

import numpy as np

from act_interface.codes import (
    ALARM_CARTESIAN_SOFT_LIMIT,
    ALARM_EMERGENCY_STOP,
    ALARM_JOINT_SOFT_LIMIT,
    ALARMED,
    BUFFER_FULL,
    MOVING,
    PAUSED,
    SERVO_ON,
)
from act_interface.errors import FULL_MOTION_QUEUE_ERR as FULL
from act_interface.errors import NG, NOT_SV_ON_ERR, OK, STATUS_ERR, VALUE_ERR
from act_interface.tools.conformance_check import CheckFailed, CheckSkipped

__all__ = ['AlarmChecks', 'MotionChecks']

JOINT_TOL = 0.05
#: a motion the check must act on while it runs: this fraction of each joint's range, slowly
SLOW_FRACTION = 0.05
SLOW_RATIO = 2
ATTEMPTS = 3


class _Inconclusive(Exception):
    """The motion ended before the check could act on it (a slower one is tried)."""


class MotionChecks:
    """Gripper, home, pause/resume, stop, queue full, servoOFF mid-motion."""

    def __init__(self, kit):
        self.k = kit

    def run(self) -> None:
        k = self.k
        k.check('gripper', 'gripper positions measured, queued in order with arm moves',
                self._gripper)
        k.check('home', 'setHome elsewhere, goHome reaches it, getHome reads it exactly',
                self._home)
        k.check('pause_resume', 'pause holds on the path, resume finishes it', self._pause)
        k.check('stop', 'stop halts the motion, the queued one never runs', self._stop)
        k.check('queue_full', 'queue full: FULL_MOTION_QUEUE_ERR for every motion, bit 0x08',
                self._queue_full)
        k.check('servo_off_motion', 'servoOFF during motion halts, the queue never runs',
                self._servo_off_motion)

    # ------------------------------------------------------------------ helpers
    def _slow_step(self, attempt: int) -> np.ndarray:
        return np.array(self.k.small_step(SLOW_FRACTION * (1 + attempt)))

    def _retrying(self, fn):
        """Run ``fn(attempt)`` until it is conclusive (a longer motion each time)."""
        k = self.k
        for attempt in range(ATTEMPTS):
            try:
                k.expect(OK, 'setSpeedJoint', spd_ratio=max(1, SLOW_RATIO - attempt))
                return fn(attempt)
            except _Inconclusive:
                k.call('stop')
                k.idle()
                k.expect(OK, 'setSpeedJoint', spd_ratio=50)
                k.expect(OK, 'movePTPJointAbs', joint_points=self._q0.tolist())
                k.idle()
            finally:
                k.call('setSpeedJoint', spd_ratio=50)
        raise CheckFailed(f'every motion ended before the check could act on it '
                          f'({ATTEMPTS} attempts, each slower)')

    def _under_way(self, q0, step, fraction: float = 0.1) -> None:
        """Wait until the motion from ``q0`` by ``step`` has covered ``fraction`` of it (the
        check acts on it in the middle of its path); inconclusive if it ended first."""
        k = self.k
        main = int(np.argmax(np.abs(step)))

        def along_or_ended():
            done = (k.joints()[main] - q0[main]) / step[main]
            return 'along' if done >= fraction else (None if k.state() & MOVING else 'ended')
        if k.until(along_or_ended, f'the motion covers {fraction:.0%} of its path',
                   poll=0.005) == 'ended':
            raise _Inconclusive()

    def _back(self, q0) -> None:
        k = self.k
        k.expect(OK, 'setSpeedJoint', spd_ratio=50)
        k.expect(OK, 'movePTPJointAbs', joint_points=[float(v) for v in q0])
        k.idle()
        k.at_rest()

    def _gripper_rest(self) -> float:
        k = self.k
        k.at_rest('the gripper stands still', gripper=True)
        return k.gripper_pos()

    # ------------------------------------------------------------------ gripper
    def _gripper(self):
        k = self.k
        if not k.gripper:
            for idl in ('closeGripper', 'openGripper'):
                k.expect(NG, idl)
            k.expect(NG, 'moveGripper', angle_ratio=50)
            return 'no gripper: NG'
        k.expect(OK, 'openGripper')
        k.idle()
        g_open = self._gripper_rest()
        k.move_ok('closeGripper')
        g_closed = self._gripper_rest()
        span = g_open - g_closed
        if span < 1.0:
            raise CheckFailed(f'closeGripper moved the gripper from {g_open:.3f} to '
                              f'{g_closed:.3f} mm: it did not close')
        k.move_ok('moveGripper', angle_ratio=25)
        g25 = self._gripper_rest()
        k.expect(OK, 'moveGripper', angle_ratio=75)
        k.idle()
        g75 = self._gripper_rest()
        f25, f75 = (g25 - g_closed) / span, (g75 - g_closed) / span
        if not (0.1 < f25 < 0.4 and 0.6 < f75 < 0.9):
            raise CheckFailed(f'moveGripper 25 / 75 % opened the gripper to {f25:.0%} / '
                              f'{f75:.0%} of its stroke')
        k.move_ok('openGripper')
        if abs(self._gripper_rest() - g_open) > 0.05 * span:
            raise CheckFailed('openGripper did not open the gripper fully again')
        order = self._gripper_order(g_open, g_closed)
        k.effect('closeGripper', 'moveGripper', 'openGripper')
        return f'stroke {span:.2f} mm, 25 % -> {f25:.0%}, 75 % -> {f75:.0%}; {order}'

    def _gripper_order(self, g_open: float, g_closed: float) -> str:
        """move, closeGripper, move queued at once run in that order: while the arm is away
        from the first move's target, the gripper is fully open (before) or closed (after)."""
        k = self.k
        q0 = k.joints()
        step = np.array(k.small_step(0.03))
        k.expect(OK, 'movePTPJointRel', joint_points=step.tolist())
        k.expect(OK, 'closeGripper')
        k.expect(OK, 'movePTPJointRel', joint_points=(-step).tolist())
        tol = 0.02 * (g_open - g_closed)
        bad, samples, t_end = [], 0, time.monotonic() + k.timeout
        while time.monotonic() < t_end:
            pos = k.call('getFeedbackPosJoint').pos
            q, g = np.array(pos[:k.n]), float(pos[k.n])
            samples += 1
            at_target = np.max(np.abs(q - (q0 + step))) <= JOINT_TOL
            if not at_target and g_closed + tol < g < g_open - tol:
                bad.append((q.round(2).tolist(), round(g, 2)))
            if not k.state() & MOVING:
                break
        k.at_rest()
        if bad:
            raise CheckFailed(f'the gripper moved while the arm was away from the first '
                              f'target: {bad[:3]}')
        if abs(self._gripper_rest() - g_closed) > tol or \
                np.max(np.abs(k.joints() - q0)) > JOINT_TOL:
            raise CheckFailed('move, close, move did not end closed where it started')
        k.move_ok('openGripper')
        return f'move, close, move in order ({samples} samples)'

    # ------------------------------------------------------------------ home
    def _home(self):
        k = self.k
        h0 = list(k.call('getHome').joint_point)
        q0 = k.joints()
        step = np.array(k.small_step(0.03))
        home = [float(v) for v in q0 + step]
        k.expect(OK, 'setHome', joint_point=home)
        got = list(k.call('getHome').joint_point)
        if got != home:
            raise CheckFailed(f'getHome reads {got}, setHome was given {home} (spec sec. 9: '
                              f'exactly)')
        k.move_ok('goHome')
        k.at_rest()
        if np.max(np.abs(k.joints() - home)) > JOINT_TOL:
            raise CheckFailed(f'goHome ended at {k.joints().round(3).tolist()}, not at the home '
                              f'set {np.round(home, 3).tolist()}')
        self._back(q0)
        k.expect(OK, 'goHome')
        k.idle()
        k.at_rest()
        if np.max(np.abs(k.joints() - home)) > JOINT_TOL:
            raise CheckFailed('goHome (service) did not reach the home set')
        self._back(q0)
        # a home outside the joint soft limits: goHome is refused, nothing moves
        lim = k.soft_limits()
        j = int(np.argmax(np.abs(step)))
        tight = lim.copy()
        tight[j, 1 if step[j] > 0 else 0] = q0[j] + step[j] / 2
        k.expect(OK, 'setSoftLimitJoint', soft_limit=k.limits(tight))
        try:
            k.expect(VALUE_ERR, 'goHome')
            if np.max(np.abs(k.joints() - q0)) > 1e-3:
                raise CheckFailed('a refused goHome moved the arm')
        finally:
            k.expect(OK, 'setSoftLimitJoint', soft_limit=k.limits(lim))
        k.expect(OK, 'setHome', joint_point=h0)
        if list(k.call('getHome').joint_point) != h0:
            raise CheckFailed('getHome does not read the restored home exactly')
        k.effect('setHome', 'getHome', 'goHome')
        return f'home {np.round(home, 2).tolist()} reached, outside the limits refused'

    # ------------------------------------------------------------------ pause / resume
    def _pause(self):
        k = self.k
        st0 = k.state()
        k.expect(OK, 'pause')          # idle: ignored
        k.expect(OK, 'resume')         # not paused: ignored
        if k.state() & PAUSED or (k.state() ^ st0) & (MOVING | PAUSED):
            raise CheckFailed('pause / resume while idle changed the state')
        self._q0 = k.joints()
        return self._retrying(self._pause_once)

    def _pause_once(self, attempt: int):
        k, q0 = self.k, self._q0
        step = self._slow_step(attempt)
        handle = k.goal('movePTPJointRel', joint_points=step.tolist())
        self._under_way(q0, step)
        k.expect(OK, 'pause')

        def paused_or_ended():
            st = k.state()
            return 'paused' if st & PAUSED else ('ended' if not st & MOVING else None)
        if k.until(paused_or_ended, 'PAUSED bit or the motion ending') == 'ended':
            if np.max(np.abs(k.joints() - (q0 + step))) <= JOINT_TOL:
                raise CheckFailed('pause during a motion did not pause it: it ran to its end')
            raise CheckFailed('the motion ended away from its target without PAUSED')
        k.at_rest('the arm holds after pause')
        held = k.joints()
        if np.max(np.abs(held - (q0 + step))) <= JOINT_TOL:
            k.call('resume')
            k.result(handle, 'movePTPJointRel')
            raise _Inconclusive()
        moved = np.abs(held - q0) / np.maximum(np.abs(step), 1e-9)
        if not k.state() & PAUSED or moved.max() >= 1.0:
            raise CheckFailed(f'paused: state 0x{k.state():x}, held at {moved.max():.0%} of '
                              f'the step')
        k.expect(OK, 'pause')          # already paused: ignored
        k.expect(OK, 'resume')
        k.until(lambda: not k.state() & PAUSED, 'PAUSED clear after resume')
        code = k.result(handle, 'movePTPJointRel')
        k.at_rest()
        if code != OK or np.max(np.abs(k.joints() - (q0 + step))) > JOINT_TOL:
            raise CheckFailed(f'after resume the motion ended {code} at '
                              f'{k.joints().round(3).tolist()}, not at its target')
        self._back(q0)
        k.effect('pause', 'resume')
        return f'held at {moved.max():.0%} of the step, resumed to the target'

    # ------------------------------------------------------------------ stop
    def _stop(self):
        k = self.k
        k.expect(OK, 'stop')           # idle: ignored
        self._q0 = k.joints()
        return self._retrying(self._stop_once)

    def _halted_between(self, q0, step, what: str) -> float:
        """The arm stands between ``q0`` and ``q0 + step``: the first motion was halted and
        the one queued behind it (another ``step``) never ran; returns the fraction done."""
        k = self.k
        k.idle()
        k.at_rest()
        done = (k.joints() - q0) / np.where(np.abs(step) > 1e-9, step, 1.0)
        main = np.abs(step) > 1e-9
        if np.any(done[main] > 1.0 + JOINT_TOL / np.abs(step[main])):
            raise CheckFailed(f'after {what} the arm went on to {done[main].max():.0%} of the '
                              f'first step: the queued motion ran')
        if np.all(done[main] >= 1.0 - JOINT_TOL / np.abs(step[main])):
            raise _Inconclusive()
        if k.state() & (MOVING | BUFFER_FULL):
            raise CheckFailed(f'state 0x{k.state():x} after {what}')
        return float(done[main].max())

    def _stop_once(self, attempt: int):
        k, q0 = self.k, self._q0
        step = self._slow_step(attempt)
        handle = k.goal('movePTPJointRel', joint_points=step.tolist())
        k.expect(OK, 'movePTPJointRel', joint_points=step.tolist())
        self._under_way(q0, step)
        k.expect(OK, 'stop')
        done = self._halted_between(q0, step, 'stop')
        k.result(handle, 'movePTPJointRel')
        k.node_time_passes()                # a motion left in the queue would start now
        k.at_rest()
        if np.max(np.abs(k.joints() - (q0 + done * step))) > JOINT_TOL or k.state() & MOVING:
            raise CheckFailed('the arm moved again after stop: the queue was not discarded')
        self._back(q0)
        k.effect('stop')
        return f'halted at {done:.0%} of the first motion; the second never ran'

    # ------------------------------------------------------------------ queue full
    def _queue_full(self):
        """Queue a slow motion and pause it at once (the queue holds: it cannot drain), fill the
        queue with short steps back and forth (the queued path stays within one step: all one
        way they could reach a joint limit or the floor), then every motion operation
        answers FULL_MOTION_QUEUE_ERR."""
        k = self.k
        k.expect(OK, 'setSpeedJoint', spd_ratio=1)
        q0 = k.joints()
        try:
            step = np.array(k.small_step(0.01)) * 0.5
            # a long first motion (seconds at 1 %): the pause reaches it while it runs even
            # on a loaded machine (a short one could end first, and the queue then drained)
            codes = [k.code('movePTPJointRel', joint_points=k.small_step(SLOW_FRACTION))]
            k.expect(OK, 'pause')
            for i in range(1, 1000):
                codes.append(k.code('movePTPJointRel',
                                    joint_points=(step if i % 2 == 0 else -step).tolist()))
                if codes[-1] != OK:
                    break
            st = k.state()
            if codes[-1] != FULL:
                raise CheckFailed(f'after {len(codes)} motions the answer was {codes[-1]}')
            if not st & BUFFER_FULL:
                raise CheckFailed('queue full but state bit 0x08 not set')
            k.refuse_every_motion(FULL, 'queue full', still=False)
            if not k.state() & BUFFER_FULL:
                raise CheckFailed('the paused queue drained')
        finally:
            k.call('stop')
            k.idle()
        self._back(q0)
        return f'full after {len(codes) - 1} motions; every motion operation refused'

    # ------------------------------------------------------------------ servo off
    def _servo_off_motion(self):
        self._q0 = self.k.joints()
        return self._retrying(self._servo_off_once)

    def _servo_off_once(self, attempt: int):
        k, q0 = self.k, self._q0
        step = self._slow_step(attempt)
        handle = k.goal('movePTPJointRel', joint_points=step.tolist())
        k.expect(OK, 'movePTPJointRel', joint_points=step.tolist())
        self._under_way(q0, step)
        k.expect(OK, 'servoOFF')
        k.until(lambda: not k.state() & (SERVO_ON | MOVING), 'servo off and nothing moving')
        done = self._halted_between(q0, step, 'servoOFF')
        if k.result(handle, 'movePTPJointRel') == OK:
            raise CheckFailed('the motion halted by servoOFF ended OK (as if finished)')
        k.until(lambda: k.code('servoON') == OK, 'servoON accepted once the arm stands')
        k.node_time_passes()
        k.at_rest()
        if np.max(np.abs(k.joints() - (q0 + done * step))) > JOINT_TOL or k.state() & MOVING:
            raise CheckFailed('the arm moved after servoON: the queue was not emptied')
        self._back(q0)
        return f'halted at {done:.0%}; nothing ran after servoON'


class AlarmChecks:
    """The emergency stop, and soft limits crossed during motion."""

    def __init__(self, kit):
        self.k = kit

    def run(self) -> None:
        k = self.k
        k.check('estop', 'emergency stop during motion: alarm 0x1, servo off, refusals',
                self._estop)
        k.check('limit_alarm_joint', 'a joint limit crossed during motion: alarm 0x4, halt, '
                'refusals, only a way back in', lambda: self._limit_alarm('joint'))
        k.check('limit_alarm_cartesian', 'the box crossed during motion: alarm 0x5, halt, '
                'refusals, only a way back in', lambda: self._limit_alarm('cartesian'))

    # ------------------------------------------------------------------ e-stop
    def _estop(self):
        from std_msgs.msg import Bool
        k = self.k
        topic = f'{k.c.namespace}/emergency_stop' if k.c.namespace else '/emergency_stop'
        if not k.c.node.count_subscribers(topic):
            raise CheckSkipped(f'no subscriber on {topic}')
        pub = k._estop = k.c.node.create_publisher(Bool, topic, 10)
        q0 = k.joints()
        try:
            k.until(lambda: pub.get_subscription_count() >= 1, f'the node subscribed to {topic}')
            k.expect(OK, 'setSpeedJoint', spd_ratio=SLOW_RATIO)
            step = np.array(k.small_step(SLOW_FRACTION))
            handle = k.goal('movePTPJointRel', joint_points=step.tolist())
            k.moving_away(q0)
            pub.publish(Bool(data=True))
            k.until(lambda: k.state() & ALARMED, 'ALARM bit after the emergency stop')
            if k.result(handle, 'movePTPJointRel') == OK:
                raise CheckFailed('the motion halted by the emergency stop ended OK')
            alarms = k.call('getActiveAlarm').alarms
            if not any(a.code == ALARM_EMERGENCY_STOP for a in alarms):
                raise CheckFailed(f'alarm 0x1 not listed: {[a.code for a in alarms]}')
            k.until(lambda: not k.state() & SERVO_ON, 'servo off after the emergency stop')
            k.refuse_every_motion(NOT_SV_ON_ERR, 'e-stop pressed')
            k.expect(STATUS_ERR, 'servoON')
            k.expect(STATUS_ERR, 'clearAlarms')
            pub.publish(Bool(data=False))
            # the release arrives on a topic: clearAlarms succeeds once the node has it
            k.until(lambda: k.code('clearAlarms') == OK, 'clearAlarms OK after the release')
            if k.call('getActiveAlarm').alarms:
                raise CheckFailed('alarms remain after clearAlarms')
            k.until(lambda: k.code('servoON') == OK, 'servoON accepted after clearAlarms')
            k.at_rest()
            if np.max(np.abs(k.joints() - (q0 + step))) <= JOINT_TOL:
                raise CheckFailed('the arm reached its target despite the emergency stop')
            k.effect('clearAlarms', 'getActiveAlarm')
            return 'halted, 0x1 listed, refused until released and cleared'
        finally:
            pub.publish(Bool(data=False))
            k.call('setSpeedJoint', spd_ratio=50)

    # ------------------------------------------------------------------ soft limits
    def _limit_alarm(self, which: str):
        """Tighten a limit ahead of a running motion: the arm crosses it."""
        k = self.k
        cart = which == 'cartesian'
        code_alarm = ALARM_CARTESIAN_SOFT_LIMIT if cart else ALARM_JOINT_SOFT_LIMIT
        lim0, box0 = k.soft_limits(), k.box()
        q0 = k.joints()
        p0, R0, cp0 = k.pose()
        j = 0
        sign = float(k.inward()[0]) if cart else (1.0 if q0[0] < lim0[0].mean() else -1.0)
        try:
            k.expect(OK, 'setSpeedJoint', spd_ratio=SLOW_RATIO)
            k.expect(OK, 'setSpeedCartesian', spd_ratio=SLOW_RATIO)
            if cart and k.arm:
                dist, name = 30.0, 'moveLinearCartesianRel'
                handle = k.goal(name, car_point=k.rel((sign * dist, 0, 0)))
                k.expect(OK, name, car_point=k.rel((sign * dist, 0, 0)))
            else:
                name = 'movePTPJointRel'
                span = lim0[j, 1] - lim0[j, 0]
                step = np.zeros(k.n)
                step[j] = sign * span * SLOW_FRACTION
                handle = k.goal('movePTPJointRel', joint_points=step.tolist())
                k.expect(OK, 'movePTPJointRel', joint_points=step.tolist())
                dist = abs(step[j])
            k.moving_away(q0, tol=0.2)
            ahead = 0.2 * dist
            for _attempt in range(ATTEMPTS):   # the arm moves on while the call travels
                if cart:
                    new = box0.copy()
                    limit = new[0, 1 if sign > 0 else 0] = k.pose()[0][0] + sign * ahead
                    xl, yl, zl = k.limits(new)
                    res = k.call('setSoftLimitCartesian', x_limit=xl, y_limit=yl, z_limit=zl)
                else:
                    new = lim0.copy()
                    limit = new[j, 1 if sign > 0 else 0] = k.joints()[j] + sign * ahead
                    res = k.call('setSoftLimitJoint', soft_limit=k.limits(new))
                if res.return_id.id != VALUE_ERR:
                    break
            if res.return_id.id == STATUS_ERR:
                raise CheckSkipped(f'refused while moving: {res.return_id.comment}')
            if res.return_id.id != OK:
                raise CheckFailed(f'the {which} limit ahead of the arm was refused: '
                                  f'{res.return_id.comment!r}')
            k.until(lambda: k.state() & ALARMED, f'alarm 0x{code_alarm:x} as the arm crosses')
            if k.result(handle, name) == OK:
                k.at_rest()
                travelled = (abs(k.pose()[0][0] - p0[0]) if cart and k.arm
                             else abs(k.joints()[j] - q0[j]))
                start = p0[0] if cart and k.arm else q0[j]
                # where the first motion ends, past the new limit (< 0: inside it)
                beyond = sign * (start + sign * dist - limit)
                if travelled > dist + 0.05 * dist or beyond < 0.05 * dist:
                    # the first motion ended before the limit took effect, or the limit (set
                    # late on a loaded machine, ahead of where the arm was then) lies beyond
                    # its end: the second one crossed it; nothing to judge
                    raise CheckSkipped(f'the limit took effect only after the first motion '
                                       f'ended ({travelled:.2f} of {dist:.2f} travelled, its end '
                                       f'{beyond:.2f} past the limit)')
                raise CheckFailed('the motion that crossed the limit ended OK')
            alarms = [a.code for a in k.call('getActiveAlarm').alarms]
            if code_alarm not in alarms:
                raise CheckFailed(f'alarm 0x{code_alarm:x} not listed: {alarms}')
            k.at_rest()
            travelled = (abs(k.pose()[0][0] - p0[0]) if cart and k.arm
                         else abs(k.joints()[j] - q0[j]))
            if travelled > 0.9 * dist:
                raise CheckFailed(f'the arm went on to {travelled:.2f} of {dist:.2f} after '
                                  f'crossing the limit (halt or queue abort missing)')
            k.refuse_every_motion(STATUS_ERR, f'alarm 0x{code_alarm:x}')
            k.until(lambda: k.code('clearAlarms') == OK, 'clearAlarms OK')
            again = self._settled_clear()
            detail = self._recovery(cart, sign, j) + (
                f' (an alarm came back {again}x while the arm settled after clearAlarms: '
                f'{"; ".join(self._came_back)})' if again else '')
            k.effect('getActiveAlarm', 'clearAlarms',
                     'setSoftLimitCartesian' if cart else 'setSoftLimitJoint')
            return f'alarm 0x{code_alarm:x}, halted, every motion refused; {detail}'
        finally:
            k.call('stop')
            k.until(lambda: k.code('clearAlarms') == OK or not k.state() & ALARMED,
                    'the alarm cleared')
            k.call('setSoftLimitJoint', soft_limit=k.limits(lim0))
            xl, yl, zl = k.limits(box0)
            k.call('setSoftLimitCartesian', x_limit=xl, y_limit=yl, z_limit=zl)
            k.call('setSpeedJoint', spd_ratio=50)
            k.call('setSpeedCartesian', spd_ratio=50)

    def _settled_clear(self) -> int:
        """Wait until the arm holds after clearAlarms; the times the alarm came back meanwhile
        (an arm halted right at a limit's margin may settle across it and back: cleared again,
        and reported in the check's detail)."""
        k = self.k
        again = 0
        self._came_back = []
        for _ in range(ATTEMPTS):
            k.at_rest('the arm holds after clearAlarms')
            if not k.state() & ALARMED:
                return again
            again += 1
            self._came_back += [f'0x{a.code:x} {a.description}'
                                for a in k.call('getActiveAlarm').alarms]
            k.until(lambda: k.code('clearAlarms') == OK, 'clearAlarms OK again')
        raise CheckFailed(f'the soft-limit alarm came back {again} times after clearAlarms with '
                          f'the arm standing still')

    def _recovery(self, cart: bool, sign: float, j: int) -> str:
        """spec sec. 9: outside a limit, a motion further out answers VALUE_ERR, a way back
        in is accepted and moves."""
        k = self.k
        q = k.joints()
        out_step = np.zeros(k.n)
        lim = k.soft_limits()
        out_step[j] = sign * 0.01 * (lim[j, 1] - lim[j, 0])
        if cart and k.arm:
            k.expect(VALUE_ERR, 'moveLinearCartesianRel', car_point=k.rel((sign * 5.0, 0, 0)))
            k.expect(VALUE_ERR, 'movePTPCartesianRel', car_point=k.rel((sign * 5.0, 0, 0)))
        else:
            k.expect(VALUE_ERR, 'movePTPJointRel', joint_points=out_step.tolist())
        if np.max(np.abs(k.joints() - q)) > 0.01:
            raise CheckFailed(f'a refused motion further out moved the arm by '
                              f'{np.abs(k.joints() - q).max():.4f}')
        if cart and k.arm:
            k.expect(OK, 'moveLinearCartesianRel', car_point=k.rel((-sign * 10.0, 0, 0)))
        else:
            k.expect(OK, 'movePTPJointRel', joint_points=(-3 * out_step).tolist())
        k.idle()
        k.at_rest()
        if np.max(np.abs(k.joints() - q)) < 0.05 or k.state() & ALARMED:
            raise CheckFailed('the way back in did not move the arm, or raised an alarm')
        return 'further out refused, back in accepted'
