"""ActCore: the 44 ACT operations on plain values, free of ROS.

The node converts messages to the small dataclasses of :mod:`act_interface.core.types` and calls :meth:`ActCore.call`;
the control thread calls :meth:`ActCore.step` once per command cycle.  Every operation either
returns an :class:`Answer` or raises an :class:`~act_interface.errors.ActError`, which
:meth:`ActCore.call` turns into a code and a comment (``errors.to_return_id``).

Threading: one short lock (``_lock``) guards the state shared with the control loop; motion
commands are serialised by ``_motion_lock`` and plan *outside* ``_lock``, so a long plan never
stalls the loop.  The simulation is touched only by the control thread (requests such as
servo on/off and e-stop are handed over through flags).
"""

from __future__ import annotations

import threading
import time

import numpy as np

from act_interface import errors
from act_interface.core.settings_ops import SettingsOps
from act_interface.core.types import (  # noqa: F401 (re-exported: the node and tests use them)
    ALARM_CARTESIAN_SOFT_LIMIT,
    ALARM_COLLISION,
    ALARM_EMERGENCY_STOP,
    ALARM_JOINT_SOFT_LIMIT,
    ALARM_OVERLOAD,
    ALARM_OVERSPEED,
    ALARM_SIMULATION_FAULT,
    ALARM_TRACKING_ERROR,
    ALARMED,
    BUFFER_FULL,
    CART_LIMIT_MARGIN_M,
    FAULT,
    MOVING,
    PAUSED,
    SERVO_ON,
    SOFT_LIMIT_MARGIN,
    TRACKING_LIMIT,
    UNKNOWN,
    WARNING,
    AlarmInfo,
    Answer,
    CarPos,
    CartSpeed,
    Limit,
    ManipInfoData,
    MotionRecord,
    Snapshot,
)
from act_interface.core.validation import (
    finite_reasons,
    hg_matrix_reasons,
    joint_vector_reasons,
    ratio_reasons,
)
from act_interface.errors import (
    ActError,
    ActValueError,
    NotServoOnError,
    NotSupportedError,
    StatusError,
)
from act_interface.units import Units


class ActCore(SettingsOps):
    """One robot arm behind the ACT interface.

    :param cfg: the robot configuration.
    :param backend: the simulation (or a real driver) with the ``Simulation`` API.
    :param units: the ACT units of every value passed in and out.
    """

    def __init__(self, cfg, backend, units: Units | None = None):
        from act_interface.kinematics import Kinematics
        from act_interface.motion import MotionExecutor, MotionPlanner

        self.cfg = cfg
        self.sim = backend
        self.units = units or Units()
        self.kin = Kinematics(cfg)
        self.planner = MotionPlanner(self.kin, cfg)
        self.executor = MotionExecutor(cfg, cfg.queue_depth)
        self.n = cfg.axis_num
        self.cycle_s = cfg.cmd_cycle_ms / 1000.0
        kinds = [j.kind for j in cfg.joints]
        self._joint_kinds = kinds
        self._jscale = self.units.joint_scales(kinds)          # ACT per SI, per joint
        self._junits = self.units.joint_unit_names(kinds)
        self._jnames = [f'J{i + 1}' for i in range(self.n)]
        self._limit_margin = np.array([SOFT_LIMIT_MARGIN[k] for k in kinds])

        self._lock = threading.RLock()
        self._motion_lock = threading.Lock()
        # Settings (SI).
        self.max_speed_joint = np.array([j.max_speed for j in cfg.joints], dtype=float)
        self.min_accel_time_joint = float(max(j.min_accel_time for j in cfg.joints))
        self.accel_time_joint = self.min_accel_time_joint
        self.speed_ratio_joint = 0
        self.max_speed_cart = tuple(float(v) for v in cfg.max_speed_cartesian)
        self.min_accel_time_cart = float(cfg.min_accel_time_cartesian)
        self.accel_time_cart = self.min_accel_time_cart
        self.speed_ratio_cart = 0
        self.soft_limit_joint = np.array([[j.soft_lower, j.soft_upper] for j in cfg.joints])
        self.soft_limit_cart = np.array(cfg.cartesian_soft_limits, dtype=float).copy()
        self.robot_in_base = np.eye(4)
        self.tcp_in_flange = np.eye(4)
        self._offsets_seen = (None, None)   # cache of _tcp_now (offsets are replaced, not
        self._offsets_args = (None, None)   # modified in place: core_settings._set_offset)
        self.home = np.array(cfg.home, dtype=float).copy()
        # State.
        self.servo_on = False
        self.alarms: dict[int, AlarmInfo] = {}
        self.estop_input = False
        self._records: dict[int, MotionRecord] = {}
        self._epoch = 0          # bumps when the queue is discarded (stop, servo off, alarm)
        self._pending: list = []  # requests for the control thread: ('servo', bool), ('estop',)
        self._cycle = 0
        self._acked_contacts: set = set()
        self._contact_keys: set = set()
        self._limit_ack = False
        self._tracking_limit = np.array([TRACKING_LIMIT[k] for k in kinds])
        q0 = self.home.copy()
        self.sim.reset(q0, cfg.gripper.open if cfg.gripper else None)
        self.executor.reset(q0, cfg.gripper.open if cfg.gripper else None)
        self._snapshot = None
        self._read_feedback()

    # ------------------------------------------------------------------ conversions ----------

    def joints_to_si(self, values) -> np.ndarray:
        return np.asarray(values, dtype=float) / self._jscale

    def joints_from_si(self, values) -> list[float]:
        return [float(v) for v in np.asarray(values, dtype=float) * self._jscale]

    def _carpos_to_si(self, cp: CarPos, name: str, use_rotation: bool = True):
        reasons = hg_matrix_reasons(f'{name}.car_pos', cp.hg, check_rotation=use_rotation)
        reasons += finite_reasons(f'{name}.elbow', [cp.elbow])
        if reasons:
            raise ActValueError('; '.join(reasons))
        return self.units.hg_to_si(cp.hg), float(cp.elbow) / self.units.angle

    def _carpos_from_si(self, T, elbow_rad: float, struct_flag: int) -> CarPos:
        return CarPos(self.units.hg_from_si(T), float(elbow_rad * self.units.angle),
                      int(struct_flag))

    # ------------------------------------------------------------------ the control loop -----

    def step(self) -> Snapshot:
        """One command cycle: executor -> backend command -> physics -> feedback -> safety."""
        with self._lock:
            pending, self._pending = self._pending, []
            for req in pending:
                if req[0] == 'servo':
                    try:
                        self.sim.set_servo(req[1])
                    except ActError as exc:  # e.g. the e-stop was pressed meanwhile
                        self.servo_on = False
                        self.executor.halt()
                        self._abort_all(f'servo on failed: {exc}')
                elif req[0] == 'estop':
                    self.sim.emergency_stop()
            if self.servo_on and not self.alarms:
                sp = self.executor.step(self.cycle_s)
                self.sim.command(sp.q, sp.qd, sp.gripper)
                self._finish_motions(sp)
        self.sim.step()
        self._cycle += 1
        snap = self._read_feedback()
        self._safety_checks(snap)
        return snap

    def _finish_motions(self, sp) -> None:
        for mid in sp.finished:
            rec = self._records.pop(mid, None)
            if rec:
                rec.code, rec.comment = errors.OK, 'motion finished'
                rec.done.set()
        for mid in sp.aborted:
            rec = self._records.pop(mid, None)
            if rec:
                rec.code, rec.comment = errors.NG, rec.abort_reason
                rec.done.set()

    def _abort_all(self, reason: str) -> None:
        for rec in self._records.values():
            rec.code, rec.comment = errors.NG, reason
            rec.done.set()
        self._records.clear()

    def _tcp_now(self, q) -> np.ndarray:
        """``tcp_in_robot(q)`` with the offsets in force; an identity offset is skipped
        (bit-identical result, saves the inverse and two products in every cycle)."""
        rib, tif = self.robot_in_base, self.tcp_in_flange
        if rib is not self._offsets_seen[0] or tif is not self._offsets_seen[1]:
            eye = np.eye(4)
            self._offsets_seen = (rib, tif)
            self._offsets_args = (None if np.array_equal(rib, eye) else rib,
                                  None if np.array_equal(tif, eye) else tif)
        return self.kin.tcp_in_robot(q, *self._offsets_args)

    def _read_feedback(self) -> Snapshot:
        fb = self.sim.feedback()
        tcp = self._tcp_now(fb.q)
        with self._lock:
            snap = Snapshot(
                stamp_ns=time.time_ns(), q=np.array(fb.q), qd=np.array(fb.qd),
                effort=np.array(fb.effort),
                gripper_q=np.array([] if fb.gripper is None else [fb.gripper]),
                gripper_qd=np.array([] if fb.gripper is None else [fb.gripper_velocity]),
                gripper_effort=np.array([] if fb.gripper is None else [fb.gripper_force]),
                gripper_blocked=bool(fb.gripper_blocked),
                tcp_in_robot=tcp, state=self._state_bits(), alarms=list(self.alarms.values()),
                queue_length=self.executor.queue_length - (self.executor.active_id is not None),
                progress=float(self.executor.progress), cycle=self._cycle)
            self._snapshot = snap
        return snap

    def _safety_checks(self, snap: Snapshot) -> None:
        contacts = self.sim.contacts()
        keys = {(c.kind, c.link_a, c.link_b) for c in contacts}
        with self._lock:
            # Contacts acknowledged by clearAlarms may persist while the arm moves away;
            # only a new touching pair raises the alarm again.
            self._acked_contacts &= keys
            self._contact_keys = keys
            new = [c for c in contacts if (c.kind, c.link_a, c.link_b) not in self._acked_contacts]
        if new:
            self.raise_alarm(ALARM_COLLISION, FAULT,
                             'collision in simulation: ' + ', '.join(str(c) for c in new))
        if self.sim.emergency_stop_active and ALARM_EMERGENCY_STOP not in self.alarms:
            self.raise_alarm(ALARM_EMERGENCY_STOP, FAULT, 'emergency stop')
        if not self.servo_on:
            return
        if not self.alarms:
            # Measured far from commanded: blocked, overloaded or a motor too weak.
            err = np.abs(snap.q - self.executor.command()[0])
            if np.any(err > self._tracking_limit):
                i = int(np.argmax(err / self._tracking_limit))
                self.raise_alarm(ALARM_TRACKING_ERROR, FAULT,
                                 f'tracking error: joint {self._jnames[i]} is '
                                 f'{err[i] * self._jscale[i]:.3g} {self._junits[i]} from its '
                                 f'command (limit {self._tracking_limit[i] * self._jscale[i]:.3g}'
                                 f' {self._junits[i]}): blocked or overloaded')
                return
        if not self._limit_ack and self._all_inside(snap):
            return  # every cycle's case: the checks below would find nothing, change nothing
        outside = False
        for i, (qi, (lo, hi)) in enumerate(zip(snap.q, self.soft_limit_joint)):
            m = SOFT_LIMIT_MARGIN[self._joint_kinds[i]]
            if qi < lo - m or qi > hi + m:
                outside = True
                if self._limit_ack:
                    continue  # acknowledged by clearAlarms: the arm may move back inside
                v = qi * self._jscale[i]
                self.raise_alarm(ALARM_JOINT_SOFT_LIMIT, FAULT,
                                 f'joint {self._jnames[i]} at {v:.4g} {self._junits[i]} crossed '
                                 f'its soft limit {lo * self._jscale[i]:.4g} .. '
                                 f'{hi * self._jscale[i]:.4g} {self._junits[i]}')
                break
        if self.kin_supports_cartesian():
            p = snap.tcp_in_robot[:3, 3]
            for k, axis in enumerate('xyz'):
                lo, hi = self.soft_limit_cart[k]
                if p[k] < lo - CART_LIMIT_MARGIN_M or p[k] > hi + CART_LIMIT_MARGIN_M:
                    outside = True
                    if self._limit_ack:
                        continue
                    L = self.units.length
                    self.raise_alarm(ALARM_CARTESIAN_SOFT_LIMIT, FAULT,
                                     f'control point {axis} = {p[k] * L:.4g} '
                                     f'{self.units.length_name} crossed the Cartesian soft limit '
                                     f'{lo * L:.4g} .. {hi * L:.4g}')
                    break
        if not outside:
            self._limit_ack = False

    def _all_inside(self, snap: Snapshot) -> bool:
        """All joints and the control point inside their soft limits (with the margins)."""
        q, lim, m = snap.q, self.soft_limit_joint, self._limit_margin
        if not bool(np.all((q >= lim[:, 0] - m) & (q <= lim[:, 1] + m))):
            return False
        if not self.kin_supports_cartesian():
            return True
        p, box = snap.tcp_in_robot[:3, 3], self.soft_limit_cart
        return bool(np.all((p >= box[:, 0] - CART_LIMIT_MARGIN_M) &
                           (p <= box[:, 1] + CART_LIMIT_MARGIN_M)))

    def kin_supports_cartesian(self) -> bool:
        return not (self.cfg.kind == 'cartesian' and self.n == 1)

    def raise_alarm(self, code: int, type_: int, description: str) -> None:
        """Raise an alarm: the arm halts at once, the queue and every pending motion end."""
        with self._lock:
            if code in self.alarms:
                return
            self.alarms[code] = AlarmInfo(code, type_, description)
            self.executor.halt()
            self._epoch += 1
            self._abort_all(f'aborted by alarm 0x{code:x}: {description}')

    def emergency_stop(self) -> None:
        """The e-stop input: alarm 0x1 and servos off (released by :meth:`release_estop`)."""
        with self._lock:
            self.estop_input = True
            self._pending.append(('estop',))
            self._servo_off_locked('emergency stop')
            self.raise_alarm(ALARM_EMERGENCY_STOP, FAULT, 'emergency stop pressed')

    def release_estop(self) -> None:
        with self._lock:
            self.estop_input = False
            # Only a flag in the simulation: release at once so a clearAlarms right after
            # this sees the input released (no wait for the next control cycle).
            self.sim.release_emergency_stop()

    def snapshot(self) -> Snapshot:
        with self._lock:
            return self._snapshot

    def _state_bits(self) -> int:
        bits = 0
        if self.servo_on:
            bits |= SERVO_ON
        ex = self.executor
        # Busy from the moment a motion is queued (not only once it has started).
        if ex.moving or (ex.queue_length and not ex.paused):
            bits |= MOVING
        if self.alarms:
            bits |= ALARMED
        if self.executor.queue_length >= self.cfg.queue_depth:
            bits |= BUFFER_FULL
        if self.executor.paused:
            bits |= PAUSED
        return bits

    # ------------------------------------------------------------------ dispatch -------------

    def call(self, idl: str, **args) -> tuple[int, str, Answer | None]:
        """Run one operation by IDL name; never raises.

        :returns: ``(code, comment, answer)``; ``answer`` is ``None`` unless the code is OK.
        """
        method = getattr(self, 'op_' + idl, None)
        if method is None:
            return errors.NG, f'unknown operation {idl!r}', None
        try:
            ans = method(**args)
        except TypeError as exc:
            return errors.VALUE_ERR, f'{idl}: bad arguments: {exc}', None
        except Exception as exc:  # noqa: BLE001 - every failure becomes an answer
            code, comment = errors.to_return_id(exc)
            return code, comment, None
        return ans.code, ans.comment, ans

    def motion_record(self, motion_id: int) -> MotionRecord | None:
        with self._lock:
            return self._records.get(motion_id)

    # ------------------------------------------------------------------ common (9) -----------

    def op_clearAlarms(self) -> Answer:
        with self._lock:
            if not self.alarms:
                return Answer('no active alarm (ignored)')
            still = []
            for code, alarm in list(self.alarms.items()):
                cause = self._alarm_cause_present(code)
                if cause:
                    still.append(f'0x{code:x} ({cause})')
                else:
                    del self.alarms[code]
            if ALARM_EMERGENCY_STOP not in self.alarms:
                self.sim.clear_alarms()
            if ALARM_JOINT_SOFT_LIMIT not in self.alarms and \
                    ALARM_CARTESIAN_SOFT_LIMIT not in self.alarms:
                self._limit_ack = True  # until the arm is back inside its limits
            if ALARM_COLLISION not in self.alarms:
                # The collision is over once the arm stood still; the user may move it away.
                self._acked_contacts = set(self._contact_keys)
            if still:
                raise StatusError('alarm(s) not cleared, their cause is still present: '
                                  + '; '.join(still))
            # The commanded position restarts from where the arm is.
            self.executor.reset(self._snapshot.q, self._gripper_measured())
            return Answer('alarms cleared')

    def _alarm_cause_present(self, code: int) -> str:
        if code == ALARM_EMERGENCY_STOP and self.estop_input:
            return 'emergency stop still engaged: release it first'
        return ''

    def op_getActiveAlarm(self) -> Answer:
        with self._lock:
            return Answer(values={'alarms': list(self.alarms.values())})

    def op_getFeedbackPosJoint(self) -> Answer:
        snap = self.snapshot()
        vals = self.joints_from_si(snap.q)
        if self.cfg.gripper is not None and len(snap.gripper_q):
            vals.append(float(snap.gripper_q[0] * self.units.length))
        return Answer(values={'pos': vals})

    def op_getManipInfo(self) -> Answer:
        c = self.cfg
        return Answer(values={'m_info': ManipInfoData(c.manufacturer, c.type_name, c.axis_num,
                                                      int(c.cmd_cycle_ms), c.gripper is not None)})

    def op_getSoftLimitJoint(self) -> Answer:
        with self._lock:
            lim = self.soft_limit_joint.copy()
        return Answer(values={'soft_limit': [Limit(float(hi * s), float(lo * s))
                                             for (lo, hi), s in zip(lim, self._jscale)]})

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
        self._epoch += 1
        self._abort_all(f'motion {reason}')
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
            self.executor.reset(self._snapshot.q, self._gripper_measured())
            self._pending.append(('servo', True))
            self.servo_on = True
            return Answer('servo on')

    def _gripper_measured(self):
        if self.cfg.gripper is None or self._snapshot is None or not len(self._snapshot.gripper_q):
            return None
        return float(self._snapshot.gripper_q[0])


    def carpos_of(self, snap: Snapshot) -> CarPos:
        """The measured control point pose of a snapshot as an ACT CarPos."""
        elbow = self.kin.elbow_angle(snap.q) if self.n == 7 else 0.0
        # FK with the offsets in force now (they may have changed since the snapshot).
        tcp = self._tcp_now(snap.q)
        return self._carpos_from_si(tcp, elbow, self.kin.posture(snap.q))

    def op_getFeedbackPosCartesian(self) -> Answer:
        return Answer(values={'pos': self.carpos_of(self.snapshot())})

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
            for rec in self._records.values():
                rec.abort_reason = 'stopped by stop'
            self.executor.stop()  # the step reports every discarded id (after decelerating)
            self._epoch += 1
            return Answer('stopping: decelerating along the path, queue discarded')

    def cancel_motion(self, motion_id: int) -> bool:
        """Cancel one motion (action cancel): decelerate if it runs, drop it if it waits."""
        with self._lock:
            rec = self._records.get(motion_id)
            if rec is None:
                return False
            if motion_id == self.executor.active_id:
                rec.abort_reason = 'cancelled: decelerated to a stop on the path'
                dropped = self.executor.stop_current()
            else:
                rec.abort_reason = 'cancelled before it started'
                dropped = self.executor.remove(motion_id)
            for mid in dropped:
                if mid != motion_id and mid in self._records:
                    self._records[mid].abort_reason = (
                        f'dropped: it was queued after motion {motion_id}, which was cancelled')
            # Later queued motions started from this one's end; their plan is no longer valid.
            self._epoch += 1
            return True

    # ------------------------------------------------------------------ motions (12) ---------

    def _check_can_move(self, ratio_attr: str | None, ratio_op: str | None) -> None:
        if not self.servo_on:
            raise NotServoOnError('servo is off: call servoON before a motion')
        if self.alarms:
            raise StatusError('an alarm is active: ' + '; '.join(
                f'0x{a.code:x} {a.description}' for a in self.alarms.values())
                + ' (remove the cause, then clearAlarms)')
        if ratio_attr and getattr(self, ratio_attr) == 0:
            raise StatusError(f'the speed ratio is 0 %: set it with {ratio_op} (1 .. 100 %)')
        if self.executor.queue_length >= self.cfg.queue_depth:
            raise errors.QueueFullError(f'the motion queue is full ({self.cfg.queue_depth} '
                                        f'motions); wait for one to finish or stop')

    def _settings(self):
        from act_interface.motion import MotionSettings
        with self._lock:
            return MotionSettings(
                joint_max_speed=self.max_speed_joint.copy(),
                joint_speed_ratio=self.speed_ratio_joint / 100.0,
                joint_accel_time=self.accel_time_joint,
                joint_min_accel_time=self.min_accel_time_joint,
                joint_max_jerk=np.array([j.max_jerk for j in self.cfg.joints]),
                cart_max_speed=self.max_speed_cart,
                cart_speed_ratio=self.speed_ratio_cart / 100.0,
                cart_accel_time=self.accel_time_cart,
                cart_min_accel_time=self.min_accel_time_cart,
                cart_max_jerk=tuple(self.cfg.max_jerk_cartesian),
                joint_soft_limits=self.soft_limit_joint.copy(),
                cart_soft_limits=self.soft_limit_cart.copy(),
                robot_in_base=self.robot_in_base.copy(),
                tcp_in_flange=self.tcp_in_flange.copy())

    def _queue(self, idl: str, plan, ratio_attr: str | None, ratio_op: str | None) -> Answer:
        """Plan outside the state lock, then enqueue if nothing discarded the queue meanwhile.

        :param plan: ``plan(q_start, gripper_start, settings) -> Motion``.
        """
        with self._motion_lock:
            for _attempt in range(3):
                with self._lock:
                    self._check_can_move(ratio_attr, ratio_op)
                    epoch = self._epoch
                    q_start, g_start = self.executor.end_state()[:2]
                settings = self._settings()
                motion = plan(np.array(q_start, dtype=float), g_start, settings)
                with self._lock:
                    if epoch != self._epoch:
                        continue  # stopped while planning: plan again from the new state
                    self._check_can_move(ratio_attr, ratio_op)
                    mid = self.executor.enqueue(motion)
                    rec = self._records[mid] = MotionRecord(mid, idl)
                    return Answer(f'{idl} queued (motion {mid}, {motion.duration:.3f} s)',
                                  motion_id=mid, record=rec)
            raise StatusError('the queue kept being discarded while planning; try again')

    def _joint_target(self, joint_points, relative: bool, q_ref) -> np.ndarray:
        lim_act = self.soft_limit_joint * self._jscale[:, None]
        ref_act = np.asarray(q_ref) * self._jscale if relative else None
        reasons = joint_vector_reasons('joint_points', joint_points, self._jnames, self._junits,
                                       limits=lim_act, relative_to=ref_act)
        if reasons:
            raise ActValueError('; '.join(reasons))
        target = self.joints_to_si(joint_points)
        return target + np.asarray(q_ref) if relative else target

    def op_movePTPJointAbs(self, joint_points) -> Answer:
        self._joint_target(joint_points, False, None)  # validate before state checks
        return self._queue('movePTPJointAbs',
                           lambda q0, g0, s: self.planner.plan_ptp(
                               q0, self._joint_target(joint_points, False, q0), s),
                           'speed_ratio_joint', 'setSpeedJoint')

    def op_movePTPJointRel(self, joint_points) -> Answer:
        with self._lock:
            q_ref = self.executor.end_state()[0]
        self._joint_target(joint_points, True, q_ref)
        return self._queue('movePTPJointRel',
                           lambda q0, g0, s: self.planner.plan_ptp(
                               q0, self._joint_target(joint_points, True, q0), s),
                           'speed_ratio_joint', 'setSpeedJoint')

    def op_goHome(self) -> Answer:
        home = self.home.copy()
        return self._queue('goHome', lambda q0, g0, s: self.planner.plan_ptp(q0, home, s),
                           'speed_ratio_joint', 'setSpeedJoint')

    # Cartesian targets ------------------------------------------------------------------

    def _require_cartesian(self, idl: str, family: str) -> None:
        kind, n = self.cfg.kind, self.n
        if kind == 'cartesian' and (family in ('linear', 'ptp') or n == 1):
            raise NotSupportedError(
                f'{idl} is not available on a {n}-axis Cartesian robot (the spec answers NG); '
                f'use movePTPJointAbs/Rel with joint values in mm'
                + ('' if n == 1 or family == 'circular' else
                   ', or moveCircularCartesianAbs/Rel'))

    def _reference_pose(self, q_ref, arm_frame: bool) -> np.ndarray:
        if arm_frame:
            return self.kin.tcp_in_robot(q_ref)
        return self.kin.tcp_in_robot(q_ref, self.robot_in_base, self.tcp_in_flange)

    def _resolve(self, cp: CarPos, name: str, relative: bool, T_ref) -> tuple[np.ndarray, float]:
        """Target pose (SI, robot frame or arm frame) from an ACT CarPos, per-kind rules."""
        use_rot = not (self.cfg.kind == 'cartesian')
        T, elbow = self._carpos_to_si(cp, name, use_rotation=use_rot)
        if relative:
            out = np.eye(4)
            out[:3, 3] = T_ref[:3, 3] + T[:3, 3]
            out[:3, :3] = T[:3, :3] @ T_ref[:3, :3] if use_rot else T_ref[:3, :3]
            T = out
        if self.cfg.kind == 'cartesian':
            # Rotations ignored (and z on the 2-axis robot): keep the reference's.
            T[:3, :3] = T_ref[:3, :3]
            if self.n == 2:
                T[2, 3] = T_ref[2, 3]
        return T, elbow

    def _cart_ik(self, T, elbow, flag, q_seed, s, arm_frame: bool):
        if arm_frame:
            return self.kin.ik(T, q_seed, struct_flag=flag, elbow=elbow,
                               limits=s.joint_soft_limits)
        return self.kin.ik(T, q_seed, struct_flag=flag, elbow=elbow,
                           robot_in_base=s.robot_in_base, tcp_in_flange=s.tcp_in_flange,
                           limits=s.joint_soft_limits)

    def _check_cart_box(self, T, s, what: str, arm_frame: bool) -> None:
        if arm_frame:
            return
        L = self.units.length
        for k, axis in enumerate('xyz'):
            lo, hi = s.cart_soft_limits[k]
            v = T[k, 3]
            if v < lo - 1e-9 or v > hi + 1e-9:
                raise errors.CartesianLimitError(axis, v * L, lo * L, hi * L,
                                                 self.units.length_name, where=what)

    def _elbow_for(self, cp: CarPos, elbow_si: float, T_ref_elbow: float, relative: bool):
        if self.n != 7 or (cp.struct_flag & 0x40):
            return None
        return elbow_si + (T_ref_elbow if relative else 0.0)

    def _move_ptp_cartesian(self, idl: str, cp: CarPos, relative: bool) -> Answer:
        self._require_cartesian(idl, 'ptp')
        self._carpos_to_si(cp, 'car_point')  # validate before state checks

        def plan(q0, g0, s):
            T_ref = self._reference_pose(q0, False)
            T, elbow = self._resolve(cp, 'car_point', relative, T_ref)
            self._check_cart_box(T, s, 'target', False)
            el = self._elbow_for(cp, elbow, self.kin.elbow_angle(q0), relative)
            res = self._cart_ik(T, el if el is not None else 0.0,
                                cp.struct_flag | (0x40 if el is None and self.n == 7 else 0),
                                q0, s, False)
            return self.planner.plan_ptp(q0, res.q, s)

        return self._queue(idl, plan, 'speed_ratio_joint', 'setSpeedJoint')

    def _move_cart_path(self, idl: str, family: str, cps: list[CarPos], relative: bool) -> Answer:
        self._require_cartesian(idl, family)
        arm_frame = self.cfg.kind == 'cartesian' and self.n == 2
        names = ['car_point'] if len(cps) == 1 else ['car_point_r', 'car_point_t']
        for cp, name in zip(cps, names):
            self._carpos_to_si(cp, name, use_rotation=self.cfg.kind != 'cartesian')

        def plan(q0, g0, s):
            T_ref = self._reference_pose(q0, arm_frame)
            e_ref = self.kin.elbow_angle(q0) if self.n == 7 else 0.0
            targets = []
            elbows = []
            for cp, name in zip(cps, names):
                T, elbow = self._resolve(cp, name, relative, T_ref)
                self._check_cart_box(T, s, name, arm_frame)
                targets.append(T)
                elbows.append(self._elbow_for(cp, elbow, e_ref, relative))
            # The goal must be reachable in the requested posture; the path keeps its branch.
            cp_t = cps[-1]
            el = elbows[-1]
            goal = self._cart_ik(targets[-1], el if el is not None else 0.0,
                                 cp_t.struct_flag | (0x40 if el is None and self.n == 7 else 0),
                                 q0, s, arm_frame)
            # Ignored components: plan to the pose the arm really reaches.
            T_goal = (self.kin.tcp_in_robot(goal.q) if arm_frame else
                      self.kin.tcp_in_robot(goal.q, s.robot_in_base, s.tcp_in_flange))
            T_goal[:3, 3] = targets[-1][:3, 3]
            if family == 'linear':
                return self.planner.plan_linear(q0, T_goal, s, elbow=el)
            return self.planner.plan_circular(q0, targets[0], T_goal, s, elbow=el)

        return self._queue(idl, plan, 'speed_ratio_cart', 'setSpeedCartesian')

    def op_movePTPCartesianAbs(self, car_point) -> Answer:
        return self._move_ptp_cartesian('movePTPCartesianAbs', car_point, False)

    def op_movePTPCartesianRel(self, car_point) -> Answer:
        return self._move_ptp_cartesian('movePTPCartesianRel', car_point, True)

    def op_moveLinearCartesianAbs(self, car_point) -> Answer:
        return self._move_cart_path('moveLinearCartesianAbs', 'linear', [car_point], False)

    def op_moveLinearCartesianRel(self, car_point) -> Answer:
        return self._move_cart_path('moveLinearCartesianRel', 'linear', [car_point], True)

    def op_moveCircularCartesianAbs(self, car_point_r, car_point_t) -> Answer:
        return self._move_cart_path('moveCircularCartesianAbs', 'circular',
                                    [car_point_r, car_point_t], False)

    def op_moveCircularCartesianRel(self, car_point_r, car_point_t) -> Answer:
        return self._move_cart_path('moveCircularCartesianRel', 'circular',
                                    [car_point_r, car_point_t], True)

    # Gripper ------------------------------------------------------------------------------

    def op_moveGripper(self, angle_ratio) -> Answer:
        return self._gripper('moveGripper', angle_ratio)

    def op_openGripper(self) -> Answer:
        return self._gripper('openGripper', 100)

    def op_closeGripper(self) -> Answer:
        return self._gripper('closeGripper', 0)

    def _gripper(self, idl: str, ratio) -> Answer:
        if self.cfg.gripper is None:
            raise NotSupportedError(f'{idl}: this robot has no gripper')
        reasons = ratio_reasons('angle_ratio', ratio)
        if reasons:
            raise ActValueError(reasons[0])
        goal = self.cfg.gripper.position(float(ratio))
        return self._queue(idl, lambda q0, g0, s: self.planner.plan_gripper(q0, g0, goal),
                           None, None)

