"""The ACT common operations (JARA_ARM's nine) and pause / resume / stop: the servo, the
alarms, the state bits and the measured positions, on the core's state machine.

:class:`CommonOps` is a part of :class:`~act_interface.core.actcore.ActCore` (its base): the
operations work on the core's state (servo, alarms, e-stop input, the executor and the
queue), declared here, under the core's lock.
"""

from __future__ import annotations

import threading
from typing import TYPE_CHECKING

import numpy as np

from act_interface.codes import ALARM_BACKEND_FAULT, ALARM_EMERGENCY_STOP
from act_interface.core.types import AlarmInfo, Answer, CarPos, ManipInfoData, Snapshot
from act_interface.errors import NotServoOnError, StatusError

if TYPE_CHECKING:
    from act_interface.backend import Backend
    from act_interface.core.arrival import CommandHistory
    from act_interface.core.queue import MotionQueue
    from act_interface.core.robot_units import RobotUnits
    from act_interface.core.safety import SafetyMonitor
    from act_interface.executor import MotionExecutor
    from act_interface.geometry import FloatArray
    from act_interface.kinematics import Kinematics
    from act_interface.robot import RobotConfig
    from act_interface.units import Units

__all__ = ['CommonOps', 'SERVO_ON_MAX_SPEED']

#: servoON is refused while a joint moves faster than this (rad/s | m/s): braking after a
#: servoOFF mid-motion (at rest the held arm measures below 1e-3).
SERVO_ON_MAX_SPEED = 0.01


class CommonOps:
    """servo, alarms, state, measured positions; pause, resume, stop (``op_*``)."""

    # the core's state (ActCore sets it)
    cfg: RobotConfig
    units: Units
    robot_units: RobotUnits
    kin: Kinematics
    backend: Backend
    executor: MotionExecutor
    queue: MotionQueue
    safety: SafetyMonitor
    commands: CommandHistory
    servo_on: bool
    alarms: dict[int, AlarmInfo]
    alarm_stamps: dict[int, int]
    estop_input: bool
    _lock: threading.RLock
    _pending: list
    _snapshot: Snapshot | None

    if TYPE_CHECKING:       # the core's own (ActCore)
        def snapshot(self) -> Snapshot: ...

        def joints_from_si(self, values: FloatArray) -> list[float]: ...

        def _tcp_now(self, q) -> np.ndarray: ...

        def _state_bits(self) -> int: ...

    def op_clearAlarms(self) -> Answer:
        with self._lock:
            if not self.alarms:
                return Answer('no active alarm (ignored)')
            still = []
            for code in list(self.alarms):
                cause = self._alarm_cause_present(code)
                if cause:
                    still.append(f'0x{code:x} ({cause})')
                else:
                    del self.alarms[code]
                    self.alarm_stamps.pop(code, None)
            if ALARM_EMERGENCY_STOP not in self.alarms:
                self.backend.clear_alarms()
            self.safety.acknowledge(self.alarms)
            if still:
                raise StatusError('alarm(s) not cleared, their cause is still present: '
                                  + '; '.join(still))
            # The commanded position restarts from where the arm is.
            self.executor.reset(self.snapshot().q, self._gripper_measured())
            self.commands.clear()
            return Answer('alarms cleared')

    def _alarm_cause_present(self, code: int) -> str:
        if code == ALARM_EMERGENCY_STOP and self.estop_input:
            return 'emergency stop still engaged: release it first'
        if code == ALARM_BACKEND_FAULT:
            return self.backend.fault() or self.snapshot().feedback_stale
        return ''

    def op_getActiveAlarm(self) -> Answer:
        with self._lock:
            return Answer(values={'alarms': list(self.alarms.values())})

    def _measured(self) -> Snapshot:
        """The snapshot, if its feedback is fresh (a stale one is no measurement of now)."""
        snap = self.snapshot()
        if not snap.feedback_fresh:
            raise StatusError(f'no fresh feedback from the arm: {snap.feedback_stale}')
        return snap

    def op_getFeedbackPosJoint(self) -> Answer:
        snap = self._measured()
        vals = self.joints_from_si(snap.q)
        if self.cfg.gripper is not None and len(snap.gripper_q):
            vals.append(float(snap.gripper_q[0] * self.units.length))
        return Answer(values={'pos': vals})

    def op_getManipInfo(self) -> Answer:
        c = self.cfg
        return Answer(values={'m_info': ManipInfoData(
            c.manufacturer, c.type_name, c.axis_num, int(c.cmd_cycle_ms),
            c.gripper is not None and self.backend.has_gripper)})

    def op_getState(self) -> Answer:
        with self._lock:
            return Answer(values={'state': self._state_bits()})

    def op_servoOFF(self) -> Answer:
        with self._lock:
            if not self.servo_on:
                return Answer('servo already off (ignored)')
            self._servo_off_locked('stopped by servoOFF')
            return Answer('servo off')

    def _servo_off_locked(self, reason: str) -> None:
        self.servo_on = False
        self.executor.halt()
        self.queue.discard()
        self.queue.abort_all(f'motion {reason}')
        self._pending.append(('servo', False))

    def op_servoON(self) -> Answer:
        with self._lock:
            if self.alarms:
                raise StatusError('servoON refused while an alarm is active: '
                                  + '; '.join(f'0x{a.code:x} {a.description}'
                                              for a in self.alarms.values())
                                  + ' (remove the cause, then clearAlarms)')
            if self.servo_on:
                return Answer('servo already on (ignored)')
            if not self.snapshot().feedback_fresh:
                raise StatusError(f'servoON refused: no fresh feedback from the arm: '
                                  f'{self.snapshot().feedback_stale}')
            # The motors take over at the measured position: not while the arm still brakes
            # after a servoOFF mid-motion (it would coast past them: tracking error).
            speed = float(np.max(np.abs(self.snapshot().qd))) if self.snapshot().qd.size else 0.0
            if speed > SERVO_ON_MAX_SPEED:
                raise StatusError(f'servoON refused: the arm is still braking ({speed:.3f} '
                                  f'rad/s or m/s); call servoON once it stands still')
            self.executor.reset(self.snapshot().q, self._gripper_measured())
            self.commands.clear()
            self._pending.append(('servo', True))
            self.servo_on = True
            return Answer('servo on')

    def _gripper_measured(self):
        if self.cfg.gripper is None or self._snapshot is None or not len(self._snapshot.gripper_q):
            return None
        return float(self._snapshot.gripper_q[0])

    def carpos_of(self, snap: Snapshot) -> CarPos:
        """The measured control point pose of a snapshot as an ACT CarPos."""
        elbow = self.kin.elbow_angle(snap.q)     # 0 without a swivel
        # FK with the offsets in force now (they may have changed since the snapshot).
        tcp = self._tcp_now(snap.q)
        return self.robot_units.carpos_from_si(tcp, elbow, self.kin.posture(snap.q))

    def op_getFeedbackPosCartesian(self) -> Answer:
        return Answer(values={'pos': self.carpos_of(self._measured())})

    # ------------------------------------------------------------------ pause/resume/stop ----

    def op_pause(self) -> Answer:
        with self._lock:
            if not self.executor.moving or self.executor.paused:
                return Answer('no motion to pause (ignored)' if not self.executor.paused
                              else 'already paused (ignored)')
            self.executor.pause()
            return Answer('pausing: decelerating along the path')

    def op_resume(self) -> Answer:
        with self._lock:
            if not self.executor.paused:
                return Answer('not paused (ignored)')
            if not self.servo_on:
                raise NotServoOnError('resume needs the servos on (servoON)')
            if self.alarms:
                raise StatusError('resume refused while an alarm is active (clearAlarms)')
            self.executor.resume()
            return Answer('resumed')

    def op_stop(self) -> Answer:
        with self._lock:
            if not self.servo_on or self.alarms:
                return Answer('servo off or alarm active: nothing to stop (ignored)')
            if not self.executor.moving and not self.executor.queue_length:
                return Answer('no motion (ignored)')
            self.queue.stop()  # the step reports every discarded id (after decelerating)
            return Answer('stopping: decelerating along the path, queue discarded')
