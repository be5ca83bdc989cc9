"""ActCore: the 44 ACT operations on plain values, free of ROS.

The node converts messages to the small dataclasses of :mod:`act_interface.core.types` and calls
:meth:`ActCore.call`; the control thread calls :meth:`ActCore.step` once per command cycle.
Every operation either returns an :class:`Answer` or raises an
:class:`~act_interface.errors.ActError`, which :meth:`ActCore.call` turns into a code and a
comment (``errors.to_return_id``).

The core is composed of one object per responsibility: the settings and their operations
(:mod:`~act_interface.core.settings`), the motion operations and their Cartesian targets
(:mod:`~act_interface.core.motions`, :mod:`~act_interface.core.targets`), the motion queue
(:mod:`~act_interface.core.queue`) and the safety monitor (:mod:`~act_interface.core.safety`);
this class holds the state machine (servo, alarms, e-stop; its operations in
:mod:`~act_interface.core.common_ops`), the control loop and the dispatch.

The arm is a :class:`~act_interface.backend.Backend` (the PyBullet simulation, or a
ros2_control arm): the core commands and reads it through that interface only.  A backend
whose feedback lags the command (``immediate_feedback`` false) gets its tracking checked
against the commanded path and its motions ended once the arm arrived
(:mod:`~act_interface.core.arrival`); its ``fault()`` (stale feedback, a missing controller)
raises alarm 0x404 before anything is commanded in that cycle.

Threading: one short lock (``_lock``) guards the state shared with the control loop; motion
commands are serialised by the queue and plan *outside* ``_lock``, so a long plan never stalls
the loop.  The backend is touched only by the control thread (requests such as servo on/off
and e-stop are handed over through flags).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from act_interface import errors
from act_interface.backend import Backend, JointCommand
from act_interface.codes import (
    ALARM_BACKEND_FAULT,
    ALARM_EMERGENCY_STOP,
    ALARMED,
    FAULT,
    MOVING,
    SERVO_ON,
)
from act_interface.core.arrival import ArrivalGate, CommandHistory
from act_interface.core.common_ops import CommonOps
from act_interface.core.gripper_command import GripperCommandOps, GripperOutcome
from act_interface.core.motions import MotionOps
from act_interface.core.planchecks import PlanningChecks
from act_interface.core.queue import MotionQueue
from act_interface.core.robot_units import RobotUnits
from act_interface.core.safety import SafetyMonitor
from act_interface.core.settings import SettingsOps
from act_interface.core.trajectories import TrajectoryOps
from act_interface.core.trajectory_goal import TrajectoryGoal
from act_interface.core.trajectory_monitor import TrajectoryRun
from act_interface.core.types import (
    AlarmInfo,
    Answer,
    CarPos,
    CartSpeed,
    Limit,
    MotionRecord,
    Snapshot,
)
from act_interface.errors import ActError, NotServoOnError, StatusError
from act_interface.executor import MotionExecutor
from act_interface.geometry import FloatArray, none_if_identity
from act_interface.motion import MotionPlanner, MotionSettings
from act_interface.robot import RobotConfig
from act_interface.units import Units

if TYPE_CHECKING:
    from act_interface.motion.collision import CollisionCheck

# CarPos, CartSpeed, Limit: ros/convert.py still reads them from this module
__all__ = ['ActCore', 'CarPos', 'CartSpeed', 'Limit']


class ActCore(CommonOps):
    """One robot arm behind the ACT interface.

    :param cfg: the robot configuration.
    :param backend: the arm: a :class:`~act_interface.backend.Backend` (the simulation, a
        ros2_control arm).
    :param units: the ACT units of every value passed in and out.
    :param collision_check: refuse motions that collide at planning time (self, floor, the
        cell's fixed ``objects``), in a collision world of the core's own
        (:meth:`set_collision_check` changes it).
    :param objects: the cell's boxes (:class:`~act_interface.sim.BoxSpec` items or the node's
        ``objects`` text) for the collision check.
    :param blend_radius_m: blend consecutive arm motions within this radius of each target
        (0: stop at every target, the spec's behaviour; :meth:`set_blend_radius`).
    :param now_ns: the node's clock (ns), for the stamps of alarms (:attr:`alarm_stamps`);
        default the wall clock.
    """

    def __init__(self, cfg: RobotConfig, backend: Backend, units: Units | None = None,
                 collision_check: bool = True, objects: Sequence[object] | str = (),
                 blend_radius_m: float = 0.0, now_ns: Callable[[], int] | None = None) -> None:
        from act_interface.kinematics import Kinematics  # Pinocchio: loaded with a core only

        self.cfg = cfg
        self.backend = backend
        self._now_ns = now_ns or time.time_ns
        self.units = units or Units()
        # the kinematics' and the planner's messages name values in the node's units
        self.kin = Kinematics(cfg, self.units)
        self.planner = MotionPlanner(self.kin, cfg, self.units)
        self.executor = MotionExecutor(cfg, cfg.queue_depth)
        self.n = cfg.axis_num
        self.cycle_s = cfg.cmd_cycle_s
        self.robot_units = RobotUnits(cfg, self.units)
        self._lock = threading.RLock()
        # State.
        self.servo_on = False
        self.alarms: dict[int, AlarmInfo] = {}
        #: node time (ns) at which each active alarm was raised
        self.alarm_stamps: dict[int, int] = {}
        self.estop_input = False
        self._pending: list = []  # requests for the control thread: ('servo', bool), ('estop',)
        self._cycle = 0
        self._snapshot: Snapshot | None = None     # set by _read_feedback below
        # cache of _tcp_now (the settings are replaced, never changed: offsets keep their identity)
        self._offsets_seen: tuple[FloatArray | None, FloatArray | None] = (None, None)
        self._offsets_args: tuple[FloatArray | None, FloatArray | None] = (None, None)
        # The parts.
        self.settings_ops = SettingsOps(
            cfg, self.robot_units, self.kin.spec, self._lock, measured_q=lambda: self.snapshot().q,
            measured_tcp=lambda: self._tcp_now(self.snapshot().q),
            motions_pending=lambda: self.executor.moving or self.executor.queue_length,
            fk=self.kin.tcp_in_robot)
        self.checks = PlanningChecks(cfg, self.planner, lambda: self.settings,
                                     objects, collision_check, blend_radius_m)
        self.queue = MotionQueue(self.executor, self._lock, self._check_can_move,
                                 self._settings_from, self.checks.check,
                                 self.checks.blend)
        self.motions = MotionOps(cfg, self.kin, self.planner, self.queue, self.robot_units,
                                 lambda: self.settings, self._queue_end)
        self.safety = SafetyMonitor(self.robot_units, self.kin.spec, self.raise_alarm, self._lock)
        # the standard ROS entry points (FollowJointTrajectory, GripperCommand): not ACT ops
        self.trajectories = TrajectoryOps(cfg, self.planner, self.queue, self._lock,
                                          self.executor, self.cycle_s, self._check_can_move)
        self.gripper_commands = GripperCommandOps(cfg, self.planner, self.queue)
        self._gripper_force: float | None = None
        self._ops = {name[3:]: getattr(part, name)
                     for part in (self, self.settings_ops, self.motions)
                     for name in dir(part) if name.startswith('op_')}
        if cfg.gripper is not None and not backend.has_gripper:
            for idl in ('moveGripper', 'openGripper', 'closeGripper'):
                self._ops[idl] = self._no_gripper
        # A lagging backend: tracking against the recent commands, motions end on arrival.
        self.lagging = not backend.immediate_feedback
        # a controller that takes a new trajectory late gets every change announced ahead
        self.executor.lead_s = float(backend.command_lead_s) if self.lagging else 0.0
        self._window = int(np.ceil(backend.tracking_window_s / self.cycle_s)) if self.lagging \
            else 1
        # a feedback up to its timeout old is checked against the window before it was measured
        age = int(np.ceil(backend.feedback_timeout_s / self.cycle_s)) if self.lagging else 0
        self.commands = CommandHistory(self._window + age + 1, self.n)
        self._feedback_ns = 0
        self.arrivals = (ArrivalGate(self.queue, backend, self.commands,
                                     self._arrival_tolerance(), backend.arrival_timeout_s,
                                     self.cycle_s, self.raise_alarm, self.robot_units)
                         if self.lagging else None)
        q0 = np.array(self.settings.home, dtype=float)
        self.backend.start(q0, cfg.gripper.open if cfg.gripper else None)
        self.executor.reset(q0, cfg.gripper.open if cfg.gripper else None)
        self._read_feedback()

    @property
    def sim(self) -> Backend:
        """The backend under its first name (the simulation's tests and benchmarks use it)."""
        return self.backend

    def _arrival_tolerance(self) -> np.ndarray:
        from act_interface.units import PRISMATIC
        b = self.backend
        return np.array([b.arrival_tolerance_m if k == PRISMATIC else b.arrival_tolerance_rad
                         for k in self.robot_units.joint_kinds])

    def _no_gripper(self, **_args) -> Answer:
        raise errors.NotSupportedError(
            f'the {self.backend.name} backend has no gripper connected (set gripper_action)')

    # ------------------------------------------------------------------ planning checks -----

    def set_collision_check(self, enabled: bool) -> None:
        """Switch the planning-time collision check on or off (the simulation's runtime
        alarm 0x401 stays either way)."""
        self.checks.set_collision_check(enabled)

    def set_blend_radius(self, radius_m: float) -> None:
        """Blend consecutive arm motions within ``radius_m`` of each target (0: off)."""
        self.checks.set_blend_radius(radius_m)

    @property
    def collision_check(self) -> bool:
        return self.checks.collision_check

    @property
    def collisions(self) -> CollisionCheck | None:
        """The :class:`~act_interface.motion.collision.CollisionCheck` (``None`` until on)."""
        return self.checks.collisions

    @property
    def blend_radius_m(self) -> float:
        return self.checks.blend_radius_m

    def close(self) -> None:
        """Release the collision world (the backend is the caller's)."""
        self.checks.close()

    @property
    def settings(self) -> MotionSettings:
        """The settings in force (a frozen value: read it once for a consistent set)."""
        return self.settings_ops.current

    @property
    def _records(self) -> dict[int, MotionRecord]:
        return self.queue.records

    # ------------------------------------------------------------------ conversions ----------

    def joints_to_si(self, values: Sequence[float]) -> FloatArray:
        return self.robot_units.joints_to_si(values)

    def joints_from_si(self, values: Sequence[float] | FloatArray) -> list[float]:
        return self.robot_units.joints_from_si(values)

    # ------------------------------------------------------------------ the control loop -----

    def step(self) -> Snapshot:
        """One command cycle: backend fault -> executor -> backend command -> backend step
        (physics, or sending) -> feedback -> arrivals -> safety."""
        fault = self.backend.fault()
        if fault:   # before anything is commanded in this cycle
            self.raise_alarm(ALARM_BACKEND_FAULT, FAULT, f'{self.backend.name}: {fault}')
        with self._lock:
            pending, self._pending = self._pending, []
            for req in pending:
                if req[0] == 'servo':
                    try:
                        self.backend.set_servo(req[1])
                    except ActError as exc:  # e.g. the e-stop was pressed meanwhile
                        self.servo_on = False
                        self.executor.halt()
                        self.queue.abort_all(f'servo on failed: {exc}')
            for motion_id, reason in self.backend.motion_failures():
                self._controller_failed(motion_id, reason)
            if self.servo_on and not self.alarms and self.snapshot().feedback_fresh:
                sp = self.executor.step(self.cycle_s)
                if sp.gripper_force != self._gripper_force:   # a GripperCommand's max_effort
                    self._gripper_force = sp.gripper_force
                    self.backend.set_gripper_force(sp.gripper_force)
                self.backend.command_setpoint(JointCommand(
                    sp.q, sp.qd, sp.qdd, self.cycle_s, sp.gripper, sp.gripper_force,
                    self.executor.segment()))
                self.trajectories.on_setpoint(sp)
                if self.arrivals is not None:          # a lagging backend
                    self.commands.push(self._cycle, sp.q)
                    self.arrivals.on_setpoint(sp, self._cycle)
                else:
                    self.queue.finish(sp)
        self.backend.step()
        self._cycle += 1
        snap = self._read_feedback()
        if self.arrivals is not None and snap.feedback_fresh:
            with self._lock:
                self.arrivals.poll(snap.q)
        self.trajectories.on_feedback(snap.q, snap.qd)
        self.safety.check(snap, self.backend, self.alarms, self.servo_on,
                          self._commanded(snap.q), self.settings)
        return snap

    def _commanded(self, q_measured) -> np.ndarray:
        """What the measured joints are checked against: this cycle's command, or (a lagging
        backend) the commanded path: the commands of the tracking window before the feedback
        was measured and, when the arm is near none of them, the running segment's setpoints
        of the window ahead too (already sent to the arm's controller, which runs them at
        their stamps: a cycle of ours that ran late has not issued them yet)."""
        if self.lagging and self.commands.count:
            age = max(0, int(self._now_ns()) - self._feedback_ns) / (self.cycle_s * 1e9)
            past = self.commands.window(self._cycle - self._window - int(np.ceil(age)))[1]
            lim = self.safety.tracking_limit
            if np.min(np.max(np.abs(past - q_measured) / lim, axis=1)) <= 1.0:
                return past
            with self._lock:
                seg = self.executor.segment()
            if seg is None or seg.kind == 'gripper':
                return past
            ahead = seg.samples(self.cycle_s, self._window, corrected=False)[1]
            return np.vstack([past, ahead])
        return self.executor.command()[0]

    def _controller_failed(self, motion_id: int, reason: str) -> None:
        """The arm's controller refused or aborted a motion (under the lock): it ends NG with
        the controller's reason; the motions queued after it are dropped (planned from its
        end) and the command restarts from where the arm is."""
        if self.arrivals is not None and self.arrivals.fail(motion_id, reason):
            return
        rec = self.queue.records.get(motion_id)
        if rec is None:
            return
        rec.abort_reason = reason
        for mid, other in self.queue.records.items():
            if mid != motion_id:
                other.abort_reason = (f'dropped: motion {motion_id} before it was refused by '
                                      f'the controller ({reason})')
        self.queue.discard()
        q_measured = self.snapshot().q
        self.executor.reset(q_measured, self._gripper_measured())
        self.commands.clear()
        self.commands.push(self._cycle, q_measured)

    def _tcp_now(self, q) -> np.ndarray:
        """``tcp_in_robot(q)`` with the offsets in force; an identity offset is skipped
        (bit-identical result, saves the inverse and two products in every cycle)."""
        robot_in_base = self.settings.robot_in_base
        tcp_in_flange = self.settings.tcp_in_flange
        if robot_in_base is not self._offsets_seen[0] or \
                tcp_in_flange is not self._offsets_seen[1]:
            self._offsets_seen = (robot_in_base, tcp_in_flange)
            self._offsets_args = (none_if_identity(robot_in_base),
                                  none_if_identity(tcp_in_flange))
        return self.kin.tcp_in_robot(q, *self._offsets_args)

    def _read_feedback(self) -> Snapshot:
        fb = self.backend.feedback()
        self._feedback_ns = int(fb.stamp_ns)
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
                progress=float(self.executor.progress), cycle=self._cycle,
                feedback_fresh=bool(fb.fresh), feedback_stale=fb.stale_reason)
            self._snapshot = snap
        return snap

    def snapshot(self) -> Snapshot:
        with self._lock:
            assert self._snapshot is not None   # read once in __init__
            return self._snapshot

    @property
    def cycle(self) -> int:
        """Control cycles stepped so far (read without the lock: an int)."""
        return self._cycle

    def _state_bits(self) -> int:
        """getState: servo on and alarm from the core, the rest from the executor's rule;
        busy also until a lagging arm has arrived (its motions end after the executor's)."""
        bits = (SERVO_ON if self.servo_on else 0) | (ALARMED if self.alarms else 0) | \
            self.executor.state_bits()
        if self.arrivals is not None and self.arrivals.waiting:
            bits |= MOVING
        return bits

    # ------------------------------------------------------------------ alarms, e-stop -------

    def raise_alarm(self, code: int, type_: int, description: str) -> None:
        """Raise an alarm: the arm halts at once, the queue and every pending motion end."""
        with self._lock:
            if code in self.alarms:
                return
            self.alarms[code] = AlarmInfo(code, type_, description)
            self.alarm_stamps[code] = int(self._now_ns())
            self.executor.halt()
            self.queue.discard()
            self.queue.abort_all(f'aborted by alarm 0x{code:x}: {description}')

    def emergency_stop(self) -> None:
        """The e-stop input: alarm 0x1 and servos off (released by :meth:`release_estop`)."""
        with self._lock:
            self.estop_input = True
            # The input latches in the simulation now (a flag: a release before the next
            # cycle cannot come before it); the brakes come with the servo off request.
            self.backend.press_emergency_stop()
            self._servo_off_locked('emergency stop')
            self.raise_alarm(ALARM_EMERGENCY_STOP, FAULT, 'emergency stop pressed')

    def release_estop(self) -> None:
        with self._lock:
            self.estop_input = False
            # Only a flag in the simulation: release at once so a clearAlarms right after
            # this sees the input released (no wait for the next control cycle).
            self.backend.release_emergency_stop()

    # ------------------------------------------------------------------ dispatch -------------

    def call(self, idl: str, **args: Any) -> tuple[int, str, Answer | None]:
        """Run one operation by IDL name; never raises.

        :returns: ``(code, comment, answer)``; ``answer`` is ``None`` unless the code is OK.
        """
        method = self._ops.get(idl)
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

    # ------------------------------------------------------------------ standard ROS goals ---

    def follow_joint_trajectory(self, goal: TrajectoryGoal) -> TrajectoryRun:
        """Check and place a FollowJointTrajectory goal as a sampled joint trajectory, with
        joint_trajectory_controller's replacement rules (never raises; the ROS adapter checks
        first, to reject at the goal response: ``trajectories.check`` / ``.follow``).

        :returns: the run: refused (``error_code`` set, nothing queued) or accepted (its
            ``record`` ends like any motion's; then ``result()``).
        """
        return self.trajectories.follow(goal)

    def gripper_command(self, position_m: float,
                        max_effort_n: float) -> tuple[int, str, Answer | None]:
        """Queue a GripperCommand goal (never raises): ``(code, comment, answer | None)``."""
        try:
            if self.cfg.gripper is not None and not self.backend.has_gripper:
                self._no_gripper()
            ans = self.gripper_commands.command(position_m, max_effort_n)
        except Exception as exc:  # noqa: BLE001 - every failure becomes an answer
            code, comment = errors.to_return_id(exc)
            return code, comment, None
        return ans.code, ans.comment, ans

    def gripper_outcome(self, target_m: float) -> GripperOutcome:
        """The measured gripper against ``target_m`` (reached / stalled)."""
        return self.gripper_commands.outcome(self.snapshot(), target_m)

    def cancel_motion(self, motion_id: int) -> bool:
        """Cancel one motion (action cancel): decelerate if it runs, drop it if it waits."""
        return self.queue.cancel(motion_id)

    # ------------------------------------------------------------------ motions: state -------

    def _check_can_move(self, ratio_field: str | None) -> None:
        if not self.servo_on:
            raise NotServoOnError('servo is off: call servoON before a motion')
        if self.alarms:
            raise StatusError('an alarm is active: ' + '; '.join(
                f'0x{a.code:x} {a.description}' for a in self.alarms.values())
                + ' (remove the cause, then clearAlarms)')
        if ratio_field:
            self.settings.check_speed_ratio(ratio_field)   # the plan's own rule, asked first
        if self.executor.queue_length >= self.cfg.queue_depth:
            raise errors.QueueFullError(f'the motion queue is full ({self.cfg.queue_depth} '
                                        f'motions); wait for one to finish or stop')

    def _queue_end(self) -> np.ndarray:
        with self._lock:
            return self.executor.end_state()[0]

    def _settings_from(self, q_start):
        """The planner's settings for a motion from ``q_start`` (SI): the limits widened where
        the start is outside them (limit recovery, shared spec section 9)."""
        s = self.settings
        tcp = (self.kin.tcp_in_robot(q_start, s.robot_in_base, s.tcp_in_flange)
               if self.kin.spec.has_cartesian else None)
        return s.recovering_from(q_start, tcp)

